#include <gtest/gtest.h>

#include "model/point_index.hpp"
#include "model/sampling.hpp"
#include "model/test_meshes.hpp"

using namespace binpick;
using namespace binpick::testing;

TEST(RepairOrientation, ConsistentMeshIsLeftAlone) {
  TriangleMesh m = Cube(10);
  const OrientationRepair r = RepairOrientation(m);
  EXPECT_EQ(r.flipped_faces, 0u);
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_EQ(r.components, 1u);
}

TEST(RepairOrientation, InwardMeshIsFlippedWithWarning) {
  TriangleMesh m = Cube(10);
  for (Vec3i& f : m.faces) std::swap(f[1], f[2]);
  const OrientationRepair r = RepairOrientation(m);
  EXPECT_EQ(r.flipped_faces, 12u);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("inward"), std::string::npos);
  const MeshStats s = ComputeMeshStats(m);
  EXPECT_NEAR(s.signed_volume, 1000.0, 1e-6);
  EXPECT_TRUE(s.closed);
}

TEST(RepairOrientation, InconsistentFacesAreRepaired) {
  TriangleMesh m = Annulus(20, 10, 8, 24);
  const TriangleMesh original = m;
  for (std::size_t f = 0; f < m.faces.size(); f += 7) std::swap(m.faces[f][1], m.faces[f][2]);
  const OrientationRepair r = RepairOrientation(m);
  EXPECT_EQ(r.flipped_faces, (original.faces.size() + 6) / 7);
  ASSERT_FALSE(r.warnings.empty());
  for (std::size_t f = 0; f < m.faces.size(); ++f)
    EXPECT_LT((FaceNormal(m, f) - FaceNormal(original, f)).norm(), 1e-5f) << "face " << f;
  EXPECT_TRUE(ComputeMeshStats(m).closed);
}

TEST(RepairOrientation, OpenMeshIsReported) {
  TriangleMesh m = Cube(10);
  m.faces.pop_back();
  const OrientationRepair r = RepairOrientation(m);
  EXPECT_EQ(r.open_components, 1u);
  EXPECT_FALSE(r.warnings.empty());
}

TEST(Sampling, DenseSamplesLieOnTheSurfaceWithFaceNormals) {
  const TriangleMesh m = Cube(20);
  const DenseSurface d = SampleSurfaceDense(m, 1.0, 42);
  EXPECT_NEAR(d.area, 2400.0, 1e-6);
  EXPECT_NEAR(double(d.positions.size()), 2400.0, 150.0);
  for (std::size_t i = 0; i < d.positions.size(); ++i) {
    const Vec3f& p = d.positions[i];
    EXPECT_NEAR(p.cwiseAbs().maxCoeff(), 10.0f, 1e-4f);
    // The normal is the axis along which the point is on the boundary, outward.
    const Vec3f expected = (p.cwiseAbs().array() > 10.0f - 1e-4f).cast<float>().matrix().cwiseProduct(p / 10.0f);
    EXPECT_LT((d.normals[i] - expected).norm(), 1e-4f);
  }
  const DenseSurface again = SampleSurfaceDense(m, 1.0, 42);
  EXPECT_EQ(again.positions, d.positions);
}

// Poisson-disk subsampling: compatible samples are at least `step` apart and
// every dense point has a compatible sample within about 1.5 steps.
TEST(Sampling, SubsampleIsUniformAndCovers) {
  const TriangleMesh m = Annulus(30, 15, 20, 64);
  const DenseSurface d = SampleSurfaceDense(m, 0.5, 1);
  const double step = 3.0;
  const PointCloud s = SubsampleUniform(d.positions, d.normals, step, 30.0 * M_PI / 180.0, 2);
  ASSERT_TRUE(s.HasNormals());
  ASSERT_GT(s.size(), 100u);
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j)
      if (s.normals[i].dot(s.normals[j]) > 0.87f) {
        EXPECT_GE((s.positions[i] - s.positions[j]).norm(), step - 1e-4);
      }
  model_detail::PointIndex index(s.positions);
  std::vector<std::uint32_t> near;
  for (std::size_t i = 0; i < d.positions.size(); i += 13) {
    index.Radius(d.positions[i], float(1.5 * step), near);
    bool covered = false;
    for (std::uint32_t k : near) covered = covered || s.normals[k].dot(d.normals[i]) > 0.7f;
    EXPECT_TRUE(covered) << "dense point " << i;
  }
  for (const Vec3f& n : s.normals) EXPECT_NEAR(n.norm(), 1.0f, 1e-4f);
}

// A 1 mm card sampled at 4 mm keeps both faces (Vidal 2018's normal clusters).
TEST(Sampling, ThinPartKeepsBothSides) {
  const TriangleMesh m = Box(60, 40, 1);
  const DenseSurface d = SampleSurfaceDense(m, 0.5, 3);
  const PointCloud s = SubsampleUniform(d.positions, d.normals, 4.0, 30.0 * M_PI / 180.0, 4);
  std::size_t top = 0, bottom = 0;
  for (const Vec3f& n : s.normals) {
    if (n.z() > 0.99f) ++top;
    if (n.z() < -0.99f) ++bottom;
  }
  EXPECT_GT(top, 60u);
  EXPECT_GT(bottom, 60u);
  EXPECT_LT(std::abs(double(top) - double(bottom)), 0.25 * double(top));
}

TEST(Sampling, SurfaceCentroid) {
  TriangleMesh m = Box(10, 20, 30);
  for (Vec3f& v : m.vertices) v += Vec3f(1, 2, 3);
  EXPECT_LT((SurfaceCentroid(m) - Vec3d(1, 2, 3)).norm(), 1e-6);
}

#include <gtest/gtest.h>

#include "model/sampling.hpp"
#include "model/symmetry.hpp"
#include "model/test_meshes.hpp"

using namespace binpick;
using namespace binpick::testing;

namespace {

struct Prepared {
  DenseSurface dense;
  PointCloud samples;
  SymmetrySurface surface;
  SymmetryConfig config;
};

// The training pipeline's sampling: step 4% of the diameter, dense at step / 4,
// tolerance 1% of the diameter.
std::unique_ptr<Prepared> Prepare(const TriangleMesh& m) {
  auto p = std::make_unique<Prepared>();
  const double d = ComputeMeshStats(m).diameter;
  const double step = 0.04 * d;
  p->dense = SampleSurfaceDense(m, step / 4, 1);
  p->samples = SubsampleUniform(p->dense.positions, p->dense.normals, step, 30.0 * M_PI / 180.0, 2);
  p->surface.dense_positions = &p->dense.positions;
  p->surface.dense_normals = &p->dense.normals;
  p->surface.dense_spacing = p->dense.spacing;
  p->surface.probe = &p->samples;
  p->surface.centre = SurfaceCentroid(m);
  p->config.tolerance_mm = 0.01 * d;
  p->config.threads = 2;
  return p;
}

// Oracle for a polyhedron: the rotation maps the vertex set onto itself.
bool MapsVerticesOntoVertices(const TriangleMesh& m, const Pose3d& T, double tol) {
  for (const Vec3f& v : m.vertices) {
    const Vec3d q = T * v.cast<double>();
    bool hit = false;
    for (const Vec3f& w : m.vertices) hit = hit || (w.cast<double>() - q).norm() < tol;
    if (!hit) return false;
  }
  return true;
}

}  // namespace

TEST(Symmetry, CubeHasTheRotationGroupOfOrder24) {
  TriangleMesh m = Cube(40);
  for (Vec3f& v : m.vertices) v += Vec3f(5, -3, 7);  // off-origin: axes must pass through the centroid
  const auto p = Prepare(m);
  const Symmetries s = DetectSymmetries(p->surface, p->config);
  EXPECT_TRUE(s.continuous.empty());
  ASSERT_EQ(s.discrete.size(), 23u);
  for (std::size_t i = 0; i < s.discrete.size(); ++i) {
    EXPECT_TRUE(IsRotation(s.discrete[i].linear(), 1e-6));
    EXPECT_TRUE(MapsVerticesOntoVertices(m, s.discrete[i], 0.05)) << "element " << i;
    EXPECT_GT(RotationAngle(s.discrete[i].linear(), Mat3d::Identity()), 0.1);
    for (std::size_t j = 0; j < i; ++j) EXPECT_GT(RotationAngle(s.discrete[i].linear(), s.discrete[j].linear()), 0.1);
  }
}

TEST(Symmetry, BoxWithDistinctSidesHasThreeHalfTurns) {
  const TriangleMesh m = Box(60, 40, 20);
  const auto p = Prepare(m);
  const Symmetries s = DetectSymmetries(p->surface, p->config);
  EXPECT_TRUE(s.continuous.empty());
  ASSERT_EQ(s.discrete.size(), 3u);
  for (const Pose3d& T : s.discrete) {
    EXPECT_NEAR(RotationAngle(T.linear(), Mat3d::Identity()), M_PI, 1e-3);
    EXPECT_TRUE(MapsVerticesOntoVertices(m, T, 0.05));
  }
}

TEST(Symmetry, CylinderIsContinuousAboutItsAxis) {
  TriangleMesh m = Cylinder(20, 50, 96);
  const auto p = Prepare(m);
  const Symmetries s = DetectSymmetries(p->surface, p->config);
  ASSERT_EQ(s.continuous.size(), 1u);
  EXPECT_GT(std::abs(s.continuous[0].axis.z()), 0.9999);
  EXPECT_LT(Vec3d(s.continuous[0].offset.x(), s.continuous[0].offset.y(), 0).norm(), 0.05);
  // The end-over-end flip remains, once (other flips equal it up to the continuous rotation).
  ASSERT_EQ(s.discrete.size(), 1u);
  const Eigen::AngleAxisd flip(s.discrete[0].linear());
  EXPECT_NEAR(flip.angle(), M_PI, 1e-3);
  EXPECT_LT(std::abs(flip.axis().z()), 0.02);  // within the 2 degree resolution
}

TEST(Symmetry, RingIsContinuous) {
  TriangleMesh m = Annulus(40, 25, 12, 128);
  for (Vec3f& v : m.vertices) v = Eigen::AngleAxisf(0.7f, Vec3f(1, 1, 0).normalized()) * v + Vec3f(10, 20, 30);
  const auto p = Prepare(m);
  const Symmetries s = DetectSymmetries(p->surface, p->config);
  ASSERT_EQ(s.continuous.size(), 1u);
  const Vec3d axis = (Eigen::AngleAxisd(0.7, Vec3d(1, 1, 0).normalized()) * Vec3d::UnitZ());
  EXPECT_GT(std::abs(s.continuous[0].axis.dot(axis)), 0.9999);
  // The offset lies on the true axis through (10, 20, 30).
  const Vec3d off = s.continuous[0].offset - Vec3d(10, 20, 30);
  EXPECT_LT((off - off.dot(axis) * axis).norm(), 0.1);
  EXPECT_EQ(s.discrete.size(), 1u);
}

TEST(Symmetry, BracketWithHoleHasNone) {
  const TriangleMesh m = LBracketWithHole();
  const auto p = Prepare(m);
  const Symmetries s = DetectSymmetries(p->surface, p->config);
  EXPECT_TRUE(s.continuous.empty());
  EXPECT_TRUE(s.discrete.empty());
}

// A hexagonal prism: 6-fold about z plus six half-turns (dihedral D6, order 12).
TEST(Symmetry, HexagonalPrismIsDihedral) {
  const TriangleMesh m = Cylinder(30, 20, 6);
  const auto p = Prepare(m);
  const Symmetries s = DetectSymmetries(p->surface, p->config);
  EXPECT_TRUE(s.continuous.empty());
  ASSERT_EQ(s.discrete.size(), 11u);
  for (const Pose3d& T : s.discrete) EXPECT_TRUE(MapsVerticesOntoVertices(m, T, 0.05));
}

TEST(Symmetry, ErrorOfIdentityIsZeroAndOfAWrongTurnIsLarge) {
  const TriangleMesh m = LBracketWithHole();
  const auto p = Prepare(m);
  const SymmetryError e0 = MeasureSymmetryError(p->surface, Pose3d::Identity(), p->config);
  EXPECT_LT(e0.mean_mm, 1e-3);
  EXPECT_EQ(e0.outlier_fraction, 0.0);
  const SymmetryError e1 = MeasureSymmetryError(p->surface, RotationAboutLine(Vec3d::UnitZ(), p->surface.centre, M_PI / 2), p->config);
  EXPECT_GT(e1.outlier_fraction, 0.1);
}

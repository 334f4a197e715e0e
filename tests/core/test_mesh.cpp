#include <gtest/gtest.h>

#include <random>

#include "core/error.hpp"
#include "core/mesh.hpp"
#include "core/types.hpp"

using namespace binpick;

namespace {
// Unit-free cube of side s centred at the origin, outward winding.
TriangleMesh Cube(float s) {
  TriangleMesh m;
  const float h = s / 2;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1 ? h : -h, i & 2 ? h : -h, i & 4 ? h : -h);
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (auto& t : f) m.faces.emplace_back(t[0], t[1], t[2]);
  return m;
}
}  // namespace

TEST(MeshStats, CubeAreaVolumeDiameterClosed) {
  const MeshStats s = ComputeMeshStats(Cube(10));
  EXPECT_NEAR(s.surface_area, 600.0, 1e-6);
  EXPECT_NEAR(s.signed_volume, 1000.0, 1e-6);
  EXPECT_NEAR(s.diameter, 10.0 * std::sqrt(3.0), 1e-5);
  EXPECT_TRUE(s.closed);
  EXPECT_EQ(s.degenerate_faces, 0u);
}

TEST(MeshStats, OpenMeshIsNotClosed) {
  TriangleMesh m = Cube(10);
  m.faces.pop_back();
  EXPECT_FALSE(ComputeMeshStats(m).closed);
}

// Back faces may be culled only for a closed mesh wound outward: open, or
// turned inside out, it would lose faces that are seen.
TEST(MeshStats, OnlyAClosedOutwardMeshMayCullItsBackFaces) {
  TriangleMesh m = Cube(10);
  EXPECT_TRUE(IsClosedOutward(m));
  TriangleMesh inside_out = m;
  for (Vec3i& f : inside_out.faces) std::swap(f[1], f[2]);
  EXPECT_TRUE(ComputeMeshStats(inside_out).closed);
  EXPECT_FALSE(IsClosedOutward(inside_out));
  m.faces.pop_back();
  EXPECT_FALSE(IsClosedOutward(m));
  EXPECT_FALSE(IsClosedOutward(TriangleMesh{}));
}

TEST(Diameter, LargeSetMatchesBruteForce) {
  std::mt19937 rng{7};
  std::normal_distribution<float> n(0, 1);
  std::vector<Vec3f> pts;
  for (int i = 0; i < 6000; ++i) pts.emplace_back(40 * n(rng), 20 * n(rng), 10 * n(rng));
  double brute = 0;
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (std::size_t j = i + 1; j < pts.size(); ++j) brute = std::max(brute, double((pts[i] - pts[j]).norm()));
  EXPECT_NEAR(Diameter(pts), brute, 1e-3);  // exact, not approximate
}

TEST(Pose, OrthonormalizeRepairsDrift) {
  Pose3d T = Pose3d::Identity();
  const Mat3d R0 = Eigen::AngleAxisd(0.7, Vec3d(1, 2, 3).normalized()).toRotationMatrix();
  T.linear() = R0;
  T.linear()(0, 1) += 1e-3;
  T.translation() = Vec3d(1, 2, 3);
  EXPECT_FALSE(IsRotation(T.linear(), 1e-5));
  const Pose3d R = OrthonormalizePose(T);
  EXPECT_TRUE(IsRotation(R.linear(), 1e-9));
  EXPECT_EQ(R.translation(), T.translation());
  EXPECT_LT(RotationAngle(R.linear(), R0), 1e-3);
}

// Splitting long edges keeps the surface: the same area, volume and
// closedness, no edge longer than asked, and every new vertex on the old
// surface (a cube's faces stay planar).
TEST(SubdivideLongEdges, SplitsEveryLongEdgeAndKeepsTheClosedSurface) {
  const TriangleMesh cube = Cube(10);
  const TriangleMesh fine = SubdivideLongEdges(cube, 2.0);
  const MeshStats a = ComputeMeshStats(cube), b = ComputeMeshStats(fine);
  EXPECT_TRUE(b.closed);
  EXPECT_TRUE(IsClosedOutward(fine));
  EXPECT_NEAR(b.surface_area, a.surface_area, 1e-6 * a.surface_area);
  EXPECT_NEAR(b.signed_volume, a.signed_volume, 1e-6 * a.signed_volume);
  EXPECT_EQ(b.degenerate_faces, 0u);
  EXPECT_GT(fine.faces.size(), 12u * 16);
  for (const Vec3i& f : fine.faces)
    for (int k = 0; k < 3; ++k)
      EXPECT_LE((fine.vertices[std::size_t(f[k])] - fine.vertices[std::size_t(f[(k + 1) % 3])]).norm(), 2.0f + 1e-5f);
  for (const Vec3f& v : fine.vertices) EXPECT_NEAR(v.cwiseAbs().maxCoeff(), 5.0f, 1e-5f);  // on a face of the cube
  // Short enough already: the mesh comes back as it was.
  const TriangleMesh same = SubdivideLongEdges(cube, 100.0);
  EXPECT_EQ(same.faces.size(), cube.faces.size());
  EXPECT_EQ(same.vertices.size(), cube.vertices.size());
  EXPECT_THROW(SubdivideLongEdges(cube, 0.0), InputError);
}

#include <gtest/gtest.h>

#include "model/sampling.hpp"
#include "model/test_meshes.hpp"
#include "model/views.hpp"

using namespace binpick;
using namespace binpick::testing;

namespace {
PointCloud Samples(const TriangleMesh& m, double step) {
  const DenseSurface d = SampleSurfaceDense(m, step / 4, 1);
  return SubsampleUniform(d.positions, d.normals, step, 30.0 * M_PI / 180.0, 2);
}
}  // namespace

TEST(Views, FibonacciDirectionsAreUnitAndSpread) {
  const auto dirs = SphereViewDirections(162);
  ASSERT_EQ(dirs.size(), 162u);
  Vec3f sum = Vec3f::Zero();
  for (const Vec3f& d : dirs) {
    EXPECT_NEAR(d.norm(), 1.0f, 1e-5f);
    sum += d;
  }
  EXPECT_LT(sum.norm() / 162.0f, 0.02f);
  // Every direction on the sphere is within 15 degrees of a view.
  for (const Vec3f& probe : SphereViewDirections(1000)) {
    float best = -1;
    for (const Vec3f& d : dirs) best = std::max(best, d.dot(probe));
    EXPECT_GT(best, std::cos(15.0f * float(M_PI) / 180.0f));
  }
}

// Seen from +z, a box shows exactly its top face.
TEST(Views, BoxFromAboveShowsTheTopFace) {
  const TriangleMesh m = Box(40, 30, 20);
  const PointCloud s = Samples(m, 3.0);
  const ViewSet v = ComputeViews(s, &m, {Vec3f::UnitZ()}, 3.0, 1);
  std::vector<std::uint32_t> expected;
  for (std::uint32_t i = 0; i < s.size(); ++i)
    if (s.normals[i].z() > 0.5f) expected.push_back(i);
  EXPECT_EQ(v.visible[0], expected);
}

// Seen from the side, a ring hides its whole inner wall behind the near outer wall.
TEST(Views, RingHidesItsInnerWallFromTheSide) {
  const TriangleMesh m = Annulus(30, 20, 10, 96);
  const PointCloud s = Samples(m, 2.0);
  for (const Vec3f& dir : std::vector<Vec3f>{Vec3f::UnitX(), Vec3f(0.6f, 0.8f, 0.0f)}) {
    const ViewSet v = ComputeViews(s, &m, {dir}, 2.0, 1);
    std::size_t outer_facing = 0, outer_seen = 0;
    for (std::uint32_t i : v.visible[0]) {
      const Vec3f& p = s.positions[i];
      const float radial = Vec3f(p.x(), p.y(), 0).norm();
      EXPECT_GT(radial, 25.0f) << "inner wall sample " << i << " reported visible";
    }
    for (std::uint32_t i = 0; i < s.size(); ++i) {
      const Vec3f& p = s.positions[i];
      // Surfaces seen at more than ~70 degrees from the view may be judged hidden.
      if (Vec3f(p.x(), p.y(), 0).norm() > 29.0f && s.normals[i].dot(dir) > 0.5f) {
        ++outer_facing;
        outer_seen += std::binary_search(v.visible[0].begin(), v.visible[0].end(), i);
      }
    }
    EXPECT_GT(outer_facing, 20u);
    EXPECT_EQ(outer_seen, outer_facing);
  }
}

TEST(Views, CloudWithoutMeshUsesSplats) {
  const TriangleMesh m = Box(40, 30, 20);
  const PointCloud s = Samples(m, 3.0);
  const ViewSet v = ComputeViews(s, nullptr, {Vec3f::UnitZ(), -Vec3f::UnitX()}, 3.0, 2);
  for (std::uint32_t i : v.visible[0]) EXPECT_GT(s.normals[i].z(), 0.5f);
  for (std::uint32_t i : v.visible[1]) EXPECT_LT(s.normals[i].x(), -0.5f);
  std::size_t top = 0;
  for (std::uint32_t i = 0; i < s.size(); ++i) top += s.normals[i].z() > 0.5f;
  EXPECT_EQ(v.visible[0].size(), top);
}

TEST(Views, BitsetsMatchLists) {
  ViewSet v;
  v.view_dirs.resize(70, Vec3f::UnitZ());
  v.visible.resize(70);
  v.visible[0] = {1, 2};
  v.visible[69] = {2};
  std::size_t words = 0;
  const auto bits = VisibilityBits(v, 3, words);
  EXPECT_EQ(words, 2u);
  EXPECT_EQ(bits[0 * 2 + 0], 0u);
  EXPECT_EQ(bits[1 * 2 + 0], 1u);
  EXPECT_EQ(bits[2 * 2 + 0], 1u);
  EXPECT_EQ(bits[2 * 2 + 1], std::uint64_t(1) << 5);
}

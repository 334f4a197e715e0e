// Renderer against analytic oracles: planes at known depth, occlusion order,
// near-plane clipping, and thread-count independence.
#include <gtest/gtest.h>

#include <random>

#include "core/error.hpp"
#include "core/render.hpp"
#include "sim/mesh_builders.hpp"

namespace binpick {
namespace {

CameraIntrinsics TestCamera() {
  CameraIntrinsics K;
  K.fx = K.fy = 500;
  K.cx = 159.5;
  K.cy = 119.5;
  K.width = 320;
  K.height = 240;
  return K;
}

Pose3d At(double x, double y, double z) {
  Pose3d T = Pose3d::Identity();
  T.translation() = Vec3d(x, y, z);
  return T;
}

TEST(Render, BoxFrontFaceHasExactDepth) {
  const TriangleMesh box = sim::MakeBox(Vec3f(100, 80, 20));  // centred at the origin
  const auto K = TestCamera();
  const auto out = RenderDepth({{&box, At(0, 0, 500)}}, K);
  // The face nearest to the camera is z = 500 - 10; its image spans
  // |u - cx| <= fx * 50 / 490.
  int inside = 0;
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      const double x = (u - K.cx) * 490.0 / K.fx, y = (v - K.cy) * 490.0 / K.fy;
      const bool expect = std::abs(x) < 49.9 && std::abs(y) < 39.9;
      const bool outside = std::abs(x) > 50.1 || std::abs(y) > 40.1;
      if (expect) {
        ++inside;
        ASSERT_NEAR(out.depth.at(u, v), 490.0, 1e-3) << u << "," << v;
        ASSERT_EQ(out.instance.at(u, v), 0);
      } else if (outside) {
        ASSERT_EQ(out.depth.at(u, v), 0.0f);
        ASSERT_EQ(out.instance.at(u, v), -1);
      }
    }
  EXPECT_GT(inside, 5000);
}

TEST(Render, TiltedPlaneMatchesRayIntersection) {
  // A large box rotated 30 degrees about x: its top face is the plane
  // n . p = d. Each pixel ray p = s * (x, y, 1) hits it at s = d / (n . r).
  const TriangleMesh box = sim::MakeBox(Vec3f(400, 400, 10));
  Pose3d T = At(0, 0, 600);
  T.linear() = Eigen::AngleAxisd(0.5235987755982988, Vec3d::UnitX()).toRotationMatrix();
  const auto K = TestCamera();
  RenderConfig cfg;
  cfg.want_normals = true;
  const auto out = RenderDepth({{&box, T}}, K, cfg);
  const Vec3d n = T.linear() * Vec3d(0, 0, -1);  // face towards the camera
  const double d = n.dot(T * Vec3d(0, 0, -5));
  int checked = 0;
  for (int v = 20; v < K.height - 20; v += 7)
    for (int u = 20; u < K.width - 20; u += 7) {
      const Vec3d r((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
      const double z = d / n.dot(r);
      ASSERT_NEAR(out.depth.at(u, v), z, 1e-3 * z) << u << "," << v;
      ASSERT_LT((out.normals.at(u, v).cast<double>() - n).norm(), 1e-5);
      ++checked;
    }
  EXPECT_GT(checked, 500);
}

TEST(Render, NearerInstanceOccludesFartherOne) {
  const TriangleMesh big = sim::MakeBox(Vec3f(200, 200, 10));
  const TriangleMesh small = sim::MakeBox(Vec3f(20, 20, 10));
  const auto K = TestCamera();
  const auto out = RenderDepth({{&big, At(0, 0, 800)}, {&small, At(0, 0, 700)}}, K);
  EXPECT_EQ(out.instance.at(160, 120), 1);
  EXPECT_NEAR(out.depth.at(160, 120), 695.0, 1e-3);
  EXPECT_EQ(out.instance.at(160 + 40, 120), 0);
  EXPECT_NEAR(out.depth.at(160 + 40, 120), 795.0, 1e-3);
  // Swapping the order changes nothing but the indices.
  const auto swapped = RenderDepth({{&small, At(0, 0, 700)}, {&big, At(0, 0, 800)}}, K);
  EXPECT_EQ(swapped.depth.data, out.depth.data);
}

TEST(Render, ClipsAtNearPlaneAndIgnoresGeometryBehind) {
  // A box straddling the camera centre: only its far face (z = +50) is in front
  // of the near plane, so every pixel sees z = 50 (the inside of the box).
  const TriangleMesh box = sim::MakeBox(Vec3f(2000, 2000, 100));
  const auto K = TestCamera();
  const auto out = RenderDepth({{&box, At(0, 0, 0)}}, K);
  for (int v = 0; v < K.height; v += 13)
    for (int u = 0; u < K.width; u += 13) ASSERT_NEAR(out.depth.at(u, v), 50.0, 1e-3);
  const auto behind = RenderDepth({{&box, At(0, 0, -500)}}, K);
  for (float z : behind.depth.data) ASSERT_EQ(z, 0.0f);
}

TEST(Render, ThreadCountDoesNotChangeTheImage) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  const TriangleMesh box = sim::MakeBox(Vec3f(30, 20, 10));
  std::vector<RenderInstance> inst;
  for (int i = 0; i < 40; ++i) {
    Pose3d T = At(60 * U(rng), 40 * U(rng), 400 + 50 * U(rng));
    T.linear() = Eigen::AngleAxisd(3 * U(rng), Vec3d(U(rng), U(rng), U(rng)).normalized()).toRotationMatrix();
    inst.push_back({&box, T});
  }
  const auto K = TestCamera();
  const auto a = RenderDepth(inst, K, {}, 1);
  const auto b = RenderDepth(inst, K, {}, 4);
  EXPECT_EQ(a.depth.data, b.depth.data);
  EXPECT_EQ(a.instance.data, b.instance.data);
}

TEST(Render, RejectsBadInput) {
  auto K = TestCamera();
  EXPECT_THROW(RenderDepth({{nullptr, Pose3d::Identity()}}, K), InputError);
  K.fx = 0;
  EXPECT_THROW(RenderDepth({}, K), InputError);
  TriangleMesh broken;
  broken.vertices = {Vec3f(0, 0, 100)};
  broken.faces = {Vec3i(0, 0, 5)};
  EXPECT_THROW(RenderDepth({{&broken, Pose3d::Identity()}}, TestCamera()), InputError);
}

}  // namespace
}  // namespace binpick

namespace binpick {
namespace {
TEST(Render, BackFaceCullingOfAClosedMeshChangesNothing) {
  const TriangleMesh box = sim::MakeLathe({{0, -20}, {15, -20}, {15, 5}, {25, 5}, {25, 20}, {0, 20}}, 40);
  Pose3d T = At(10, -5, 300);
  T.linear() = Eigen::AngleAxisd(0.7, Vec3d(1, 2, 0.5).normalized()).toRotationMatrix();
  const auto a = RenderDepth({{&box, T, false}}, TestCamera());
  const auto b = RenderDepth({{&box, T, true}}, TestCamera());
  EXPECT_EQ(a.depth.data, b.depth.data);
  EXPECT_EQ(a.instance.data, b.instance.data);
}
}  // namespace
}  // namespace binpick

// Resting poses on a floor (quasi-static, convex hull) and the grasps that
// reach a part in them, on hand-built parts with known answers.
#include <gtest/gtest.h>

#include <cmath>

#include "model/resting.hpp"
#include "model/test_meshes.hpp"

namespace binpick {
namespace {

using testing::Box;
using testing::Cube;

double Sum(const std::vector<RestingPose>& poses) {
  double s = 0;
  for (const RestingPose& p : poses) s += p.probability;
  return s;
}

// Solid angle of a centred a x b face at distance d (a rectangular pyramid's apex angle).
double FaceShare(double a, double b, double d) {
  return 4 * std::asin(a * b / std::sqrt((a * a + 4 * d * d) * (b * b + 4 * d * d))) / (4 * M_PI);
}

TEST(RestingPoses, ACubeRestsOnEachFaceAlike) {
  const std::vector<RestingPose> poses = RestingPoses(Cube(30));
  ASSERT_EQ(poses.size(), 6u);
  for (const RestingPose& p : poses) {
    EXPECT_NEAR(p.probability, 1.0 / 6, 1e-6);
    EXPECT_NEAR(p.down_object.cwiseAbs().maxCoeff(), 1.0, 1e-6);  // a face normal: an axis
  }
  EXPECT_NEAR(Sum(poses), 1, 1e-9);
}

TEST(RestingPoses, APlateRestsMostlyOnItsLargeFaces) {
  const std::vector<RestingPose> poses = RestingPoses(Box(60, 40, 20));
  ASSERT_EQ(poses.size(), 6u);
  EXPECT_NEAR(Sum(poses), 1, 1e-9);
  // The two 60 x 40 faces first, each with the solid angle it subtends from the centre.
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(std::abs(poses[i].down_object.z()), 1.0, 1e-6);
    EXPECT_NEAR(poses[i].probability, FaceShare(60, 40, 10), 1e-6);
  }
  EXPECT_GT(poses[1].probability, poses[2].probability);
}

// A prism whose cross-section is the obtuse triangle A (0, 0), B (10, 0),
// C (60, 10): its centre of mass (x = 23.3) lies beyond the short face AB,
// so a part landing on AB rolls over B onto BC; AB is no resting pose.
TEST(RestingPoses, APartLandingOnAnUnstableFaceRollsOntoItsNeighbour) {
  TriangleMesh m;
  const float h = 40;
  for (float z : {0.f, h}) {
    m.vertices.emplace_back(0.f, 0.f, z);
    m.vertices.emplace_back(10.f, 0.f, z);
    m.vertices.emplace_back(60.f, 10.f, z);
  }
  const int A = 0, B = 1, C = 2, A1 = 3, B1 = 4, C1 = 5;
  const int f[8][3] = {{A, C, B}, {A1, B1, C1}, {A, B, B1}, {A, B1, A1}, {B, C, C1}, {B, C1, B1}, {C, A, A1}, {C, A1, C1}};
  for (auto& t : f) m.faces.emplace_back(t[0], t[1], t[2]);
  const std::vector<RestingPose> poses = RestingPoses(m);
  EXPECT_NEAR(Sum(poses), 1, 1e-9);
  const Vec3d ab_down(0, -1, 0), bc_down = Vec3d(10, -50, 0).normalized();
  double on_ab = 0, on_bc = 0;
  for (const RestingPose& p : poses) {
    if (p.down_object.dot(ab_down) > 0.999) on_ab += p.probability;
    if (p.down_object.dot(bc_down) > 0.999) on_bc += p.probability;
  }
  EXPECT_EQ(on_ab, 0.0);
  EXPECT_GT(on_bc, 0.2);
}

TEST(RestingPoses, TooFewPointsHaveNone) {
  TriangleMesh m;
  m.vertices = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)};
  m.faces.emplace_back(0, 1, 2);
  EXPECT_TRUE(RestingPoses(m).empty());
  EXPECT_TRUE(RestingPoses(TriangleMesh{}).empty());
}

// A plate with one suction grasp, on its bottom face (the cup moves up into
// it): reachable from above only when the plate lies upside down. Jaws
// closing across it reach it in every pose, turned about the closing axis.
TEST(RestingGraspCoverage, AGraspOnTheFaceItRestsOnIsOutOfReach) {
  PartModel m;
  m.mesh = Box(60, 40, 20);
  SuctionGrasp bottom;
  bottom.position = Vec3f(0, 0, -10), bottom.approach = Vec3f::UnitZ();
  m.grasps.suction = {bottom};
  ParallelGrasp across;
  across.closing_axis = Vec3f::UnitX(), across.approach = -Vec3f::UnitZ(), across.width_mm = 60;
  m.grasps.parallel = {across};
  const std::vector<RestingPose> poses = RestingPoses(m.mesh);
  const double tilt = 40 * M_PI / 180;
  GraspCoverage c = RestingGraspCoverage(m, poses, tilt);
  EXPECT_NEAR(c.suction, FaceShare(60, 40, 10), 1e-6);  // upside down only
  // Closing along x: level except when the plate stands on a 40 x 20 end.
  EXPECT_NEAR(c.parallel, 1 - 2 * FaceShare(40, 20, 30), 1e-6);
  SuctionGrasp top = bottom;
  top.position = Vec3f(0, 0, 10), top.approach = -Vec3f::UnitZ();
  m.grasps.suction.push_back(top);
  c = RestingGraspCoverage(m, poses, tilt);
  EXPECT_NEAR(c.suction, 2 * FaceShare(60, 40, 10), 1e-6);
  // A user's grasps are taken as given: the jaws are not turned.
  m.grasps.user_defined = true;
  EXPECT_NEAR(RestingGraspCoverage(m, poses, tilt).parallel, FaceShare(60, 40, 10), 1e-6);
  EXPECT_EQ(RestingGraspCoverage(m, {}, tilt).suction, 0.0);
}

}  // namespace
}  // namespace binpick

#include <gtest/gtest.h>

#include "core/camera.hpp"
#include "core/error.hpp"

using namespace binpick;

namespace {
CameraIntrinsics SmallCamera() {
  CameraIntrinsics K;
  K.fx = 500;
  K.fy = 400;
  K.cx = 2;
  K.cy = 1.5;
  K.width = 4;
  K.height = 3;
  return K;
}
}  // namespace

TEST(BackProject, MatchesHandComputedPoints) {
  const CameraIntrinsics K = SmallCamera();
  DepthImage d(4, 3, 0.0f);
  d.at(0, 0) = 1000.0f;  // u=0, v=0: x = (0-2)*1000/500 = -4, y = (0-1.5)*1000/400 = -3.75
  d.at(3, 2) = 500.0f;   // u=3, v=2: x = (3-2)*500/500 = 1, y = (2-1.5)*500/400 = 0.625
  const PointCloud c = BackProject(d, K);
  ASSERT_TRUE(c.IsOrganized());
  EXPECT_EQ(c.width, 4);
  EXPECT_EQ(c.height, 3);
  EXPECT_EQ(CountValid(c), 2u);
  EXPECT_NEAR(c.positions[0].x(), -4.0f, 1e-5);
  EXPECT_NEAR(c.positions[0].y(), -3.75f, 1e-5);
  EXPECT_NEAR(c.positions[0].z(), 1000.0f, 1e-5);
  const Vec3f& p = c.positions[2 * 4 + 3];
  EXPECT_NEAR(p.x(), 1.0f, 1e-5);
  EXPECT_NEAR(p.y(), 0.625f, 1e-5);
  EXPECT_NEAR(p.z(), 500.0f, 1e-5);
  EXPECT_FALSE(PointCloud::IsValid(c.positions[1]));
}

TEST(BackProject, ProjectInvertsUnproject) {
  const CameraIntrinsics K = SmallCamera();
  const Vec3f p = K.Unproject(1.25, 2.5, 731.0);
  const auto uv = K.Project(p.cast<double>());
  ASSERT_TRUE(uv.has_value());
  EXPECT_NEAR(uv->x(), 1.25, 1e-4);
  EXPECT_NEAR(uv->y(), 2.5, 1e-4);
  EXPECT_FALSE(K.Project(Vec3d(0, 0, -1)).has_value());
}

TEST(BackProject, RejectsSizeMismatch) {
  DepthImage d(5, 3, 1.0f);
  try {
    BackProject(d, SmallCamera());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("5x3"), std::string::npos) << e.what();
  }
}

TEST(CameraIntrinsics, ValidateNamesTheProblem) {
  CameraIntrinsics K = SmallCamera();
  K.fx = std::nan("");
  EXPECT_THROW(K.Validate("cam.json"), InputError);
  K = SmallCamera();
  K.fy = -3;
  try {
    K.Validate("cam.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("cam.json: focal lengths must be positive", 0), 0u) << e.what();
  }
  EXPECT_NO_THROW(SmallCamera().Validate());
}

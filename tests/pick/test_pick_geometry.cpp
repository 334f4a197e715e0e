// The swept-volume tests against brute force (dense sampling of the sweep),
// and the gripper presets.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>

#include "core/error.hpp"
#include "model/part_model.hpp"
#include "model/test_meshes.hpp"
#include "pick/gripper.hpp"
#include "pick/pick.hpp"
#include "pick/sweep.hpp"

namespace binpick::test {
namespace {

bool InsideStatic(const GripperPrimitive& p, const Pose3d& T_grasp_primitive, const Vec3d& q, double grow) {
  const Vec3d a = T_grasp_primitive.inverse() * q;
  if (p.shape == PrimitiveShape::kBox)
    return (a.cwiseAbs() - (0.5 * p.size_mm + Vec3d::Constant(grow))).maxCoeff() <= 0;
  return a.head<2>().norm() <= p.radius_mm + grow && std::abs(a.z()) <= 0.5 * p.height_mm + grow;
}

// Brute force: is q inside the primitive at any sweep offset (0.05 mm steps)?
bool BruteSwept(const GripperPrimitive& p, const Pose3d& T, const Vec3d& q, double sweep, double grow) {
  for (double s = 0; s <= sweep + 1e-9; s += 0.05)
    if (InsideStatic(p, T, q + Vec3d(0, 0, s), grow)) return true;
  return false;
}

Pose3d RandomPose(std::mt19937& rng, double trans) {
  std::uniform_real_distribution<double> u(-1, 1);
  Pose3d T = Pose3d::Identity();
  T.linear() = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
  T.translation() = trans * Vec3d(u(rng), u(rng), u(rng));
  return T;
}

// A box (odd trials) or a cylinder (even) of 5-30 mm sizes at a random pose.
GripperPrimitive RandomPrimitive(std::mt19937& rng, int trial) {
  std::uniform_real_distribution<double> pos(5, 30);
  GripperPrimitive p;
  p.shape = trial % 2 ? PrimitiveShape::kBox : PrimitiveShape::kCylinder;
  p.radius_mm = pos(rng);
  p.height_mm = pos(rng);
  p.size_mm = Vec3d(pos(rng), pos(rng), pos(rng));
  p.T_grasp_primitive = RandomPose(rng, 20);
  return p;
}

TEST(SweptPrimitive, PointTestsMatchBruteForce) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  int checked = 0, hits = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const GripperPrimitive p = RandomPrimitive(rng, trial);
    const double sweep = 40;
    const detail::SweptPrimitive sp = detail::PrepareSwept(p, 0, 0, sweep);
    for (int k = 0; k < 200; ++k) {
      const Vec3d q(40 * u(rng), 40 * u(rng), 50 * u(rng));
      const bool lo = BruteSwept(p, p.T_grasp_primitive, q, sweep, -0.05);
      const bool hi = BruteSwept(p, p.T_grasp_primitive, q, sweep, 0.05);
      if (lo != hi) continue;  // within the sampling tolerance of the boundary
      ++checked;
      hits += lo;
      EXPECT_EQ(detail::SweptHits(sp, q), lo) << "trial " << trial << " point " << q.transpose();
    }
  }
  EXPECT_GT(checked, 10000);
  EXPECT_GT(hits, 300);  // the test exercises both outcomes
}

// A segment hits the sweep when any of its points does: dense sampling of the
// segment (0.1 mm) with the point test, away from the boundary.
TEST(SweptPrimitive, SegmentTestsMatchDenseSampling) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  int checked = 0, hits = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const GripperPrimitive p = RandomPrimitive(rng, trial);
    const double sweep = trial % 4 < 2 ? 40 : 0;
    const detail::SweptPrimitive sp = detail::PrepareSwept(p, 0, 0, sweep);
    const auto sampled = [&](const Vec3d& a, const Vec3d& b, double grow) {
      const int n = std::max(1, int(std::ceil((b - a).norm() / 0.1)));
      for (int i = 0; i <= n; ++i)
        if (BruteSwept(p, p.T_grasp_primitive, a + (double(i) / n) * (b - a), sweep, grow)) return true;
      return false;
    };
    for (int k = 0; k < 25; ++k) {
      const Vec3d a(40 * u(rng), 40 * u(rng), 50 * u(rng));
      // Along a viewing ray from a camera far above: mostly along z, some tilt; a point now and then.
      const Vec3d b = k % 5 == 0 ? a : a + Vec3d(4 * u(rng), 4 * u(rng), 12 * u(rng));
      const bool lo = sampled(a, b, -0.1), hi = sampled(a, b, 0.1);
      if (lo != hi) continue;
      ++checked;
      hits += lo;
      EXPECT_EQ(detail::SweptHitsSegment(sp, a, b), lo) << "trial " << trial << " segment " << a.transpose() << " -> " << b.transpose();
      if (a == b) {
        EXPECT_EQ(detail::SweptHitsSegment(sp, a, b), detail::SweptHits(sp, a));
      }
    }
  }
  EXPECT_GT(checked, 800);
  EXPECT_GT(hits, 50);
}

TEST(SweptPrimitive, JawOffsetMovesFingersAlongX) {
  const GripperModel g = TwoFingerGripperPreset();
  for (const GripperPrimitive& p : g.primitives) {
    if (p.jaw == 0) continue;
    const Pose3d T0 = PrimitivePoseAt(p, 0), T50 = PrimitivePoseAt(p, 50);
    EXPECT_NEAR((T50.translation() - T0.translation()).x(), p.jaw * 25.0, 1e-12);
  }
}

// Oracle for the bin test: points on the box primitive's surface (1 mm grid)
// at every 0.5 mm of the sweep, tested against the wall and floor regions.
detail::BinContact BruteBin(const GripperPrimitive& p, const Pose3d& T_bin_grasp, double sweep, const BinModel& bin,
                            double grow) {
  const Vec3d h = 0.5 * p.size_mm + Vec3d::Constant(grow);
  std::vector<Vec3d> surf;
  const int n[3] = {int(std::ceil(2 * h.x())) + 1, int(std::ceil(2 * h.y())) + 1, int(std::ceil(2 * h.z())) + 1};
  for (int i = 0; i < n[0]; ++i)
    for (int j = 0; j < n[1]; ++j)
      for (int k = 0; k < n[2]; ++k) {
        if (i != 0 && i != n[0] - 1 && j != 0 && j != n[1] - 1 && k != 0 && k != n[2] - 1) continue;
        surf.emplace_back(-h.x() + 2 * h.x() * i / (n[0] - 1), -h.y() + 2 * h.y() * j / (n[1] - 1), -h.z() + 2 * h.z() * k / (n[2] - 1));
      }
  bool floor = false;
  for (double s = 0; s <= sweep + 1e-9; s += 0.5) {
    const Pose3d T = T_bin_grasp * Pose3d(Eigen::Translation3d(0, 0, -s)) * p.T_grasp_primitive;
    for (const Vec3d& l : surf) {
      const Vec3d b = T * l;
      if (b.z() <= bin.inner_size_mm.z() &&
          (std::abs(b.x()) >= 0.5 * bin.inner_size_mm.x() || std::abs(b.y()) >= 0.5 * bin.inner_size_mm.y()))
        return detail::BinContact::kWall;
      floor |= b.z() < 0;
    }
  }
  return floor ? detail::BinContact::kFloor : detail::BinContact::kNone;
}

TEST(SweptPrimitive, BinContactMatchesBruteForceForBoxes) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1), size(4, 25);
  BinModel bin;
  bin.inner_size_mm = Vec3d(120, 100, 60);
  bin.T_camera_bin = Pose3d(Eigen::Translation3d(0, 0, 800)) * Pose3d(Eigen::AngleAxisd(M_PI, Vec3d::UnitX()));
  int checked = 0, walls = 0, floors = 0, free = 0;
  for (int trial = 0; trial < 300; ++trial) {
    GripperPrimitive p;
    p.shape = PrimitiveShape::kBox;
    p.size_mm = Vec3d(size(rng), size(rng), size(rng));
    p.T_grasp_primitive = RandomPose(rng, 10);
    // A grasp somewhere in the bin, approach roughly downwards.
    Pose3d T_bin_grasp = Pose3d::Identity();
    const Vec3d z = (Vec3d(0.5 * u(rng), 0.5 * u(rng), -1)).normalized();
    const Vec3d x = z.unitOrthogonal();
    T_bin_grasp.linear() << x, z.cross(x), z;
    T_bin_grasp.translation() = Vec3d(60 * u(rng), 50 * u(rng), 30 + 30 * u(rng));
    const double sweep = 20;
    const detail::BinContact lo = BruteBin(p, T_bin_grasp, sweep, bin, -0.6);
    const detail::BinContact hi = BruteBin(p, T_bin_grasp, sweep, bin, 0.6);
    if (lo != hi) continue;
    ++checked;
    const detail::SweptPrimitive sp = detail::PrepareSwept(p, 0, 0, sweep);
    const detail::BinContact got = detail::SweptBinContact(sp, bin.T_camera_bin * T_bin_grasp, bin);
    EXPECT_EQ(int(got), int(lo)) << "trial " << trial;
    walls += lo == detail::BinContact::kWall, floors += lo == detail::BinContact::kFloor, free += lo == detail::BinContact::kNone;
  }
  EXPECT_GT(checked, 200);
  EXPECT_GT(walls, 10);
  EXPECT_GT(floors, 3);
  EXPECT_GT(free, 10);
}

// The two-finger preset's fingers span z in [-25, 5] of the grasp frame
// (tips 5 mm past the centre) and |y| <= 10. A bar 10 mm tall and 10 wide
// (points every 0.5 mm on its faces), the grasp centre at its middle: the
// fingers hold all 10 mm. Backed off 8 mm, the bar lies at z in [3, 13] and
// the fingers hold 2 mm of it; backed off 12, none.
TEST(Gripper, JawHoldIsThePartBetweenTheFingersAlongTheApproach) {
  const GripperModel g = TwoFingerGripperPreset();
  const std::optional<detail::FingerExtent> f = detail::FingerExtentOf(g);
  ASSERT_TRUE(f);
  EXPECT_DOUBLE_EQ(f->z_max, 5);
  EXPECT_DOUBLE_EQ(f->z_min, -25);
  EXPECT_DOUBLE_EQ(f->half_width, 10);
  EXPECT_FALSE(detail::FingerExtentOf(SuctionGripperPreset()));
  std::vector<Vec3d> bar;
  for (double x = -60; x <= 60; x += 0.5)
    for (double t = -5; t <= 5; t += 0.5) {
      bar.emplace_back(x, t, -5), bar.emplace_back(x, t, 5);  // top and bottom faces
      bar.emplace_back(x, -5, t), bar.emplace_back(x, 5, t);  // the faces the jaws close on
    }
  const double opening = 22;
  for (const auto& [lift, hold] : {std::pair{0.0, 10.0}, std::pair{8.0, 2.0}, std::pair{12.0, 0.0}}) {
    // Grasp x across the bar (part y), z down (part z): backed off by `lift`.
    Pose3d T_grasp_object = Pose3d::Identity();
    T_grasp_object.linear() << 0, 1, 0, 1, 0, 0, 0, 0, -1;
    T_grasp_object.translation() = Vec3d(0, 0, lift);
    EXPECT_NEAR(detail::JawHoldMm(g, opening, T_grasp_object, bar), hold, 1e-9) << "lift " << lift;
  }
}

TEST(Gripper, PresetsValidateAndBadDescriptionsThrow) {
  EXPECT_NO_THROW(SuctionGripperPreset().Validate());
  EXPECT_NO_THROW(TwoFingerGripperPreset().Validate());
  EXPECT_EQ(GripperPreset("two-finger").type, GripperType::kParallel);
  EXPECT_THROW(GripperPreset("vacuum"), UsageError);
  GripperModel g = SuctionGripperPreset();
  g.primitives[1].radius_mm = -1;
  try {
    g.Validate("cup.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cup.json: primitives[1] (shaft).radius_mm"), std::string::npos) << e.what();
  }
  g = TwoFingerGripperPreset();
  g.max_opening_mm = 0;
  EXPECT_THROW(g.Validate(), InputError);
}

// --gripper auto: suction only when the cup reaches the part from above in
// most of its resting poses. A plate whose one flat patch is its bottom face
// (it rests on it) is taken with the jaws; with a patch on each large face it
// takes the cup; a part without any takes the jaws; one without a mesh (a
// scanned segment) takes the cup when it has a patch.
TEST(Gripper, AutoTakesTheCupOnlyWhereItReachesThePartAsItLies) {
  PartModel m;
  m.mesh = testing::Box(60, 40, 20);
  SuctionGrasp bottom;
  bottom.position = Vec3f(0, 0, -10), bottom.approach = Vec3f::UnitZ();
  ParallelGrasp across;
  across.closing_axis = Vec3f::UnitX(), across.approach = -Vec3f::UnitZ(), across.width_mm = 60;
  m.grasps.suction = {bottom};
  m.grasps.parallel = {across};
  EXPECT_EQ(DefaultGripperPresetFor({&m}), "two-finger");  // 32 % of its poses
  SuctionGrasp top = bottom;
  top.position = Vec3f(0, 0, 10), top.approach = -Vec3f::UnitZ();
  m.grasps.suction.push_back(top);
  EXPECT_EQ(DefaultGripperPresetFor({&m}), "suction");  // 65 %
  PartModel scanned = m;
  scanned.mesh = TriangleMesh{};
  scanned.grasps.suction = {bottom};
  EXPECT_EQ(DefaultGripperPresetFor({&scanned}), "suction");
  PartModel no_patch = m;
  no_patch.grasps.suction.clear();
  EXPECT_EQ(DefaultGripperPresetFor({&m, &no_patch}), "two-finger");
}

// A pin lying flat (its axis along camera x, a continuous symmetry about it)
// whose only model grasp closes across the shaft 30 deg off the horizontal:
// its approach is 30 deg off the vertical. The same contacts turned about the
// axis are a grasp on the same part, and that copy, from straight above, is
// offered after the model's own; a symmetric part's grasp that is already
// vertical gets no copy.
TEST(TransformGrasps, ASymmetricPartsGraspIsAlsoTakenInTheReadingFromAbove) {
  PartModel pin;
  pin.mesh = testing::Box(32, 6, 6);
  pin.diameter = 33;
  pin.symmetries.continuous.push_back({Vec3d::UnitX(), Vec3d::Zero()});
  ParallelGrasp across;
  const Mat3d tilt = Eigen::AngleAxisd(30 * M_PI / 180, Vec3d::UnitX()).toRotationMatrix();
  across.center = Vec3f(8, 0, 0);
  across.closing_axis = (tilt * Vec3d::UnitY()).cast<float>();
  across.approach = (tilt * Vec3d::UnitZ()).cast<float>();  // +z: into the part, away from the camera
  across.width_mm = 6;
  pin.grasps.parallel = {across};
  Pose3d T_camera_object = Pose3d::Identity();
  T_camera_object.translation() = Vec3d(0, 0, 500);
  const Vec3d down = Vec3d::UnitZ();
  const std::vector<SceneGrasp> grasps =
      TransformGrasps(pin, T_camera_object, GripperType::kParallel, down, Vec3d::UnitX(), 40 * M_PI / 180);
  ASSERT_EQ(grasps.size(), 2u);
  EXPECT_NEAR(grasps[0].tilt_rad * 180 / M_PI, 30, 0.1);
  EXPECT_NEAR(grasps[1].tilt_rad * 180 / M_PI, 0, 0.1);
  EXPECT_EQ(grasps[1].grasp_index, 0);
  EXPECT_DOUBLE_EQ(grasps[1].width_mm, 6);
  // The same place along the shaft, on its axis; the jaws close across it, level.
  EXPECT_LT((grasps[1].T_camera_grasp.translation() - Vec3d(8, 0, 500)).norm(), 1e-6);
  EXPECT_LT(std::abs(grasps[1].T_camera_grasp.linear().col(0).dot(Vec3d::UnitX())), 1e-6);
  EXPECT_LT(std::abs(grasps[1].T_camera_grasp.linear().col(0).dot(down)), 1e-6);
  // Without the symmetry, only the model's own.
  PartModel plain = pin;
  plain.symmetries = {};
  EXPECT_EQ(TransformGrasps(plain, T_camera_object, GripperType::kParallel, down, Vec3d::UnitX(), 40 * M_PI / 180).size(), 1u);
  // Already from above: no copy.
  pin.grasps.parallel[0].closing_axis = Vec3f::UnitY(), pin.grasps.parallel[0].approach = Vec3f::UnitZ();
  EXPECT_EQ(TransformGrasps(pin, T_camera_object, GripperType::kParallel, down, Vec3d::UnitX(), 40 * M_PI / 180).size(), 1u);
}

// One 60 x 40 x 20 box read twice, the second reading 9 mm aside and 5 mm
// nearer (its centre beyond 0.1 d of the first): the same space, one part.
// A box lying on it (20 mm nearer), and one beside it, touching, are parts of their own.
TEST(RendersShareSpace, TheSamePartReadTwiceButNotAPartOnItOrBesideIt) {
  PartModel box;
  box.mesh = testing::Box(60, 40, 20);
  box.bbox_min = Vec3f(-30, -20, -10), box.bbox_size = Vec3f(60, 40, 20);
  box.diameter = box.bbox_size.norm();
  const CameraIntrinsics K{600, 600, 320, 240, 640, 480};
  const auto at = [&](double x, double y, double z) {
    Pose3d T = Pose3d::Identity();
    T.translation() = Vec3d(x, y, z);
    return RenderDetection(box, T, K);
  };
  const InstanceRender first = at(0, 0, 800);
  ASSERT_FALSE(first.empty());
  EXPECT_TRUE(RendersShareSpace(first, at(9, 0, 795), box));
  EXPECT_TRUE(RendersShareSpace(at(9, 0, 795), first, box));
  EXPECT_FALSE(RendersShareSpace(first, at(0, 0, 780), box));  // lying on it
  EXPECT_FALSE(RendersShareSpace(first, at(60, 0, 800), box));  // beside it, touching
  EXPECT_FALSE(RendersShareSpace(first, at(0, 300, 800), box));  // elsewhere
}

}  // namespace
}  // namespace binpick::test

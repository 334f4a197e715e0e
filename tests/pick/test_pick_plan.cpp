// PlanPicks on hand-built bins rendered exactly: every expectation is
// geometric truth worked out from the placement (see the comments per case).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "core/error.hpp"
#include "core/render.hpp"
#include "pick/pick.hpp"
#include "pick_test_util.hpp"

namespace binpick::test {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct Fixture {
  PartModel box = BoxPart(Vec3f(60, 40, 20));
  TestScene ts;
  Fixture() { ts.models = {&box}; }
};

// Oracle: the fraction of A's rendered silhouette where B's rendered surface
// lies more than 3 mm in front.
double CoveredFraction(const Fixture& f, int a, int b) {
  const RenderOutput ra = RenderDepth({{&f.box.mesh, f.ts.T_camera_object(a)}}, f.ts.K);
  const RenderOutput rb = RenderDepth({{&f.box.mesh, f.ts.T_camera_object(b)}}, f.ts.K);
  int sil = 0, cov = 0;
  for (std::size_t i = 0; i < ra.depth.data.size(); ++i) {
    if (!(ra.depth.data[i] > 0)) continue;
    ++sil;
    cov += rb.depth.data[i] > 0 && rb.depth.data[i] < ra.depth.data[i] - 3;
  }
  return double(cov) / sil;
}

TEST(PlanPicks, SingleFlatPartIsPickedFromTheTopWithTheRightFrames) {
  Fixture f;
  f.ts.Add(0, Vec3d(0, 0, 10));
  PickConfig cfg = f.ts.Config();
  cfg.T_base_camera = Pose3d(Eigen::Translation3d(500, -200, 1200)) * Pose3d(Eigen::AngleAxisd(M_PI, Vec3d::UnitX())) *
                      Pose3d(Eigen::AngleAxisd(30 * kDeg, Vec3d::UnitZ()));
  const PickResult r = PlanPicks(f.ts.Scene(), f.ts.models, f.ts.Detections(), cfg);
  ASSERT_EQ(r.picks.size(), 1u) << (r.rejected.empty() ? "" : r.rejected[0].reason);
  const Pick& p = r.picks[0];
  EXPECT_EQ(p.grasp.grasp_index, 0);  // the top face
  // Top face centre: bin (0, 0, 20) = camera (0, 0, 980); approach = camera +z.
  EXPECT_LT((p.T_camera_grasp.translation() - Vec3d(0, 0, 980)).norm(), 1e-6);
  EXPECT_GT(p.T_camera_grasp.linear().col(2).dot(Vec3d::UnitZ()), 1 - 1e-9);
  EXPECT_LT(p.grasp.tilt_rad, 1e-6);
  EXPECT_TRUE(IsRotation(p.T_camera_grasp.linear(), 1e-9));
  // Yaw (001 §4.1): the tool x follows the part's long axis (object x = camera x).
  EXPECT_GT(std::abs(p.T_camera_grasp.linear().col(0).dot(Vec3d::UnitX())), 1 - 1e-9);
  EXPECT_LE(std::abs(p.grasp.yaw_rad), M_PI / 2 + 1e-9);
  // Hand-eye: T_base_grasp = T_base_camera * T_camera_grasp; pre-grasp 80 mm back along -z.
  EXPECT_TRUE(p.T_base_grasp.isApprox(cfg.T_base_camera * p.T_camera_grasp, 1e-9));
  EXPECT_LT((p.T_camera_pregrasp.translation() - Vec3d(0, 0, 900)).norm(), 1e-6);
  EXPECT_EQ(p.occluded_fraction, 0.0);
  EXPECT_GE(p.support_fraction, 0.99);
  EXPECT_LT(p.flatness_mm, 0.1);
  EXPECT_NEAR(p.height_mm, 10.0, 1e-6);
  EXPECT_EQ(r.strategy, "highest*1+occlusion_free*1+score*1");
}

// B (rotated 90 deg, 40 along x) lies on A's top, covering A's x in [0, 30] of [-30, 30]: half of it.
TEST(PlanPicks, OccludedPartIsRejectedAndTheOccluderNamed) {
  Fixture f;
  const int a = f.ts.Add(0, Vec3d(0, 0, 10));
  const int b = f.ts.Add(0, Vec3d(20, 0, 30), RotZ(90));
  const DetectScene scene = f.ts.Scene();
  PickConfig cfg = f.ts.Config();
  const PickResult r = PlanPicks(scene, f.ts.models, f.ts.Detections(), cfg);
  ASSERT_NE(FindPick(r, b), nullptr);
  const Rejection* rej = FindRejection(r, a);
  ASSERT_NE(rej, nullptr);
  EXPECT_EQ(rej->code, RejectCode::kOccluded);
  EXPECT_NE(rej->reason.find("by instance 1"), std::string::npos) << rej->reason;
  const double truth = CoveredFraction(f, a, b);
  EXPECT_NEAR(truth, 0.5, 0.05);
  EXPECT_NEAR(rej->occluded_fraction, truth, 0.03);
  EXPECT_EQ(rej->reason.rfind("occluded ", 0), 0u);
}

// B (rotated 90 deg) lies across A's edge, covering A's x in [25, 30] of
// [-30, 30]: a strip of 3 pixels along A's rim. With the 1-pixel rim left out
// the estimate read under 7.5 % (a third of the strip is rim); the rim counts
// where the measurement is not behind A, and the estimate follows the oracle.
TEST(PlanPicks, APartOverTheTargetsEdgeCoversItsRimToo) {
  Fixture f;
  const int a = f.ts.Add(0, Vec3d(0, 0, 10));
  const int b = f.ts.Add(0, Vec3d(45, 0, 30), RotZ(90));
  PickConfig cfg = f.ts.Config();
  cfg.max_occlusion = 0.075;
  const PickResult r = PlanPicks(f.ts.Scene(), f.ts.models, f.ts.Detections(), cfg);
  const double truth = CoveredFraction(f, a, b);
  EXPECT_NEAR(truth, 5.0 / 60.0, 0.02);
  const Rejection* rej = FindRejection(r, a);
  ASSERT_NE(rej, nullptr) << "A is " << truth << " covered, over the 0.075 limit";
  EXPECT_EQ(rej->code, RejectCode::kOccluded);
  EXPECT_NEAR(rej->occluded_fraction, truth, 0.01);
  EXPECT_NE(rej->reason.find("by instance 1"), std::string::npos) << rej->reason;
}

// A 2 mm plate B lying across half of plate A: B's top is only 2 mm above A's,
// inside the depth tolerance, so the depth alone reads A as free; B's rendered
// surface in front of A's explains those pixels (the stacked-disc failures of
// the bin-clearing runs).
struct ThinPlateOnPlate {
  PartModel plate = BoxPart(Vec3f(60, 40, 2));
  TestScene ts;
  int a = -1, b = -1;
  ThinPlateOnPlate() {
    ts.models = {&plate};
    a = ts.Add(0, Vec3d(0, 0, 1));
    b = ts.Add(0, Vec3d(20, 0, 3), RotZ(90));
  }
  ThinPlateOnPlate(const ThinPlateOnPlate&) = delete;  // ts.models points at plate
};
TEST(PlanPicks, AThinPartLyingOnTheTargetOccludesIt) {
  const ThinPlateOnPlate s;
  const TestScene& ts = s.ts;
  const int a = s.a, b = s.b;
  PickConfig cfg = ts.Config();
  ASSERT_GT(cfg.occlusion_tolerance_mm + 2 * cfg.depth_noise_mm, 2.0);  // level within the tolerance
  const PickResult r = PlanPicks(ts.Scene(), ts.models, ts.Detections(), cfg);
  ASSERT_NE(FindPick(r, b), nullptr);
  const Rejection* rej = FindRejection(r, a);
  ASSERT_NE(rej, nullptr);
  EXPECT_EQ(rej->code, RejectCode::kOccluded);
  EXPECT_NE(rej->reason.find("by instance 1"), std::string::npos) << rej->reason;
  // B covers A's x in [0, 30] of [-30, 30] (B is 40 wide along x once turned).
  EXPECT_NEAR(rej->occluded_fraction, 0.5, 0.06);
}

// The same 2 mm plate on the target, seen by a sensor with 1.86 mm of depth
// noise (the Kinect preset at 1 m): the plate's render is 2 mm in front of the
// target's, more than 1 sigma, so it still covers the target. Both surfaces
// are renders, so a margin of 2 sigma (3.7 mm) would be for noise they do not
// have, and misses the plate.
TEST(PlanPicks, AThinPartOnTheTargetOccludesItThroughTheSensorNoise) {
  const ThinPlateOnPlate s;
  const TestScene& ts = s.ts;
  const int a = s.a, b = s.b;
  PickConfig cfg = ts.Config();
  cfg.depth_noise_mm = 1.86;
  const PickResult r = PlanPicks(ts.Scene(), ts.models, ts.Detections(), cfg);
  ASSERT_NE(FindPick(r, b), nullptr);
  const Rejection* rej = FindRejection(r, a);
  ASSERT_NE(rej, nullptr);
  EXPECT_EQ(rej->code, RejectCode::kOccluded);
  EXPECT_NEAR(rej->occluded_fraction, 0.5, 0.06);
  PickConfig wide = cfg;
  wide.occluder_in_front_sigmas = 2;
  const PickResult rw = PlanPicks(ts.Scene(), ts.models, ts.Detections(), wide);
  const Rejection* rw_rej = FindRejection(rw, a);
  ASSERT_NE(rw_rej, nullptr);  // the gripper still meets the plate lying on it
  EXPECT_NE(rw_rej->code, RejectCode::kOccluded) << rw_rej->reason;
}

TEST(PlanPicks, UndetectedOccluderIsReportedAsUnexplained) {
  Fixture f;
  const int a = f.ts.Add(0, Vec3d(0, 0, 10));
  f.ts.Add(0, Vec3d(20, 0, 30), RotZ(90), /*detected=*/false);
  const PickResult r = PlanPicks(f.ts.Scene(), f.ts.models, f.ts.Detections(), f.ts.Config());
  ASSERT_EQ(r.picks.size(), 0u);
  const Rejection* rej = FindRejection(r, a);
  ASSERT_NE(rej, nullptr);
  EXPECT_EQ(rej->code, RejectCode::kOccluded);
  EXPECT_NE(rej->reason.find("by unexplained scene points"), std::string::npos) << rej->reason;
}

// A (rotated: x in [-20, 20]) beside a 160 mm column at x in [24, 54]: the
// suction wrist flange (r = 30 mm, 100-140 mm above the cup) passes through the column.
TEST(PlanPicks, GripperHittingATallNeighbourIsRejected) {
  Fixture f;
  PartModel column = BoxPart(Vec3f(30, 30, 160), "column");
  f.ts.models.push_back(&column);
  const int a = f.ts.Add(0, Vec3d(0, 0, 10), RotZ(90));
  const int c = f.ts.Add(1, Vec3d(39, 0, 80));
  const PickResult r = PlanPicks(f.ts.Scene(), f.ts.models, f.ts.Detections(), f.ts.Config());
  const Rejection* rej = FindRejection(r, a);
  ASSERT_NE(rej, nullptr);
  EXPECT_EQ(rej->code, RejectCode::kHitsInstance) << rej->reason;
  EXPECT_NE(rej->reason.find("instance 1"), std::string::npos) << rej->reason;
  EXPECT_EQ(rej->occluded_fraction, 0.0);
  ASSERT_EQ(r.picks.size(), 1u);
  EXPECT_EQ(r.picks[0].instance, c);
  // Control: moved 20 mm further away (x in [44, 74] > 31 mm reach), the flange clears it.
  f.ts.parts[c].T_bin_object.translation().x() = 59;
  const PickResult r2 = PlanPicks(f.ts.Scene(), f.ts.models, f.ts.Detections(), f.ts.Config());
  EXPECT_EQ(r2.picks.size(), 2u);
}

// 004's unreachable case: a part near the +x wall inclined towards it (top
// normal (sin 30, 0, cos 30)): the tool axis along the normal runs into the wall.
TEST(PlanPicks, PartInclinedTowardsTheWallIsRejectedWithTheWallAsReason) {
  Fixture f;
  const int a = f.ts.Add(0, Vec3d(150, 0, 40), RotY(30));
  const PickResult r = PlanPicks(f.ts.Scene(), f.ts.models, f.ts.Detections(), f.ts.Config());
  ASSERT_EQ(r.picks.size(), 0u);
  const Rejection* rej = FindRejection(r, a);
  ASSERT_NE(rej, nullptr);
  EXPECT_EQ(rej->code, RejectCode::kHitsBinWall) << rej->reason;
  EXPECT_EQ(rej->reason.rfind("gripper hits bin wall", 0), 0u) << rej->reason;
  // Inclined away from the wall, the same part is pickable at a 30 deg tilt.
  f.ts.parts[a].T_bin_object.linear() = RotY(-30);
  const PickResult r2 = PlanPicks(f.ts.Scene(), f.ts.models, f.ts.Detections(), f.ts.Config());
  ASSERT_EQ(r2.picks.size(), 1u) << (r2.rejected.empty() ? "" : r2.rejected[0].reason);
  EXPECT_NEAR(r2.picks[0].grasp.tilt_rad, 30 * kDeg, 1e-6);
}

TEST(PlanPicks, SteepPartIsRejectedForTilt) {
  Fixture f;
  f.ts.Add(0, Vec3d(0, 0, 60), RotY(52));
  const PickResult r = PlanPicks(f.ts.Scene(), f.ts.models, f.ts.Detections(), f.ts.Config());
  ASSERT_EQ(r.rejected.size(), 1u);
  EXPECT_EQ(r.rejected[0].code, RejectCode::kTilt);
  EXPECT_EQ(r.rejected[0].reason, "approach tilt 52° > 40°");
}

TEST(PlanPicks, SuctionAtAnEdgeLacksSupport) {
  Fixture f;
  f.box.grasps.suction = {f.box.grasps.suction[0]};
  f.box.grasps.suction[0].position = Vec3f(28, 18, 10);  // 2 mm from two edges: about 40 % of the cup on the part
  f.ts.Add(0, Vec3d(0, 0, 10));
  const PickResult r = PlanPicks(f.ts.Scene(), f.ts.models, f.ts.Detections(), f.ts.Config());
  ASSERT_EQ(r.rejected.size(), 1u);
  EXPECT_EQ(r.rejected[0].code, RejectCode::kSuctionSupport) << r.rejected[0].reason;
  EXPECT_EQ(r.rejected[0].reason.rfind("suction cup support", 0), 0u);
}

TEST(PlanPicks, SuctionOnARidgeIsNotFlat) {
  Fixture f;
  PartModel ridged = f.box;
  AppendMesh(ridged.mesh, BoxMesh(Vec3f(4, 40, 3), Vec3f(4, 0, 11.5)));  // 3 mm ridge across the cup
  f.ts.models = {&ridged};
  f.ts.Add(0, Vec3d(0, 0, 10));
  const PickResult r = PlanPicks(f.ts.Scene(), f.ts.models, f.ts.Detections(), f.ts.Config());
  ASSERT_EQ(r.rejected.size(), 1u);
  EXPECT_EQ(r.rejected[0].code, RejectCode::kSuctionFlatness) << r.rejected[0].reason;
}

TEST(PlanPicks, ParallelGripperClearanceWidthAndNeighbours) {
  Fixture f;
  const int a = f.ts.Add(0, Vec3d(0, 0, 10));
  PickConfig cfg = f.ts.Config();
  cfg.gripper = TwoFingerGripperPreset();
  {
    const PickResult r = PlanPicks(f.ts.Scene(), f.ts.models, f.ts.Detections(), cfg);
    ASSERT_EQ(r.picks.size(), 1u) << (r.rejected.empty() ? "" : r.rejected[0].reason);
    EXPECT_FALSE(r.picks[0].grasp.reaimed);  // the model's approach is within the tilt limit: kept
    // Closing axis = object y = camera -y (folded by the yaw rule).
    EXPECT_GT(std::abs(r.picks[0].T_camera_grasp.linear().col(0).dot(Vec3d::UnitY())), 1 - 1e-9);
    EXPECT_LT((r.picks[0].T_camera_grasp.translation() - Vec3d(0, 0, 990)).norm(), 1e-6);
  }
  // A neighbour 7 mm beside A's +y face: the open finger (jaw 4 mm out, 8 mm thick) lands on it.
  f.ts.Add(0, Vec3d(0, 47, 10));
  {
    const PickResult r = PlanPicks(f.ts.Scene(), f.ts.models, f.ts.Detections(), cfg);
    const Rejection* rej = FindRejection(r, a);
    ASSERT_NE(rej, nullptr);
    EXPECT_EQ(rej->code, RejectCode::kJawBlocked) << rej->reason;
    EXPECT_NE(rej->reason.find("instance 1"), std::string::npos) << rej->reason;
  }
  f.ts.parts.pop_back();
  f.box.grasps.parallel[0].width_mm = 90;
  const PickResult r = PlanPicks(f.ts.Scene(), f.ts.models, f.ts.Detections(), cfg);
  ASSERT_EQ(r.rejected.size(), 1u);
  EXPECT_EQ(r.rejected[0].code, RejectCode::kJawWidth);
  EXPECT_EQ(r.rejected[0].reason, "grasp width 90 mm > usable jaw opening 78 mm");
}

// Which measured points are the target's own (AssignPixels): beside its
// rendered silhouette only within own_point_halo_mm (3), in whole pixels at
// its depth and at least one. Box B lies level with A, 4 mm beside A's +y
// face, undetected. At half the test camera's resolution (3.3 mm a pixel at
// 990 mm) the halo is one pixel, and none of B's points is A's: a fixed two
// pixels (6.6 mm) took B's nearest row, two pixels from A's last, for A's,
// and that is where an open finger goes down. At full resolution (1.65 mm a
// pixel) the halo is two pixels and B's nearest row four pixels off.
TEST(PlanPicks, PointsBesideTheTargetAreItsOwnOnlyWithinThePoseError) {
  PartModel box = BoxPart(Vec3f(60, 40, 20));
  for (const double scale : {0.5, 1.0}) {
    TestScene ts;
    ts.models = {&box};
    ts.K.fx = ts.K.fy = 600 * scale;
    ts.K.cx = 320 * scale - 0.5, ts.K.cy = 240 * scale - 0.5;
    ts.K.width = int(640 * scale), ts.K.height = int(480 * scale);
    const int a = ts.Add(0, Vec3d(0, 0, 10));
    ts.Add(0, Vec3d(0, 44, 10), Mat3d::Identity(), /*detected=*/false);
    const PickScene scene = MakePickScene(ts.Scene());
    const PickConfig cfg = ts.Config();
    const Image<std::int32_t> owner = AssignPixels(scene, {RenderDetection(box, ts.T_camera_object(a), ts.K)}, cfg);
    const double mm_per_px = 990 / ts.K.fx;
    const int halo_px = std::max(1, int(std::ceil(cfg.own_point_halo_mm / mm_per_px)));
    EXPECT_EQ(halo_px, scale < 1 ? 1 : 2);
    const Pose3d T_bin_camera = ts.bin.T_camera_bin.inverse();
    int own = 0, of_b = 0;
    double farthest = 0;  // beyond A's +y face, mm
    for (std::size_t k = 0; k < owner.data.size(); ++k) {
      if (owner.data[k] != 0) continue;
      const Vec3d p = T_bin_camera * scene.cloud.positions[k].cast<double>();
      ++own;
      of_b += p.y() > 23.9;
      farthest = std::max(farthest, p.y() - 20);
    }
    EXPECT_GT(own, 0);
    EXPECT_EQ(of_b, 0) << "scale " << scale;
    EXPECT_LE(farthest, halo_px * mm_per_px * std::sqrt(2.0) + 0.1) << "scale " << scale;
  }
}

// AssignPixels against the plain rule on random renders and depths: a pixel
// is render j's when |z - d| <= tolerance for its rendered depth d, or, off
// the silhouette, for the nearest rendered depth within the halo window, the
// nearest render winning (the window bounds shortcut must not change a pixel).
TEST(PlanPicks, PixelOwnersMatchTheBruteForceRule) {
  std::mt19937 rng(7);
  PickScene scene;
  scene.K.fx = scene.K.fy = 1800, scene.K.cx = 79.5, scene.K.cy = 59.5, scene.K.width = 160, scene.K.height = 120;
  scene.depth = DepthImage(160, 120, 0.0f);
  std::uniform_real_distribution<float> Z(680, 720);
  for (float& z : scene.depth.data) z = rng() % 8 == 0 ? 0.0f : Z(rng);
  std::vector<InstanceRender> renders(3);
  for (int j = 0; j < 3; ++j) {
    InstanceRender& r = renders[std::size_t(j)];
    r.u0 = 10 + 45 * j, r.v0 = 20 + 10 * j;
    r.depth = DepthImage(60, 50, 0.0f);
    for (int y = 0; y < 50; ++y)
      for (int x = 0; x < 60; ++x)
        if ((x - 30) * (x - 30) + (y - 25) * (y - 25) < 400 && rng() % 5 != 0) r.depth.at(x, y) = Z(rng);
  }
  PickConfig cfg;
  const Image<std::int32_t> owner = AssignPixels(scene, renders, cfg);
  const float tol = float(cfg.own_point_tolerance_mm + 2 * cfg.depth_noise_mm);
  Image<float> best(160, 120, std::numeric_limits<float>::infinity());
  Image<std::int32_t> expect(160, 120, -1);
  int by_window = 0;
  for (int j = 0; j < 3; ++j) {
    const InstanceRender& r = renders[std::size_t(j)];
    double zsum = 0;
    int zn = 0;
    for (const float d : r.depth.data)
      if (d > 0) zsum += d, ++zn;
    const int w = std::max(1, int(std::ceil(cfg.own_point_halo_mm * scene.K.fx * zn / zsum - 1e-9)));
    ASSERT_GE(w, 5);  // a 2 MP-class halo
    for (int v = 0; v < 120; ++v)
      for (int u = 0; u < 160; ++u) {
        const float z = scene.depth.at(u, v);
        if (!(z > 0)) continue;
        float diff = std::numeric_limits<float>::infinity();
        if (r.At(u, v) > 0) {
          diff = std::abs(z - r.At(u, v));
        } else {
          for (int dy = -w; dy <= w; ++dy)
            for (int dx = -w; dx <= w; ++dx)
              if (r.At(u + dx, v + dy) > 0) diff = std::min(diff, std::abs(z - r.At(u + dx, v + dy)));
          by_window += diff <= tol;
        }
        if (diff <= tol && diff < best.at(u, v)) best.at(u, v) = diff, expect.at(u, v) = j;
      }
  }
  EXPECT_GT(by_window, 100);
  EXPECT_EQ(owner.data, expect.data);
}

// A 120 x 16 x 16 mm bar lying flat, grasped from above across y: opening
// 16 + 2 x 6 = 28, fingers at |y| in [14, 22], tips 5 mm below the centre
// (bin z = 3). A 3 x 6 mm strip lying against its +y flank (y in [9, 12], top
// at z = 6) is outside the open fingers' path but where the +y finger closes:
// it would be squeezed with the bar. 20 mm further out it is clear of both.
TEST(PlanPicks, APartWhereTheJawsCloseIsSqueezedWithTheTarget) {
  PartModel bar = BoxPart(Vec3f(120, 16, 16), "bar");
  PartModel strip = BoxPart(Vec3f(80, 3, 6), "strip");
  SampleMeshSurface(bar);
  SampleMeshSurface(strip);
  TestScene ts;
  ts.models = {&bar, &strip};
  const int target = ts.Add(0, Vec3d(0, 0, 8));
  ts.Add(1, Vec3d(0, 10.5, 3));
  PickConfig cfg = ts.Config();
  cfg.gripper = TwoFingerGripperPreset();
  {
    const PickResult r = PlanPicks(ts.Scene(), ts.models, ts.Detections(), cfg);
    const Rejection* rej = FindRejection(r, target);
    ASSERT_NE(rej, nullptr);
    EXPECT_EQ(rej->code, RejectCode::kJawBlocked) << rej->reason;
    EXPECT_NE(rej->reason.find("instance 1 between the jaws"), std::string::npos) << rej->reason;
  }
  ts.parts[1].T_bin_object.translation().y() = 30.5;
  const PickResult r = PlanPicks(ts.Scene(), ts.models, ts.Detections(), cfg);
  EXPECT_NE(FindPick(r, target), nullptr) << (FindRejection(r, target) ? FindRejection(r, target)->reason : "");
}

// The same grasp against detected neighbours' model surfaces, hidden sides
// included (CheckGripperClearsNeighbours): the strip against the flank is
// squeezed; a 10 x 10 x 2 plate on the bar's top between the fingers lies on
// it; the plate on the floor under the +y finger (y in [13, 23], z in [3, 5],
// the finger tip at z = 3 comes down to 2 with the margin) is hit on the way
// down, where its measured points would be the bin floor's; the plate 30 mm
// along the bar (beyond the 20 mm wide fingers), or 40 mm out on the floor
// (below the palm), or a detection under the score gate, does not count.
TEST(PlanPicks, DetectedNeighboursBetweenTheJawsBlockTheGrasp) {
  PartModel bar = BoxPart(Vec3f(120, 16, 16), "bar");
  PartModel strip = BoxPart(Vec3f(80, 3, 6), "strip");
  PartModel plate = BoxPart(Vec3f(10, 10, 2), "plate");
  for (PartModel* m : {&bar, &strip, &plate}) SampleMeshSurface(*m, 1.0);
  TestScene ts;
  ts.models = {&bar, &strip, &plate};
  ts.Add(0, Vec3d(0, 0, 8));
  PickConfig cfg = ts.Config();
  cfg.gripper = TwoFingerGripperPreset();
  const PickResult alone = PlanPicks(ts.Scene(), ts.models, ts.Detections(), cfg);
  ASSERT_EQ(alone.picks.size(), 1u) << (alone.rejected.empty() ? "" : alone.rejected[0].reason);
  const SceneGrasp g = alone.picks[0].grasp;
  const double opening = JawOpening(cfg.gripper, g.width_mm);
  ASSERT_DOUBLE_EQ(opening, 28);
  const auto check = [&](int model, const Vec3d& p_bin, double score) {
    TestScene two = ts;
    two.Add(model, p_bin, Mat3d::Identity(), true, score);
    return CheckGripperClearsNeighbours(two.models, two.Detections().instances, 0, g, opening, cfg);
  };
  EXPECT_TRUE(check(1, Vec3d(0, 30.5, 3), 0.9).ok);
  const CheckOutcome squeezed = check(1, Vec3d(0, 10.5, 3), 0.9);
  EXPECT_FALSE(squeezed.ok);
  EXPECT_EQ(squeezed.code, RejectCode::kJawBlocked);
  EXPECT_EQ(squeezed.reason.rfind("instance 1 between the jaws (", 0), 0u) << squeezed.reason;
  EXPECT_TRUE(check(1, Vec3d(0, 10.5, 3), 0.5 * cfg.min_score).ok);
  const CheckOutcome on_top = check(2, Vec3d(0, 0, 17), 0.9);
  EXPECT_FALSE(on_top.ok);
  EXPECT_EQ(on_top.reason.rfind("instance 1 lies on the part between the jaws (", 0), 0u) << on_top.reason;
  EXPECT_TRUE(check(2, Vec3d(30, 0, 17), 0.9).ok);
  const CheckOutcome descent = check(2, Vec3d(0, 18, 4), 0.9);
  EXPECT_FALSE(descent.ok);
  EXPECT_EQ(descent.code, RejectCode::kHitsInstance);
  EXPECT_EQ(descent.reason.rfind("gripper hits instance 1 (finger_", 0), 0u) << descent.reason;
  EXPECT_TRUE(check(2, Vec3d(0, 40, 4), 0.9).ok);
}

// Plate B (60 x 40 x 4) lies across A's +x third (x in [10, 30] of [-30, 30]),
// 4 mm above it, but is detected sunk to A's depth (the pose error of a disc
// on another's rim): the two renders coincide over a third of each part,
// neither lies in front, and which is on top cannot be told. With a depth
// tolerance that reads the 4 mm step as level, A is otherwise pickable: it is
// offered after plate C, level with it and clear of both, naming B (B's cup
// meets the points of its true top, 4 mm above its estimate). Detected where
// it lies, B is in front: A is occluded and B picked without a conflict.
// Neighbours side by side whose estimates overlap by a millimetre (under a
// pixel) are not in conflict.
TEST(PlanPicks, TwoDetectionsInTheSameSpaceRankLast) {
  PartModel plate = BoxPart(Vec3f(60, 40, 4), "plate");
  TestScene ts;
  ts.models = {&plate};
  const int a = ts.Add(0, Vec3d(0, 0, 2));
  const int b = ts.Add(0, Vec3d(40, 0, 6));
  const int c = ts.Add(0, Vec3d(-100, 80, 2));
  PickConfig cfg = ts.Config();
  cfg.occlusion_tolerance_mm = 5;
  DetectResult sunk = ts.Detections();
  sunk.instances[std::size_t(b)].T_camera_object = ts.bin.T_camera_bin * Pose3d(Eigen::Translation3d(40, 0, 2));
  const PickResult r = PlanPicks(ts.Scene(), ts.models, sunk, cfg);
  ASSERT_EQ(r.picks.size(), 2u) << (r.rejected.empty() ? "" : r.rejected[0].reason);
  EXPECT_EQ(r.picks[0].instance, c);
  EXPECT_EQ(r.picks[0].conflicting_instance, -1);
  EXPECT_EQ(r.picks[1].instance, a);
  EXPECT_EQ(r.picks[1].conflicting_instance, b);
  EXPECT_NEAR(r.picks[1].pose_conflict, 1.0 / 3, 0.03);  // 20 of 60 mm, the eroded rim aside
  // Without the check A and C are alike (same height, score and occlusion): the instance order puts A first.
  PickConfig off = cfg;
  off.max_pose_conflict = 1;
  const PickResult r_off = PlanPicks(ts.Scene(), ts.models, sunk, off);
  ASSERT_EQ(r_off.picks.size(), 2u);
  EXPECT_EQ(r_off.picks[0].instance, a);
  EXPECT_EQ(r_off.picks[0].conflicting_instance, -1);
  std::vector<InstanceRender> renders;
  for (const Detection& d : sunk.instances) renders.push_back(RenderDetection(plate, d.T_camera_object, ts.K));
  const PoseConflict conflict = MeasurePoseConflict(renders, a, cfg);
  EXPECT_EQ(conflict.instance, b);
  EXPECT_NEAR(conflict.fraction, r.picks[1].pose_conflict, 1e-12);
  const PickResult on_top = PlanPicks(ts.Scene(), ts.models, ts.Detections(), ts.Config());
  ASSERT_NE(FindPick(on_top, b), nullptr);
  EXPECT_EQ(FindPick(on_top, b)->conflicting_instance, -1);
  ASSERT_NE(FindRejection(on_top, a), nullptr);
  EXPECT_EQ(FindRejection(on_top, a)->code, RejectCode::kOccluded);
  ts.parts[std::size_t(b)].T_bin_object.translation() = Vec3d(60.5, 0, 2);
  DetectResult beside = ts.Detections();
  beside.instances[std::size_t(b)].T_camera_object = ts.bin.T_camera_bin * Pose3d(Eigen::Translation3d(59, 0, 2));
  const PickResult r_beside = PlanPicks(ts.Scene(), ts.models, beside, ts.Config());
  ASSERT_EQ(r_beside.picks.size(), 3u) << (r_beside.rejected.empty() ? "" : r_beside.rejected[0].reason);
  for (const Pick& p : r_beside.picks) EXPECT_EQ(p.conflicting_instance, -1);
}

// A 120 x 16 x 16 mm bar lying flat on the floor, with one jaw grasp across
// its middle whose model approach runs along the bar (as the generated rod
// grasps do): taken as defined it is 90 deg from the vertical, beyond the
// 40 deg limit. The jaws hold the same contacts from above, so the planner
// turns the approach about the closing axis to the vertical: fingers 4 mm out from the 16 mm faces, tips
// 5 mm below the centre, 2 mm above the floor with the 1 mm margin. A user's
// grasp file fixes its approaches: then the bar is rejected for tilt.
TEST(PlanPicks, AJawGraspIsTurnedAboutItsClosingAxisToTheVertical) {
  PartModel bar = BoxPart(Vec3f(120, 16, 16), "bar");
  bar.grasps.parallel[0].approach = Vec3f::UnitX();
  SampleMeshSurface(bar);
  TestScene ts;
  ts.models = {&bar};
  ts.Add(0, Vec3d(0, 0, 8), RotZ(20));
  PickConfig cfg = ts.Config();
  cfg.gripper = TwoFingerGripperPreset();
  const PickResult r = PlanPicks(ts.Scene(), ts.models, ts.Detections(), cfg);
  ASSERT_EQ(r.picks.size(), 1u) << (r.rejected.empty() ? "" : r.rejected[0].reason);
  const Pick& p = r.picks[0];
  EXPECT_TRUE(p.grasp.reaimed);
  EXPECT_NEAR(p.grasp.tilt_rad, 0, 1e-6);
  // Approach straight down into the bin (camera +z); closing across the bar (object y).
  EXPECT_GT(p.T_camera_grasp.linear().col(2).dot(Vec3d::UnitZ()), 1 - 1e-9);
  const Vec3d bar_y = ts.T_camera_object(0).linear().col(1);
  EXPECT_GT(std::abs(p.T_camera_grasp.linear().col(0).dot(bar_y)), 1 - 1e-9);
  EXPECT_LT((p.T_camera_grasp.translation() - ts.T_camera_object(0).translation()).norm(), 1e-6);
  bar.grasps.user_defined = true;
  const PickResult fixed = PlanPicks(ts.Scene(), ts.models, ts.Detections(), cfg);
  ASSERT_EQ(fixed.rejected.size(), 1u);
  EXPECT_EQ(fixed.rejected[0].code, RejectCode::kTilt);
  EXPECT_EQ(fixed.rejected[0].reason, "approach tilt 90° > 40°");
}

// A 10 mm bar lying on the floor, grasped from above across its width: the
// finger tips reach 5 mm below the grasp centre, i.e. to the floor, and 1 mm
// into it with the sweep margin. Backed off by 1.5 mm along the approach they
// clear it by 0.5 mm, and the jaws close 1.5 mm higher on the bar. Allowed
// only 1 mm of lift, the grasp hits the floor.
TEST(PlanPicks, AJawGraspIsLiftedOffTheBinFloor) {
  PartModel bar = BoxPart(Vec3f(120, 10, 10), "bar");
  SampleMeshSurface(bar);
  TestScene ts;
  ts.models = {&bar};
  ts.Add(0, Vec3d(0, 0, 5));
  PickConfig cfg = ts.Config();
  cfg.gripper = TwoFingerGripperPreset();
  const PickResult r = PlanPicks(ts.Scene(), ts.models, ts.Detections(), cfg);
  ASSERT_EQ(r.picks.size(), 1u) << (r.rejected.empty() ? "" : r.rejected[0].reason);
  EXPECT_NEAR(r.picks[0].grasp.lift_mm, 1.5, 1e-6);
  const Vec3d centre_bin = ts.bin.T_camera_bin.inverse() * r.picks[0].T_camera_grasp.translation();
  EXPECT_LT((centre_bin - Vec3d(0, 0, 6.5)).norm(), 1e-6);
  cfg.max_grasp_lift_mm = 1;
  const PickResult low = PlanPicks(ts.Scene(), ts.models, ts.Detections(), cfg);
  ASSERT_EQ(low.rejected.size(), 1u);
  EXPECT_EQ(low.rejected[0].code, RejectCode::kHitsBinFloor) << low.rejected[0].reason;
}

// How far a jaw grasp may be lifted: the fingers (tips 5 mm past the grasp
// centre) keep jaw_min_contact_mm (4) of the part between them. The 10 mm bar
// above, gripped at its middle: 5 mm of it above the centre, so 5 + 5 - 4 =
// 6 mm. A bar 4 mm thick lying on the floor, gripped at 2 mm, would need
// 4.5 mm (tips 3 mm into the floor, the 1 mm sweep margin, 0.5 mm clearance)
// but may rise only 2 + 5 - 4 = 3 mm: the fingers would close above it, and
// the grasp is rejected for the floor instead.
TEST(PlanPicks, AJawGraspIsLiftedOnlyAsFarAsTheFingersStillHoldThePart) {
  PickConfig base;
  base.gripper = TwoFingerGripperPreset();
  for (const auto& [height, limit] : {std::pair{10.0, 6.0}, std::pair{4.0, 3.0}}) {
    PartModel bar = BoxPart(Vec3f(120, 10, float(height)), "bar");
    SampleMeshSurface(bar, 1.0);
    TestScene ts;
    ts.models = {&bar};
    ts.Add(0, Vec3d(0, 0, 0.5 * height));
    PickConfig cfg = ts.Config();
    cfg.gripper = base.gripper;
    const DetectResult found = ts.Detections();
    const std::vector<Detection>& dets = found.instances;
    // The model's grasp across the bar at its middle, straight down.
    SceneGrasp g;
    g.kind = GripperType::kParallel;
    g.width_mm = 10;
    // Closing across the bar (grasp x = object y), approach down (grasp z = object -z).
    Mat3d R_object_grasp;
    R_object_grasp << 0, 1, 0, 1, 0, 0, 0, 0, -1;
    g.T_camera_grasp = dets[0].T_camera_object;
    g.T_camera_grasp.linear() = dets[0].T_camera_object.linear() * R_object_grasp;
    EXPECT_NEAR(JawLiftLimit(bar, dets[0].T_camera_object, g, cfg), limit, 1e-3) << "bar " << height << " mm";
    const PickResult r = PlanPicks(ts.Scene(), ts.models, found, cfg);
    if (height > 5) {
      ASSERT_EQ(r.picks.size(), 1u) << (r.rejected.empty() ? "" : r.rejected[0].reason);
      EXPECT_NEAR(r.picks[0].grasp.lift_mm, 1.5, 1e-6);
    } else {
      ASSERT_TRUE(r.picks.empty()) << "lifted " << r.picks[0].grasp.lift_mm << " mm";
      ASSERT_EQ(r.rejected.size(), 1u);
      EXPECT_EQ(r.rejected[0].code, RejectCode::kHitsBinFloor) << r.rejected[0].reason;
    }
  }
}

// Jaws across a 10 mm wall (contacts at x = +/-5 of the grasp frame, which is
// the object frame here), opening 18: the fingers span |x| in [9, 17]. A second
// face of the part stands at x = -18.6, 1.6 mm beyond the left finger. Moved by
// s along x the fingers clear the part by min(4 - s, 1.6 + s), sought in
// 0.5 mm steps up to 3 mm: 1.5 at s = 0, 2.0 at 0.5, 2.5 at 1.0 (at 1.5 the
// left finger's inner face is 2.5 mm from the wall: no better). Without the
// second face both fingers clear the wall by 4 mm: nothing to move.
TEST(PlanPicks, OpenJawsAreCentredWhereTheyClearThePart) {
  PartModel part = BoxPart(Vec3f(10, 40, 20), "wall");
  AppendMesh(part.mesh, BoxMesh(Vec3f(3.25f, 40, 20), Vec3f(-20.225f, 0, 0)));
  SampleMeshSurface(part, 1.0);
  PickConfig cfg;
  cfg.gripper = TwoFingerGripperPreset();
  cfg.gripper.opening_clearance_mm = 4;  // the geometry above
  const double opening = JawOpening(cfg.gripper, 10);
  ASSERT_DOUBLE_EQ(opening, 18);
  SceneGrasp g;
  g.kind = GripperType::kParallel;
  g.width_mm = 10;
  const Pose3d T_camera_object(Eigen::Translation3d(0, 0, 900));
  g.T_camera_grasp = T_camera_object;
  const SceneGrasp c = CentreJawsOnPart(part, T_camera_object, g, opening, cfg);
  EXPECT_DOUBLE_EQ(c.jaw_shift_mm, 1.0);
  EXPECT_LT((c.T_camera_grasp.translation() - Vec3d(1.0, 0, 900)).norm(), 1e-9);
  cfg.max_jaw_shift_mm = 0.5;
  EXPECT_DOUBLE_EQ(CentreJawsOnPart(part, T_camera_object, g, opening, cfg).jaw_shift_mm, 0.5);
  cfg.max_jaw_shift_mm = 2;
  PartModel wall = BoxPart(Vec3f(10, 40, 20), "wall");  // nothing beyond the fingers: they clear it by 4 mm
  SampleMeshSurface(wall, 1.0);
  EXPECT_EQ(CentreJawsOnPart(wall, T_camera_object, g, opening, cfg).jaw_shift_mm, 0.0);
}

// The gripper against the target's own model surface, hidden sides included:
// the bar above, grasped from above, clears itself; with a 60 mm wide plate
// 4 mm under the bar (object z in [-14, -10], hidden from a camera above), the
// finger tips (5 mm below the centre, 1 mm margin: down to z = -6) still clear
// it, but lowered 6 mm deeper (grasp centre 6 mm below the bar's) they reach
// z = -12, inside the plate.
TEST(PlanPicks, TheGripperMustNotEnterThePartsOwnHiddenSurface) {
  PartModel bar = BoxPart(Vec3f(120, 16, 16), "bar");
  AppendMesh(bar.mesh, BoxMesh(Vec3f(30, 60, 4), Vec3f(0, 0, -12)));
  SampleMeshSurface(bar);
  PickConfig cfg;
  cfg.gripper = TwoFingerGripperPreset();
  const double opening = JawOpening(cfg.gripper, 16);
  Pose3d T_object_grasp = Pose3d::Identity();  // approach -z of the object (from above), closing along y
  T_object_grasp.linear().col(0) = Vec3d::UnitY();
  T_object_grasp.linear().col(1) = Vec3d::UnitX();
  T_object_grasp.linear().col(2) = -Vec3d::UnitZ();
  const Pose3d T_camera_object(Eigen::Translation3d(10, -5, 900));
  const CheckOutcome ok = CheckGripperClearsPart(bar, T_camera_object, T_camera_object * T_object_grasp, opening, cfg);
  EXPECT_TRUE(ok.ok) << ok.reason;
  T_object_grasp.translation() = Vec3d(0, 0, -6);
  const CheckOutcome hit = CheckGripperClearsPart(bar, T_camera_object, T_camera_object * T_object_grasp, opening, cfg);
  EXPECT_FALSE(hit.ok);
  EXPECT_EQ(hit.code, RejectCode::kJawBlocked);
  EXPECT_EQ(hit.reason.rfind("gripper would hit the part itself (finger_", 0), 0u) << hit.reason;
}

// A bar with a collar at one end (object x = -40), grasped across at x = +40.
// Read end for end (an alternative pose: turned 180 deg about the vertical)
// the same fingers would close on the collar, so with that alternative the
// grasp is rejected; a grasp across the middle, clear under both readings, is
// taken instead.
TEST(PlanPicks, AJawGraspMustClearThePartUnderItsAlternativePoses) {
  PartModel bar = BoxPart(Vec3f(120, 16, 16), "collared bar");
  AppendMesh(bar.mesh, BoxMesh(Vec3f(8, 28, 16), Vec3f(-40, 0, 0)));
  bar.grasps.parallel[0].center = Vec3f(40, 0, 0);
  SampleMeshSurface(bar);
  TestScene ts;
  ts.models = {&bar};
  ts.Add(0, Vec3d(0, 0, 8));
  PickConfig cfg = ts.Config();
  cfg.gripper = TwoFingerGripperPreset();
  DetectResult det = ts.Detections();
  ASSERT_EQ(det.instances.size(), 1u);
  {
    const PickResult r = PlanPicks(ts.Scene(), ts.models, det, cfg);
    ASSERT_EQ(r.picks.size(), 1u) << (r.rejected.empty() ? "" : r.rejected[0].reason);
  }
  Pose3d turn = Pose3d::Identity();
  turn.linear() = RotZ(180);
  det.instances[0].alternatives = {det.instances[0].T_camera_object * turn};
  {
    const PickResult r = PlanPicks(ts.Scene(), ts.models, det, cfg);
    ASSERT_TRUE(r.picks.empty());
    ASSERT_EQ(r.rejected.size(), 1u);
    EXPECT_EQ(r.rejected[0].code, RejectCode::kJawBlocked);
    EXPECT_NE(r.rejected[0].reason.find("under the alternative pose 1"), std::string::npos) << r.rejected[0].reason;
  }
  ParallelGrasp middle = bar.grasps.parallel[0];
  middle.center = Vec3f::Zero();
  middle.quality = 0.5f;
  bar.grasps.parallel.push_back(middle);
  const PickResult r = PlanPicks(ts.Scene(), ts.models, det, cfg);
  ASSERT_EQ(r.picks.size(), 1u) << (r.rejected.empty() ? "" : r.rejected[0].reason);
  const Vec3d centre_object = det.instances[0].T_camera_object.inverse() * r.picks[0].T_camera_grasp.translation();
  EXPECT_LT(std::abs(centre_object.x()), 1.0) << centre_object.transpose();
}

// Two boxes side by side, 16 mm apart (faces at y = 20 and y = 36): the open
// fingers (jaw 4 mm out, 8 mm thick, inflated by the 1 mm sweep margin) clear
// the neighbour by 3 mm as measured. A third box stands alone. With the default
// uncertainty (half a 1.65 mm pixel footprint) every pick is clear; when the
// uncertainty is 4 footprints (6.6 mm) the pair's picks are tight and rank after
// the lone box's, whatever their ranking values (all equal here).
TEST(PlanPicks, AGraspClearOnlyAsMeasuredIsTightAndRanksLast) {
  Fixture f;
  f.ts.Add(0, Vec3d(0, 0, 10));
  f.ts.Add(0, Vec3d(0, 56, 10));
  f.ts.Add(0, Vec3d(-120, 0, 10));
  PickConfig cfg = f.ts.Config();
  cfg.gripper = TwoFingerGripperPreset();
  auto plan = [&](const PickConfig& c) {
    const PickResult r = PlanPicks(f.ts.Scene(), f.ts.models, f.ts.Detections(), c);
    std::vector<std::pair<int, bool>> o;
    for (const Pick& p : r.picks) o.emplace_back(p.instance, p.tight_clearance);
    return o;
  };
  using Order = std::vector<std::pair<int, bool>>;
  EXPECT_EQ(plan(cfg), (Order{{0, false}, {1, false}, {2, false}}));
  cfg.clearance_footprint_fraction = 4;
  EXPECT_EQ(plan(cfg), (Order{{2, false}, {0, true}, {1, true}}));
  // Nominal clearance only: the uncertainty check is off.
  cfg.clearance_footprint_fraction = 0, cfg.clearance_depth_sigmas = 0, cfg.clearance_hole_window_px = 0;
  EXPECT_EQ(plan(cfg), (Order{{0, false}, {1, false}, {2, false}}));
}

TEST(PlanPicks, RankingStrategiesOrderAsDefined) {
  Fixture f;
  f.ts.Add(0, Vec3d(-120, 0, 10), Mat3d::Identity(), true, 0.5);
  f.ts.Add(0, Vec3d(0, 0, 50), Mat3d::Identity(), true, 0.9);
  f.ts.Add(0, Vec3d(110, 60, 90), Mat3d::Identity(), true, 0.7);
  const DetectScene scene = f.ts.Scene();
  const DetectResult det = f.ts.Detections();
  auto order = [&](std::vector<RankTerm> terms) {
    PickConfig cfg = f.ts.Config();
    cfg.strategy = terms;
    const PickResult r = PlanPicks(scene, f.ts.models, det, cfg);
    std::vector<int> o;
    for (const Pick& p : r.picks) o.push_back(p.instance);
    return o;
  };
  EXPECT_EQ(order({{RankStrategy::kHighest, 1}}), (std::vector<int>{2, 1, 0}));
  EXPECT_EQ(order({{RankStrategy::kCentre, 1}}), (std::vector<int>{1, 0, 2}));
  EXPECT_EQ(order({{RankStrategy::kScore, 1}}), (std::vector<int>{1, 2, 0}));
  // Highest (weight 1) + score (weight 3): 2 -> 1 + 0.5, 1 -> 0.5 + 3, 0 -> 0 + 0.
  EXPECT_EQ(order({{RankStrategy::kHighest, 1}, {RankStrategy::kScore, 3}}), (std::vector<int>{1, 2, 0}));
  EXPECT_EQ(DescribeStrategy({{RankStrategy::kHighest, 1}, {RankStrategy::kScore, 3}}), "highest*1+score*3");
  EXPECT_EQ(ParseRankStrategy("occlusion-free"), RankStrategy::kOcclusionFree);
  EXPECT_THROW(ParseRankStrategy("lowest"), UsageError);
}

TEST(PlanPicks, LowScoreAndEmptyInputs) {
  Fixture f;
  f.ts.Add(0, Vec3d(0, 0, 10), Mat3d::Identity(), true, 0.1);
  PickResult r = PlanPicks(f.ts.Scene(), f.ts.models, f.ts.Detections(), f.ts.Config());
  ASSERT_EQ(r.rejected.size(), 1u);
  EXPECT_EQ(r.rejected[0].code, RejectCode::kLowScore);
  EXPECT_EQ(r.rejected[0].reason, "score 0.10 < 0.30");
  r = PlanPicks(f.ts.Scene(), f.ts.models, DetectResult{}, f.ts.Config());
  EXPECT_TRUE(r.picks.empty());
  EXPECT_TRUE(r.rejected.empty());
  DetectResult bad = f.ts.Detections();
  bad.instances[0].model_index = 3;
  EXPECT_THROW(PlanPicks(f.ts.Scene(), f.ts.models, bad, f.ts.Config()), InputError);
  DetectScene no_depth;
  EXPECT_THROW(PlanPicks(no_depth, f.ts.models, f.ts.Detections(), f.ts.Config()), InputError);
  // A model without suction grasps.
  f.box.grasps.suction.clear();
  f.ts.parts[0].score = 0.9;
  r = PlanPicks(f.ts.Scene(), f.ts.models, f.ts.Detections(), f.ts.Config());
  ASSERT_EQ(r.rejected.size(), 1u);
  EXPECT_EQ(r.rejected[0].code, RejectCode::kNoGrasps);
}

TEST(PlanPicks, ResultDoesNotDependOnTheThreadCount) {
  Fixture f;
  f.ts.Add(0, Vec3d(0, 0, 10));
  f.ts.Add(0, Vec3d(20, 0, 30), RotZ(90));
  f.ts.Add(0, Vec3d(-120, 50, 10), RotZ(25));
  f.ts.Add(0, Vec3d(150, 0, 40), RotY(30));
  const DetectScene scene = f.ts.Scene();
  PickConfig c1 = f.ts.Config(), c4 = c1;
  c1.threads = 1, c4.threads = 4;
  const PickResult r1 = PlanPicks(scene, f.ts.models, f.ts.Detections(), c1);
  const PickResult r4 = PlanPicks(scene, f.ts.models, f.ts.Detections(), c4);
  ASSERT_EQ(r1.picks.size(), r4.picks.size());
  for (std::size_t i = 0; i < r1.picks.size(); ++i) {
    EXPECT_EQ(r1.picks[i].instance, r4.picks[i].instance);
    EXPECT_TRUE(r1.picks[i].T_camera_grasp.isApprox(r4.picks[i].T_camera_grasp, 0));
  }
  ASSERT_EQ(r1.rejected.size(), r4.rejected.size());
  for (std::size_t i = 0; i < r1.rejected.size(); ++i) EXPECT_EQ(r1.rejected[i].reason, r4.rejected[i].reason);
}

// A camera that does not look straight down: mounted 25 deg off the bin's
// vertical, 1 m from the floor centre. A box lying flat on the floor is still
// taken from straight above in the bin's frame (approach along the bin's
// down, tilt 0, at its top face's centre), not along the optical axis, and
// the same holds when the bin is detected from the tilted view.
TEST(PlanPicks, ATiltedCameraStillPicksAlongTheBinsVertical) {
  Fixture f;
  f.ts.bin.T_camera_bin = Pose3d(Eigen::Translation3d(0, 0, 1000)) *
                          Pose3d(Eigen::AngleAxisd(25 * kDeg, Vec3d::UnitX())) *
                          Pose3d(Eigen::AngleAxisd(M_PI, Vec3d::UnitX()));
  const int a = f.ts.Add(0, Vec3d(20, -30, 10), RotZ(15));
  for (const bool detect_bin : {false, true}) {
    PickConfig cfg = f.ts.Config();
    if (detect_bin) cfg.bin.reset(), cfg.detect_bin = true;
    const PickResult r = PlanPicks(f.ts.Scene(), f.ts.models, f.ts.Detections(), cfg);
    const Pick* p = FindPick(r, a);
    ASSERT_NE(p, nullptr) << (r.rejected.empty() ? "" : r.rejected[0].reason);
    const Vec3d down = -f.ts.bin.UpInCamera();
    EXPECT_GT(p->T_camera_grasp.linear().col(2).dot(down), std::cos(1.0 * kDeg)) << detect_bin;
    EXPECT_LT(p->grasp.tilt_rad, 1.0 * kDeg);
    const Vec3d top = f.ts.bin.T_camera_bin * Vec3d(20, -30, 20);
    EXPECT_LT((p->T_camera_grasp.translation() - top).norm(), detect_bin ? 3.0 : 1e-6);
    EXPECT_NEAR(p->height_mm, 10.0, detect_bin ? 3.0 : 1e-6);
  }
}

// Jaws across a block lying 15 mm from the +x wall, closing parallel to it:
// from straight above the wrist (35 mm radius) meets the wall; the same
// contacts from an approach turned about the closing axis, leaning away from
// the wall within the tilt limit, clear it.
TEST(PlanPicks, APartByTheWallIsTakenWithTheHandLeaningAwayFromIt) {
  PartModel block = BoxPart(Vec3f(20, 40, 20), "block");
  SampleMeshSurface(block);
  TestScene ts;
  ts.models = {&block};
  const int a = ts.Add(0, Vec3d(175, 0, 10));
  PickConfig cfg = ts.Config();
  cfg.gripper = TwoFingerGripperPreset();
  const PickResult r = PlanPicks(ts.Scene(), ts.models, ts.Detections(), cfg);
  const Pick* p = FindPick(r, a);
  ASSERT_NE(p, nullptr) << (r.rejected.empty() ? "" : r.rejected[0].reason);
  EXPECT_NE(p->grasp.approach_turn_rad, 0.0);
  EXPECT_LE(p->grasp.tilt_rad, cfg.max_tilt_deg * kDeg + 1e-9);
  EXPECT_GT(p->grasp.tilt_rad, 10 * kDeg);
  // Descending towards +x: the hand comes from the side away from the wall.
  const Vec3d approach_bin = ts.bin.T_camera_bin.linear().transpose() * p->T_camera_grasp.linear().col(2);
  EXPECT_GT(approach_bin.x(), 0.2);
  // The same contacts: the jaws close along the bin's y.
  const Vec3d closing_bin = ts.bin.T_camera_bin.linear().transpose() * p->T_camera_grasp.linear().col(0);
  EXPECT_GT(std::abs(closing_bin.y()), 0.99);
  // Held to the vertical, it is out of reach because of the wall.
  cfg.max_tilt_deg = 5;
  const PickResult straight = PlanPicks(ts.Scene(), ts.models, ts.Detections(), cfg);
  const Rejection* rej = FindRejection(straight, a);
  ASSERT_NE(rej, nullptr);
  EXPECT_EQ(rej->code, RejectCode::kHitsBinWall) << rej->reason;
}

TEST(PlanPicks, DetectsTheBinWhenNoneIsGiven) {
  Fixture f;
  const int a = f.ts.Add(0, Vec3d(150, 0, 40), RotY(30));
  PickConfig cfg = f.ts.Config();
  cfg.bin.reset();
  cfg.detect_bin = true;
  const PickResult r = PlanPicks(f.ts.Scene(), f.ts.models, f.ts.Detections(), cfg);
  EXPECT_TRUE(r.bin_detected);
  ASSERT_TRUE(r.bin.has_value());
  const Rejection* rej = FindRejection(r, a);
  ASSERT_NE(rej, nullptr);
  EXPECT_EQ(rej->code, RejectCode::kHitsBinWall) << rej->reason;
}

}  // namespace
}  // namespace binpick::test

namespace binpick::test {
namespace {

// The real part differs from its CAD along the rim: a lip `lip_mm` wide and
// 6 mm tall (twice the occlusion tolerance) stands along the long edges of
// the top face, inside the CAD's outline. Scene rendered from the real part,
// detection and planning with the CAD.
PickResult PlanOnPartWithLip(float lip_mm, const PartModel& cad, PartModel& real) {
  real = cad;
  AppendMesh(real.mesh, BoxMesh(Vec3f(60, lip_mm, 6), Vec3f(0, 20 - lip_mm / 2, 13)));
  AppendMesh(real.mesh, BoxMesh(Vec3f(60, lip_mm, 6), Vec3f(0, -20 + lip_mm / 2, 13)));
  TestScene ts;
  ts.models = {&cad, &real};
  ts.Add(1, Vec3d(0, 0, 10));
  DetectResult det = ts.Detections();
  det.instances[0].model_index = 0;
  det.instances[0].part = cad.name;
  return PlanPicks(ts.Scene(), ts.models, det, ts.Config());
}

// A 2 mm lip (3 mm at 1 px = 1.67 mm) stays within occlusion_rim_mm of the
// outline: the CAD mismatch is no occluder, and the part is picked, the lip
// reported as an ignored rim region.
TEST(PlanPicks, AThinRimDisagreementIsNotOcclusion) {
  const PartModel cad = BoxPart(Vec3f(60, 40, 20));
  PartModel real;
  const PickResult r = PlanOnPartWithLip(2, cad, real);
  ASSERT_EQ(r.picks.size(), 1u) << (r.rejected.empty() ? "" : r.rejected[0].reason);
  EXPECT_EQ(r.picks[0].occluded_fraction, 0.0);
  ASSERT_FALSE(r.picks[0].occlusion_regions.empty());  // what was judged, and why it does not count
  for (const OccludedRegion& g : r.picks[0].occlusion_regions) {
    EXPECT_FALSE(g.counted);
    EXPECT_EQ(g.ignored_as, "rim");
  }
}

// The same lip 12 mm wide reaches far past the band: something stands on the
// part, and it is rejected as occluded by unexplained scene points, about
// the lips' share of the top face (2 x 12 / 40).
TEST(PlanPicks, AWideRegionInFrontAlongTheRimIsOcclusion) {
  const PartModel cad = BoxPart(Vec3f(60, 40, 20));
  PartModel real;
  const PickResult r = PlanOnPartWithLip(12, cad, real);
  ASSERT_EQ(r.rejected.size(), 1u);
  EXPECT_EQ(r.rejected[0].code, RejectCode::kOccluded) << r.rejected[0].reason;
  EXPECT_NE(r.rejected[0].reason.find("unexplained"), std::string::npos) << r.rejected[0].reason;
  EXPECT_NEAR(r.rejected[0].occluded_fraction, 24.0 / 40.0, 0.08);
}

// A reading slid 24 mm along the part's 60 mm length hangs over the bin
// floor, 20 mm below its top face: the sensor sees through that share of it.
// Such a pose is wrong whatever its score, and is rejected as seen through,
// with the fraction the oracle (renders of the pose and of the scene) gives.
// The true pose is seen through nowhere, and a reading 1 mm off stays within
// the tolerance.
TEST(PlanPicks, APoseTheSceneIsSeenThroughIsRejected) {
  Fixture f;
  f.ts.Add(0, Vec3d(0, 0, 10));
  const DetectScene scene = f.ts.Scene();
  const PickConfig cfg = f.ts.Config();
  const auto plan_at = [&](const Vec3d& offset_bin) {
    DetectResult det = f.ts.Detections();
    det.instances[0].T_camera_object = f.ts.bin.T_camera_bin * Pose3d(Eigen::Translation3d(offset_bin)) *
                                       f.ts.parts[0].T_bin_object;
    return std::make_pair(PlanPicks(scene, f.ts.models, det, cfg), det.instances[0].T_camera_object);
  };
  const auto [exact, T_exact] = plan_at(Vec3d::Zero());
  ASSERT_EQ(exact.picks.size(), 1u) << (exact.rejected.empty() ? "" : exact.rejected[0].reason);
  EXPECT_EQ(exact.picks[0].seen_through_fraction, 0.0);
  const auto [near, T_near] = plan_at(Vec3d(1, 0, 0));
  ASSERT_EQ(near.picks.size(), 1u) << (near.rejected.empty() ? "" : near.rejected[0].reason);
  EXPECT_LT(near.picks[0].seen_through_fraction, cfg.max_seen_through);

  const auto [slid, T_slid] = plan_at(Vec3d(24, 0, 0));
  ASSERT_EQ(slid.rejected.size(), 1u);
  EXPECT_EQ(slid.rejected[0].code, RejectCode::kSeenThrough) << slid.rejected[0].reason;
  const RenderOutput r = RenderDepth({{&f.box.mesh, T_slid}}, f.ts.K);
  const double tol = cfg.occlusion_tolerance_mm + 2 * cfg.depth_noise_mm;
  // Over the silhouette less its 1-pixel rim where that is seen behind
  // (occlusion_edge_erosion_px: mixed pixels at a true outline).
  int sil = 0, through = 0;
  const int W = r.depth.width;
  for (int v = 1; v + 1 < r.depth.height; ++v)
    for (int u = 1; u + 1 < W; ++u) {
      const float d = r.depth.at(u, v);
      if (!(d > 0)) continue;
      const bool rim = !(r.depth.at(u - 1, v) > 0 && r.depth.at(u + 1, v) > 0 && r.depth.at(u, v - 1) > 0 &&
                         r.depth.at(u, v + 1) > 0);
      const bool behind = scene.depth->at(u, v) > d + tol;
      if (rim && behind) continue;
      ++sil;
      through += behind;
    }
  EXPECT_NEAR(double(through) / sil, 24.0 / 60.0, 0.05);
  EXPECT_NEAR(slid.rejected[0].seen_through_fraction, double(through) / sil, 0.01);
}

}  // namespace
}  // namespace binpick::test

namespace binpick::test {
namespace {

// What the cell is told to do: pick, rescan, stir or nothing left.
TEST(AdviseCell, SaysWhatTheCellShouldDoNext) {
  PickResult r;
  EXPECT_EQ(AdviseCell(r).action, CellAction::kEmpty);
  Rejection covered;
  covered.code = RejectCode::kOccluded;
  Rejection wall;
  wall.code = RejectCode::kHitsBinWall;
  r.rejected = {covered, covered, wall};
  const CellAdvice stir = AdviseCell(r);
  EXPECT_EQ(stir.action, CellAction::kStir);
  EXPECT_NE(stir.reason.find("2 occluded"), std::string::npos) << stir.reason;
  Rejection faint;
  faint.code = RejectCode::kLowScore;
  r.rejected = {faint, faint, wall};
  EXPECT_EQ(AdviseCell(r).action, CellAction::kRescan);
  Pick tight;
  tight.tight_clearance = true;
  r.picks = {tight};
  EXPECT_EQ(AdviseCell(r).action, CellAction::kRescan);
  r.picks.push_back(Pick{});
  EXPECT_EQ(AdviseCell(r).action, CellAction::kPick);
  EXPECT_EQ(ToString(CellAction::kStir), "stir");
}

}  // namespace
}  // namespace binpick::test

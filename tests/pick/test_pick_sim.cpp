// End to end on simulated bins (physics-settled, Kinect-like noise) against
// the simulator's ground truth: the top-ranked pick is a correct pose, truly
// unoccluded, and collision-free against the ground-truth geometry; the layer
// search agrees with the whole-bin search where the top pick is well defined.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "pick_sim_util.hpp"

namespace binpick::test {
namespace {

struct Outcome {
  bool ok = false;
  std::string why;
};

void ExpectTopPickIsSound(const SimCase& c, const PartModel& model, const PickResult& r, const PickConfig& cfg,
                          const std::string& label) {
  ASSERT_FALSE(r.picks.empty()) << label << ": no pick among " << r.detections.size() << " detections"
                                << (r.rejected.empty() ? "" : "; first rejection: " + r.rejected[0].reason);
  const Pick& top = r.picks[0];
  double adi = 0;
  const int gt = MatchGt(c, model, top.T_camera_object, &adi);
  ASSERT_GE(gt, 0) << label;
  EXPECT_LE(adi, 0.1 * model.diameter) << label << ": top pick pose is wrong (ADI " << adi << " mm)";
  EXPECT_GE(c.image.gt[gt].visib_fract, 0.95) << label << ": top pick GT instance " << gt << " is occluded";
  const double opening = top.grasp.kind == GripperType::kParallel ? JawOpening(cfg.gripper, top.grasp.width_mm) : 0;
  const GtGraspCheck g = CheckGraspAgainstGt(c, gt, top.T_camera_grasp, cfg, opening);
  EXPECT_EQ(g.points_above_cup, 0) << label << ": a GT part lies above the grasp";
  EXPECT_EQ(g.points_in_sweep, 0) << label << ": the gripper sweep hits GT parts";
  EXPECT_EQ(g.target_points_in_sweep, 0) << label << ": the gripper sweep hits the picked part itself";
  EXPECT_EQ(int(g.bin), int(detail::BinContact::kNone)) << label << ": the gripper hits the bin";
  EXPECT_TRUE(g.Holds()) << label << ": the jaws hold only " << g.jaw_hold_mm << " mm of the part";
}

// The sensor noise is left to be measured on the depth, as a user runs it.
PickConfig SimPickConfig(const SimCase& c) {
  PickConfig cfg;
  cfg.bin = c.bin_model;
  cfg.threads = 2;
  return cfg;
}

DetectConfig SimDetectConfig() {
  DetectConfig d;
  d.threads = 2;
  return d;
}

// The card: 12 cards in a bin settle flat on the floor, most in pairs, and
// are found by their footprints (DetectConfig::plates.enabled).
TEST(PickSim, TopPickIsCorrectUnoccludedAndCollisionFree) {
  for (const auto& [part, seed] : std::vector<std::pair<std::string, int>>{{"bracket", 3}, {"disc", 5}, {"card", 1001}}) {
    const PartModel& model = TrainedModel(part);
    const SimCase c = MakeSimCase(part, 12, std::uint64_t(seed));
    const PickConfig cfg = SimPickConfig(c);
    const PickResult r = LayeredSearch(c.Scene(), {&model}, SimDetectConfig(), cfg);
    ExpectTopPickIsSound(c, model, r, cfg, part + " seed " + std::to_string(seed));
    // The noise measured on the depth: the preset's axial sigma at mid-bin
    // with its disparity quantisation (2.85 mm steps at 1 m, 0.8 mm sigma).
    EXPECT_TRUE(r.depth_noise_estimated);
    EXPECT_NEAR(r.depth_noise_mm, std::hypot(c.noise_sigma_mm, 0.8), 0.3 * c.noise_sigma_mm) << part;
  }
}

// The tee's jaw grasps: ranked by quality alone, all 32 sat at the junction
// (|x| <= 12 mm), whose every approach meets the branch or a neighbour, and 14
// of bench_pick's 50 tee bins had no pick. Spread over the part, the run (60 mm
// along x, OD 24) is pinched beyond the branch (OD 24, so |x| > 12) on both
// sides. In bin 1032 every tee was rejected before (the fingers on the part
// itself); now the top pick is sound.
// Nothing stands above the floor by more than a few mm: the layer search's
// pile is the floor itself, and the card lying on it is searched and picked
// (it was a bin with nothing to detect). Clean depth, so that no noisy pixel
// stands in for a pile.
TEST(PickSim, ALoneCardOnTheFloorIsPicked) {
  const PartModel& model = TrainedModel("card");
  SimCase c = MakeSimCase("card", 1, 7);
  c.depth = c.image.depth;
  const PickConfig cfg = SimPickConfig(c);
  const PickResult r = LayeredSearch(c.Scene(), {&model}, SimDetectConfig(), cfg);
  ExpectTopPickIsSound(c, model, r, cfg, "card alone");
  ASSERT_FALSE(r.layers.empty());
  EXPECT_EQ(r.layers.size(), 1u);
}

// A disc alone on the bin floor, its 4 mm plate flat on it, with sensor noise:
// the floor margin (1.5 steps + 2 sigma, about 8 mm) leaves only its hub to
// vote, and no layer finds it; the floor pass (0.5 steps) does.
TEST(PickSim, ADiscLyingAloneOnTheFloorIsFound) {
  const PartModel& model = TrainedModel("disc");
  const SimCase c = MakeSimCase("disc", 1, 2);
  ASSERT_EQ(c.bin.instances.size(), 1u);
  const Pose3d& T = c.bin.instances[0].T_world_object;
  ASSERT_GT(T.linear().col(2).z(), 0.99) << "the disc should lie flat, hub up";
  ASSERT_LT(T.translation().z(), 1.0) << "the disc should lie on the floor";
  PickConfig cfg = SimPickConfig(c);
  const PickResult r = LayeredSearch(c.Scene(), {&model}, SimDetectConfig(), cfg);
  ExpectTopPickIsSound(c, model, r, cfg, "disc alone on the floor");
  ASSERT_FALSE(r.picks.empty());
  ASSERT_FALSE(r.layers.empty());
  EXPECT_EQ(r.picks[0].layer, r.layers.back().layer) << "found by the floor pass";
  // Without the floor pass it is not found.
  cfg.layers.floor_pass_margin_steps = cfg.layers.floor_margin_steps;
  EXPECT_TRUE(LayeredSearch(c.Scene(), {&model}, SimDetectConfig(), cfg).picks.empty());
}

// Bin 1036 of bench_pick's rods: a neighbour lying with its end 6 mm above the
// floor beside the best-scoring rod is detected 2 mm off along its axis. With
// the sweep margin alone (1 mm) a finger's corner passes the neighbour's model
// samples and meets its real end cap; its measured points there are within the
// floor margin (the bin's). Clearing the neighbours by the measurement's
// lateral uncertainty too marks that grasp tight, and a clear pick comes first.
TEST(PickSim, TheFingersClearANeighbourReadOffByThePoseUncertainty) {
  const PartModel& model = TrainedModel("rod");
  const SimCase c = MakeSimCase("rod", 12, 1036);
  PickConfig cfg = SimPickConfig(c);
  cfg.gripper = TwoFingerGripperPreset();
  const PickResult r = LayeredSearch(c.Scene(), {&model}, SimDetectConfig(), cfg);
  ExpectTopPickIsSound(c, model, r, cfg, "rod seed 1036");
  ASSERT_FALSE(r.picks.empty());
  EXPECT_FALSE(r.picks[0].tight_clearance);
}

TEST(PickSim, TheTeeCanBeTakenByItsRun) {
  const PartModel& model = TrainedModel("tee");
  int left = 0, right = 0;
  for (const ParallelGrasp& g : model.grasps.parallel) {
    if (std::abs(g.closing_axis.x()) > 0.26f || std::abs(g.width_mm - 24.0f) > 1.0f) continue;  // across the run
    left += g.center.x() < -15, right += g.center.x() > 15;
  }
  EXPECT_GT(left, 0);
  EXPECT_GT(right, 0);
  const SimCase c = MakeSimCase("tee", 12, 1032);
  PickConfig cfg = SimPickConfig(c);
  cfg.gripper = TwoFingerGripperPreset();
  const PickResult r = LayeredSearch(c.Scene(), {&model}, SimDetectConfig(), cfg);
  ExpectTopPickIsSound(c, model, r, cfg, "tee seed 1032");
}

// A kitting rack of three bins sharing their walls (physics-settled each):
// tees in the left one, discs in the middle one (more surface, and the bin
// the camera looks into), rings in the right one. No bin is given: the three
// are found, the tees are searched in each, and the left bin is the one
// whose content the tee's fits explain. Every detection lies in it, and the
// top pick is sound.
TEST(PickSim, ARackOfBinsIsSearchedInTheBinThatHoldsTheParts) {
  const PartModel& model = TrainedModel("tee");
  const std::vector<std::pair<std::string, int>> content{{"tee", 8}, {"disc", 8}, {"ring", 8}};
  sim::BinGeometry geometry;
  geometry.inner_size_mm = Vec3d(180, 300, 120);
  SimCase c;
  for (std::size_t k = 0; k < content.size(); ++k) {
    sim::SimConfig sc;
    sc.bin = geometry;
    sc.parts.push_back({sim::BuiltinSimPart(content[k].first), content[k].second});
    sc.seed = 4200 + k;
    const sim::SimBin b = sim::SimulateBin(sc);
    const Pose3d T_rack_bin(Eigen::Translation3d((geometry.inner_size_mm.x() + geometry.wall_thickness_mm) * (double(k) - 1), 0, 0));
    const int type0 = int(c.bin.types.size());
    c.bin.types.insert(c.bin.types.end(), b.types.begin(), b.types.end());
    for (sim::SimInstance inst : b.instances) {
      inst.type += type0;
      inst.T_world_object = T_rack_bin * inst.T_world_object;
      c.bin.instances.push_back(inst);
    }
    const int base = int(c.bin.bin_mesh.vertices.size());
    for (const Vec3f& v : b.bin_mesh.vertices) c.bin.bin_mesh.vertices.push_back((T_rack_bin.cast<float>() * v));
    for (const Vec3i& f : b.bin_mesh.faces) c.bin.bin_mesh.faces.push_back(f + Vec3i::Constant(base));
    if (k == 0) c.bin.bin = b.bin, c.bin_model.T_camera_bin = T_rack_bin;  // world -> camera below
  }
  const int tees = 8;
  const sim::CameraPreset preset = sim::FindCameraPreset("kinect-640x480");
  c.K = preset.K.Scaled(preset.K.width / 2, preset.K.height / 2);
  std::mt19937_64 rng(7);
  c.T_camera_world = sim::TopDownCameraPose(preset.mounting_distance_mm, 0, rng);
  sim::SceneImageConfig ic;
  ic.want_gray = false;
  c.image = sim::RenderSceneImage(c.bin, c.T_camera_world, c.K, ic);
  c.depth = sim::ApplySensorNoise(c.image.depth, c.image.normals, c.K, preset.noise, rng);
  c.bin_model.T_camera_bin = c.T_camera_world * c.bin_model.T_camera_bin;
  c.bin_model.inner_size_mm = geometry.inner_size_mm;
  c.bin_model.wall_thickness_mm = geometry.wall_thickness_mm;

  PickConfig cfg;
  cfg.threads = 2;
  cfg.gripper = TwoFingerGripperPreset();
  const PickResult r = LayeredSearch(c.Scene(), {&model}, SimDetectConfig(), cfg);
  ASSERT_TRUE(r.bin.has_value());
  // Without the parts' model, the middle bin (discs) holds the most points.
  const BinDetectResult found = DetectBin(c.depth, c.K);
  ASSERT_EQ(found.bins_in_view.size(), 3u) << found.message;
  EXPECT_GT((c.bin_model.T_camera_bin.inverse() * found.bin->T_camera_bin.translation()).head<2>().norm(), 100.0);
  bool told = false;
  for (const std::string& w : r.warnings) told |= w.find("3 bins in view") != std::string::npos;
  EXPECT_TRUE(told) << (r.warnings.empty() ? "" : r.warnings[0]);
  const Vec3d off = c.bin_model.T_camera_bin.inverse() * r.bin->T_camera_bin.translation();
  EXPECT_LT(off.head<2>().norm(), 10.0) << "the bin taken is not the tees'";
  ASSERT_EQ(r.bins_in_view.size(), 3u);
  ASSERT_EQ(r.bins_explained.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k)
    if (r.bins_in_view[k].T_camera_bin.isApprox(r.bin->T_camera_bin)) {
      EXPECT_EQ(r.bins_explained[k], *std::max_element(r.bins_explained.begin(), r.bins_explained.end()));
    } else {
      EXPECT_LT(r.bins_explained[k], 0.5) << "bin " << k << " holds no tees";
    }
  int in_tee_bin = 0;
  for (const Detection& d : r.detections) {
    const Vec3d p = c.bin_model.T_camera_bin.inverse() * d.T_camera_object.translation();
    EXPECT_LT(std::abs(p.x()), 0.5 * geometry.inner_size_mm.x() + 5) << "a detection outside the tees' bin";
    in_tee_bin += std::abs(p.x()) < 0.5 * geometry.inner_size_mm.x();
  }
  EXPECT_GE(in_tee_bin, 1);
  EXPECT_LE(int(r.detections.size()), tees + 2);
  ExpectTopPickIsSound(c, model, r, cfg, "tees in a rack");
}

TEST(PickSim, LayerSearchAgreesWithTheFullSearchWhenTheTopIsClear) {
  const PartModel& model = TrainedModel("bracket");
  const SimCase c = MakeSimCase("bracket", 16, 11);
  const PickConfig cfg = SimPickConfig(c);
  const PickResult full = FullSearch(c.Scene(), {&model}, SimDetectConfig(), cfg);
  const PickResult layered = LayeredSearch(c.Scene(), {&model}, SimDetectConfig(), cfg);
  ExpectTopPickIsSound(c, model, full, cfg, "full");
  ExpectTopPickIsSound(c, model, layered, cfg, "layered");
  ASSERT_FALSE(full.picks.empty());
  // Well defined: the full search's top pick is clearly the highest (10 mm) and unoccluded.
  bool clear = true;
  for (std::size_t i = 1; i < full.picks.size(); ++i) clear &= full.picks[i].height_mm < full.picks[0].height_mm - 10;
  if (clear) {
    SCOPED_TRACE(::testing::Message() << "full: " << full.detections.size() << " detections; layered: "
                                      << layered.detections.size() << " detections in " << layered.layers.size()
                                      << " layers");
    ASSERT_FALSE(layered.picks.empty());
    EXPECT_LT((layered.picks[0].T_camera_object.translation() - full.picks[0].T_camera_object.translation()).norm(),
              0.1 * model.diameter);
    EXPECT_GE(layered.picks[0].layer, 1);
  }
}

// A ring's outer face fits the convex edge of a bin's rim (the rim's top and
// the inner wall): searched over the whole image, rings are reported along
// the rim. DetectInBin searches the bin it finds, up to a layer above the
// rim: every instance it reports is a ring in the bin, and every ring that
// shows half its surface is found.
TEST(PickSim, DetectInBinReportsNoPartOnTheBinsRim) {
  const PartModel& model = TrainedModel("ring");
  const SimCase c = MakeSimCase("ring", 12, 9301, 2, "realsense-d415");
  PickConfig cfg;
  cfg.threads = 2;
  const DetectResult whole = Detect(c.Scene(), {&model}, SimDetectConfig());
  int off_parts = 0;
  for (const Detection& d : whole.instances) {
    double adi = 0;
    off_parts += MatchGt(c, model, d.T_camera_object, &adi) < 0 || adi > 0.1 * model.diameter;
  }
  EXPECT_GT(off_parts, 0) << "the whole image gives no false ring: the case tests nothing";
  const BinSearchResult r = DetectInBin(c.Scene(), {&model}, SimDetectConfig(), cfg);
  ASSERT_TRUE(r.bin.has_value());
  EXPECT_TRUE(r.bin_detected);
  const Vec3d off = c.bin_model.T_camera_bin.inverse() * r.bin->T_camera_bin.translation();
  EXPECT_LT(off.head<2>().norm(), 5.0);
  std::vector<int> found(c.bin.instances.size(), 0);
  for (const Detection& d : r.found.instances) {
    double adi = 0;
    const int gt = MatchGt(c, model, d.T_camera_object, &adi);
    ASSERT_GE(gt, 0) << "an instance where no ring is";
    EXPECT_LE(adi, 0.1 * model.diameter) << "ring " << gt << " read wrong";
    ++found[std::size_t(gt)];
  }
  for (std::size_t i = 0; i < found.size(); ++i) {
    EXPECT_LE(found[i], 1) << "ring " << i << " reported twice";
    if (c.image.gt[i].visib_fract >= 0.5) {
      EXPECT_EQ(found[i], 1) << "ring " << i << " not found";
    }
  }
}

}  // namespace
}  // namespace binpick::test

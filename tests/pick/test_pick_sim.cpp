// End to end on simulated bins (physics-settled, Kinect-like noise) against
// the simulator's ground truth: the top-ranked pick is a correct pose, truly
// unoccluded, and collision-free against the ground-truth geometry; the layer
// search agrees with the whole-bin search where the top pick is well defined.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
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
// are found by their footprints (DetectConfig::plates_on_support).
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
    ASSERT_FALSE(layered.picks.empty());
    EXPECT_LT((layered.picks[0].T_camera_object.translation() - full.picks[0].T_camera_object.translation()).norm(),
              0.1 * model.diameter);
    EXPECT_GE(layered.picks[0].layer, 1);
  }
  std::printf("[ info ] full: %zu detections, %.0f ms detect; layered: %zu detections in %zu layers, %.0f ms detect\n",
              full.detections.size(), full.timings.detect_ms, layered.detections.size(), layered.layers.size(),
              layered.timings.detect_ms);
}

}  // namespace
}  // namespace binpick::test

// Bin clearing: the success oracle on hand-built piles with known answers
// (pose, occlusion, parts above the cup, gripper sweep, bin walls), the
// left-behind classification, and the whole loop on tiny simulated bins: a
// three-part bin runs to empty with counts that add up, the stop rule after N
// failures, and the same result for 1 and 2 threads.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include "core/error.hpp"
#include "eval/bin_clearing.hpp"
#include "sim/camera_presets.hpp"
#include "shared_data.hpp"

namespace binpick::eval {
namespace {

// ---- Hand-built pile: cards (85 x 54 x 2 mm, thickness along z) -------------

struct HandPile {
  sim::SimBin bin;
  sim::SceneImage image;
  std::vector<std::vector<Vec3d>> surface;
  PartModel model;
  Pose3d T_camera_world;
  BinModel bin_model;
  ClearingGt Gt() const {
    ClearingGt gt;
    gt.bin = &bin;
    gt.image = &image;
    gt.T_camera_world = T_camera_world;
    gt.bin_model = bin_model;
    gt.surface_points = &surface;
    return gt;
  }
  Pose3d GtPose(int i) const { return T_camera_world * bin.instances[std::size_t(i)].T_world_object; }
};

Pose3d WorldTranslation(double x, double y, double z) {
  Pose3d T = Pose3d::Identity();
  T.translation() = Vec3d(x, y, z);
  return T;
}

// Cards lying flat at the given world centres; visib_fract as given.
HandPile MakeHandPile(const std::vector<Vec3d>& centres, const std::vector<double>& visib) {
  HandPile p;
  p.bin.types.push_back(sim::BuiltinSimPart("card"));
  for (const Vec3d& c : centres) {
    sim::SimInstance inst;
    inst.T_world_object = WorldTranslation(c.x(), c.y(), c.z());
    p.bin.instances.push_back(inst);
    sim::InstanceGt g;
    g.visib_fract = visib[p.bin.instances.size() - 1];
    p.image.gt.push_back(g);
  }
  p.surface.push_back(SampleSurfacePoints(p.bin.types[0].mesh, 2.0));
  p.model.name = "card";
  p.model.diameter = std::sqrt(85.0 * 85 + 54 * 54 + 2 * 2);
  for (const Vec3d& q : SampleSurfacePoints(p.bin.types[0].mesh, 4.0)) p.model.samples.positions.push_back(q.cast<float>());
  std::mt19937_64 rng(1);
  p.T_camera_world = sim::TopDownCameraPose(1000, 0, rng).inverse();
  p.bin_model.T_camera_bin = p.T_camera_world;
  p.bin_model.inner_size_mm = Vec3d(400, 300, 200);
  return p;
}

// A top-down suction grasp at world point (x, y, z): grasp z = -world z (into the part).
Pose3d TopDownGrasp(const HandPile& p, double x, double y, double z) {
  Pose3d T_world_grasp = WorldTranslation(x, y, z);
  T_world_grasp.linear() = Vec3d(1, -1, -1).asDiagonal();
  return p.T_camera_world * T_world_grasp;
}

PickResult OnePick(const Pose3d& T_camera_object, const Pose3d& T_camera_grasp) {
  PickResult r;
  Pick pick;
  pick.instance = 0;
  pick.T_camera_object = T_camera_object;
  pick.T_camera_grasp = T_camera_grasp;
  pick.grasp.kind = GripperType::kSuction;
  r.picks.push_back(pick);
  r.detections.resize(1);
  return r;
}

TEST(BinClearingOracle, ClearGraspAboveNothingIsClean) {
  const HandPile p = MakeHandPile({{0, 0, 1}, {150, 0, 1}}, {1, 1});
  const GtGraspCheck g = CheckGraspAgainstGt(p.Gt(), 0, TopDownGrasp(p, 0, 0, 2), SuctionGripperPreset(), 0, 1.0);
  EXPECT_EQ(g.points_in_sweep, 0);
  EXPECT_EQ(g.points_above, 0);
  EXPECT_FALSE(g.hits_bin_wall);
  EXPECT_FALSE(g.hits_bin_floor);
}

TEST(BinClearingOracle, APartAboveTheCupIsAboveAndInTheSweep) {
  const HandPile p = MakeHandPile({{0, 0, 1}, {0, 0, 40}}, {1, 1});
  const GtGraspCheck g = CheckGraspAgainstGt(p.Gt(), 0, TopDownGrasp(p, 0, 0, 2), SuctionGripperPreset(), 0, 1.0);
  EXPECT_GT(g.points_above, 0);
  EXPECT_GT(g.points_in_sweep, 0);
  // The target itself never counts.
  const GtGraspCheck self = CheckGraspAgainstGt(p.Gt(), 1, TopDownGrasp(p, 0, 0, 41), SuctionGripperPreset(), 0, 1.0);
  EXPECT_EQ(self.points_above, 0);
}

TEST(BinClearingOracle, AGraspAgainstTheWallHitsTheBin) {
  const HandPile p = MakeHandPile({{0, 0, 1}}, {1});
  // Inner wall at x = 200: the cup (r = 10) centred 2 mm from it reaches into the wall.
  const GtGraspCheck g = CheckGraspAgainstGt(p.Gt(), 0, TopDownGrasp(p, 198, 0, 2), SuctionGripperPreset(), 0, 1.0);
  EXPECT_TRUE(g.hits_bin_wall);
  EXPECT_EQ(g.points_in_sweep, 0);
}

TEST(BinClearingOracle, JudgesTheTopPickByPoseOcclusionAndCollision) {
  BinClearingConfig cfg;
  {
    const HandPile p = MakeHandPile({{0, 0, 1}, {150, 0, 1}}, {1, 1});
    const PickJudgement j = JudgeTopPick(OnePick(p.GtPose(0), TopDownGrasp(p, 0, 0, 2)), p.model, p.Gt(), cfg);
    EXPECT_EQ(j.outcome, PickOutcome::kSuccess) << j.reason;
    EXPECT_EQ(j.gt_instance, 0);
    EXPECT_NEAR(j.adi_mm, 0, 1e-6);
    // The same pick in the pose of the other card picks that one.
    const PickJudgement k = JudgeTopPick(OnePick(p.GtPose(1), TopDownGrasp(p, 150, 0, 2)), p.model, p.Gt(), cfg);
    EXPECT_EQ(k.outcome, PickOutcome::kSuccess) << k.reason;
    EXPECT_EQ(k.gt_instance, 1);
  }
  {  // 30 mm off along the card's thickness: ADI >= 28 mm > 0.1 * 101 mm.
    const HandPile p = MakeHandPile({{0, 0, 1}}, {1});
    const Pose3d off = p.GtPose(0) * WorldTranslation(0, 0, 30);
    const PickJudgement j = JudgeTopPick(OnePick(off, TopDownGrasp(p, 0, 0, 32)), p.model, p.Gt(), cfg);
    EXPECT_EQ(j.outcome, PickOutcome::kWrongPose) << j.reason;
    EXPECT_GT(j.adi_mm, 0.1 * p.model.diameter);
    const Pose3d far = p.GtPose(0) * WorldTranslation(0, 0, 500);
    EXPECT_EQ(JudgeTopPick(OnePick(far, TopDownGrasp(p, 0, 0, 502)), p.model, p.Gt(), cfg).outcome,
              PickOutcome::kFalseDetection);
  }
  {  // Correct pose, 90 % visible in the GT render.
    const HandPile p = MakeHandPile({{0, 0, 1}}, {0.9});
    const PickJudgement j = JudgeTopPick(OnePick(p.GtPose(0), TopDownGrasp(p, 0, 0, 2)), p.model, p.Gt(), cfg);
    EXPECT_EQ(j.outcome, PickOutcome::kOccluded) << j.reason;
    EXPECT_DOUBLE_EQ(j.visib_fract, 0.9);
  }
  {  // Visible enough by the render, but a card lies above the cup.
    const HandPile p = MakeHandPile({{0, 0, 1}, {0, 0, 40}}, {1, 1});
    EXPECT_EQ(JudgeTopPick(OnePick(p.GtPose(0), TopDownGrasp(p, 0, 0, 2)), p.model, p.Gt(), cfg).outcome,
              PickOutcome::kPartAbove);
  }
  {  // Against the wall.
    const HandPile p = MakeHandPile({{160, 0, 1}}, {1});
    EXPECT_EQ(JudgeTopPick(OnePick(p.GtPose(0), TopDownGrasp(p, 198, 0, 2)), p.model, p.Gt(), cfg).outcome,
              PickOutcome::kHitsBin);
  }
  {  // No pick: the reason counts the rejection codes.
    const HandPile p = MakeHandPile({{0, 0, 1}}, {1});
    PickResult r;
    r.detections.resize(3);
    for (RejectCode c : {RejectCode::kOccluded, RejectCode::kTilt, RejectCode::kOccluded}) {
      Rejection x;
      x.code = c;
      r.rejected.push_back(x);
    }
    const PickJudgement j = JudgeTopPick(r, p.model, p.Gt(), cfg);
    EXPECT_EQ(j.outcome, PickOutcome::kNoPick);
    EXPECT_EQ(j.reason, "no feasible pick: 2 occluded, 1 tilt");
    EXPECT_EQ(DescribeNoPick(PickResult{}), "no feasible pick: nothing detected");
  }
}

TEST(BinClearingOracle, ClassifiesThePartsLeftBehind) {
  // 0: the failed top pick (occluded), 1: rejected for tilt, 2: feasible but
  // ranked below, 3: undetected and buried, 4: undetected but visible.
  const HandPile p = MakeHandPile({{-150, -100, 1}, {-150, 0, 1}, {0, 0, 1}, {150, 0, 1}, {150, 100, 1}},
                                  {0.5, 1, 1, 0.05, 0.8});
  PickResult r = OnePick(p.GtPose(0), TopDownGrasp(p, -150, -100, 2));
  Pick second = r.picks[0];
  second.T_camera_object = p.GtPose(2);
  r.picks.push_back(second);
  // Part 1 has two rejected detections: 5 mm off (within the ADI tolerance)
  // and exact; the nearer one names the reason.
  Rejection x;
  x.code = RejectCode::kOutsideBin;
  x.T_camera_object = p.GtPose(1) * WorldTranslation(0, 0, 5);
  r.rejected.push_back(x);
  x.code = RejectCode::kTilt;
  x.T_camera_object = p.GtPose(1);
  r.rejected.push_back(x);
  BinClearingConfig cfg;
  const PickJudgement j = JudgeTopPick(r, p.model, p.Gt(), cfg);
  ASSERT_EQ(j.outcome, PickOutcome::kOccluded);
  const auto left = ClassifyLeftBehind(r, j, p.model, p.Gt(), cfg.adi_k);
  const std::map<std::string, int> expected{{"occluded", 1},
                                            {"tilt", 1},
                                            {"feasible, behind the failed pick", 1},
                                            {"buried (visible < 10 %)", 1},
                                            {"not detected", 1}};
  EXPECT_EQ(left, expected);
}

TEST(BinClearingOracle, SurfacePointsCoverTheFacesAtTheStep) {
  const TriangleMesh card = sim::BuiltinSimPart("card").mesh;
  const std::vector<Vec3d> pts = SampleSurfacePoints(card, 2.0);
  // Every point lies on the card's surface ...
  for (const Vec3d& q : pts) {
    const bool on_face = std::abs(std::abs(q.z()) - 1.0) < 1e-6 || std::abs(std::abs(q.x()) - 42.5) < 1e-6 ||
                         std::abs(std::abs(q.y()) - 27.0) < 1e-6;
    ASSERT_TRUE(on_face) << q.transpose();
  }
  // ... and the top face is covered at the step: the largest gap to the nearest point is under it.
  double worst = 0;
  for (double x = -40; x <= 40; x += 3.7)
    for (double y = -25; y <= 25; y += 3.1) {
      double best = 1e9;
      for (const Vec3d& q : pts) best = std::min(best, (q - Vec3d(x, y, 1)).norm());
      worst = std::max(worst, best);
    }
  EXPECT_LT(worst, 2.0);
}

TEST(BinClearing, RejectsBadConfigs) {
  BinClearingConfig cfg;
  cfg.count = 0;
  EXPECT_THROW(RunBinClearing(cfg), UsageError);
  cfg = BinClearingConfig{};
  cfg.max_consecutive_failures = 0;
  EXPECT_THROW(RunBinClearing(cfg), UsageError);
  cfg = BinClearingConfig{};
  cfg.part = "no-such-part";
  cfg.bins = 1;
  EXPECT_THROW(RunBinClearing(cfg), UsageError);
  cfg = BinClearingConfig{};
  cfg.camera = "no-such-camera";
  EXPECT_THROW(RunBinClearing(cfg), UsageError);
}

// ---- The whole loop on tiny simulated bins ----------------------------------

// Three discs, seed 5: a pile the current detector and the suction preset can
// clear. Many three-part piles cannot be cleared today (the simulator drops a
// partial layer in the first row of cells, along the -y wall, where the
// preset's flange hits the wall; parts lying flat on the floor fall under the
// detection ROI's floor margin): that is what the benchmark reports, not what
// this test is about.
BinClearingConfig TinyConfig(int threads) {
  BinClearingConfig cfg;
  cfg.part = "disc";
  cfg.count = 3;
  cfg.bins = 1;
  cfg.seed = 5;
  cfg.resolution_scale = 0.5;  // half resolution keeps detection fast enough for a unit test
  cfg.threads = threads;
  return cfg;
}

void ExpectCountsAddUp(const BinClearingResult& r) {
  int cycles = 0;
  for (const ClearingBin& b : r.bins) {
    EXPECT_EQ(b.cycles, b.successes + b.failed_picks + b.empty_cycles) << "bin " << b.bin;
    EXPECT_EQ(b.attempts, b.successes + b.failed_picks);
    EXPECT_EQ(b.cleared, b.successes);
    EXPECT_EQ(b.left, b.parts - b.cleared - b.spilled);
    // Every failure but a bin's last is followed by a retry, or by a stir.
    EXPECT_EQ(b.retries, b.failed_picks + b.empty_cycles - b.stirs - (b.emptied ? 0 : 1));
    EXPECT_LE(b.stirs, b.empty_cycles);
    int left_explained = 0;
    for (const auto& [why, n] : b.left_behind) left_explained += n;
    EXPECT_EQ(left_explained, b.left);
    cycles += b.cycles;
  }
  EXPECT_EQ(int(r.cycles.size()), cycles);
  EXPECT_EQ(r.cycles_total, cycles);
  EXPECT_EQ(r.perception.samples, cycles);
  EXPECT_EQ(r.cleared + r.left + r.spilled, r.parts);
  int failures = 0;
  for (const auto& [why, n] : r.failures) failures += n;
  EXPECT_EQ(failures, r.failed_picks + r.empty_cycles);
  if (r.attempts > 0) {
    EXPECT_DOUBLE_EQ(r.success_rate, double(r.successes) / r.attempts);
  }
}

TEST(BinClearing, TinyBinRunsToEmpty) {
  const BinClearingResult r = RunBinClearing(TinyConfig(2));
  ASSERT_EQ(r.bins.size(), 1u);
  const ClearingBin& b = r.bins[0];
  ::testing::Message cycles;
  for (const ClearingCycle& c : r.cycles)
    cycles << "\ncycle " << c.cycle << ": " << c.parts_in_bin << " parts, " << ToString(c.outcome) << " (" << c.reason
           << "), layer " << c.layer;
  SCOPED_TRACE(cycles);
  EXPECT_EQ(b.parts, 3);
  EXPECT_TRUE(b.emptied) << b.stop_reason;
  EXPECT_EQ(b.stop_reason, "bin empty");
  EXPECT_EQ(b.cleared, 3);
  EXPECT_EQ(b.left, 0);
  EXPECT_TRUE(b.left_behind.empty());
  ExpectCountsAddUp(r);
  // Each success removed exactly one part: the bin shrinks by one after each.
  int parts = b.parts;
  for (const ClearingCycle& c : r.cycles) {
    EXPECT_EQ(c.parts_in_bin, parts);
    if (c.outcome == PickOutcome::kSuccess) {
      --parts;
      EXPECT_LE(c.adi_mm, 0.1 * r.diameter_mm);
      EXPECT_GE(c.visib_fract, 0.95);
      EXPECT_EQ(c.gt_points_in_sweep, 0);
      EXPECT_EQ(c.gt_points_above, 0);
    }
  }
  EXPECT_EQ(parts, 0);

  // Same seed, one thread: the same picks (only the timings differ).
  const BinClearingResult one = RunBinClearing(TinyConfig(1));
  ASSERT_EQ(one.cycles.size(), r.cycles.size());
  for (std::size_t i = 0; i < r.cycles.size(); ++i) {
    EXPECT_EQ(one.cycles[i].outcome, r.cycles[i].outcome) << "cycle " << i;
    EXPECT_EQ(one.cycles[i].gt_instance, r.cycles[i].gt_instance) << "cycle " << i;
    EXPECT_DOUBLE_EQ(one.cycles[i].adi_mm, r.cycles[i].adi_mm) << "cycle " << i;
  }
}

// --gripper auto: a ring has no flat patch for the suction cup, so the
// two-finger preset is chosen, and the little pile is cleared with it.
TEST(BinClearing, TheGripperIsChosenForThePart) {
  BinClearingConfig cfg = TinyConfig(2);
  cfg.part = "ring";
  cfg.choose_gripper = true;
  const BinClearingResult r = RunBinClearing(cfg);
  EXPECT_EQ(r.gripper, TwoFingerGripperPreset().name);
  ASSERT_EQ(r.bins.size(), 1u);
  EXPECT_GT(r.cleared, 0) << r.bins[0].stop_reason;
  ExpectCountsAddUp(r);
  cfg.part = "disc";
  EXPECT_EQ(RunBinClearing(cfg).gripper, SuctionGripperPreset().name);
}

TEST(BinClearing, StopsAfterNConsecutiveFailures) {
  BinClearingConfig cfg = TinyConfig(2);
  cfg.pick.min_score = 1.01;  // no detection scores above 1: nothing is ever pickable
  cfg.max_consecutive_failures = 2;
  const BinClearingResult r = RunBinClearing(cfg);
  ASSERT_EQ(r.bins.size(), 1u);
  const ClearingBin& b = r.bins[0];
  EXPECT_FALSE(b.emptied);
  EXPECT_EQ(b.cycles, 2);
  EXPECT_EQ(b.empty_cycles, 2);
  EXPECT_EQ(b.attempts, 0);
  EXPECT_EQ(b.retries, 1);
  EXPECT_EQ(b.left, b.parts);
  EXPECT_EQ(r.success_rate, 0.0);
  EXPECT_EQ(b.stop_reason.rfind("2 consecutive failures (last: no feasible pick", 0), 0u) << b.stop_reason;
  ExpectCountsAddUp(r);
  // Every detected part was rejected for its score; the rest were not detected.
  for (const auto& [why, n] : b.left_behind)
    EXPECT_TRUE(why == "low_score" || why == "not detected" || why == "buried (visible < 10 %)") << why;
}

// A cell that finds parts but can take none where they lie stirs the bin and
// looks again (seed 004's recovery): here the discs must be taken straight
// down (0.5 degrees of tilt at most), so that most lie out of reach.
TEST(BinClearing, APileNoPartOfWhichCanBeTakenIsStirred) {
  BinClearingConfig cfg = TinyConfig(2);
  cfg.pick.max_tilt_deg = 0.5;
  cfg.max_stirs_in_a_row = 2;
  const BinClearingResult r = RunBinClearing(cfg);
  ASSERT_EQ(r.bins.size(), 1u);
  const ClearingBin& b = r.bins[0];
  EXPECT_GT(b.stirs, 0) << b.stop_reason;
  EXPECT_EQ(r.stirs, b.stirs);
  ExpectCountsAddUp(r);
  int in_a_row = 0;
  for (const ClearingCycle& c : r.cycles) {
    if (c.stirred) {
      EXPECT_EQ(c.outcome, PickOutcome::kNoPick);
      EXPECT_LE(++in_a_row, cfg.max_stirs_in_a_row);
    }
    if (c.outcome == PickOutcome::kSuccess) in_a_row = 0;
  }
  // A cell that cannot stir gives up after the failures in a row instead.
  cfg.max_stirs_in_a_row = 0;
  const BinClearingResult still = RunBinClearing(cfg);
  EXPECT_EQ(still.stirs, 0);
  for (const ClearingCycle& c : still.cycles) EXPECT_FALSE(c.stirred);
  ExpectCountsAddUp(still);
}

// The CLI adapter: `binpick --json eval clear` on the tiny bin prints the
// counts of TinyBinRunsToEmpty, and --report writes a self-contained folder.
TEST(BinClearing, CliPrintsTheSummaryAndWritesTheReport) {
  namespace fs = std::filesystem;
  REQUIRE_CLI();
  const fs::path dir = fs::temp_directory_path() / ("binpick_eval_clear_cli_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string out = (dir / "out.json").string();
  const std::string cmd = std::string(BINPICK_CLI_PATH) +
                          " --json --threads 2 --seed 5 eval clear --part disc --count 3 --bins 1 --scale 0.5 --report " +
                          (dir / "report").string() + " > " + out + " 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(out);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // TinyBinRunsToEmpty: the same pile (seed 5) is cleared, 3 parts, none left.
  EXPECT_NE(text.find("\"cleared\": 3,"), std::string::npos) << text;
  EXPECT_NE(text.find("\"left\": 0,"), std::string::npos) << text;
  EXPECT_NE(text.find("\"part\": \"disc\""), std::string::npos) << text;
  for (const char* f : {"index.html", "report.md", "success_per_layer.png", "perception_time_cdf.png", "time_per_stage.png",
                        "parts_left.png"})
    EXPECT_TRUE(fs::exists(dir / "report" / f)) << f;
  // An unknown part is a usage error (exit code 2).
  const std::string bad = std::string(BINPICK_CLI_PATH) + " eval clear --part no-such-part --bins 1 2>/dev/null";
  EXPECT_EQ(WEXITSTATUS(std::system(bad.c_str())), 2);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace binpick::eval

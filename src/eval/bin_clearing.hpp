#pragma once
// Bin clearing in simulation: "pick until the bin is empty", the experiment of
// seeds 001 (§5, 89.7 % pick success) and 003 (§5, 93.8 %), run against the
// simulator's exact ground truth instead of a robot.
//
//   RunBinClearing(config):
//     TrainFromMesh (once) -> per bin: BinSimulation (drop and settle) -> repeat:
//       RenderSceneImage -> ApplySensorNoise -> LayeredSearch (detect + plan)
//       -> JudgePick (pose, occlusion, collisions against the GT geometry)
//       -> success: RemoveAndSettle | no part can be taken where it lies: StirAndSettle
//       | failure: retry on a fresh capture of the same pile
//     until the bin is empty or max_consecutive_failures failures in a row.
//
// A top pick succeeds when all of these hold (issue 7, step 2):
//   1. its pose is correct: ADI <= adi_k * diameter w.r.t. the nearest GT part
//      (ADI is symmetry-aware by construction; Hinterstoisser et al. 2012);
//   2. the part is truly unoccluded: its GT visible fraction in the clean
//      render is >= min_visib_fract, and no other GT part lies above the
//      contact within the gripper's footprint (FootprintOf: the suction cup's
//      disc, or the rectangle between the open jaws as deep as the fingers);
//   3. the grasp is collision-free against the GT geometry: no surface point
//      of another GT part inside the gripper swept from the pre-grasp to the
//      grasp pose, and the sweep clear of the bin's walls and floor.
// A failed pick leaves the pile as it was (the cell re-captures and retries,
// 003's protocol); a cycle without any feasible pick is a failure too.
//
// Deterministic: the same config gives the same picks and counts whatever the
// thread count (only the timings differ). Frames: world = the bin frame (floor
// centre, z up, mm); detection and planning work in the camera frame.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/progress.hpp"
#include "core/shard.hpp"
#include "core/types.hpp"
#include "detect/detect.hpp"
#include "eval/report.hpp"
#include "model/part_model.hpp"
#include "sim/material.hpp"
#include "pick/pick.hpp"
#include "sim/simulate.hpp"

namespace binpick::eval {

struct BinClearingConfig {
  // The part: a built-in name (sim/parts.hpp) unless sim_part is set (a user mesh, sim::MeshSimPart).
  std::string part = "bracket";
  std::optional<sim::SimPartType> sim_part;
  int count = 30;                         // parts dropped into each bin
  int bins = 20;                          // independent bins, each with its own seed
  // Only the bins this shard holds (id modulo count) are cleared, each exactly
  // as in the whole run (its seed comes from `seed` and its id).
  Shard shard;
  std::string camera = "kinect-640x480";  // sim::CameraPresets() name
  // Image size relative to the preset (0.5 = half resolution, as the unit tests use).
  double resolution_scale = 1.0;
  double camera_tilt_deg = 0;             // random orbit of the top-down camera, per bin (sim::TopDownCameraPose)
  bool sensor_noise = true;               // the preset's noise model; false = clean depth
  sim::Material material = sim::Material::kMatte;  // the parts' material as the sensor sees it (sim/material.hpp), with the noise
  std::uint64_t seed = 1;                 // every bin, capture and training draw derives from it
  int max_consecutive_failures = 3;       // N: stop a bin after this many failed cycles in a row
  // When the planner advises a stir (CellAction::kStir: parts found, none can
  // be taken where it lies), the bin is stirred (sim::BinSimulation::StirAndSettle)
  // and captured again, as a cell would, up to this many times without a
  // successful pick in between; a stir is not a failure. 0 = never stir.
  int max_stirs_in_a_row = 3;
  bool full_search = false;               // one whole-bin detection instead of LayeredSearch (seed 000 Alg. 1)
  // Pick planning; the bin (known to the cell) is filled in per bin, the
  // depth noise is measured on each capture (PickConfig::depth_noise_mm < 0)
  // as in a cell. Default gripper: suction.
  PickConfig pick;
  // The gripper chosen for the part (CLI --gripper auto): suction when the
  // trained part has a flat patch for the suction preset's cup that faces up
  // in most of its resting poses, else the two-finger preset
  // (DefaultGripperPresetFor); pick.gripper is ignored.
  bool choose_gripper = false;
  DetectConfig detect;
  // Training; grasps.cup_radius_mm / grasps.max_jaw_width_mm are taken from the gripper.
  TrainConfig train;
  sim::BinGeometry bin;                   // inner 400 x 300 x 200 mm
  sim::PhysicsConfig physics;
  // Success criteria.
  double adi_k = 0.1;                     // pose correct when ADI <= adi_k * diameter
  double min_visib_fract = 0.95;          // GT visible fraction of an unoccluded part
  double above_tolerance_mm = 1.0;        // GT points of other parts this far above the contact (along -approach) count as "above"
  double min_jaw_hold_mm = 2.0;           // parallel: the part's GT surface between the fingers spans at least this along the approach
  double gt_surface_step_mm = 2.0;        // spacing of the GT surface points used for the collision oracle
  int threads = 0;                        // 0 = all cores; results do not depend on it
};

// What happened to one cycle's top pick.
enum class PickOutcome {
  kSuccess,
  kNoPick,           // the planner found no feasible pick
  kFalseDetection,   // no GT part near the picked pose
  kWrongPose,        // nearest GT part beyond the ADI tolerance
  kOccluded,         // GT visible fraction below min_visib_fract
  kPartAbove,        // another GT part above the contact, within the gripper footprint
  kHitsPart,         // the swept gripper hits another GT part
  kHitsBin,          // the swept gripper hits the bin's walls or floor
  kNoHold,           // parallel: the closed jaws hold less than min_jaw_hold_mm of the part
};
std::string ToString(PickOutcome o);  // "success", "no_pick", "false_detection", "wrong_pose", ...
std::optional<PickOutcome> ParsePickOutcome(const std::string& name);  // ToString's inverse

struct ClearingCycle {
  int bin = 0;                 // the bin's id (ClearingBin::bin)
  int cycle = 0;               // 0-based within the bin
  int parts_in_bin = 0;        // before this cycle
  bool retry = false;          // this cycle re-captures the pile after a failure
  bool stirred = false;        // no pick; the bin was stirred after this cycle
  PickOutcome outcome = PickOutcome::kNoPick;
  std::string reason;          // words: "wrong pose: ADI 9.1 mm > 6.0 mm", "no feasible pick: 3 occluded, 1 tilt"
  int gt_instance = -1;        // the GT part the top pick matched (index into the bin's instances at that time)
  double adi_mm = -1;          // to that part; -1 when none is near
  double visib_fract = -1;     // GT visible fraction of that part
  int gt_points_in_sweep = 0, gt_points_above = 0;
  int layer = 0;               // layer of the top pick (1 = top layer; 0 = whole-bin search or no pick)
  double score = 0;            // detection score of the top pick
  std::size_t detections = 0, feasible_picks = 0;
  double perception_ms = 0;    // detect + plan (PickResult timings.total_ms), wall time
  double detect_ms = 0, plan_ms = 0;
};

struct ClearingBin {
  int bin = 0;
  std::uint64_t seed = 0;      // the simulation seed of this bin
  int requested = 0;           // parts dropped
  int parts = 0;               // parts that settled inside the bin (requested minus spilled)
  int cycles = 0;              // perception cycles = successes + failed_picks + empty_cycles
  int attempts = 0;            // cycles with a pick to try (successes + failed_picks)
  int successes = 0;
  int failed_picks = 0;
  int empty_cycles = 0;        // cycles without a feasible pick
  int retries = 0;             // cycles that re-captured after a failure
  int stirs = 0;               // times the bin was stirred (max_stirs_in_a_row)
  int spilled = 0;             // parts a stir tossed out of the bin (not cleared)
  int cleared = 0;             // == successes
  int left = 0;                // parts still in the bin at the end (parts - cleared - spilled)
  bool emptied = false;
  double success_rate = 0;     // successes / attempts (0 when no attempt)
  std::string stop_reason;     // "bin empty" or "3 consecutive failures (last: ...)"
  // Why each part left behind stayed, from the last cycle: the failed top
  // pick's outcome, a rejection code of pick/pick.hpp ("occluded", "tilt", ...),
  // "feasible, behind the failed pick", "not detected" or "buried (visible < 10 %)".
  std::map<std::string, int> left_behind;
};

struct TimeSummary {
  double median_ms = 0, mean_ms = 0, max_ms = 0;
  int samples = 0;
};
TimeSummary SummarizeTimes(std::vector<double> values_ms);

struct BinClearingResult {
  std::string part, camera, gripper, strategy;
  int image_width = 0, image_height = 0;
  double diameter_mm = 0;
  double train_ms = 0;
  std::vector<ClearingBin> bins;
  std::vector<ClearingCycle> cycles;    // every cycle of every bin, in order
  // Totals over the bins.
  int parts = 0, cleared = 0, left = 0;
  int cycles_total = 0, attempts = 0, successes = 0, failed_picks = 0, empty_cycles = 0, retries = 0, stirs = 0, spilled = 0;
  int bins_emptied = 0;
  double success_rate = 0;              // successes / attempts
  double clear_rate = 0;                // cleared / parts
  double mean_cleared_per_bin = 0;
  std::map<std::string, int> failures;  // by ToString(PickOutcome), failed cycles only
  std::map<std::string, int> left_behind;
  TimeSummary perception, detect, plan;  // per cycle
  // Top picks per layer of the layered search (index = layer; 0 = whole-bin search).
  std::vector<int> attempts_per_layer, successes_per_layer;
};

// ---- Steps ------------------------------------------------------------------

// Ground truth of one rendered cycle, as JudgePick sees it.
struct ClearingGt {
  const sim::SimBin* bin = nullptr;           // the pile (world frame)
  const sim::SceneImage* image = nullptr;     // clean render: visib_fract per instance
  Pose3d T_camera_world = Pose3d::Identity();
  BinModel bin_model;                         // the bin in the camera frame
  // Per part type: surface points in the object frame (SampleSurfacePoints).
  const std::vector<std::vector<Vec3d>>* surface_points = nullptr;
};

// Vertices plus a barycentric grid of spacing <= step_mm on every face (object frame).
std::vector<Vec3d> SampleSurfacePoints(const TriangleMesh& mesh, double step_mm);

// The GT instance nearest to a pose by ADI over the model's samples (instances
// whose centre is farther than one diameter are skipped); -1 when none is near.
int MatchGtInstance(const PartModel& model, const std::vector<Pose3d>& T_camera_gt, const Pose3d& T_camera_object,
                    double* adi_mm);

// The oracle for criterion 3 and the "above" half of criterion 2: other GT
// parts inside the gripper swept from the pre-grasp pose (approach distance
// back along -z) to the grasp pose, GT points above the contact within the
// footprint, and contact with the bin.
struct GtGraspCheck {
  int points_in_sweep = 0;
  // Parallel grippers: GT surface points of the picked part itself inside the
  // swept gripper (a finger landing on the part; suction cups touch it by design).
  int target_points_in_sweep = 0;
  int points_above = 0;
  bool hits_bin_wall = false, hits_bin_floor = false;
  // Parallel grippers: how much of the picked part the jaws hold along the
  // approach (detail::JawHoldMm over its GT surface); -1 for suction.
  double jaw_hold_mm = -1;
};
GtGraspCheck CheckGraspAgainstGt(const ClearingGt& gt, int target, const Pose3d& T_camera_grasp,
                                 const GripperModel& gripper, double opening_mm, double above_tolerance_mm);

struct PickJudgement {
  PickOutcome outcome = PickOutcome::kNoPick;
  std::string reason;
  int gt_instance = -1;
  double adi_mm = -1, visib_fract = -1;
  GtGraspCheck grasp;
};
// Criteria 1-3 for the top pick of `result` (kNoPick when it has none).
PickJudgement JudgeTopPick(const PickResult& result, const PartModel& model, const ClearingGt& gt,
                           const BinClearingConfig& config);

// "no feasible pick: 3 occluded, 1 tilt" / "no feasible pick: nothing detected".
std::string DescribeNoPick(const PickResult& result);

// Why each GT part still in the bin stayed, after the last cycle.
std::map<std::string, int> ClassifyLeftBehind(const PickResult& last, const PickJudgement& last_judgement,
                                              const PartModel& model, const ClearingGt& gt, double adi_k);

// The totals of `result` (parts ... successes_per_layer) from its bins and
// cycles; what RunBinClearing ends with, and what joins the shards of a run.
void AddUpTotals(BinClearingResult& result);

// ---- Orchestrator -----------------------------------------------------------

// Throws UsageError for an unknown part or camera, count < 1, bins < 1,
// max_consecutive_failures < 1, or a resolution scale outside (0, 4]; InputError
// when the part does not fit the bin.
BinClearingResult RunBinClearing(const BinClearingConfig& config, const ProgressFn& progress = {});

// The report of a run (eval/report.hpp; pure, Write does the I/O): summary,
// per-bin and failure tables, parts left behind and why; plots of success per
// layer, perception time per cycle (cumulative), time per stage, and parts
// left in each bin against the cycle.
Report BinClearingReport(const BinClearingConfig& config, const BinClearingResult& result);

}  // namespace binpick::eval

// Bin clearing in simulation (bin_clearing.hpp): the pick-until-empty loop of
// seeds 001 and 003 against the simulator's ground truth.
#include "eval/bin_clearing.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>

#include "core/error.hpp"
#include "eval/pose_error.hpp"
#include "model/train.hpp"
#include "pick/sweep.hpp"
#include "sim/camera_presets.hpp"
#include "model/symmetry.hpp"
#include "sim/simulate.hpp"

namespace binpick::eval {
namespace {

using Clock = std::chrono::steady_clock;

// SplitMix64 finaliser: independent streams (bins, captures) from one seed.
std::uint64_t Mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  return Mix(Mix(Mix(seed) ^ stream) ^ index);
}
constexpr std::uint64_t kBinStream = 1, kCameraStream = 2, kNoiseStream = 3, kStirStream = 4;

void Validate(const BinClearingConfig& c) {
  if (c.count < 1) throw UsageError("bin clearing: count must be at least 1 part per bin");
  if (c.bins < 1) throw UsageError("bin clearing: bins must be at least 1");
  if (c.shard.count < 1 || c.shard.index < 0 || c.shard.index >= c.shard.count)
    throw UsageError("bin clearing: the shard index must be in [0, shard count)");
  if (c.max_consecutive_failures < 1) throw UsageError("bin clearing: max consecutive failures must be at least 1");
  if (c.max_stirs_in_a_row < 0) throw UsageError("bin clearing: max stirs in a row must be at least 0");
  if (!(c.resolution_scale > 0 && c.resolution_scale <= 4))
    throw UsageError("bin clearing: resolution scale must be in (0, 4]");
  if (!(c.camera_tilt_deg >= 0 && c.camera_tilt_deg < 60)) throw UsageError("bin clearing: camera tilt must be in [0, 60) degrees");
  if (!(c.adi_k > 0)) throw UsageError("bin clearing: the ADI tolerance k must be positive");
  if (!(c.min_visib_fract >= 0 && c.min_visib_fract <= 1))
    throw UsageError("bin clearing: the minimum visible fraction must be in [0, 1]");
  if (!(c.gt_surface_step_mm > 0)) throw UsageError("bin clearing: the GT surface step must be positive");
}

std::string Histogram(const std::map<std::string, int>& counts) {
  std::vector<std::pair<std::string, int>> v(counts.begin(), counts.end());
  std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  std::string s;
  for (const auto& [name, n] : v) s += (s.empty() ? "" : ", ") + std::to_string(n) + " " + name;
  return s;
}

std::string Fixed(double v, int digits = 1) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::vector<Pose3d> GtPoses(const ClearingGt& gt) {
  std::vector<Pose3d> poses;
  poses.reserve(gt.bin->instances.size());
  for (const sim::SimInstance& inst : gt.bin->instances) poses.push_back(gt.T_camera_world * inst.T_world_object);
  return poses;
}

}  // namespace

std::string ToString(PickOutcome o) {
  switch (o) {
    case PickOutcome::kSuccess: return "success";
    case PickOutcome::kNoPick: return "no_pick";
    case PickOutcome::kFalseDetection: return "false_detection";
    case PickOutcome::kWrongPose: return "wrong_pose";
    case PickOutcome::kOccluded: return "occluded";
    case PickOutcome::kPartAbove: return "part_above";
    case PickOutcome::kHitsPart: return "hits_part";
    case PickOutcome::kHitsBin: return "hits_bin";
    case PickOutcome::kNoHold: return "no_hold";
  }
  return "?";
}

std::optional<PickOutcome> ParsePickOutcome(const std::string& name) {
  for (PickOutcome o : {PickOutcome::kSuccess, PickOutcome::kNoPick, PickOutcome::kFalseDetection, PickOutcome::kWrongPose,
                        PickOutcome::kOccluded, PickOutcome::kPartAbove, PickOutcome::kHitsPart, PickOutcome::kHitsBin,
                        PickOutcome::kNoHold})
    if (ToString(o) == name) return o;
  return std::nullopt;
}

TimeSummary SummarizeTimes(std::vector<double> values_ms) {
  TimeSummary s;
  s.samples = int(values_ms.size());
  if (values_ms.empty()) return s;
  std::sort(values_ms.begin(), values_ms.end());
  const std::size_t n = values_ms.size();
  s.median_ms = n % 2 ? values_ms[n / 2] : 0.5 * (values_ms[n / 2 - 1] + values_ms[n / 2]);
  s.mean_ms = std::accumulate(values_ms.begin(), values_ms.end(), 0.0) / double(n);
  s.max_ms = values_ms.back();
  return s;
}

std::vector<Vec3d> SampleSurfacePoints(const TriangleMesh& mesh, double step_mm) {
  std::vector<Vec3d> out;
  out.reserve(mesh.vertices.size() + mesh.faces.size() * 3);
  for (const Vec3f& v : mesh.vertices) out.push_back(v.cast<double>());
  for (const Vec3i& f : mesh.faces) {
    const Vec3d a = mesh.vertices[std::size_t(f[0])].cast<double>();
    const Vec3d b = mesh.vertices[std::size_t(f[1])].cast<double>();
    const Vec3d c = mesh.vertices[std::size_t(f[2])].cast<double>();
    const double longest = std::max({(b - a).norm(), (c - a).norm(), (c - b).norm()});
    const int n = std::max(1, int(std::ceil(longest / step_mm)));
    if (n == 1) continue;  // the vertices already cover a face smaller than the step
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) {
        if ((i == 0 && j == 0) || i == n || j == n) continue;  // the three corners are vertices
        out.push_back(a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n));
      }
  }
  return out;
}

int MatchGtInstance(const PartModel& model, const std::vector<Pose3d>& T_camera_gt, const Pose3d& T_camera_object,
                    double* adi_mm) {
  int best = -1;
  double best_adi = -1;
  for (std::size_t i = 0; i < T_camera_gt.size(); ++i) {
    if ((T_camera_gt[i].translation() - T_camera_object.translation()).norm() > model.diameter) continue;
    const double a = Adi(T_camera_object, T_camera_gt[i], model.samples.positions);
    if (best < 0 || a < best_adi) best = int(i), best_adi = a;
  }
  if (adi_mm) *adi_mm = best_adi;
  return best;
}

GtGraspCheck CheckGraspAgainstGt(const ClearingGt& gt, int target, const Pose3d& T_camera_grasp,
                                 const GripperModel& gripper, double opening_mm, double above_tolerance_mm) {
  GtGraspCheck r;
  std::vector<detail::SweptPrimitive> prims;
  for (const GripperPrimitive& p : gripper.primitives)
    prims.push_back(detail::PrepareSwept(p, opening_mm, 0.0, gripper.approach_distance_mm));
  const GripperFootprint footprint = FootprintOf(gripper, opening_mm);
  const Pose3d T_grasp_camera = T_camera_grasp.inverse();
  for (std::size_t i = 0; i < gt.bin->instances.size(); ++i) {
    const sim::SimInstance& inst = gt.bin->instances[i];
    const Pose3d T_grasp_object = T_grasp_camera * gt.T_camera_world * inst.T_world_object;
    if (int(i) == target) {
      if (gripper.type == GripperType::kParallel) {
        for (const Vec3d& p : (*gt.surface_points)[std::size_t(inst.type)])
          r.target_points_in_sweep += std::any_of(prims.begin(), prims.end(),
                                                  [&](const detail::SweptPrimitive& sp) { return detail::SweptHits(sp, T_grasp_object * p); });
        r.jaw_hold_mm = detail::JawHoldMm(gripper, opening_mm, T_grasp_object, (*gt.surface_points)[std::size_t(inst.type)]);
      }
      continue;
    }
    for (const Vec3d& p : (*gt.surface_points)[std::size_t(inst.type)]) {
      const Vec3d q = T_grasp_object * p;
      for (const detail::SweptPrimitive& sp : prims)
        if (detail::SweptHits(sp, q)) {
          ++r.points_in_sweep;
          break;
        }
      // Grasp +z points into the part: "above" the contact is z < 0.
      if (q.z() < -above_tolerance_mm && footprint.Contains(q)) ++r.points_above;
    }
  }
  for (const detail::SweptPrimitive& sp : prims) {
    const detail::BinContact c = detail::SweptBinContact(sp, T_camera_grasp, gt.bin_model);
    r.hits_bin_wall = r.hits_bin_wall || c == detail::BinContact::kWall;
    r.hits_bin_floor = r.hits_bin_floor || c == detail::BinContact::kFloor;
  }
  return r;
}

std::string DescribeNoPick(const PickResult& result) {
  if (result.detections.empty()) return "no feasible pick: nothing detected";
  std::map<std::string, int> codes;
  for (const Rejection& x : result.rejected) ++codes[ToString(x.code)];
  if (codes.empty()) return "no feasible pick";
  return "no feasible pick: " + Histogram(codes);
}

PickJudgement JudgeTopPick(const PickResult& result, const PartModel& model, const ClearingGt& gt,
                           const BinClearingConfig& config) {
  PickJudgement j;
  if (result.picks.empty()) {
    j.outcome = PickOutcome::kNoPick;
    j.reason = DescribeNoPick(result);
    return j;
  }
  const Pick& top = result.picks[0];
  // 1. Pose.
  j.gt_instance = MatchGtInstance(model, GtPoses(gt), top.T_camera_object, &j.adi_mm);
  const double tolerance = config.adi_k * model.diameter;
  if (j.gt_instance < 0) {
    j.outcome = PickOutcome::kFalseDetection;
    j.reason = "false detection: no part within one diameter of the picked pose";
    return j;
  }
  j.visib_fract = gt.image->gt[std::size_t(j.gt_instance)].visib_fract;
  if (j.adi_mm > tolerance) {
    j.outcome = PickOutcome::kWrongPose;
    j.reason = "wrong pose: ADI " + Fixed(j.adi_mm) + " mm > " + Fixed(tolerance) + " mm";
    return j;
  }
  // 2. Truly unoccluded.
  if (j.visib_fract < config.min_visib_fract) {
    j.outcome = PickOutcome::kOccluded;
    j.reason = "occluded: GT visible fraction " + Fixed(100 * j.visib_fract) + " % < " +
               Fixed(100 * config.min_visib_fract) + " %";
    return j;
  }
  const GripperModel& gripper = config.pick.gripper;
  const double opening = top.grasp.kind == GripperType::kParallel ? JawOpening(gripper, top.grasp.width_mm) : 0.0;
  j.grasp = CheckGraspAgainstGt(gt, j.gt_instance, top.T_camera_grasp, gripper, opening, config.above_tolerance_mm);
  if (j.grasp.points_above > 0) {
    j.outcome = PickOutcome::kPartAbove;
    j.reason = "another part lies above the grasp (" + std::to_string(j.grasp.points_above) + " GT points)";
    return j;
  }
  // 3. Collision-free against the GT geometry.
  if (j.grasp.points_in_sweep > 0) {
    j.outcome = PickOutcome::kHitsPart;
    j.reason = "gripper hits another part (" + std::to_string(j.grasp.points_in_sweep) + " GT points in the sweep)";
    return j;
  }
  if (j.grasp.target_points_in_sweep > 0) {
    j.outcome = PickOutcome::kHitsPart;
    j.reason = "gripper hits the part it picks (" + std::to_string(j.grasp.target_points_in_sweep) + " GT points in the sweep)";
    return j;
  }
  if (j.grasp.hits_bin_wall || j.grasp.hits_bin_floor) {
    j.outcome = PickOutcome::kHitsBin;
    j.reason = std::string("gripper hits the bin ") + (j.grasp.hits_bin_wall ? "wall" : "floor");
    return j;
  }
  if (j.grasp.jaw_hold_mm >= 0 && j.grasp.jaw_hold_mm < config.min_jaw_hold_mm) {
    j.outcome = PickOutcome::kNoHold;
    j.reason = "the jaws hold only " + Fixed(j.grasp.jaw_hold_mm) + " mm of the part < " + Fixed(config.min_jaw_hold_mm) + " mm";
    return j;
  }
  j.outcome = PickOutcome::kSuccess;
  j.reason = "picked";
  return j;
}

std::map<std::string, int> ClassifyLeftBehind(const PickResult& last, const PickJudgement& last_judgement,
                                              const PartModel& model, const ClearingGt& gt, double adi_k) {
  const std::vector<Pose3d> poses = GtPoses(gt);
  std::vector<std::string> why(poses.size());
  // Each part takes the label of the detection nearest to it (smallest ADI
  // within the tolerance): a flipped pose rejected for reaching into the floor
  // does not hide a correct one rejected for its grasp.
  std::vector<double> best_adi(poses.size(), std::numeric_limits<double>::infinity());
  const double tolerance = adi_k * model.diameter;
  auto claim = [&](const Pose3d& T_camera_object, const std::string& label) {
    double adi = 0;
    const int i = MatchGtInstance(model, poses, T_camera_object, &adi);
    if (i < 0 || adi > tolerance || !(adi < best_adi[std::size_t(i)])) return;
    best_adi[std::size_t(i)] = adi;
    why[std::size_t(i)] = label;
  };
  for (std::size_t k = 1; k < last.picks.size(); ++k) claim(last.picks[k].T_camera_object, "feasible, behind the failed pick");
  for (const Rejection& x : last.rejected) claim(x.T_camera_object, ToString(x.code));
  // The failed top pick names its own part, whatever its pose error.
  if (last_judgement.gt_instance >= 0 && last_judgement.outcome != PickOutcome::kSuccess)
    why[std::size_t(last_judgement.gt_instance)] = ToString(last_judgement.outcome);
  std::map<std::string, int> counts;
  for (std::size_t i = 0; i < why.size(); ++i) {
    if (why[i].empty()) why[i] = gt.image->gt[i].visib_fract < 0.1 ? "buried (visible < 10 %)" : "not detected";
    ++counts[why[i]];
  }
  return counts;
}

namespace {

struct Prepared {
  sim::SimPartType part;
  sim::CameraPreset preset;
  CameraIntrinsics K;
  PartModel model;
  std::vector<std::vector<Vec3d>> surface_points;
  double train_ms = 0;
};

Prepared Prepare(const BinClearingConfig& config, const ProgressFn& progress) {
  Prepared p;
  p.part = config.sim_part ? *config.sim_part : sim::BuiltinSimPart(config.part);
  p.preset = sim::FindCameraPreset(config.camera);
  p.K = p.preset.K;
  if (config.resolution_scale != 1.0)
    p.K = p.K.Scaled(std::max(8, int(std::lround(p.K.width * config.resolution_scale))),
                     std::max(8, int(std::lround(p.K.height * config.resolution_scale))));
  TrainConfig tc = config.train;
  tc.threads = config.threads;
  tc.seed = StreamSeed(config.seed, 0, 0);
  // The model's grasps must fit the gripper that executes them (either
  // preset's when the gripper is chosen for the part).
  if (config.choose_gripper) {
    tc.grasps.cup_radius_mm = SuctionGripperPreset().cup_radius_mm;
    tc.grasps.max_jaw_width_mm = TwoFingerGripperPreset().max_opening_mm;
  } else if (config.pick.gripper.type == GripperType::kSuction) {
    tc.grasps.cup_radius_mm = config.pick.gripper.cup_radius_mm;
  } else {
    tc.grasps.max_jaw_width_mm = config.pick.gripper.max_opening_mm;
  }
  const auto t0 = Clock::now();
  ProgressFn train_progress;
  if (progress) train_progress = [&](double f, std::string_view) { progress(0.05 * f, "train"); };
  std::optional<Symmetries> declared;  // a built-in part's exact symmetries; a user mesh's are detected
  if (const auto known = sim::KnownSymmetries(p.part)) declared = DeclaredSymmetries(known->discrete, known->continuous);
  p.model = TrainFromMesh(p.part.mesh, tc, p.part.name, train_progress, declared);
  p.train_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  p.surface_points.push_back(SampleSurfacePoints(p.part.mesh, config.gt_surface_step_mm));
  return p;
}

// One bin, cleared until empty or N failures in a row; appends its cycles.
ClearingBin ClearOneBin(const BinClearingConfig& config, const Prepared& p, int b, std::vector<ClearingCycle>& cycles,
                        const ProgressFn& progress) {
  ClearingBin out;
  out.bin = b;
  out.seed = StreamSeed(config.seed, kBinStream, std::uint64_t(b));
  sim::SimConfig sc;
  sc.bin = config.bin;
  sc.physics = config.physics;
  sc.parts.push_back({p.part, config.count});
  sc.seed = out.seed;
  sim::BinSimulation simulation(sc);
  out.requested = simulation.bin().requested;
  out.parts = int(simulation.bin().instances.size());

  std::mt19937_64 camera_rng(StreamSeed(config.seed, kCameraStream, std::uint64_t(b)));
  const Pose3d T_camera_world =
      sim::TopDownCameraPose(p.preset.mounting_distance_mm, config.camera_tilt_deg * M_PI / 180.0, camera_rng).inverse();
  BinModel bin_model;  // world = bin frame: floor centre, z up
  bin_model.T_camera_bin = T_camera_world;
  bin_model.inner_size_mm = config.bin.inner_size_mm;
  bin_model.wall_thickness_mm = config.bin.wall_thickness_mm;
  bin_model.floor_thickness_mm = config.bin.wall_thickness_mm;

  PickConfig pc = config.pick;
  pc.bin = bin_model;
  pc.threads = config.threads;
  // The depth noise is measured on each capture (PickConfig::depth_noise_mm < 0), as a cell would.
  DetectConfig dc = config.detect;
  dc.threads = config.threads;
  sim::SceneImageConfig ic;
  ic.want_gray = false;
  ic.threads = config.threads;
  const std::vector<const PartModel*> models{&p.model};

  int consecutive_failures = 0, stirs_in_a_row = 0;
  for (int cycle = 0;; ++cycle) {
    const sim::SimBin& pile = simulation.bin();
    if (pile.instances.empty()) {
      out.emptied = true;
      out.stop_reason = "bin empty";
      break;
    }
    const sim::SceneImage image = sim::RenderSceneImage(pile, T_camera_world, p.K, ic);
    DetectScene scene;
    scene.K = p.K;
    if (config.sensor_noise) {
      std::mt19937_64 noise_rng(StreamSeed(config.seed, kNoiseStream, (std::uint64_t(b) << 32) | std::uint64_t(cycle)));
      scene.depth = sim::ApplySensorNoise(image.depth, image.normals, p.K, p.preset.noise, noise_rng);
      scene.depth = sim::ApplyMaterial(*scene.depth, image, p.K, sim::MaterialResponseFor(config.material), noise_rng);
    } else {
      scene.depth = image.depth;
    }
    const PickResult r = config.full_search ? FullSearch(scene, models, dc, pc) : LayeredSearch(scene, models, dc, pc);
    ClearingGt gt;
    gt.bin = &pile;
    gt.image = &image;
    gt.T_camera_world = T_camera_world;
    gt.bin_model = bin_model;
    gt.surface_points = &p.surface_points;
    const PickJudgement j = JudgeTopPick(r, p.model, gt, config);

    ClearingCycle c;
    c.bin = b;
    c.cycle = cycle;
    c.parts_in_bin = int(pile.instances.size());
    c.retry = consecutive_failures > 0;
    c.outcome = j.outcome;
    c.reason = j.reason;
    c.gt_instance = j.gt_instance;
    c.adi_mm = j.adi_mm;
    c.visib_fract = j.visib_fract;
    c.gt_points_in_sweep = j.grasp.points_in_sweep;
    c.gt_points_above = j.grasp.points_above;
    if (!r.picks.empty()) c.layer = r.picks[0].layer, c.score = r.picks[0].score;
    c.detections = r.detections.size();
    c.feasible_picks = r.picks.size();
    c.perception_ms = r.timings.total_ms;
    c.detect_ms = r.timings.detect_ms;
    c.plan_ms = std::max(0.0, r.timings.total_ms - r.timings.detect_ms);
    cycles.push_back(c);

    ++out.cycles;
    out.retries += c.retry;
    if (j.outcome == PickOutcome::kNoPick) ++out.empty_cycles;
    else ++out.attempts;
    if (j.outcome == PickOutcome::kSuccess) {
      ++out.successes;
      consecutive_failures = 0;
      stirs_in_a_row = 0;
      simulation.RemoveAndSettle(j.gt_instance);
      if (progress) progress(double(out.successes) / double(std::max(1, out.parts)), "clear");
      continue;
    }
    if (j.outcome != PickOutcome::kNoPick) ++out.failed_picks;
    // No part can be taken where it lies: the cell stirs the bin, as the
    // planner advises (seed 004's recovery), and looks again.
    if (j.outcome == PickOutcome::kNoPick && r.advice.action == CellAction::kStir && stirs_in_a_row < config.max_stirs_in_a_row) {
      ++stirs_in_a_row;
      ++out.stirs;
      cycles.back().stirred = true;
      const int before = int(simulation.bin().instances.size());
      simulation.StirAndSettle(StreamSeed(config.seed, kStirStream, (std::uint64_t(b) << 32) | std::uint64_t(cycle)));
      out.spilled += before - int(simulation.bin().instances.size());
      consecutive_failures = 0;
      continue;
    }
    if (++consecutive_failures >= config.max_consecutive_failures) {
      out.stop_reason = std::to_string(consecutive_failures) + " consecutive failures (last: " + j.reason + ")";
      out.left_behind = ClassifyLeftBehind(r, j, p.model, gt, config.adi_k);
      break;
    }
  }
  out.cleared = out.successes;
  out.left = int(simulation.bin().instances.size());
  out.success_rate = out.attempts > 0 ? double(out.successes) / double(out.attempts) : 0.0;
  return out;
}

}  // namespace

BinClearingResult RunBinClearing(const BinClearingConfig& given, const ProgressFn& progress) {
  Validate(given);
  const Prepared p = Prepare(given, progress);
  BinClearingConfig config = given;
  if (config.choose_gripper)
    config.pick.gripper = GripperPreset(DefaultGripperPresetFor({&p.model}, config.pick.max_tilt_deg * M_PI / 180));
  BinClearingResult res;
  res.part = p.part.name;
  res.camera = p.preset.name;
  res.gripper = config.pick.gripper.name;
  res.strategy = DescribeStrategy(config.pick.strategy);
  res.image_width = p.K.width;
  res.image_height = p.K.height;
  res.diameter_mm = p.model.diameter;
  res.train_ms = p.train_ms;

  int held = 0;
  for (int b = 0; b < config.bins; ++b) held += config.shard.Holds(b);
  for (int b = 0; b < config.bins; ++b) {
    if (!config.shard.Holds(b)) continue;
    const double done = double(res.bins.size());
    ProgressFn bin_progress;
    if (progress)
      bin_progress = [&, done](double f, std::string_view stage) {
        progress(0.05 + 0.95 * (done + std::clamp(f, 0.0, 1.0)) / double(held), stage);
      };
    res.bins.push_back(ClearOneBin(config, p, b, res.cycles, bin_progress));
  }
  AddUpTotals(res);
  if (progress) progress(1.0, "done");
  return res;
}

void AddUpTotals(BinClearingResult& res) {
  res.parts = res.cleared = res.left = 0;
  res.cycles_total = res.attempts = res.successes = res.failed_picks = res.empty_cycles = res.retries = res.stirs = res.spilled = 0;
  res.bins_emptied = 0;
  res.failures.clear();
  res.left_behind.clear();
  res.attempts_per_layer.clear();
  res.successes_per_layer.clear();
  std::vector<double> perception, detect, plan;
  for (const ClearingCycle& c : res.cycles) {
    perception.push_back(c.perception_ms);
    detect.push_back(c.detect_ms);
    plan.push_back(c.plan_ms);
    if (c.outcome != PickOutcome::kSuccess) ++res.failures[ToString(c.outcome)];
    if (c.outcome == PickOutcome::kNoPick) continue;
    const std::size_t layer = std::size_t(std::max(0, c.layer));
    if (res.attempts_per_layer.size() <= layer) {
      res.attempts_per_layer.resize(layer + 1, 0);
      res.successes_per_layer.resize(layer + 1, 0);
    }
    ++res.attempts_per_layer[layer];
    res.successes_per_layer[layer] += c.outcome == PickOutcome::kSuccess;
  }
  for (const ClearingBin& b : res.bins) {
    res.parts += b.parts;
    res.cleared += b.cleared;
    res.left += b.left;
    res.cycles_total += b.cycles;
    res.attempts += b.attempts;
    res.successes += b.successes;
    res.failed_picks += b.failed_picks;
    res.empty_cycles += b.empty_cycles;
    res.retries += b.retries;
    res.stirs += b.stirs;
    res.spilled += b.spilled;
    res.bins_emptied += b.emptied;
    for (const auto& [why, n] : b.left_behind) res.left_behind[why] += n;
  }
  res.success_rate = res.attempts > 0 ? double(res.successes) / double(res.attempts) : 0.0;
  res.clear_rate = res.parts > 0 ? double(res.cleared) / double(res.parts) : 0.0;
  res.mean_cleared_per_bin = res.bins.empty() ? 0.0 : double(res.cleared) / double(res.bins.size());
  res.perception = SummarizeTimes(perception);
  res.detect = SummarizeTimes(detect);
  res.plan = SummarizeTimes(plan);
}

// ---- Report -------------------------------------------------------------------

namespace {

std::string Percent(double fraction) { return Fixed(100 * fraction) + " %"; }

std::string CountsText(const std::map<std::string, int>& m) {
  const std::string s = Histogram(m);
  return s.empty() ? "none" : s;
}

// Empirical CDF of `values` as a step series (x sorted, y = fraction <= x).
PlotSeries Cumulative(const std::string& label, std::vector<double> values) {
  PlotSeries s;
  s.label = label;
  std::sort(values.begin(), values.end());
  for (std::size_t i = 0; i < values.size(); ++i) {
    s.x.push_back(values[i]);
    s.y.push_back(double(i + 1) / double(values.size()));
  }
  return s;
}

}  // namespace

Report BinClearingReport(const BinClearingConfig& config, const BinClearingResult& r) {
  Report rep("binpick eval clear: " + r.part);
  rep.Paragraph(std::to_string(r.bins.size()) + " simulated bin(s) of " + std::to_string(config.count) + " x " + r.part +
                " (diameter " + Fixed(r.diameter_mm) + " mm), seen by the " + r.camera + " preset at " +
                std::to_string(r.image_width) + "x" + std::to_string(r.image_height) +
                (config.sensor_noise ? " with sensor noise" : " without noise") + ", picked with the " + r.gripper +
                " gripper, strategy " + r.strategy + ", " + (config.full_search ? "whole-bin search" : "layered search") +
                ". A pick succeeds when its pose is within ADI " + Fixed(config.adi_k, 2) +
                " x diameter of a GT part, that part is at least " + Percent(config.min_visib_fract) +
                " visible with nothing above the gripper's footprint, and the swept gripper is clear of the other parts "
                "and the bin. A bin stops when empty or after " + std::to_string(config.max_consecutive_failures) +
                " failed cycles in a row; when no part can be taken where it lies the bin is stirred, up to " +
                std::to_string(config.max_stirs_in_a_row) + " times in a row. Seed " + std::to_string(config.seed) + ".");

  rep.Heading("Summary");
  rep.Table({"quantity", "value"},
            {{"parts cleared (clear rate)", std::to_string(r.cleared) + " of " + std::to_string(r.parts) + " (" +
                                   Percent(r.clear_rate) + ", " + Fixed(r.mean_cleared_per_bin) + " per bin)"},
             {"bins emptied", std::to_string(r.bins_emptied) + " of " + std::to_string(r.bins.size())},
             {"pick success rate (of the picks tried)", Percent(r.success_rate) + " (" + std::to_string(r.successes) + " of " +
                                       std::to_string(r.attempts) + " picks)"},
             {"perception cycles", std::to_string(r.cycles_total)},
             {"cycles without a feasible pick", std::to_string(r.empty_cycles)},
             {"retries", std::to_string(r.retries)},
             {"stirs (no part could be taken where it lay)", std::to_string(r.stirs) + (r.spilled ? ", " + std::to_string(r.spilled) + " part(s) tossed out of the bin" : "")},
             {"perception per cycle (detect + plan)",
              "median " + Fixed(r.perception.median_ms, 0) + " ms, mean " + Fixed(r.perception.mean_ms, 0) + " ms"},
             {"training", Fixed(r.train_ms, 0) + " ms (once)"},
             {"failed cycles", CountsText(r.failures)},
             {"parts left behind", CountsText(r.left_behind)}});

  rep.Heading("Bins");
  std::vector<std::vector<std::string>> rows;
  for (const ClearingBin& b : r.bins)
    rows.push_back({std::to_string(b.bin), std::to_string(b.parts), std::to_string(b.cycles), std::to_string(b.attempts),
                    std::to_string(b.successes), std::to_string(b.failed_picks), std::to_string(b.empty_cycles),
                    std::to_string(b.retries), std::to_string(b.stirs), std::to_string(b.left), Percent(b.success_rate), b.stop_reason,
                    b.left_behind.empty() ? "" : CountsText(b.left_behind)});
  rep.Table({"bin", "parts", "cycles", "picks", "succeeded", "failed", "no pick", "retries", "stirs", "left", "success",
             "stopped", "left behind"},
            rows);

  rep.Heading("Failed cycles");
  rows.clear();
  for (const ClearingCycle& c : r.cycles)
    if (c.outcome != PickOutcome::kSuccess)
      rows.push_back({std::to_string(c.bin), std::to_string(c.cycle), std::to_string(c.parts_in_bin), ToString(c.outcome),
                      c.reason, c.layer > 0 ? std::to_string(c.layer) : "", c.score > 0 ? Fixed(c.score, 2) : ""});
  if (rows.empty())
    rep.Paragraph("None: every cycle picked a part.");
  else
    rep.Table({"bin", "cycle", "parts in bin", "outcome", "reason", "layer", "score"}, rows);

  rep.Heading("Plots");
  {
    PlotSpec s;
    s.kind = PlotSpec::Kind::kBars;
    s.title = "Pick success per layer";
    s.x_label = "layer of the top pick (0 = whole-bin search)";
    s.y_label = "picks";
    PlotSeries attempts{"attempted", {}, {}}, ok{"succeeded", {}, {}};
    for (std::size_t l = 0; l < r.attempts_per_layer.size(); ++l) {
      if (r.attempts_per_layer[l] == 0 && l == 0) continue;
      s.categories.push_back(std::to_string(l));
      attempts.y.push_back(r.attempts_per_layer[l]);
      ok.y.push_back(r.successes_per_layer[l]);
    }
    s.series = {attempts, ok};
    rep.Plot("success_per_layer.png", s, "Top picks tried and succeeded, by the layer of the layered search they came from.");
  }
  {
    std::vector<double> perception, detect, plan;
    for (const ClearingCycle& c : r.cycles) {
      perception.push_back(c.perception_ms);
      detect.push_back(c.detect_ms);
      plan.push_back(c.plan_ms);
    }
    PlotSpec s;
    s.kind = PlotSpec::Kind::kSteps;
    s.title = "Perception time per cycle";
    s.x_label = "ms";
    s.y_label = "fraction of cycles";
    s.y_min = 0;
    s.y_max = 1;
    s.series = {Cumulative("detect + plan", perception), Cumulative("detect", detect), Cumulative("plan", plan)};
    rep.Plot("perception_time_cdf.png", s, "Cumulative distribution of the perception time per cycle.");

    PlotSpec t;
    t.kind = PlotSpec::Kind::kBars;
    t.title = "Time per stage";
    t.y_label = "ms per cycle";
    t.categories = {"detect", "plan", "detect + plan"};
    t.series = {{"median", {}, {r.detect.median_ms, r.plan.median_ms, r.perception.median_ms}},
                {"mean", {}, {r.detect.mean_ms, r.plan.mean_ms, r.perception.mean_ms}}};
    rep.Plot("time_per_stage.png", t, "Median and mean time per cycle of detection and of pick planning.");
  }
  {
    PlotSpec s;
    s.kind = PlotSpec::Kind::kSteps;
    s.title = "Parts left in the bin";
    s.x_label = "cycle";
    s.y_label = "parts";
    constexpr std::size_t kMaxBins = 8;  // more lines than this are unreadable
    for (const ClearingBin& b : r.bins) {
      if (s.series.size() >= kMaxBins) break;
      PlotSeries line{"bin " + std::to_string(b.bin), {}, {}};
      for (const ClearingCycle& c : r.cycles)
        if (c.bin == b.bin) line.x.push_back(c.cycle), line.y.push_back(c.parts_in_bin);
      line.x.push_back(b.cycles);
      line.y.push_back(b.left);
      s.series.push_back(line);
    }
    rep.Plot("parts_left.png", s,
             "Parts in each bin before every cycle (first " + std::to_string(std::min(kMaxBins, r.bins.size())) +
                 " bins); a level held over several cycles marks failed cycles.");
  }
  return rep;
}

}  // namespace binpick::eval

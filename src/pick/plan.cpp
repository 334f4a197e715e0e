// PlanPicks: the orchestrator. Reads like the checklist a robot cell runs
// before it moves: is the pose trustworthy, is the part free, can the gripper
// reach it without touching anything, and which part first.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/error.hpp"
#include "core/parallel.hpp"
#include "pick/pick.hpp"

namespace binpick {

std::string ToString(RejectCode c) {
  switch (c) {
    case RejectCode::kLowScore: return "low_score";
    case RejectCode::kOccluded: return "occluded";
    case RejectCode::kNoGrasps: return "no_grasps";
    case RejectCode::kTilt: return "tilt";
    case RejectCode::kSuctionSupport: return "suction_support";
    case RejectCode::kSuctionFlatness: return "suction_flatness";
    case RejectCode::kJawWidth: return "jaw_width";
    case RejectCode::kJawBlocked: return "jaw_blocked";
    case RejectCode::kHitsBinWall: return "hits_bin_wall";
    case RejectCode::kHitsBinFloor: return "hits_bin_floor";
    case RejectCode::kHitsInstance: return "hits_instance";
    case RejectCode::kHitsScene: return "hits_scene";
    case RejectCode::kOutsideImage: return "outside_image";
    case RejectCode::kOutsideBin: return "outside_bin";
    case RejectCode::kSeenThrough: return "seen_through";
  }
  return "?";
}

std::optional<BinModel> ResolveBin(const PickScene& scene, const PickConfig& config, bool* detected,
                                   std::vector<std::string>* warnings, std::vector<BinModel>* bins_in_view) {
  if (detected) *detected = false;
  if (bins_in_view) bins_in_view->clear();
  if (config.bin) return config.bin;
  if (!config.detect_bin) return std::nullopt;
  BinDetectConfig bc = config.bin_detect;
  if (config.roi_px) bc.pixels = config.roi_px;
  BinDetectResult r = DetectBin(scene.depth, scene.K, bc);
  if (!r.bin) {
    if (warnings) warnings->push_back("no bin given and none detected (" + r.message + "): the whole image is searched, and no bin walls are checked");
    return std::nullopt;
  }
  if (detected) *detected = true;
  if (bins_in_view) *bins_in_view = std::move(r.bins_in_view);
  return r.bin;
}

DetectRoi BinRoi(const BinModel& bin, double above_rim_mm, double above_floor_mm) {
  DetectRoi roi;
  const double h = bin.inner_size_mm.z() + above_rim_mm - above_floor_mm;
  roi.T_camera_box = bin.T_camera_bin * Pose3d(Eigen::Translation3d(0, 0, above_floor_mm + 0.5 * h));
  roi.box_size = Vec3d(bin.inner_size_mm.x(), bin.inner_size_mm.y(), h);
  roi.support_below_box_mm = above_floor_mm;
  return roi;
}

namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

std::string Degrees(double rad) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f°", rad * 180.0 / M_PI);
  return buf;
}

struct Outcome {
  std::optional<Pick> pick;
  Rejection rejection;
  double occlusion_ms = 0, grasps_ms = 0, collision_ms = 0;
};

// Everything the per-instance checks share.
struct Context {
  const PickScene& scene;
  const std::vector<const PartModel*>& models;
  const std::vector<Detection>& detections;
  const std::vector<InstanceRender>& renders;
  const Image<std::int32_t>& owner;
  const std::optional<BinModel>& bin;
  const PickConfig& config;
  Vec3d down, up, yaw_ref;
};

// The instance under evaluation: its index, detection layer, detection and model.
struct Instance {
  int i = 0, layer = 0;
  const Detection& det;
  const PartModel& model;
};

// The rejection's description of the instance (the outcome's fields before any check).
void DescribeInstance(const Instance& in, Rejection& rej) {
  const Detection& det = in.det;
  rej.instance = in.i, rej.model_index = det.model_index, rej.part = det.part.empty() ? in.model.name : det.part;
  rej.score = det.score, rej.layer = in.layer, rej.T_camera_object = det.T_camera_object;
}

// Checks 1 and 1b: is the pose trustworthy (its score), and physically
// possible (not inside the bin's floor or walls)? False, with `rej` filled in,
// when not.
bool PoseTrustworthy(const Context& cx, const Instance& in, Rejection& rej) {
  const Detection& det = in.det;
  const PickConfig& cfg = cx.config;
  char buf[160];
  if (det.score < cfg.min_score) {
    std::snprintf(buf, sizeof buf, "score %.2f < %.2f", det.score, cfg.min_score);
    rej.code = RejectCode::kLowScore, rej.reason = buf;
    return false;
  }
  if (cx.bin) {
    const BinPenetration pen = MeasureBinPenetration(in.model, det.T_camera_object, *cx.bin);
    const double tol = cfg.max_bin_penetration_mm + 2 * cfg.depth_noise_mm;
    if (pen.floor_mm > tol || pen.wall_mm > tol) {
      const bool floor = pen.floor_mm >= pen.wall_mm;
      std::snprintf(buf, sizeof buf, "pose reaches %.0f mm into the bin %s", floor ? pen.floor_mm : pen.wall_mm,
                    floor ? "floor" : "wall");
      rej.code = RejectCode::kOutsideBin, rej.reason = buf;
      return false;
    }
  }
  return true;
}

// Check 2 on the occlusion estimate: is the part in the image, not seen
// through (a pose in free space), and free (nothing between it and the
// camera)? The estimate goes into `rej`; false, with the reason, when not.
bool PartIsFree(const OcclusionEstimate& occ, const PickConfig& cfg, Rejection& rej) {
  rej.occluded_fraction = occ.occluded_fraction;
  rej.seen_through_fraction = occ.seen_through_fraction;
  rej.occlusion_regions = occ.regions;
  if (occ.silhouette_pixels == 0) {
    rej.code = RejectCode::kOutsideImage, rej.reason = "no observed depth on the instance's silhouette";
    return false;
  }
  if (occ.seen_through_fraction > cfg.max_seen_through) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "scene seen through %.0f %% of the part (pose in free space)",
                  100.0 * occ.seen_through_fraction);
    rej.code = RejectCode::kSeenThrough, rej.reason = buf;
    return false;
  }
  if (occ.occluded_fraction > cfg.max_occlusion) {
    rej.code = RejectCode::kOccluded, rej.reason = DescribeOcclusion(occ);
    return false;
  }
  return true;
}

// Step 3: the model's grasps in the scene within the tilt limit, best
// quality first (then least tilted), at most cfg.max_grasps_per_instance.
// Empty, with the rejection in `out`, when there are none.
std::vector<SceneGrasp> ReachableGrasps(const Context& cx, const Instance& in, Outcome& out) {
  const PickConfig& cfg = cx.config;
  Rejection& rej = out.rejection;
  const auto t0 = Clock::now();
  const double max_tilt = cfg.max_tilt_deg * M_PI / 180.0;
  std::vector<SceneGrasp> grasps =
      TransformGrasps(in.model, in.det.T_camera_object, cfg.gripper.type, cx.down, cx.yaw_ref,
                      cfg.reaim_parallel_grasps ? max_tilt : std::numeric_limits<double>::infinity());
  if (grasps.empty()) {
    rej.code = RejectCode::kNoGrasps;
    rej.reason = std::string("the model has no ") + (cfg.gripper.type == GripperType::kSuction ? "suction" : "parallel-jaw") +
                 " grasps";
    return {};
  }
  double min_tilt = M_PI;
  std::vector<SceneGrasp> reachable;
  for (const SceneGrasp& g : grasps) {
    min_tilt = std::min(min_tilt, g.tilt_rad);
    if (g.tilt_rad <= max_tilt) reachable.push_back(g);
  }
  if (reachable.empty()) {
    rej.code = RejectCode::kTilt;
    rej.reason = "approach tilt " + Degrees(min_tilt) + " > " + Degrees(max_tilt);
    rej.grasps_tried = int(grasps.size());
    out.grasps_ms = Ms(t0, Clock::now());
    return {};
  }
  std::stable_sort(reachable.begin(), reachable.end(), [](const SceneGrasp& a, const SceneGrasp& b) {
    if (a.quality != b.quality) return a.quality > b.quality;
    return a.tilt_rad < b.tilt_rad;
  });
  if (cfg.max_grasps_per_instance > 0 && int(reachable.size()) > cfg.max_grasps_per_instance)
    reachable.resize(std::size_t(cfg.max_grasps_per_instance));
  return reachable;
}

// A jaw grasp placed on the part: lifted off the bin's floor as far as the
// part allows, then centred on the part between the jaws. Suction grasps as
// they are.
SceneGrasp PlaceJaws(const Context& cx, const Instance& in, SceneGrasp g) {
  const PickConfig& cfg = cx.config;
  if (g.kind != GripperType::kParallel) return g;
  if (cx.bin) {
    const double opening = JawOpening(cfg.gripper, g.width_mm);
    g = LiftGraspOffFloor(g, opening, *cx.bin, cfg, JawLiftLimit(in.model, in.det.T_camera_object, g, cfg));
  }
  return CentreJawsOnPart(in.model, in.det.T_camera_object, g, JawOpening(cfg.gripper, g.width_mm), cfg);
}

// The gripper's contact: the suction cup's support (`support`, `flat`), or
// the jaws' clearance of the scene, the part and its neighbours, and of the
// part under each of its alternative poses (`opening`: the jaws' opening).
CheckOutcome CheckContact(const Context& cx, const Instance& in, const SceneGrasp& g, double& support, double& flat,
                          double& opening) {
  const PickConfig& cfg = cx.config;
  if (g.kind == GripperType::kSuction) return CheckSuctionSupport(cx.scene, g.T_camera_grasp, cfg, &support, &flat);
  CheckOutcome contact = CheckJawClearance(cx.scene, g, cx.owner, in.i, cx.bin, cfg);
  opening = JawOpening(cfg.gripper, g.width_mm);
  if (contact.ok) contact = CheckGripperClearsPart(in.model, in.det.T_camera_object, g.T_camera_grasp, opening, cfg);
  if (contact.ok) contact = CheckGripperClearsNeighbours(cx.models, cx.detections, in.i, g, opening, cfg);
  // The other readings of the same points (a rod end for end): the fingers
  // must clear the part under each of them too.
  for (std::size_t k = 0; k < in.det.alternatives.size() && contact.ok; ++k) {
    contact = CheckGripperClearsPart(in.model, in.det.alternatives[k], g.T_camera_grasp, opening, cfg);
    if (!contact.ok) contact.reason += " (under the alternative pose " + std::to_string(k + 1) + ")";
  }
  return contact;
}

// Whether a grasp that clears nominally also clears with the measurement's
// uncertainty (the suction cup's support is not a clearance: unchanged).
bool ClearsWithUncertainty(const Context& cx, const Instance& in, const SceneGrasp& g, double opening) {
  const PickConfig& cfg = cx.config;
  const ClearanceUncertainty u = MeasurementUncertainty(cfg, cx.scene.K, g.T_camera_grasp);
  return u.nominal() ||
         ((g.kind == GripperType::kSuction ||
           (CheckJawClearance(cx.scene, g, cx.owner, in.i, cx.bin, cfg, u).ok &&
            CheckGripperClearsNeighbours(cx.models, cx.detections, in.i, g, opening, cfg, u.lateral_mm).ok)) &&
          CheckCollisions(cx.scene, cx.owner, in.i, g.T_camera_grasp, opening, cx.bin, cfg, u).ok);
}

// The pick of grasp g on the instance (`clear`: it clears with the
// uncertainty), with the part's height and distance from the bin's centre
// (or the camera's axis without a bin).
Pick MakePick(const Context& cx, const Instance& in, const std::string& part, const OcclusionEstimate& occ,
              const PoseConflict& conflict, const SceneGrasp& g, double support, double flat, bool clear) {
  const Detection& det = in.det;
  const PickConfig& cfg = cx.config;
  Pick p;
  p.instance = in.i, p.model_index = det.model_index, p.part = part, p.score = det.score;
  p.occluded_fraction = occ.occluded_fraction, p.seen_through_fraction = occ.seen_through_fraction, p.layer = in.layer, p.grasp = g;
  p.occlusion_regions = occ.regions;
  p.T_camera_object = det.T_camera_object;
  p.T_camera_grasp = g.T_camera_grasp;
  p.T_camera_pregrasp = g.T_camera_grasp * Pose3d(Eigen::Translation3d(0, 0, -cfg.gripper.approach_distance_mm));
  p.T_base_grasp = cfg.T_base_camera * g.T_camera_grasp;
  p.support_fraction = support, p.flatness_mm = flat;
  p.tight_clearance = !clear;
  p.conflicting_instance = conflict.instance, p.pose_conflict = conflict.fraction;
  const Vec3d centre = det.T_camera_object * (in.model.bbox_min + 0.5 * in.model.bbox_size).cast<double>();
  if (cx.bin) {
    const Vec3d c_bin = cx.bin->T_camera_bin.inverse() * centre;
    p.height_mm = c_bin.z();
    p.centre_distance_mm = c_bin.head<2>().norm();
  } else {
    p.height_mm = -centre.z();
    p.centre_distance_mm = centre.head<2>().norm();
  }
  return p;
}

// Step 4: contact and sweep checks of the reachable grasps, nominal first:
// the first grasp that also passes them with the measurement's uncertainty
// is taken; failing that, the first that passes nominally, marked tight;
// failing that, the rejection of the furthest stage reached (bin walls,
// contact, collisions).
void TryGrasps(const Context& cx, const Instance& in, const OcclusionEstimate& occ, const PoseConflict& conflict,
               std::vector<SceneGrasp>& reachable, Outcome& out) {
  const PickConfig& cfg = cx.config;
  Rejection& rej = out.rejection;
  const double max_tilt = cfg.max_tilt_deg * M_PI / 180.0;
  // When a grasp's own approach met a bin wall: the same jaw contacts from
  // approaches leaning away from it, after all of them, within the grasp budget.
  const bool may_turn = cfg.gripper.type == GripperType::kParallel && cfg.reaim_parallel_grasps && !in.model.grasps.user_defined;
  bool turned_added = false;
  int best_stage = -1;
  CheckOutcome best_fail;
  std::optional<Pick> tight;
  bool wall_in_the_way = false;
  for (std::size_t k = 0;; ++k) {
    if (k == reachable.size()) {
      if (turned_added || !wall_in_the_way || !may_turn) break;
      turned_added = true;
      std::vector<SceneGrasp> turned = TurnJawGrasps(reachable, cx.down, cx.yaw_ref, max_tilt);
      if (cfg.max_grasps_per_instance > 0)
        turned.resize(std::min(turned.size(), std::size_t(std::max(0, cfg.max_grasps_per_instance - int(reachable.size())))));
      reachable.insert(reachable.end(), turned.begin(), turned.end());
      if (k == reachable.size()) break;
    }
    ++rej.grasps_tried;
    const SceneGrasp g = PlaceJaws(cx, in, reachable[k]);
    double support = -1, flat = -1, opening = 0;
    auto tc = Clock::now();
    // The bin first: analytic, and the cheapest test.
    if (cx.bin) {
      const CheckOutcome walls = CheckBinClearance(g.T_camera_grasp, g.kind == GripperType::kParallel ? JawOpening(cfg.gripper, g.width_mm) : 0.0, *cx.bin, cfg);
      if (!walls.ok) {
        out.collision_ms += Ms(tc, Clock::now());
        wall_in_the_way |= walls.code == RejectCode::kHitsBinWall;
        if (best_stage < 0) best_stage = 0, best_fail = walls;
        continue;
      }
    }
    const CheckOutcome contact = CheckContact(cx, in, g, support, flat, opening);
    out.grasps_ms += Ms(tc, Clock::now());
    if (!contact.ok) {
      if (best_stage < 1) best_stage = 1, best_fail = contact;
      continue;
    }
    tc = Clock::now();
    const CheckOutcome coll = CheckCollisions(cx.scene, cx.owner, in.i, g.T_camera_grasp, opening, cx.bin, cfg);
    out.collision_ms += Ms(tc, Clock::now());
    if (!coll.ok) {  // the walls were tested first: scene points
      if (best_stage < 2) best_stage = 2, best_fail = coll;
      continue;
    }
    tc = Clock::now();
    const bool clear = ClearsWithUncertainty(cx, in, g, opening);
    out.collision_ms += Ms(tc, Clock::now());
    if (!clear && tight) continue;
    const Pick p = MakePick(cx, in, rej.part, occ, conflict, g, support, flat, clear);
    if (!clear) {
      tight = p;
      continue;
    }
    out.pick = p;
    return;
  }
  if (tight) {
    out.pick = tight;
    return;
  }
  rej.code = best_fail.code;
  rej.reason = best_fail.reason;
}

// The checks a robot cell runs on one instance before it moves, in order;
// the first that fails rejects it.
Outcome EvaluateInstance(const Context& cx, int i, int layer) {
  Outcome out;
  const Detection& det = cx.detections[i];
  const Instance in{i, layer, det, *cx.models[det.model_index]};
  Rejection& rej = out.rejection;
  DescribeInstance(in, rej);
  // 1. Is the pose trustworthy (and 1b. physically possible)?
  if (!PoseTrustworthy(cx, in, rej)) return out;
  // 2. Is the part free (nothing between it and the camera)?
  const auto t0 = Clock::now();
  const OcclusionEstimate occ = EstimateOcclusion(cx.scene, cx.renders, i, cx.config);
  out.occlusion_ms = Ms(t0, Clock::now());
  if (!PartIsFree(occ, cx.config, rej)) return out;
  // 2b. Does another detection claim the same space (one of the two poses is wrong)?
  PoseConflict conflict = MeasurePoseConflict(cx.renders, i, cx.config);
  if (!(conflict.fraction > cx.config.max_pose_conflict)) conflict = PoseConflict{};
  // 3. Grasps in the scene, within the tilt limit, best quality first.
  std::vector<SceneGrasp> reachable = ReachableGrasps(cx, in, out);
  if (reachable.empty()) return out;
  // 4. Contact and sweep checks, nominal first, then with the uncertainty.
  TryGrasps(cx, in, occ, conflict, reachable, out);
  return out;
}

}  // namespace

BinPenetration MeasureBinPenetration(const PartModel& model, const Pose3d& T_camera_object, const BinModel& bin) {
  BinPenetration p;
  const Pose3d T_bin_object = bin.T_camera_bin.inverse() * T_camera_object;
  const auto& pts = model.mesh.vertices.empty() ? model.samples.positions : model.mesh.vertices;
  const double hx = 0.5 * bin.inner_size_mm.x(), hy = 0.5 * bin.inner_size_mm.y(), rim = bin.inner_size_mm.z();
  for (const Vec3f& v : pts) {
    const Vec3d b = T_bin_object * v.cast<double>();
    p.floor_mm = std::max(p.floor_mm, -b.z());
    if (b.z() <= rim) p.wall_mm = std::max({p.wall_mm, std::abs(b.x()) - hx, std::abs(b.y()) - hy});
  }
  return p;
}

PickResult PlanPicks(const DetectScene& detect_scene, const std::vector<const PartModel*>& models,
                     const DetectResult& detections, const PickConfig& given_config, const std::vector<int>& layers) {
  const auto t_start = Clock::now();
  PickConfig config = given_config;
  config.gripper.Validate("PickConfig.gripper");
  if (config.bin) config.bin->Validate("PickConfig.bin");
  for (std::size_t i = 0; i < detections.instances.size(); ++i) {
    const int m = detections.instances[i].model_index;
    if (m < 0 || std::size_t(m) >= models.size() || !models[m])
      throw InputError("detections", "instance " + std::to_string(i) + " refers to model " + std::to_string(m) + " but " +
                                         std::to_string(models.size()) + " models were given");
  }
  PickResult result;
  result.strategy = DescribeStrategy(config.strategy);
  result.detections = detections.instances;
  result.detection_layer = layers.size() == detections.instances.size() ? layers
                                                                         : std::vector<int>(detections.instances.size(), 0);
  const PickScene scene = MakePickScene(detect_scene);
  auto t0 = Clock::now();
  result.bin = ResolveBin(scene, config, &result.bin_detected, &result.warnings);
  result.timings.bin_ms = Ms(t0, Clock::now());
  config.depth_noise_mm = result.depth_noise_mm =
      ResolveDepthNoise(scene, result.bin, given_config, &result.depth_noise_estimated);
  const std::size_t n = detections.instances.size();
  // The scene as instances: renders and pixel ownership.
  t0 = Clock::now();
  std::vector<InstanceRender> renders(n);
  ParallelFor(n, config.threads, [&](std::size_t i) {
    const Detection& d = detections.instances[i];
    renders[i] = RenderDetection(*models[d.model_index], d.T_camera_object, scene.K);
  }, 1);
  const Image<std::int32_t> owner = AssignPixels(scene, renders, config);
  result.timings.occlusion_ms = Ms(t0, Clock::now());
  Context cx{scene, models, detections.instances, renders, owner, result.bin, config, Vec3d::UnitZ(), -Vec3d::UnitZ(), Vec3d::UnitX()};
  if (result.bin) cx.up = result.bin->UpInCamera(), cx.down = -cx.up;
  cx.yaw_ref = config.T_base_camera.linear().transpose() * config.yaw_reference_base;
  std::vector<Outcome> outcomes(n);
  ParallelFor(n, config.threads, [&](std::size_t i) { outcomes[i] = EvaluateInstance(cx, int(i), result.detection_layer[i]); }, 1);
  for (Outcome& o : outcomes) {
    result.timings.occlusion_ms += o.occlusion_ms;
    result.timings.grasps_ms += o.grasps_ms;
    result.timings.collision_ms += o.collision_ms;
    if (o.pick)
      result.picks.push_back(*o.pick);
    else
      result.rejected.push_back(o.rejection);
  }
  t0 = Clock::now();
  RankPicks(result.picks, config.strategy);
  if (config.max_picks > 0 && result.picks.size() > config.max_picks) result.picks.resize(config.max_picks);
  result.timings.rank_ms = Ms(t0, Clock::now());
  result.advice = AdviseCell(result);
  result.timings.total_ms = Ms(t_start, Clock::now());
  return result;
}

}  // namespace binpick

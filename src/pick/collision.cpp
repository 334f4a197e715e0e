// The gripper swept along its approach against the scene and the bin.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <string>

#include "pick/clearance.hpp"
#include "pick/pick.hpp"
#include "pick/sweep.hpp"

namespace binpick {
namespace {

// A grasp lifted off the floor clears it by this much (SweptBinContact's floor is at 0).
constexpr double kFloorLiftClearanceMm = 0.5;
// CentreJawsOnPart looks for this clearance of the open fingers from the part,
// in steps of this (shift and clearance alike).
constexpr double kJawClearanceGoalMm = 3.0;
constexpr double kJawClearanceStepMm = 0.5;

}  // namespace

namespace detail {

PixelPolicy MakePixelPolicy(const PickScene& scene, const Image<std::int32_t>& owner, int target, bool test_target,
                            const std::optional<BinModel>& bin, const PickConfig& config,
                            const ClearanceUncertainty& uncertainty) {
  PixelPolicy p{scene, owner, target, test_target, std::nullopt, nullptr, config.bin_point_margin_mm, uncertainty};
  if (bin) p.T_bin_camera = bin->T_camera_bin.inverse(), p.bin = &*bin;
  return p;
}

PixelTest ClassifyPixel(const PixelPolicy& policy, std::size_t index) {
  const PointCloud& cloud = policy.scene.cloud;
  const auto is_bin = [&](const Vec3f& x) {
    return policy.bin && IsBinPoint(x.cast<double>(), *policy.T_bin_camera, *policy.bin, policy.bin_margin_mm);
  };
  const ClearanceUncertainty& u = policy.uncertainty;
  const Vec3f& p = cloud.positions[index];
  if (PointCloud::IsValid(p)) {
    if (is_bin(p)) return {};
    if (policy.owner.data[index] == policy.target)
      return policy.test_target ? PixelTest{PixelTest::kPoint, 0, 0} : PixelTest{};
    if (u.depth_mm <= 0 && u.lateral_mm <= 0) return {PixelTest::kPoint, 0, 0};
    return {PixelTest::kRay, std::max(1.0, double(p.z()) - u.depth_mm), double(p.z()) + u.depth_mm};
  }
  if (u.hole_window_px <= 0) return {};
  // A hole: the depth range of the other parts' points around it, if any.
  const int W = int(cloud.width), H = int(cloud.height), w = u.hole_window_px;
  const int x0 = int(index % cloud.width), y0 = int(index / cloud.width);
  double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
  for (int y = std::max(0, y0 - w); y <= std::min(H - 1, y0 + w); ++y)
    for (int x = std::max(0, x0 - w); x <= std::min(W - 1, x0 + w); ++x) {
      const std::size_t j = std::size_t(y) * cloud.width + std::size_t(x);
      const Vec3f& q = cloud.positions[j];
      if (!PointCloud::IsValid(q) || policy.owner.data[j] == policy.target || is_bin(q)) continue;
      zmin = std::min(zmin, double(q.z())), zmax = std::max(zmax, double(q.z()));
    }
  if (!(zmin <= zmax)) return {};
  return {PixelTest::kRay, std::max(1.0, zmin - u.depth_mm), zmax + u.depth_mm};
}

int MainOwner(const std::vector<std::size_t>& hits, const Image<std::int32_t>& owner, int* count) {
  std::map<int, int> by_owner;
  for (std::size_t idx : hits) ++by_owner[owner.data[idx]];
  int who = -1, most = 0;
  for (const auto& [o, n] : by_owner)
    if (n > most) who = o, most = n;
  if (count) *count = most;
  return who;
}

std::vector<SweptPrimitive> PrepareAll(const GripperModel& g, bool fingers_only, double opening_mm, double margin_mm) {
  std::vector<SweptPrimitive> prims;
  for (const GripperPrimitive& p : g.primitives)
    if (!fingers_only || p.role == PrimitiveRole::kFinger)
      prims.push_back(PrepareSwept(p, opening_mm, margin_mm, g.approach_distance_mm));
  return prims;
}

}  // namespace detail

ClearanceUncertainty MeasurementUncertainty(const PickConfig& config, const CameraIntrinsics& K, const Pose3d& T_camera_grasp) {
  ClearanceUncertainty u;
  u.depth_mm = std::max(0.0, config.clearance_depth_sigmas) * std::max(0.0, config.depth_noise_mm);
  const double z = std::max(1.0, T_camera_grasp.translation().z());
  u.lateral_mm = std::max(0.0, config.clearance_footprint_fraction) * z / std::min(K.fx, K.fy);
  u.hole_window_px = std::max(0, config.clearance_hole_window_px);
  return u;
}

namespace {

CheckOutcome BinClearance(const std::vector<detail::SweptPrimitive>& prims, const Pose3d& T_camera_grasp, const BinModel& bin) {
  for (const auto& sp : prims) {
    const detail::BinContact c = detail::SweptBinContact(sp, T_camera_grasp, bin);
    if (c == detail::BinContact::kWall)
      return {false, RejectCode::kHitsBinWall, "gripper hits bin wall (" + sp.primitive->name + ")", 0};
    if (c == detail::BinContact::kFloor)
      return {false, RejectCode::kHitsBinFloor, "gripper hits bin floor (" + sp.primitive->name + ")", 0};
  }
  return {true, RejectCode::kHitsBinWall, "", 0};
}

}  // namespace

CheckOutcome CheckBinClearance(const Pose3d& T_camera_grasp, double opening_mm, const BinModel& bin, const PickConfig& config) {
  return BinClearance(detail::PrepareAll(config.gripper, false, opening_mm, config.sweep_margin_mm), T_camera_grasp, bin);
}

CheckOutcome CheckCollisions(const PickScene& scene, const Image<std::int32_t>& owner, int target,
                             const Pose3d& T_camera_grasp, double opening_mm, const std::optional<BinModel>& bin,
                             const PickConfig& config, const ClearanceUncertainty& uncertainty) {
  const GripperModel& g = config.gripper;
  const std::vector<detail::SweptPrimitive> prims = detail::PrepareAll(g, false, opening_mm, config.sweep_margin_mm);
  // 1. Bin walls and floor, analytically.
  if (bin) {
    const CheckOutcome walls = BinClearance(prims, T_camera_grasp, *bin);
    if (!walls.ok) return walls;
  }
  // 2. Scene points, the target's own and the bin's excluded.
  const std::vector<detail::SweptPrimitive> wide =
      detail::PrepareAll(g, false, opening_mm, config.sweep_margin_mm + std::max(0.0, uncertainty.lateral_mm));
  const detail::PixelPolicy policy = detail::MakePixelPolicy(scene, owner, target, false, bin, config, uncertainty);
  const auto hits = detail::SweptSceneHits(scene.cloud, scene.K, T_camera_grasp, prims, wide,
                                           [&](std::size_t idx) { return detail::ClassifyPixel(policy, idx); });
  if (int(hits.size()) < config.min_collision_points) return {true, RejectCode::kHitsScene, "", double(hits.size())};
  int most = 0;
  const int who = detail::MainOwner(hits, owner, &most);
  char buf[160];
  if (who >= 0) {
    std::snprintf(buf, sizeof buf, "gripper hits instance %d (%d of %zu colliding points)", who, most, hits.size());
    return {false, RejectCode::kHitsInstance, buf, double(hits.size())};
  }
  std::snprintf(buf, sizeof buf, "gripper hits unexplained scene points (%zu points)", hits.size());
  return {false, RejectCode::kHitsScene, buf, double(hits.size())};
}

double JawLiftLimit(const PartModel& model, const Pose3d& T_camera_object, const SceneGrasp& grasp,
                    const PickConfig& config) {
  const double cap = std::max(0.0, config.max_grasp_lift_mm);
  const std::optional<detail::FingerExtent> fingers = detail::FingerExtentOf(config.gripper);
  if (!fingers || model.samples.empty()) return cap;
  // The part's highest point between the closed jaws (grasp -z is up the approach).
  const Pose3d T_grasp_object = grasp.T_camera_grasp.inverse() * T_camera_object;
  const double half_gap = 0.5 * std::max(grasp.width_mm, 0.0) + 1.0;
  double top = -std::numeric_limits<double>::infinity();
  for (const Vec3f& s : model.samples.positions) {
    const Vec3d q = T_grasp_object * s.cast<double>();
    if (std::abs(q.x()) <= half_gap && std::abs(q.y()) <= fingers->half_width) top = std::max(top, -q.z());
  }
  if (!std::isfinite(top)) return cap;
  return std::clamp(top + fingers->z_max - config.jaw_min_contact_mm, 0.0, cap);
}

SceneGrasp LiftGraspOffFloor(const SceneGrasp& grasp, double opening_mm, const BinModel& bin, const PickConfig& config,
                             double max_lift_mm) {
  const std::vector<detail::SweptPrimitive> prims =
      detail::PrepareAll(config.gripper, false, opening_mm, config.sweep_margin_mm);
  double lowest = std::numeric_limits<double>::infinity();
  for (const auto& sp : prims) lowest = std::min(lowest, detail::SweptLowestBinZ(sp, grasp.T_camera_grasp, bin));
  // Backing off along the approach raises the gripper by lift * (how much the approach points down).
  const Vec3d z = grasp.T_camera_grasp.linear().col(2);
  const double descent = -(bin.T_camera_bin.linear().transpose() * z).z();
  if (!(lowest < 0) || !(descent > 1e-6)) return grasp;
  const double lift = (kFloorLiftClearanceMm - lowest) / descent;
  if (lift > (max_lift_mm >= 0 ? max_lift_mm : config.max_grasp_lift_mm)) return grasp;
  SceneGrasp g = grasp;
  g.T_camera_grasp.translation() -= lift * z;
  g.lift_mm = lift;
  return g;
}

SceneGrasp CentreJawsOnPart(const PartModel& model, const Pose3d& T_camera_object, const SceneGrasp& grasp,
                            double opening_mm, const PickConfig& config) {
  const double max_shift = std::max(0.0, config.max_jaw_shift_mm);
  if (!(max_shift > 0) || model.samples.empty()) return grasp;
  const Pose3d T_grasp_object = grasp.T_camera_grasp.inverse() * T_camera_object;
  // Only the samples that can come near a finger: inside the bounding box of
  // some finger over its sweep (back along -z), grown by the clearance sought
  // and, along x, the shift.
  std::vector<std::pair<Vec3d, Vec3d>> boxes;
  const Vec3d grow(kJawClearanceGoalMm + max_shift, kJawClearanceGoalMm, kJawClearanceGoalMm);
  for (const GripperPrimitive& prim : config.gripper.primitives) {
    if (prim.role != PrimitiveRole::kFinger) continue;
    Vec3d lo = Vec3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (const Vec3d& c : PrimitiveCorners(prim, opening_mm)) lo = lo.cwiseMin(c), hi = hi.cwiseMax(c);
    lo.z() -= config.gripper.approach_distance_mm;
    boxes.emplace_back(lo - grow, hi + grow);
  }
  std::vector<Vec3d> pts;
  for (const Vec3f& p : model.samples.positions) {
    const Vec3d q = T_grasp_object * p.cast<double>();
    if (std::any_of(boxes.begin(), boxes.end(), [&](const auto& b) {
          return (q.array() >= b.first.array()).all() && (q.array() <= b.second.array()).all();
        }))
      pts.push_back(q);
  }
  // The clearance of the fingers from the part with the jaws shifted by `shift`
  // along x, to the nearest kJawClearanceStepMm, up to kJawClearanceGoalMm.
  std::vector<std::vector<detail::SweptPrimitive>> fingers;
  for (double m = kJawClearanceGoalMm; m > 0; m -= kJawClearanceStepMm)
    fingers.push_back(detail::PrepareAll(config.gripper, true, opening_mm, m));
  auto clearance = [&](double shift) {
    for (std::size_t k = 0; k < fingers.size(); ++k) {
      const bool hit = std::any_of(pts.begin(), pts.end(), [&](const Vec3d& q) {
        const Vec3d qs(q.x() - shift, q.y(), q.z());
        return std::any_of(fingers[k].begin(), fingers[k].end(), [&](const auto& sp) { return detail::SweptHits(sp, qs); });
      });
      if (!hit) return kJawClearanceGoalMm - double(k) * kJawClearanceStepMm;
    }
    return 0.0;
  };
  double best_shift = 0, best = clearance(0);
  const int steps = int(std::floor(max_shift / kJawClearanceStepMm + 1e-9));
  for (int i = 1; i <= steps && best < kJawClearanceGoalMm; ++i)
    for (int sign = -1; sign <= 1; sign += 2) {
      const double shift = sign * i * kJawClearanceStepMm;
      const double c = clearance(shift);
      if (c > best) best = c, best_shift = shift;
    }
  if (best_shift == 0) return grasp;
  SceneGrasp g = grasp;
  g.T_camera_grasp.translation() += best_shift * grasp.T_camera_grasp.linear().col(0);
  g.jaw_shift_mm = best_shift;
  return g;
}

CheckOutcome CheckGripperClearsPart(const PartModel& model, const Pose3d& T_camera_object, const Pose3d& T_camera_grasp,
                                    double opening_mm, const PickConfig& config) {
  const std::vector<detail::SweptPrimitive> prims =
      detail::PrepareAll(config.gripper, false, opening_mm, std::max(0.0, config.self_clearance_mm));
  const Pose3d T_grasp_object = T_camera_grasp.inverse() * T_camera_object;
  int hits = 0;
  const detail::SweptPrimitive* first = nullptr;
  for (const Vec3f& p : model.samples.positions) {
    const Vec3d q = T_grasp_object * p.cast<double>();
    for (const auto& sp : prims)
      if (detail::SweptHits(sp, q)) {
        if (!first) first = &sp;
        ++hits;
        break;
      }
  }
  if (hits == 0) return {true, RejectCode::kJawBlocked, "", 0};
  char buf[160];
  std::snprintf(buf, sizeof buf, "gripper would hit the part itself (%s, %d surface points)", first->primitive->name.c_str(),
                hits);
  return {false, RejectCode::kJawBlocked, buf, double(hits)};
}

CheckOutcome CheckGripperClearsNeighbours(const std::vector<const PartModel*>& models, const std::vector<Detection>& detections,
                                          int target, const SceneGrasp& grasp, double opening_mm, const PickConfig& config,
                                          double extra_margin_mm) {
  if (config.gripper.type != GripperType::kParallel) return {true, RejectCode::kJawBlocked, "", 0};
  const std::vector<GripperPrimitive> paths =
      ClosingPathPrimitives(config.gripper, opening_mm, grasp.width_mm, config.self_clearance_mm);
  std::vector<detail::SweptPrimitive> closing;
  double reach = 0;  // bounding radius of the closing boxes about the grasp origin
  for (const GripperPrimitive& p : paths) {
    closing.push_back(detail::PrepareSwept(p, opening_mm, 0, 0));
    reach = std::max(reach, p.T_grasp_primitive.translation().norm() + 0.5 * p.size_mm.norm());
  }
  const std::optional<GripperPrimitive> above = AboveContactsPrimitive(config.gripper, opening_mm, 1.0);
  std::optional<detail::SweptPrimitive> above_sp;
  if (above) {
    above_sp = detail::PrepareSwept(*above, opening_mm, 0, 0);
    reach = std::max(reach, above->T_grasp_primitive.translation().norm() + 0.5 * above->size_mm.norm());
  }
  // The open gripper's descent from the pre-grasp pose, inflated by the sweep margin.
  const double margin = config.sweep_margin_mm + std::max(0.0, extra_margin_mm);
  const std::vector<detail::SweptPrimitive> descent = detail::PrepareAll(config.gripper, false, opening_mm, margin);
  for (const GripperPrimitive& p : config.gripper.primitives)
    reach = std::max(reach, p.T_grasp_primitive.translation().norm() + 0.5 * p.size_mm.norm() + opening_mm +
                                config.gripper.approach_distance_mm + margin);
  const Pose3d T_grasp_camera = grasp.T_camera_grasp.inverse();
  // A neighbour's samples at one of its readings: in the descent, where the
  // fingers close, or on the part between the jaws.
  const auto judge = [&](std::size_t d, const PartModel& m, const Pose3d& T_camera_object,
                         const std::string& reading) -> std::optional<CheckOutcome> {
    const Pose3d T_grasp_object = T_grasp_camera * T_camera_object;
    const Vec3d centre = T_grasp_object * (m.bbox_min + 0.5 * m.bbox_size).cast<double>();
    if (centre.norm() > reach + 0.5 * double(m.bbox_size.norm())) return std::nullopt;
    int hit = 0, squeezed = 0, on_top = 0;
    const detail::SweptPrimitive* first = nullptr;
    for (const Vec3f& p : m.samples.positions) {
      const Vec3d q = T_grasp_object * p.cast<double>();
      const auto in = [&](const detail::SweptPrimitive& sp) { return detail::SweptHits(sp, q); };
      if (const auto it = std::find_if(descent.begin(), descent.end(), in); it != descent.end()) {
        if (!first) first = &*it;
        ++hit;
      } else if (std::any_of(closing.begin(), closing.end(), in)) {
        ++squeezed;
      } else if (above_sp && in(*above_sp)) {
        ++on_top;
      }
    }
    char buf[200];
    if (hit >= config.min_neighbour_samples) {
      std::snprintf(buf, sizeof buf, "gripper hits instance %zu (%s, %d of its model points%s)", d, first->primitive->name.c_str(),
                    hit, reading.c_str());
      return CheckOutcome{false, RejectCode::kHitsInstance, buf, double(hit)};
    }
    if (squeezed >= config.min_neighbour_samples) {
      std::snprintf(buf, sizeof buf, "instance %zu between the jaws (%d of its model points where the fingers close%s)", d,
                    squeezed, reading.c_str());
      return CheckOutcome{false, RejectCode::kJawBlocked, buf, double(squeezed)};
    }
    if (squeezed + on_top >= config.min_neighbour_samples) {
      std::snprintf(buf, sizeof buf, "instance %zu lies on the part between the jaws (%d of its model points%s)", d,
                    squeezed + on_top, reading.c_str());
      return CheckOutcome{false, RejectCode::kJawBlocked, buf, double(squeezed + on_top)};
    }
    return std::nullopt;
  };
  for (std::size_t d = 0; d < detections.size(); ++d) {
    const Detection& det = detections[d];
    if (int(d) == target || det.score < config.min_score) continue;
    const PartModel& m = *models[std::size_t(det.model_index)];
    // Its other readings of the same points (a rod end for end) may put its
    // hidden shape elsewhere: the gripper must clear every one of them.
    if (auto fail = judge(d, m, det.T_camera_object, "")) return *fail;
    for (std::size_t k = 0; k < det.alternatives.size(); ++k)
      if (auto fail = judge(d, m, det.alternatives[k], ", under its alternative pose " + std::to_string(k + 1))) return *fail;
  }
  return {true, RejectCode::kJawBlocked, "", 0};
}

}  // namespace binpick

// The model's grasps taken into the scene, with approach tilt and gripper yaw
// (001 §4.1), and the per-grasp checks of the contact: suction support
// (flatness and area under the cup) and parallel-jaw clearance.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>

#include "pick/clearance.hpp"
#include "pick/pick.hpp"
#include "pick/sweep.hpp"

namespace binpick {
namespace {

// A jaw grasp beyond the tilt limit is turned towards the vertical only when
// that changes its approach by more than this.
constexpr double kReaimMinAngleRad = 5.0 * M_PI / 180.0;
// The turns about the closing axis, either way, tried after a jaw grasp's own
// approach (SceneGrasp::approach_turn_rad, TurnJawGrasps), least first.
constexpr double kApproachTurnsDeg[] = {15, 30};

// A continuous symmetry's readings for grasping, this far apart about its axis.
constexpr int kContinuousReadingSteps = 36;

// T_object_reading for every reading of the part that looks the same: the
// identity first, then the discrete symmetries, and each of those turned about
// the first continuous symmetry axis in kContinuousReadingSteps steps (a
// second axis, a sphere's, would multiply them by as many again for grasps
// that the first already turns level).
std::vector<Pose3d> SymmetricReadings(const Symmetries& symmetries) {
  std::vector<Pose3d> readings{Pose3d::Identity()};
  readings.insert(readings.end(), symmetries.discrete.begin(), symmetries.discrete.end());
  if (!symmetries.continuous.empty()) {
    const ContinuousSymmetry& c = symmetries.continuous.front();
    const std::size_t n = readings.size();
    for (int k = 1; k < kContinuousReadingSteps; ++k) {
      Pose3d turn = Pose3d::Identity();
      turn.linear() = Eigen::AngleAxisd(2 * M_PI * k / kContinuousReadingSteps, c.axis.normalized()).toRotationMatrix();
      turn.translation() = c.offset - turn.linear() * c.offset;
      for (std::size_t i = 0; i < n; ++i) readings.push_back(turn * readings[i]);
    }
  }
  return readings;
}

// Any unit vector perpendicular to z.
Vec3d Perpendicular(const Vec3d& z) {
  const Vec3d a = std::abs(z.x()) < 0.9 ? Vec3d::UnitX() : Vec3d::UnitY();
  return (a - a.dot(z) * z).normalized();
}

// x projected onto the plane normal to z; nullopt-like zero when degenerate.
Vec3d ProjectPerp(const Vec3d& x, const Vec3d& z) {
  const Vec3d p = x - x.dot(z) * z;
  const double n = p.norm();
  return n > 1e-6 ? Vec3d(p / n) : Vec3d::Zero();
}

// Signed angle from a to b about z (a, b perpendicular to z).
double SignedAngle(const Vec3d& a, const Vec3d& b, const Vec3d& z) { return std::atan2(z.dot(a.cross(b)), a.dot(b)); }

// Builds the grasp frame from approach z and a preferred x, folds x by 180 deg
// (jaw and cup symmetry) so that |yaw| vs the reference is at most 90 deg.
SceneGrasp MakeGrasp(const Vec3d& origin, const Vec3d& z, Vec3d x, const Vec3d& down, const Vec3d& yaw_ref) {
  SceneGrasp g;
  if (x.isZero()) x = ProjectPerp(yaw_ref, z);
  if (x.isZero()) x = Perpendicular(z);
  const Vec3d ref = ProjectPerp(yaw_ref, z);
  double yaw = ref.isZero() ? 0.0 : SignedAngle(ref, x, z);
  if (yaw > M_PI / 2 || yaw < -M_PI / 2) {
    x = -x;
    yaw = yaw > 0 ? yaw - M_PI : yaw + M_PI;
  }
  g.T_camera_grasp.setIdentity();
  g.T_camera_grasp.linear().col(0) = x;
  g.T_camera_grasp.linear().col(1) = z.cross(x);
  g.T_camera_grasp.linear().col(2) = z;
  g.T_camera_grasp.translation() = origin;
  g.tilt_rad = std::acos(std::clamp(z.dot(down), -1.0, 1.0));
  g.yaw_rad = yaw;
  return g;
}

}  // namespace

std::vector<SceneGrasp> TransformGrasps(const PartModel& model, const Pose3d& T_camera_object, GripperType type,
                                        const Vec3d& down_camera, const Vec3d& yaw_reference_camera, double reaim_tilt_rad) {
  std::vector<SceneGrasp> out;
  const Mat3d R = T_camera_object.linear();
  const Vec3d down = down_camera.normalized();
  if (type == GripperType::kSuction) {
    // The suction tool's x follows the part's longest bounding-box axis (001 §4.1: the
    // target's yaw relative to the gripper), so an elongated part hangs along the tool axis.
    int longest = 0;
    for (int i = 1; i < 3; ++i)
      if (model.bbox_size[i] > model.bbox_size[longest]) longest = i;
    const Vec3d long_axis = R.col(longest);
    for (std::size_t i = 0; i < model.grasps.suction.size(); ++i) {
      const SuctionGrasp& s = model.grasps.suction[i];
      const Vec3d a = s.approach.cast<double>();
      if (!(a.norm() > 1e-6) || !s.position.allFinite()) continue;
      const Vec3d z = (R * a).normalized();
      SceneGrasp g = MakeGrasp(T_camera_object * s.position.cast<double>(), z, ProjectPerp(long_axis, z), down,
                               yaw_reference_camera);
      g.grasp_index = int(i);
      g.kind = GripperType::kSuction;
      g.quality = s.quality;
      out.push_back(g);
    }
  } else {
    // The part's symmetric readings: a grasp on one of them is a grasp on the
    // part. Each grasp is taken as the model gives it, and again in the
    // reading that brings its approach nearest the vertical when that is
    // kReaimMinAngleRad nearer (a pin lying flat is gripped across its shaft
    // from above anywhere along it, not only where the model's grasp list
    // happened to put its contacts level).
    const std::vector<Pose3d> readings = SymmetricReadings(model.symmetries);
    for (std::size_t i = 0; i < model.grasps.parallel.size(); ++i) {
      const ParallelGrasp& p = model.grasps.parallel[i];
      if (!(p.approach.norm() > 1e-6) || !(p.closing_axis.norm() > 1e-6) || !p.center.allFinite()) continue;
      // The grasp in one reading, turned towards the vertical when beyond
      // the tilt limit: the jaws hold the same contacts from any approach
      // about the closing axis (a rod lying flat is taken from above, not
      // along its axis). PlanPicks checks that the gripper then clears the
      // part's own surface (CheckGripperClearsPart). A user's grasp file fixes
      // its approaches.
      const auto in_reading = [&](const Pose3d& T_object_reading) -> std::optional<SceneGrasp> {
        const Pose3d T_camera_reading = T_camera_object * T_object_reading;
        const Mat3d Rr = T_camera_reading.linear();
        const Vec3d z = (Rr * p.approach.cast<double>()).normalized();
        const Vec3d x = ProjectPerp(Rr * p.closing_axis.cast<double>(), z);
        if (x.isZero()) return std::nullopt;  // closing axis along the approach: not a usable jaw grasp
        const Vec3d centre = T_camera_reading * p.center.cast<double>();
        SceneGrasp g = MakeGrasp(centre, z, x, down, yaw_reference_camera);
        if (g.tilt_rad > reaim_tilt_rad && !model.grasps.user_defined) {
          const Vec3d closing = (Rr * p.closing_axis.cast<double>()).normalized();
          const Vec3d z_vertical = ProjectPerp(down, closing);
          if (!z_vertical.isZero() && z_vertical.dot(z) < std::cos(kReaimMinAngleRad)) {
            g = MakeGrasp(centre, z_vertical, closing, down, yaw_reference_camera);
            g.reaimed = true;
          }
        }
        g.grasp_index = int(i);
        g.kind = GripperType::kParallel;
        g.width_mm = p.width_mm;
        g.quality = p.quality;
        return g;
      };
      // The tilt a reading's grasp gets, without building it.
      const auto tilt_in = [&](const Pose3d& T_object_reading) {
        const Mat3d Rr = T_camera_object.linear() * T_object_reading.linear();
        const Vec3d z = (Rr * p.approach.cast<double>()).normalized();
        const double tilt = std::acos(std::clamp(z.dot(down), -1.0, 1.0));
        if (!(tilt > reaim_tilt_rad) || model.grasps.user_defined) return tilt;
        const Vec3d closing = (Rr * p.closing_axis.cast<double>()).normalized();
        return std::min(tilt, std::asin(std::min(1.0, std::abs(closing.dot(down)))));
      };
      const std::optional<SceneGrasp> own = in_reading(readings.front());
      if (own) out.push_back(*own);
      std::size_t best = 0;
      double best_tilt = own ? own->tilt_rad : M_PI;
      for (std::size_t r = 1; r < readings.size(); ++r) {
        const double t = tilt_in(readings[r]);
        if (t < best_tilt) best_tilt = t, best = r;
      }
      if (best == 0 || (own && !(best_tilt < own->tilt_rad - kReaimMinAngleRad))) continue;
      if (const std::optional<SceneGrasp> g = in_reading(readings[best])) out.push_back(*g);
    }
  }
  return out;
}

std::vector<SceneGrasp> TurnJawGrasps(const std::vector<SceneGrasp>& grasps, const Vec3d& down_camera,
                                      const Vec3d& yaw_reference_camera, double max_tilt_rad) {
  std::vector<SceneGrasp> out;
  const Vec3d down = down_camera.normalized();
  for (const double turn_deg : kApproachTurnsDeg)
    for (const SceneGrasp& g : grasps)
      for (const double sign : {1.0, -1.0}) {
        if (g.kind != GripperType::kParallel || g.approach_turn_rad != 0) continue;
        const Vec3d closing = g.T_camera_grasp.linear().col(0);
        const Vec3d z_vertical = ProjectPerp(down, closing);
        if (z_vertical.isZero()) continue;
        const double turn = sign * turn_deg * M_PI / 180.0;
        const Vec3d z = Eigen::AngleAxisd(turn, closing) * z_vertical;
        if (z.dot(g.T_camera_grasp.linear().col(2)) > std::cos(kReaimMinAngleRad)) continue;  // the grasp's own approach
        SceneGrasp v = MakeGrasp(g.T_camera_grasp.translation(), z, closing, down, yaw_reference_camera);
        if (v.tilt_rad > max_tilt_rad) continue;
        v.grasp_index = g.grasp_index, v.kind = g.kind, v.width_mm = g.width_mm, v.quality = g.quality;
        v.reaimed = true;
        v.approach_turn_rad = turn;
        out.push_back(v);
      }
  return out;
}

CheckOutcome CheckSuctionSupport(const PickScene& scene, const Pose3d& T_camera_grasp, const PickConfig& config,
                                 double* support_fraction, double* flatness_mm) {
  CheckOutcome res;
  const double r = config.gripper.cup_radius_mm;
  const Vec3d c = T_camera_grasp.translation();
  if (!(c.z() > 1.0)) {
    res = {false, RejectCode::kOutsideImage, "grasp point behind the camera", 0};
    return res;
  }
  // Cells no finer than the data: at least 1.5 pixel footprints.
  const double footprint = c.z() / std::min(scene.K.fx, scene.K.fy);
  const double cell = std::max(config.support_cell_mm, 1.5 * footprint);
  const double window = std::max(r, 5.0) + 2 * config.depth_noise_mm;  // depth window around the contact plane
  const double max_flat = config.max_flatness_mm + 3.5 * config.depth_noise_mm;
  // Pixel rectangle covering the disc.
  detail::SweptPrimitive disc;
  GripperPrimitive cyl;
  cyl.shape = PrimitiveShape::kCylinder;
  cyl.radius_mm = r;
  cyl.height_mm = 2 * window;
  disc = detail::PrepareSwept(cyl, 0, 0, 0);
  const detail::PixelRect rect = detail::SweptPixelRect({disc}, T_camera_grasp, scene.K);
  const Pose3d T_grasp_camera = T_camera_grasp.inverse();
  std::vector<Vec3d> pts;
  for (int v = rect.v0; v <= rect.v1 && !rect.empty(); ++v)
    for (int u = rect.u0; u <= rect.u1; ++u) {
      const Vec3f& p = scene.cloud.positions[std::size_t(v) * scene.cloud.width + u];
      if (!PointCloud::IsValid(p)) continue;
      const Vec3d q = T_grasp_camera * p.cast<double>();
      if (q.x() * q.x() + q.y() * q.y() <= r * r && std::abs(q.z()) <= window) pts.push_back(q);
    }
  // Disc cells.
  const int n = int(std::ceil(r / cell));
  std::map<std::pair<int, int>, bool> cells;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j) {
      const double x = (i + 0.5) * cell - 0.5 * cell, y = (j + 0.5) * cell - 0.5 * cell;
      if (x * x + y * y <= r * r) cells[{i, j}] = false;
    }
  double frac = 0, flat = 0;
  if (pts.size() >= 3) {
    // Least-squares plane (PCA).
    Vec3d mean = Vec3d::Zero();
    for (const Vec3d& q : pts) mean += q;
    mean /= double(pts.size());
    Mat3d C = Mat3d::Zero();
    for (const Vec3d& q : pts) C += (q - mean) * (q - mean).transpose();
    Eigen::SelfAdjointEigenSolver<Mat3d> es(C);
    Vec3d nrm = es.eigenvectors().col(0);
    if (nrm.z() < 0) nrm = -nrm;
    std::vector<double> dev;
    dev.reserve(pts.size());
    for (const Vec3d& q : pts) dev.push_back(std::abs((q - mean).dot(nrm)));
    std::vector<double> sorted = dev;
    const std::size_t k = std::min(sorted.size() - 1, std::size_t(0.95 * double(sorted.size())));
    std::nth_element(sorted.begin(), sorted.begin() + k, sorted.end());
    flat = sorted[k];
    for (std::size_t i = 0; i < pts.size(); ++i) {
      if (dev[i] > max_flat) continue;
      const int ci = int(std::round(pts[i].x() / cell)), cj = int(std::round(pts[i].y() / cell));
      auto it = cells.find({ci, cj});
      if (it != cells.end()) it->second = true;
    }
    std::size_t covered = 0;
    for (const auto& kv : cells) covered += kv.second;
    frac = cells.empty() ? 0.0 : double(covered) / double(cells.size());
    const double normal_angle = std::acos(std::clamp(nrm.z(), -1.0, 1.0));
    if (support_fraction) *support_fraction = frac;
    if (flatness_mm) *flatness_mm = flat;
    char buf[128];
    if (flat > max_flat) {
      std::snprintf(buf, sizeof buf, "surface under the cup not flat: %.1f mm > %.1f mm", flat, max_flat);
      return {false, RejectCode::kSuctionFlatness, buf, flat};
    }
    if (frac < config.min_support_fraction) {
      std::snprintf(buf, sizeof buf, "suction cup support %.0f %% < %.0f %%", 100 * frac, 100 * config.min_support_fraction);
      return {false, RejectCode::kSuctionSupport, buf, frac};
    }
    if (normal_angle > config.max_support_normal_deg * M_PI / 180) {
      std::snprintf(buf, sizeof buf, "surface under the cup tilted %.0f° from the approach > %.0f°", normal_angle * 180 / M_PI,
                    config.max_support_normal_deg);
      return {false, RejectCode::kSuctionFlatness, buf, normal_angle};
    }
    return {true, RejectCode::kSuctionSupport, "", frac};
  }
  if (support_fraction) *support_fraction = 0;
  if (flatness_mm) *flatness_mm = 0;
  char buf[96];
  std::snprintf(buf, sizeof buf, "suction cup support 0 %% < %.0f %% (no data under the cup)", 100 * config.min_support_fraction);
  return {false, RejectCode::kSuctionSupport, buf, 0};
}

CheckOutcome CheckJawClearance(const PickScene& scene, const SceneGrasp& grasp, const Image<std::int32_t>& owner,
                               int target, const std::optional<BinModel>& bin, const PickConfig& config,
                               const ClearanceUncertainty& uncertainty) {
  const GripperModel& g = config.gripper;
  const double usable = g.max_opening_mm - 2 * config.jaw_margin_mm;
  char buf[160];
  if (!(grasp.width_mm <= usable)) {
    std::snprintf(buf, sizeof buf, "grasp width %.0f mm > usable jaw opening %.0f mm", grasp.width_mm, usable);
    return {false, RejectCode::kJawWidth, buf, grasp.width_mm};
  }
  const double opening = JawOpening(g, grasp.width_mm);
  const std::vector<detail::SweptPrimitive> fingers = detail::PrepareAll(g, true, opening, config.sweep_margin_mm);
  const std::vector<detail::SweptPrimitive> wide =
      detail::PrepareAll(g, true, opening, config.sweep_margin_mm + std::max(0.0, uncertainty.lateral_mm));
  // Every scene point counts, the target's own too: a finger must not land on the part.
  // Bin structure is left to the analytic wall test of CheckCollisions.
  const detail::PixelPolicy policy = detail::MakePixelPolicy(scene, owner, target, true, bin, config, uncertainty);
  const auto hits = detail::SweptSceneHits(scene.cloud, scene.K, grasp.T_camera_grasp, fingers, wide,
                                           [&](std::size_t idx) { return detail::ClassifyPixel(policy, idx); });
  if (int(hits.size()) < config.min_collision_points) {
    // Closing: another part between an open finger and the target would be
    // squeezed with it. Measured points only; the target's own are skipped.
    const std::vector<GripperPrimitive> paths = ClosingPathPrimitives(g, opening, grasp.width_mm, config.self_clearance_mm);
    std::vector<detail::SweptPrimitive> closing;
    for (const GripperPrimitive& p : paths) closing.push_back(detail::PrepareSwept(p, opening, 0, 0));
    const detail::PixelPolicy others = detail::MakePixelPolicy(scene, owner, target, false, bin, config, {});
    const auto squeezed = detail::SweptSceneHits(scene.cloud, scene.K, grasp.T_camera_grasp, closing, closing,
                                                 [&](std::size_t idx) { return detail::ClassifyPixel(others, idx); });
    if (int(squeezed.size()) < config.min_collision_points) return {true, RejectCode::kJawBlocked, "", double(hits.size())};
    const int who = detail::MainOwner(squeezed, owner);
    const std::string whose = who >= 0 ? "instance " + std::to_string(who) : "scene points";
    std::snprintf(buf, sizeof buf, "%s between the jaws (%zu points where the fingers close)", whose.c_str(), squeezed.size());
    return {false, RejectCode::kJawBlocked, buf, double(squeezed.size())};
  }
  const int who = detail::MainOwner(hits, owner);
  std::string whose = who == target ? "the part itself" : who >= 0 ? "instance " + std::to_string(who) : "scene points";
  std::snprintf(buf, sizeof buf, "jaw path blocked by %s (%zu points where the open fingers go down)", whose.c_str(),
                hits.size());
  return {false, RejectCode::kJawBlocked, buf, double(hits.size())};
}

double JawOpening(const GripperModel& gripper, double width_mm) {
  return std::min(gripper.max_opening_mm, width_mm + 2 * gripper.opening_clearance_mm);
}

}  // namespace binpick

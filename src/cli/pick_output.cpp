// Pick-planning output shared by `binpick pick` and `binpick demo`.
#include "cli/pick_output.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include "cli/overlay.hpp"
#include "io/image_io.hpp"

namespace binpick::cli {

void WritePickOverlay(const std::string& path, const DetectScene& scene, const PickResult& r, const PickConfig& cfg,
                      const std::vector<const PartModel*>& models, const std::optional<RgbImage>& background) {
  const DepthImage& d = *scene.depth;
  const CameraIntrinsics& K = *scene.K;
  Canvas cv = CanvasOver(d, background);
  auto project = [&](const Vec3d& p, double& u, double& v) {
    const auto uv = K.Project(p);
    if (!uv) return false;
    u = uv->x(), v = uv->y();
    return true;
  };
  const double radius = cfg.gripper.type == GripperType::kSuction ? cfg.gripper.cup_radius_mm : 0.5 * cfg.gripper.max_opening_mm;
  const Colour red{230, 40, 40};
  auto model_of = [&](int m) { return m >= 0 && std::size_t(m) < models.size() ? models[std::size_t(m)] : nullptr; };
  for (const Rejection& x : r.rejected)
    if (const PartModel* m = model_of(x.model_index)) cv.Contour(*m, x.T_camera_object, K, red);
  for (std::size_t k = r.picks.size(); k-- > 0;) {
    const Pick& p = r.picks[k];
    const Colour col = k == 0 ? Colour{40, 230, 40} : Colour{230, 210, 40};
    if (const PartModel* m = model_of(p.model_index)) cv.Contour(*m, p.T_camera_object, K, col);
    double u, v;
    if (project(p.T_camera_object.translation(), u, v)) cv.Number(int(u) + 8, int(v) - 12, int(k) + 1, col);
  }
  for (std::size_t k = r.picks.size(); k-- > 0;) {
    const Pick& p = r.picks[k];
    const Colour col = k == 0 ? Colour{40, 230, 40} : Colour{230, 210, 40};
    const Pose3d& T = p.T_camera_grasp;
    double u0, v0, u1, v1;
    for (int i = 0; i < 48; ++i) {
      const double a0 = 2 * M_PI * i / 48, a1 = 2 * M_PI * (i + 1) / 48;
      if (project(T * Vec3d(radius * std::cos(a0), radius * std::sin(a0), 0), u0, v0) &&
          project(T * Vec3d(radius * std::cos(a1), radius * std::sin(a1), 0), u1, v1))
        cv.Line(u0, v0, u1, v1, col);
    }
    if (project(T * Vec3d(-radius, 0, 0), u0, v0) && project(T * Vec3d(radius, 0, 0), u1, v1)) cv.Line(u0, v0, u1, v1, col);
    if (project(T * Vec3d::Zero(), u0, v0) && project(T * Vec3d(0, 0, -cfg.gripper.approach_distance_mm), u1, v1))
      cv.Line(u0, v0, u1, v1, col);
  }
  for (const Rejection& x : r.rejected) {
    double u, v;
    if (!project(x.T_camera_object.translation(), u, v)) continue;
    cv.Line(u - 4, v - 4, u + 4, v + 4, red);
    cv.Line(u - 4, v + 4, u + 4, v - 4, red);
    cv.Number(int(u) + 6, int(v) + 4, x.instance, red);
  }
  io::WriteRgbPng(path, cv.img);
}

void PrintPickTable(const PickResult& r) {
  std::printf("strategy %s; %zu pick(s), %zu rejected; %.0f ms (detect %.0f ms); next: %s (%s)\n", r.strategy.c_str(),
              r.picks.size(), r.rejected.size(), r.timings.total_ms, r.timings.detect_ms, ToString(r.advice.action).c_str(),
              r.advice.reason.c_str());
  std::printf("%4s %8s %-14s %6s %6s %5s %7s %6s  %s\n", "rank", "instance", "part", "score", "occl%", "layer", "tilt", "yaw",
              "T_camera_grasp t (mm)");
  for (std::size_t k = 0; k < r.picks.size(); ++k) {
    const Pick& p = r.picks[k];
    const Vec3d t = p.T_camera_grasp.translation();
    // "tight": clear of the measured scene but not of its uncertainty (ranked after every clear pick);
    // a pose conflict ranks after those.
    std::string note = p.tight_clearance ? "  tight clearance" : "";
    if (p.conflicting_instance >= 0)
      note += "  pose conflicts with instance " + std::to_string(p.conflicting_instance) + " (" +
              std::to_string(int(std::lround(100 * p.pose_conflict))) + " %)";
    std::printf("%4zu %8d %-14s %6.3f %6.1f %5d %6.1f° %5.0f°  (%.1f, %.1f, %.1f)%s\n", k + 1, p.instance, p.part.c_str(), p.score,
                100 * p.occluded_fraction, p.layer, p.grasp.tilt_rad * 180 / M_PI, p.grasp.yaw_rad * 180 / M_PI, t.x(), t.y(), t.z(),
                note.c_str());
  }
  for (const Rejection& x : r.rejected)
    std::printf("   - %8d %-14s %6.3f %6.1f %5d  rejected: %s\n", x.instance, x.part.c_str(), x.score, 100 * x.occluded_fraction,
                x.layer, x.reason.c_str());
}

}  // namespace binpick::cli

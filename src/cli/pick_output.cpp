// Pick-planning output shared by `binpick pick` and `binpick demo`.
#include "cli/pick_output.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include "io/image_io.hpp"

namespace binpick::cli {
namespace {
// ---- Overlay: the depth image in gray, the chosen grasp in green, other picks
// in yellow, rejected instances crossed in red.
struct Canvas {
  io::RgbImage img;
  void Put(int u, int v, const std::array<unsigned char, 3>& c) {
    if (u < 0 || v < 0 || u >= img.width || v >= img.height) return;
    std::copy(c.begin(), c.end(), img.data.begin() + (std::size_t(v) * img.width + u) * 3);
  }
  void Line(double u0, double v0, double u1, double v1, const std::array<unsigned char, 3>& c) {
    const int n = int(std::ceil(std::max(std::abs(u1 - u0), std::abs(v1 - v0)))) + 1;
    for (int i = 0; i <= n; ++i) {
      const double t = double(i) / n;
      Put(int(std::lround(u0 + t * (u1 - u0))), int(std::lround(v0 + t * (v1 - v0))), c);
    }
  }
  // A number in a 3 x 5 pixel font, scaled by 2, its top left at (u, v).
  void Number(int u, int v, int n, const std::array<unsigned char, 3>& c) {
    static const char* const kDigits[10] = {"111101101101111", "010110010010111", "111001111100111", "111001111001111",
                                            "101101111001001", "111100111001111", "111100111101111", "111001001001001",
                                            "111101111101111", "111101111001111"};
    const std::string s = std::to_string(std::max(0, n));
    for (std::size_t k = 0; k < s.size(); ++k)
      for (int y = 0; y < 5; ++y)
        for (int x = 0; x < 3; ++x)
          if (kDigits[s[k] - '0'][y * 3 + x] == '1')
            for (int dy = 0; dy < 2; ++dy)
              for (int dx = 0; dx < 2; ++dx) Put(u + int(k) * 8 + 2 * x + dx, v + 2 * y + dy, c);
  }
  // The model's contour at T: rendered pixels beside an empty one or across a depth step.
  void Contour(const PartModel& model, const Pose3d& T, const CameraIntrinsics& K, const std::array<unsigned char, 3>& c) {
    const InstanceRender r = RenderDetection(model, T, K);
    const float step = float(std::max(2.0, 2 * model.sampling_step));
    for (int y = 0; y < r.depth.height; ++y)
      for (int x = 0; x < r.depth.width; ++x) {
        const float d = r.depth.at(x, y);
        if (!(d > 0)) continue;
        bool edge = false;
        for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
          const int xx = x + dx, yy = y + dy;
          const float dn = xx >= 0 && yy >= 0 && xx < r.depth.width && yy < r.depth.height ? r.depth.at(xx, yy) : 0.0f;
          edge |= !(dn > 0) || dn - d > step;
        }
        if (edge) Put(x + r.u0, y + r.v0, c);
      }
  }
};

}  // namespace

void WritePickOverlay(const std::string& path, const DetectScene& scene, const PickResult& r, const PickConfig& cfg,
                      const std::vector<const PartModel*>& models) {
  const DepthImage& d = *scene.depth;
  const CameraIntrinsics& K = *scene.K;
  Canvas cv;
  cv.img.width = d.width, cv.img.height = d.height;
  cv.img.data.assign(std::size_t(d.width) * d.height * 3, 0);
  float lo = 1e30f, hi = 0;
  for (float z : d.data)
    if (z > 0) lo = std::min(lo, z), hi = std::max(hi, z);
  for (int v = 0; v < d.height; ++v)
    for (int u = 0; u < d.width; ++u) {
      const float z = d.at(u, v);
      const unsigned char g = z > 0 && hi > lo ? (unsigned char)(230 - 200 * (z - lo) / (hi - lo)) : 0;
      cv.Put(u, v, {g, g, g});
    }
  auto project = [&](const Vec3d& p, double& u, double& v) {
    const auto uv = K.Project(p);
    if (!uv) return false;
    u = uv->x(), v = uv->y();
    return true;
  };
  const double radius = cfg.gripper.type == GripperType::kSuction ? cfg.gripper.cup_radius_mm : 0.5 * cfg.gripper.max_opening_mm;
  const std::array<unsigned char, 3> red{230, 40, 40};
  auto model_of = [&](int m) { return m >= 0 && std::size_t(m) < models.size() ? models[std::size_t(m)] : nullptr; };
  for (const Rejection& x : r.rejected)
    if (const PartModel* m = model_of(x.model_index)) cv.Contour(*m, x.T_camera_object, K, red);
  for (std::size_t k = r.picks.size(); k-- > 0;) {
    const Pick& p = r.picks[k];
    const std::array<unsigned char, 3> col = k == 0 ? std::array<unsigned char, 3>{40, 230, 40} : std::array<unsigned char, 3>{230, 210, 40};
    if (const PartModel* m = model_of(p.model_index)) cv.Contour(*m, p.T_camera_object, K, col);
    double u, v;
    if (project(p.T_camera_object.translation(), u, v)) cv.Number(int(u) + 8, int(v) - 12, int(k) + 1, col);
  }
  for (std::size_t k = r.picks.size(); k-- > 0;) {
    const Pick& p = r.picks[k];
    const std::array<unsigned char, 3> col = k == 0 ? std::array<unsigned char, 3>{40, 230, 40} : std::array<unsigned char, 3>{230, 210, 40};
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

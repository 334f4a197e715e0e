// The height of a part resting on the support under the ROI box
// (DetectRoi::support_below_box_mm). The box starts a margin above the floor
// so that the floor's pixels neither vote nor get normals; a part whose top
// lies inside that margin (a ring 8 mm thick under a box starting 8.6 mm up)
// is then fitted by ICP to the few pixels that noise lifted into the box, and
// reads high by about a noise sigma. Here its top faces are fitted again, as
// one translation along the support's normal, to every measured pixel under
// them, box or not: the pixels' own heights, not the truncated ones.
//
// Only pixels the part covers take part: under a top-facing model sample,
// with all four neighbours about 3 mm away lying well above the support (not
// the floor beside the part, not a mixed pixel at its rim), and with a Tukey
// kernel narrower than the sample's height above the support (a floor pixel
// can never pull the part down into the floor). Nothing else of the pose
// moves: ICP fixed it from the pixels inside the box. The move is kept only
// for a part that then rests on the support.
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "core/parallel.hpp"
#include "detect/internal.hpp"

namespace binpick {

double RefineHeightOnSupport(const OrganizedScene& scene, const PartModel& model, const Floor3d& support,
                             double box_above_support_mm, Detection& d, const DetectConfig& config) {
  if (!config.support_height.enabled || !(box_above_support_mm > 0)) return 0;
  // A plate-like part (a card) is within the noise of the floor: SearchPlatesOnSupport reads it.
  if (model.IsPlateLike()) return 0;
  const Vec3f up = support.up.cast<float>();
  const float s0 = float(support.offset);
  const float margin = float(box_above_support_mm);
  const float fx = float(scene.K.fx), fy = float(scene.K.fy), cx = float(scene.K.cx), cy = float(scene.K.cy);
  const int W = scene.points.width, H = scene.points.height;
  const float c_kernel = float(config.refine.tukey_rel * model.sampling_step);
  const float cos_top = float(std::cos(config.support_height.max_tilt_deg * M_PI / 180.0));
  const float cos_incidence = float(std::cos(config.verify.max_incidence_deg * M_PI / 180.0));

  const Pose3f T = d.T_camera_object.cast<float>();
  const Mat3f R = T.linear();
  // The rim test looks about 3 mm away: past a pixel of pose error and the
  // sensor's mixed pixels at the outline, at 1 to 3 pixels.
  const float pixel_mm = std::max(1.0f, T.translation().z()) / std::min(fx, fy);
  const int rim_px = std::clamp(int(std::lround(3.0f / pixel_mm)), 1, 3);
  std::vector<std::uint32_t> all;
  const Vec3f to_camera = -(T * detect_internal::ModelCentre(model)).normalized();
  const auto& visible = detect_internal::VisibleSamples(model, R, to_camera, all);
  // The top-facing visible samples (camera frame, at the ICP pose), and how
  // much of the visible surface lies under the box.
  std::vector<Vec3f> top_p, top_n;
  std::size_t facing = 0, under_box = 0;
  for (std::uint32_t i : visible) {
    if (i >= model.samples.size()) continue;
    const Vec3f p = T * model.samples.positions[i];
    const Vec3f n = R * model.samples.normals[i];
    if (!(p.z() > 0) || n.dot(p) > -cos_incidence * p.norm()) continue;
    ++facing;
    // Measured, but outside the box: a pixel ICP could not use.
    const int u = int(std::lround(fx * p.x() / p.z() + cx));
    const int v = int(std::lround(fy * p.y() / p.z() + cy));
    if (u >= 0 && v >= 0 && u < W && v < H && std::isfinite(scene.points.at(u, v).z()) && !scene.in_box.at(u, v))
      ++under_box;
    if (n.dot(up) >= cos_top) top_p.push_back(p), top_n.push_back(n);
  }
  if (facing == 0 || double(under_box) < config.support_height.min_under_fraction * double(facing)) return 0;

  // Measured height above the support of pixel (u, v); NaN without depth.
  auto height = [&](int u, int v) {
    if (u < 0 || v < 0 || u >= W || v >= H) return std::numeric_limits<float>::quiet_NaN();
    const Vec3f& q = scene.points.at(u, v);
    return std::isfinite(q.z()) ? up.dot(q) - s0 : std::numeric_limits<float>::quiet_NaN();
  };
  float shift = 0;
  int used = 0;
  for (int it = 0; it < 10; ++it) {
    double num = 0, den = 0;
    used = 0;
    for (std::size_t k = 0; k < top_p.size(); ++k) {
      const Vec3f p = top_p[k] + shift * up;
      const Vec3f& n = top_n[k];
      const int u = int(std::lround(fx * p.x() / p.z() + cx));
      const int v = int(std::lround(fy * p.y() / p.z() + cy));
      const float hq = height(u, v);
      if (!std::isfinite(hq)) continue;
      const float hp = up.dot(p) - s0;
      if (!(hp > 0)) continue;
      // Inside the part's image: the neighbours are on it too, not on the floor.
      bool interior = true;
      for (const auto& [du, dv] : {std::pair{rim_px, 0}, {-rim_px, 0}, {0, rim_px}, {0, -rim_px}}) {
        const float hn = height(u + du, v + dv);
        interior = interior && std::isfinite(hn) && hn > 0.5f * hp;
      }
      if (!interior) continue;
      const float r = n.dot(scene.points.at(u, v) - p);
      const float c = std::min(c_kernel, 0.6f * hp);
      if (std::abs(r) >= c) continue;
      const float a = n.dot(up);
      const float x = r / c;
      const float w = (1 - x * x) * (1 - x * x);
      num += double(w) * a * r;
      den += double(w) * a * a;
      ++used;
    }
    if (used < config.support_height.min_pixels || !(den > 0)) return 0;
    const float step = float(num / den);
    shift += step;
    if (std::abs(shift) > margin + c_kernel) return 0;
    if (std::abs(step) < 0.01f) break;
  }
  if (used < config.support_height.min_pixels) return 0;

  Detection moved = d;
  moved.T_camera_object.translation() += double(shift) * support.up;
  // Resting on the support: the part's lowest point ends within half the
  // kernel of it, neither sunk into it nor lying on something else (a disc
  // on another disc, its flange 4 mm up, is fitted by ICP from the box).
  double deepest = -std::numeric_limits<double>::infinity();
  for (const Vec3f& p : model.samples.positions)
    deepest = std::max(deepest, support.offset - support.up.dot(moved.T_camera_object * p.cast<double>()));
  if (std::abs(deepest) > 0.5 * double(c_kernel)) return 0;
  // Both poses judged with the pixels under the box counted in full: the
  // fit above took only pixels well above the support and inside the part's
  // image, the part's own top, which the verification would otherwise
  // discount as floor (verify.outside_box_weight) once the part sits at its true
  // height.
  DetectConfig judge = config;
  judge.verify.outside_box_weight = 1;
  const VerifyResult before = VerifyOrganized(scene, model, d.T_camera_object, judge);
  const VerifyResult after = VerifyOrganized(scene, model, moved.T_camera_object, judge);
  if (after.score < config.min_score || after.score + config.support_height.score_tolerance < before.score) return 0;
  moved.score = after.score;
  moved.visible_fraction = after.visible_fraction;
  moved.occluded_fraction = after.occluded_fraction;
  moved.free_space_violation = after.free_space_violation;
  d = std::move(moved);
  return double(shift);
}

void RefineHeightsOnSupport(const OrganizedScene& scene, const std::vector<const PartModel*>& models,
                            const DetectRoi& roi, const DetectConfig& config, std::vector<Detection>& instances) {
  if (!(roi.support_below_box_mm > 0)) return;
  std::optional<Floor3d> support = RoiSupport(roi);
  if (!support) return;
  support->offset -= roi.support_below_box_mm;
  ParallelFor(instances.size(), config.threads, [&](std::size_t i) {
    Detection& d = instances[i];
    RefineHeightOnSupport(scene, *models[std::size_t(d.model_index)], *support, roi.support_below_box_mm, d, config);
  }, 1);
  std::stable_sort(instances.begin(), instances.end(), [](const Detection& a, const Detection& b) { return a.score > b.score; });
}

}  // namespace binpick

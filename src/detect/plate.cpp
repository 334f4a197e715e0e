// Plate-like parts lying flat on the support (SearchPlatesOnSupport, see
// detect.hpp): a card on the bin floor is within the sensor's noise of the
// floor pixel by pixel, but over its footprint the mean height above the
// support steps up by the plate's thickness, and back down just outside it.
//
// 1. Heights above the support, in the ROI's depth band; the support's level
//    as the sensor reads it is measured (the median of the cells near it) and
//    taken out, and the per-pixel noise measured.
// 2. Each flat reading of the part (face up; face down unless its footprint
//    is the same) gives a footprint on the support: a mask with the signed
//    distance to its outline, and sample points inside it and on a ring
//    around it, both half a pixel off the outline.
// 3. Coarse search: the heights are binned into cells of about an eighth of
//    the plate's width, and every yaw of every reading is slid over them (the
//    mean height inside less the mean on the ring); local maxima in (x, y,
//    yaw) are the seeds.
// 4. Each seed is refined in the image by a pattern search over (x, y, yaw)
//    on that contrast, projecting the footprint's points into the depth
//    image, and scored: the step down at the outline in eight sectors, times
//    the fraction of the footprint measured and on one plane.
// 5. Greedy suppression by footprint overlap, best first.
//
// The footprints are built in plate_footprint.cpp, the coarse search runs in
// plate_coarse.cpp, the evidence at a pose and the refinement are in
// plate_fit.cpp.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/parallel.hpp"
#include "detect/internal.hpp"
#include "detect/plate_internal.hpp"

namespace binpick {
namespace {

using detect_internal::CoarseGrid;
using detect_internal::Footprint;
using detect_internal::HeightMap;
using detect_internal::PlateFit;
using detect_internal::PlateScales;
using detect_internal::PlateSeed;
using detect_internal::SurfaceFit;

constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

// The scales of the search for `model` on `support`.
PlateScales ScalesOf(const OrganizedScene& scene, const PartModel& model, const PlateSupport& support,
                     const DetectConfig& config) {
  PlateScales ps;
  ps.thickness = double(model.bbox_size.minCoeff());
  ps.tall = ps.thickness + config.plates.tall_rel * model.sampling_step;
  // Pixel size on the support, at its origin's depth.
  ps.px_mm = std::max(0.25, support.T_camera_support.translation().norm() / scene.K.fx);
  ps.ring_from = std::max(config.plates.outline_margin_px * ps.px_mm, 0.5);
  ps.ring_to = ps.ring_from + std::max(2 * ps.px_mm, model.sampling_step);
  // A pixel apart, and at most about 4000 points over the footprint (a large
  // sheet at a fine resolution would otherwise cost millions per look).
  const double area = double(model.bbox_size.maxCoeff()) *
                      double(model.bbox_size.sum() - model.bbox_size.minCoeff() - model.bbox_size.maxCoeff());
  ps.spacing = std::max({ps.px_mm, 0.5, std::sqrt(std::max(0.0, area) / 4000.0)});
  return ps;
}

// The support xy bounds of the heights at the plate's level.
struct LevelExtent {
  double lo_x = 1e30, hi_x = -1e30, lo_y = 1e30, hi_y = -1e30;
};

// Step 1: the heights above the support, in the depth band and over the
// support's extents; `extent` receives the bounds of those up to `tall`.
HeightMap HeightsAboveSupport(const OrganizedScene& scene, const PartModel& model, const PlateSupport& support,
                              const Pose3d& T_support_camera, const DetectRoi& roi, const DetectConfig& config,
                              const PlateScales& ps, LevelExtent& extent) {
  HeightMap hm;
  hm.T_camera_support = support.T_camera_support;
  hm.K = scene.K;
  hm.h = Image<float>(scene.points.width, scene.points.height, kNaNf);
  for (int v = 0; v < scene.points.height; ++v)
    for (int u = 0; u < scene.points.width; ++u) {
      const Vec3f& p = scene.points.at(u, v);
      if (!std::isfinite(p.z())) continue;
      if (roi.min_depth_mm > 0 && p.z() < roi.min_depth_mm) continue;
      if (roi.max_depth_mm > 0 && p.z() > roi.max_depth_mm + ps.thickness) continue;
      const Vec3d q = T_support_camera * p.cast<double>();
      if (support.half_extent_mm.x() > 0 &&
          (std::abs(q.x()) > support.half_extent_mm.x() || std::abs(q.y()) > support.half_extent_mm.y()))
        continue;
      if (q.z() < -config.plates.below_support_rel * model.sampling_step) continue;  // a hole, not the support
      hm.h.at(u, v) = float(q.z());
      if (q.z() <= ps.tall) {
        extent.lo_x = std::min(extent.lo_x, q.x()), extent.hi_x = std::max(extent.hi_x, q.x());
        extent.lo_y = std::min(extent.lo_y, q.y()), extent.hi_y = std::max(extent.hi_y, q.y());
      }
    }
  return hm;
}

// Step 3's cells: about an eighth of the plate's width (`width`, mm), at most
// 250000 of them over the extent.
CoarseGrid BinHeights(const OrganizedScene& scene, const HeightMap& hm, const Pose3d& T_support_camera,
                      const LevelExtent& e, double width, const PlateScales& ps) {
  CoarseGrid g;
  g.lo_x = e.lo_x, g.lo_y = e.lo_y;
  double cell = std::max(ps.px_mm, width / 8.0);
  while (((e.hi_x - e.lo_x) / cell + 1) * ((e.hi_y - e.lo_y) / cell + 1) > 250000) cell *= 1.5;
  g.cell = cell;
  g.gw = int((e.hi_x - e.lo_x) / cell) + 1, g.gh = int((e.hi_y - e.lo_y) / cell) + 1;
  g.sum_h.assign(std::size_t(g.gw) * std::size_t(g.gh), 0.f);
  g.n_level.assign(g.sum_h.size(), 0), g.n_tall.assign(g.sum_h.size(), 0);
  for (int v = 0; v < hm.h.height; ++v)
    for (int u = 0; u < hm.h.width; ++u) {
      const float hv = hm.h.at(u, v);
      if (!std::isfinite(hv)) continue;
      const Vec3d q = T_support_camera * scene.points.at(u, v).cast<double>();
      const int gx = int((q.x() - e.lo_x) / cell), gy = int((q.y() - e.lo_y) / cell);
      if (gx < 0 || gy < 0 || gx >= g.gw || gy >= g.gh) continue;
      const std::size_t k = std::size_t(gy) * std::size_t(g.gw) + std::size_t(gx);
      if (hv > ps.tall) {
        ++g.n_tall[k];
      } else {
        g.sum_h[k] += std::max(hv, float(-ps.thickness));
        ++g.n_level[k];
      }
    }
  return g;
}

// Step 1's support as measured: a sensor reads a floor with an offset of its
// own (a millimetre or so for a Kinect at 1 m, against the bin model), which
// a plate's height would carry. The median of the cells near the support
// level, refined twice to those under half a thickness above it, is taken
// out of the heights and the cells' sums.
void TakeOutSupportLevel(HeightMap& hm, CoarseGrid& g, double thickness) {
  std::vector<float> means;
  double level = 0;
  for (int pass = 0; pass < 3; ++pass) {
    means.clear();
    for (std::size_t k = 0; k < g.sum_h.size(); ++k)
      if (g.n_level[k] >= 2 && (pass == 0 || g.sum_h[k] / float(g.n_level[k]) < float(level + 0.5 * thickness)))
        means.push_back(g.sum_h[k] / float(g.n_level[k]));
    if (means.size() < 8) break;
    std::nth_element(means.begin(), means.begin() + std::ptrdiff_t(means.size() / 2), means.end());
    level = means[means.size() / 2];
  }
  level = std::clamp(level, -thickness, thickness);
  for (float& hv : hm.h.data)
    if (std::isfinite(hv)) hv -= float(level);
  for (std::size_t k = 0; k < g.sum_h.size(); ++k) g.sum_h[k] -= float(level) * float(g.n_level[k]);
}

// Step 1's noise: the heights' per-pixel noise, the RMS difference between
// horizontal neighbours over sqrt 2 (a median would read a quantised
// sensor's steps), steps beyond the plate band left out; at least 0.3 mm.
double HeightNoise(const HeightMap& hm, double tall) {
  double sigma_px = 0.3;
  double sq = 0;
  std::size_t n = 0;
  for (int v = 0; v < hm.h.height; v += 2)
    for (int u = 0; u + 1 < hm.h.width; ++u) {
      const float a = hm.h.at(u, v), b = hm.h.at(u + 1, v);
      if (!std::isfinite(a) || !std::isfinite(b) || a > tall || b > tall) continue;
      sq += double(a - b) * double(a - b), ++n;
    }
  if (n >= 16) sigma_px = std::max(sigma_px, std::sqrt(sq / double(n) / 2));
  return sigma_px;
}

// What step 4 reads: the heights, the readings, the scales, and the coarse
// search's cell, yaw step and noise.
struct PlateLook {
  const HeightMap& hm;
  const std::vector<Footprint>& readings;
  const PlateScales& ps;
  double cell = 0, yaw_step = 0, sigma_px = 0;
};

// The refined seeds' evidence (per seed; default for those not refined).
struct RefinedSeeds {
  std::vector<PlateFit> fits;
  std::vector<SurfaceFit> surfaces;
};

// Whether seed s lies well inside (beyond the ring's end) the footprint of
// the plate q refined already.
bool InsidePlate(const PlateSeed& s, const PlateSeed& q, const std::vector<Footprint>& readings, double ring_to) {
  const double c = std::cos(q.yaw), sn = std::sin(q.yaw);
  const double x = s.x - q.x, y = s.y - q.y;
  return readings[std::size_t(q.reading)].At(c * x + sn * y, -sn * x + c * y) > ring_to;
}

// Step 4 over the seeds: in batches of a fixed size (the result does not
// depend on the threads), best coarse score first; a seed well inside a plate
// refined in an earlier batch is that plate again and is not refined (a full
// bin of cards has a few hundred seeds, and the refinement is the costly
// step), nor is one within a quarter of the diameter of a `known_xy`
// position (support xy). Seeds not refined get score -1.
RefinedSeeds RefineSeeds(const PlateLook& look, const std::vector<Eigen::Vector2d>& known_xy, double diameter,
                         const DetectConfig& config, std::vector<PlateSeed>& seeds) {
  RefinedSeeds r;
  r.fits.resize(seeds.size());
  r.surfaces.resize(seeds.size());
  constexpr std::size_t kBatch = 16;
  std::vector<std::size_t> found;  // refined seeds reaching min_score
  for (std::size_t b0 = 0; b0 < seeds.size(); b0 += kBatch) {
    const std::size_t b1 = std::min(seeds.size(), b0 + kBatch);
    std::vector<std::size_t> todo;
    for (std::size_t i = b0; i < b1; ++i) {
      const bool known = std::any_of(found.begin(), found.end(), [&](std::size_t a) {
        return InsidePlate(seeds[i], seeds[a], look.readings, look.ps.ring_to);
      });
      const bool found_before = std::any_of(known_xy.begin(), known_xy.end(), [&](const Eigen::Vector2d& k) {
        return std::hypot(seeds[i].x - k.x(), seeds[i].y - k.y()) < 0.25 * diameter;
      });
      if (known || found_before) seeds[i].score = -1;
      else todo.push_back(i);
    }
    ParallelFor(todo.size(), config.threads, [&](std::size_t k) {
      const std::size_t i = todo[k];
      detect_internal::RefineSeed(look.hm, look.readings[std::size_t(seeds[i].reading)], look.ps, look.cell,
                                  look.yaw_step, look.sigma_px, seeds[i], r.fits[i], r.surfaces[i]);
    }, 1);
    for (std::size_t i : todo)
      if (seeds[i].score >= config.min_score) found.push_back(i);
  }
  return r;
}

// Whether p's footprint f lies mostly (beyond `max_overlap` of its inside
// points) on the footprint g of the accepted plate q.
bool MostlyOn(const PlateSeed& p, const Footprint& f, const PlateSeed& q, const Footprint& g, double max_overlap) {
  const double c = std::cos(p.yaw), s = std::sin(p.yaw), cq = std::cos(q.yaw), sq = std::sin(q.yaw);
  int on = 0;
  for (const Eigen::Vector2d& pt : f.inside) {
    const double x = c * pt.x() - s * pt.y() + p.x - q.x, y = s * pt.x() + c * pt.y() + p.y - q.y;
    on += g.At(cq * x + sq * y, -sq * x + cq * y) > 0;
  }
  return double(on) > max_overlap * double(f.inside.size());
}

// Step 5: the seeds reaching min_score, best first, less those whose
// footprint lies mostly on an accepted one (the same plate).
std::vector<std::size_t> AcceptedSeeds(const std::vector<PlateSeed>& seeds, const std::vector<Footprint>& readings,
                                       const DetectConfig& config) {
  std::vector<std::size_t> order(seeds.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return seeds[a].score > seeds[b].score; });
  std::vector<std::size_t> accepted;
  for (std::size_t i : order) {
    const PlateSeed& p = seeds[i];
    if (p.score < config.min_score) break;
    const Footprint& f = readings[std::size_t(p.reading)];
    bool overlaps = false;
    for (std::size_t a : accepted) {
      overlaps = MostlyOn(p, f, seeds[a], readings[std::size_t(seeds[a].reading)], config.conflicts.max_overlap);
      if (overlaps) break;
    }
    if (!overlaps) accepted.push_back(i);
  }
  return accepted;
}

// The detection of an accepted seed: lying flat, turned by the yaw, then
// tilted onto the fitted top face about the footprint's origin, raised to it.
Detection PlateDetection(const PlateSeed& p, const Footprint& f, const PlateFit& fit, const SurfaceFit& sf,
                         const PlateSupport& support, const PartModel& model, int model_index, double thickness) {
  Detection d;
  d.model_index = model_index;
  d.part = model.name;
  const Mat3d R_yaw = Eigen::AngleAxisd(p.yaw, Vec3d::UnitZ()).toRotationMatrix();
  const Vec3d n_face = R_yaw * Vec3d(-sf.b, -sf.c, 1).normalized();  // the face's normal, support frame
  const Mat3d R_tilt = Eigen::Quaterniond::FromTwoVectors(Vec3d::UnitZ(), n_face).toRotationMatrix();
  Pose3d T_support_object = Pose3d::Identity();
  T_support_object.linear() = R_tilt * R_yaw * f.R_support_flat;
  T_support_object.translation() = Vec3d(p.x, p.y, f.lift_mm + std::max(0.0, sf.a - thickness));
  d.T_camera_object = support.T_camera_support * T_support_object;
  d.score = p.score;
  d.visible_fraction = fit.coverage;
  d.occluded_fraction = fit.occluded;
  d.free_space_violation = 0;
  d.icp_rms_mm = fit.rms_mm;
  d.icp_improved = false;
  d.inlier_count = fit.inside_measured;
  return d;
}

}  // namespace

std::optional<Floor3d> RoiSupport(const DetectRoi& roi) {
  if (!roi.T_camera_box) return std::nullopt;
  const Mat3d R = roi.T_camera_box->linear();
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(R.col(k).z()) > std::abs(R.col(axis).z())) axis = k;
  Floor3d f;
  f.up = R.col(axis).z() < 0 ? Vec3d(R.col(axis)) : Vec3d(-R.col(axis));  // towards the camera (-z)
  f.axis = axis;
  const Vec3d floor_point = roi.T_camera_box->translation() - f.up * (0.5 * roi.box_size[axis]);
  f.offset = f.up.dot(floor_point);
  return f;
}

DetectRoi SupportBandRoi(const DetectRoi& roi) {
  const std::optional<Floor3d> f = RoiSupport(roi);
  if (!f || !(roi.support_below_box_mm > 0)) return roi;
  DetectRoi out = roi;
  out.box_size[f->axis] += roi.support_below_box_mm;
  out.T_camera_box->translation() -= 0.5 * roi.support_below_box_mm * f->up;
  out.support_below_box_mm = 0;
  return out;
}

std::vector<Detection> SearchPlatesOnSupport(const OrganizedScene& scene, const PartModel& model, int model_index,
                                             const PlateSupport& support, const DetectRoi& roi,
                                             const DetectConfig& config, const std::vector<Vec3d>& known) {
  const PlateScales ps = ScalesOf(scene, model, support, config);
  if (!(ps.thickness > 0) || scene.points.empty()) return {};
  const Pose3d T_support_camera = support.T_camera_support.inverse();
  // 1. Heights above the support, in the depth band and over the support's extents.
  LevelExtent extent;
  HeightMap hm = HeightsAboveSupport(scene, model, support, T_support_camera, roi, config, ps, extent);
  if (!(extent.hi_x > extent.lo_x) || !(extent.hi_y > extent.lo_y)) return {};
  // 2. Flat readings: face up, and face down unless its footprint is the same.
  const std::vector<Footprint> readings = detect_internal::FlatReadings(model, ps.ring_from, ps.ring_to, ps.spacing);
  if (readings[0].cells_inside == 0 || readings[0].inside.empty()) return {};
  // 3. Coarse search over cells of an eighth of the plate's width (the
  // support's level and the heights' noise measured on the way).
  CoarseGrid grid = BinHeights(scene, hm, T_support_camera, extent, readings[0].width, ps);
  TakeOutSupportLevel(hm, grid, ps.thickness);
  const double sigma_px = HeightNoise(hm, ps.tall);
  const std::vector<std::pair<int, double>> yaws = detect_internal::CoarseYaws(readings, grid.cell);
  const double yaw_step = yaws.size() > 1 ? std::abs(yaws[1].second - yaws[0].second) : M_PI / 12;
  const std::vector<std::vector<float>> score_at =
      detect_internal::CoarseScores(grid, readings, yaws, ps, config.threads);
  std::vector<PlateSeed> seeds = detect_internal::CoarsePeaks(grid, yaws, score_at, config);
  // 4. Refinement in the image, skipping the plates found already.
  std::vector<Eigen::Vector2d> known_xy;
  for (const Vec3d& k : known) known_xy.push_back((T_support_camera * k).head<2>());
  const PlateLook look{hm, readings, ps, grid.cell, yaw_step, sigma_px};
  const RefinedSeeds refined = RefineSeeds(look, known_xy, model.diameter, config, seeds);
  // 5. Best first; a footprint mostly on an accepted one is the same plate.
  std::vector<Detection> out;
  for (std::size_t i : AcceptedSeeds(seeds, readings, config))
    out.push_back(PlateDetection(seeds[i], readings[std::size_t(seeds[i].reading)], refined.fits[i],
                                 refined.surfaces[i], support, model, model_index, ps.thickness));
  return out;
}

std::optional<PlateSupport> PlateSupportOf(const DetectRoi& roi, const std::optional<SupportPlane>& plane,
                                      const ScenePoints& samples) {
  PlateSupport s;
  Vec3d up, x_axis, origin;
  if (const std::optional<Floor3d> f = RoiSupport(roi)) {
    up = f->up;
    const double offset = f->offset - std::max(0.0, roi.support_below_box_mm);
    const Vec3d c = roi.T_camera_box->translation();
    origin = c - up * (up.dot(c) - offset);
    const int ax = (f->axis + 1) % 3, ay = (f->axis + 2) % 3;
    x_axis = roi.T_camera_box->linear().col(ax);
    s.half_extent_mm = Eigen::Vector2d(0.5 * roi.box_size[ax], 0.5 * roi.box_size[ay]);
  } else if (plane && plane->points > 0) {
    up = plane->normal.normalized();
    Vec3d mean = Vec3d::Zero();
    std::size_t n = 0;
    for (std::size_t i = 0; i < samples.size() && i < plane->on_plane.size(); ++i)
      if (plane->on_plane[i]) mean += samples.positions[i].cast<double>(), ++n;
    if (n == 0) return std::nullopt;
    mean /= double(n);
    origin = mean - up * (up.dot(mean) - plane->offset);
    x_axis = Vec3d::UnitX() - up * up.x();
    if (x_axis.norm() < 1e-6) x_axis = Vec3d::UnitY() - up * up.y();
  } else {
    return std::nullopt;
  }
  x_axis = (x_axis - up * up.dot(x_axis)).normalized();
  s.T_camera_support.linear().col(0) = x_axis;
  s.T_camera_support.linear().col(1) = up.cross(x_axis);
  s.T_camera_support.linear().col(2) = up;
  s.T_camera_support.translation() = origin;
  return s;
}

void AddPlatesOnSupport(const OrganizedScene& scene, const std::vector<const PartModel*>& models,
                        const PlateSupport& support, const DetectRoi& roi, const DetectConfig& config,
                        std::vector<Detection>& instances) {
  for (std::size_t mi = 0; mi < models.size(); ++mi) {
    if (!models[mi]->IsPlateLike()) continue;
    const PartModel& model = *models[mi];
    std::vector<Vec3d> verified;
    for (const Detection& e : instances)
      if (e.model_index == int(mi) && e.score >= config.plates.known_score) verified.push_back(e.T_camera_object.translation());
    for (Detection& d : SearchPlatesOnSupport(scene, model, int(mi), support, roi, config, verified)) {
      const auto same = std::find_if(instances.begin(), instances.end(), [&](const Detection& e) {
        return e.model_index == int(mi) &&
               (e.T_camera_object.translation() - d.T_camera_object.translation()).norm() < 0.25 * model.diameter;
      });
      if (same == instances.end()) instances.push_back(std::move(d));
      else if (d.score > same->score) *same = std::move(d);
    }
  }
  std::stable_sort(instances.begin(), instances.end(), [](const Detection& a, const Detection& b) { return a.score > b.score; });
  if (config.conflicts.max_instances > 0 && int(instances.size()) > config.conflicts.max_instances)
    instances.resize(std::size_t(config.conflicts.max_instances));
}

}  // namespace binpick

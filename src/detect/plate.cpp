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
#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "core/parallel.hpp"
#include "detect/internal.hpp"

namespace binpick {
namespace {

constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
constexpr int kPlateSectors = 8;
constexpr std::uint8_t kNoSector = 255;

// One flat reading: the model turned to lie on the support, its thin axis
// along the support's up, its lowest point on it.
struct Footprint {
  Mat3d R_support_flat = Mat3d::Identity();  // object -> support, before the yaw
  double lift_mm = 0;                        // the object origin's height above the support
  double res = 0.5;                          // mask cell, mm
  double x0 = 0, y0 = 0;                     // support xy of cell (0, 0)'s corner
  int w = 0, h = 0;
  std::vector<float> dist;  // signed distance to the outline, mm: > 0 inside
  std::vector<Eigen::Vector2d> inside, ring;  // sample points, support xy before the yaw
  // Angular sector (about the inside points' centroid) of each point: the
  // outline's step is judged sector by sector.
  // Inside points in the sectors' judgement: those within the ring's width
  // of the outline (kNoSector for the others), where the step shows.
  std::vector<std::uint8_t> inside_sector, ring_sector;
  double radius = 0;        // farthest footprint point from the origin, mm
  double width = 0;         // the footprint's smaller extent, mm
  int cells_inside = 0;

  float At(double x, double y) const {
    const int i = int(std::floor((x - x0) / res)), j = int(std::floor((y - y0) / res));
    if (i < 0 || j < 0 || i >= w || j >= h) return -1e9f;
    return dist[std::size_t(j) * std::size_t(w) + std::size_t(i)];
  }
};

// Two-pass chamfer distance (mm) from each cell to the nearest cell where
// `target` is false (weights res, res sqrt 2).
std::vector<float> ChamferDistance(const std::vector<std::uint8_t>& target, int w, int h, double res) {
  const float inf = 1e9f, a = float(res), b = float(res * std::sqrt(2.0));
  std::vector<float> d(target.size());
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = target[i] ? inf : 0.f;
  auto at = [&](int x, int y) -> float& { return d[std::size_t(y) * std::size_t(w) + std::size_t(x)]; };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float& c = at(x, y);
      if (c == 0) continue;
      if (x > 0) c = std::min(c, at(x - 1, y) + a);
      if (y > 0) c = std::min(c, at(x, y - 1) + a);
      if (x > 0 && y > 0) c = std::min(c, at(x - 1, y - 1) + b);
      if (x + 1 < w && y > 0) c = std::min(c, at(x + 1, y - 1) + b);
    }
  for (int y = h - 1; y >= 0; --y)
    for (int x = w - 1; x >= 0; --x) {
      float& c = at(x, y);
      if (c == 0) continue;
      if (x + 1 < w) c = std::min(c, at(x + 1, y) + a);
      if (y + 1 < h) c = std::min(c, at(x, y + 1) + a);
      if (x + 1 < w && y + 1 < h) c = std::min(c, at(x + 1, y + 1) + b);
      if (x > 0 && y + 1 < h) c = std::min(c, at(x - 1, y + 1) + b);
    }
  return d;
}

Footprint MakeFootprint(const PartModel& model, const Mat3d& R_support_flat, double ring_from_mm, double ring_to_mm,
                        double spacing_mm) {
  Footprint f;
  f.R_support_flat = R_support_flat;
  std::vector<Vec3d> pts;
  const bool mesh = !model.mesh.faces.empty() && !model.mesh.vertices.empty();
  if (mesh)
    for (const Vec3f& v : model.mesh.vertices) pts.push_back(R_support_flat * v.cast<double>());
  else
    for (const Vec3f& v : model.samples.positions) pts.push_back(R_support_flat * v.cast<double>());
  double zmin = 1e30, xmin = 1e30, ymin = 1e30, xmax = -1e30, ymax = -1e30;
  for (const Vec3d& p : pts) {
    zmin = std::min(zmin, p.z());
    xmin = std::min(xmin, p.x()), xmax = std::max(xmax, p.x());
    ymin = std::min(ymin, p.y()), ymax = std::max(ymax, p.y());
  }
  f.lift_mm = -zmin;
  f.width = std::min(xmax - xmin, ymax - ymin);
  f.res = std::clamp(std::max(xmax - xmin, ymax - ymin) / 300.0, 0.25, 2.0);
  const double pad = ring_to_mm + 2 * f.res;
  f.x0 = xmin - pad, f.y0 = ymin - pad;
  f.w = int(std::ceil((xmax - xmin + 2 * pad) / f.res)), f.h = int(std::ceil((ymax - ymin + 2 * pad) / f.res));
  std::vector<std::uint8_t> in(std::size_t(f.w) * std::size_t(f.h), 0);
  auto cell_x = [&](int i) { return f.x0 + (i + 0.5) * f.res; };
  auto cell_y = [&](int j) { return f.y0 + (j + 0.5) * f.res; };
  if (mesh) {
    for (const Vec3i& t : model.mesh.faces) {
      const Vec3d& A = pts[std::size_t(t[0])];
      const Vec3d& B = pts[std::size_t(t[1])];
      const Vec3d& C = pts[std::size_t(t[2])];
      const double den = (B.y() - C.y()) * (A.x() - C.x()) + (C.x() - B.x()) * (A.y() - C.y());
      if (std::abs(den) < 1e-12) continue;  // edge-on: covered by its neighbours
      const int i0 = std::max(0, int(std::floor((std::min({A.x(), B.x(), C.x()}) - f.x0) / f.res)));
      const int i1 = std::min(f.w - 1, int(std::ceil((std::max({A.x(), B.x(), C.x()}) - f.x0) / f.res)));
      const int j0 = std::max(0, int(std::floor((std::min({A.y(), B.y(), C.y()}) - f.y0) / f.res)));
      const int j1 = std::min(f.h - 1, int(std::ceil((std::max({A.y(), B.y(), C.y()}) - f.y0) / f.res)));
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
          const double x = cell_x(i), y = cell_y(j);
          const double l1 = ((B.y() - C.y()) * (x - C.x()) + (C.x() - B.x()) * (y - C.y())) / den;
          const double l2 = ((C.y() - A.y()) * (x - C.x()) + (A.x() - C.x()) * (y - C.y())) / den;
          if (l1 >= -1e-9 && l2 >= -1e-9 && l1 + l2 <= 1 + 1e-9) in[std::size_t(j) * std::size_t(f.w) + std::size_t(i)] = 1;
        }
    }
  } else {
    // A scanned segment: its samples splatted over a sampling step.
    const double r = 0.75 * model.sampling_step;
    for (const Vec3d& p : pts) {
      const int i0 = std::max(0, int((p.x() - r - f.x0) / f.res)), i1 = std::min(f.w - 1, int((p.x() + r - f.x0) / f.res));
      const int j0 = std::max(0, int((p.y() - r - f.y0) / f.res)), j1 = std::min(f.h - 1, int((p.y() + r - f.y0) / f.res));
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i)
          if (std::hypot(cell_x(i) - p.x(), cell_y(j) - p.y()) <= r) in[std::size_t(j) * std::size_t(f.w) + std::size_t(i)] = 1;
    }
  }
  std::vector<std::uint8_t> out(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) out[i] = !in[i];
  const std::vector<float> d_in = ChamferDistance(in, f.w, f.h, f.res), d_out = ChamferDistance(out, f.w, f.h, f.res);
  f.dist.resize(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    f.dist[i] = in[i] ? d_in[i] - 0.5f * float(f.res) : -(d_out[i] - 0.5f * float(f.res));
    f.cells_inside += in[i];
    if (in[i]) {
      const int x = int(i % std::size_t(f.w)), y = int(i / std::size_t(f.w));
      f.radius = std::max(f.radius, std::hypot(cell_x(x), cell_y(y)));
    }
  }
  // Sample points on a lattice: inside, eroded by the ring's start (the
  // outline's mixed pixels and a fraction of a pixel of pose error), and on
  // the ring outside.
  const double s = std::max(spacing_mm, f.res);
  for (double y = f.y0 + 0.5 * s; y < f.y0 + f.h * f.res; y += s)
    for (double x = f.x0 + 0.5 * s; x < f.x0 + f.w * f.res; x += s) {
      const float d = f.At(x, y);
      if (d >= ring_from_mm) f.inside.emplace_back(x, y);
      else if (-d >= ring_from_mm && -d <= ring_to_mm) f.ring.emplace_back(x, y);
    }
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : f.inside) centroid += p;
  if (!f.inside.empty()) centroid /= double(f.inside.size());
  auto sector = [&](const Eigen::Vector2d& p) {
    const double a = std::atan2(p.y() - centroid.y(), p.x() - centroid.x()) + M_PI;  // [0, 2 pi]
    return std::uint8_t(std::min(kPlateSectors - 1, int(a / (2 * M_PI) * kPlateSectors)));
  };
  for (const Eigen::Vector2d& p : f.inside)
    f.inside_sector.push_back(f.At(p.x(), p.y()) <= ring_to_mm ? sector(p) : kNoSector);
  for (const Eigen::Vector2d& p : f.ring) f.ring_sector.push_back(sector(p));
  return f;
}

// Fraction of a's footprint that b covers when b is turned by `yaw`.
double FootprintOverlap(const Footprint& a, const Footprint& b, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  int n = 0, both = 0;
  for (int j = 0; j < a.h; ++j)
    for (int i = 0; i < a.w; ++i) {
      if (a.dist[std::size_t(j) * std::size_t(a.w) + std::size_t(i)] <= 0) continue;
      const double x = a.x0 + (i + 0.5) * a.res, y = a.y0 + (j + 0.5) * a.res;
      ++n;
      both += b.At(c * x + s * y, -s * x + c * y) > 0;  // b's frame: turned back by yaw
    }
  return n ? double(both) / n : 0.0;
}

// The evidence for a plate at one pose, from the pixels its points project to.
struct PlateFit {
  double score = 0, fit = 0, coverage = 0, occluded = 0, rms_mm = 0;
  double outline = 0;  // mean step down at the outline over the sectors judged, in thicknesses (at most 1 each)
  int inside_measured = 0;
};

struct HeightMap {
  Image<float> h;        // height above the support, mm; NaN where unmeasured or outside the band
  Pose3d T_camera_support = Pose3d::Identity();
  CameraIntrinsics K;
};

// `surface` (when given) receives the inside points measured (footprint x,
// y before the yaw, height).
// `stride` > 1 judges every stride-th point only (a rough look while the
// refinement's steps are large).
PlateFit FitAt(const HeightMap& hm, const Footprint& f, double x, double y, double yaw, double thickness, double tall,
               std::vector<Vec3d>* surface = nullptr, std::size_t stride = 1) {
  PlateFit r;
  const double c = std::cos(yaw), s = std::sin(yaw);
  const Mat3d R = hm.T_camera_support.linear();
  const Vec3d t = hm.T_camera_support.translation();
  auto height = [&](const Eigen::Vector2d& p, double z, bool& measured) {
    const Vec3d q = R * Vec3d(c * p.x() - s * p.y() + x, s * p.x() + c * p.y() + y, z) + t;
    measured = false;
    if (!(q.z() > 0)) return 0.0;
    const long u = std::lround(hm.K.fx * q.x() / q.z() + hm.K.cx), v = std::lround(hm.K.fy * q.y() / q.z() + hm.K.cy);
    if (u < 0 || v < 0 || u >= hm.h.width || v >= hm.h.height) return 0.0;
    const float hv = hm.h.at(int(u), int(v));
    if (!std::isfinite(hv)) return 0.0;
    measured = true;
    return double(hv);
  };
  double in_sum = 0, in_sq = 0, ring_sum = 0;
  int in_n = 0, ring_n = 0, covered = 0;
  std::array<double, kPlateSectors> sec_in{}, sec_ring{};
  std::array<int, kPlateSectors> sec_in_n{}, sec_ring_n{};
  bool m = false;
  for (std::size_t k = 0; k < f.inside.size(); k += stride) {
    const Eigen::Vector2d& p = f.inside[k];
    const double hv = height(p, thickness, m);
    if (!m) continue;
    if (hv > tall) {
      ++covered;
      continue;
    }
    const double hc = std::max(hv, -thickness);
    in_sum += hc, in_sq += (hc - thickness) * (hc - thickness), ++in_n;
    if (f.inside_sector[k] != kNoSector) sec_in[f.inside_sector[k]] += hc, ++sec_in_n[f.inside_sector[k]];
    if (surface) surface->emplace_back(p.x(), p.y(), hc);
  }
  for (std::size_t k = 0; k < f.ring.size(); k += stride) {
    const Eigen::Vector2d& p = f.ring[k];
    const double hv = height(p, 0.0, m);
    if (!m || hv > tall) continue;
    ring_sum += std::max(hv, -thickness), ++ring_n;
    sec_ring[f.ring_sector[k]] += std::max(hv, -thickness), ++sec_ring_n[f.ring_sector[k]];
  }
  const double n_in = double(std::max<std::size_t>(1, (f.inside.size() + stride - 1) / stride));
  r.coverage = in_n / n_in;
  r.occluded = covered / n_in;
  r.inside_measured = in_n;
  // The step needs both sides seen: a fifth of the ring at least.
  if (in_n == 0 || std::size_t(ring_n) < std::max<std::size_t>(4, f.ring.size() / stride / 5)) return r;
  r.fit = (in_sum / in_n - ring_sum / ring_n) / thickness;
  r.rms_mm = std::sqrt(in_sq / in_n);
  // The step down at the outline, sector by sector: a reading laid across a
  // plate lying on it (its outline on that plate) has sectors without one.
  double steps = 0;
  int judged = 0;
  for (int k = 0; k < kPlateSectors; ++k) {
    if (sec_in_n[std::size_t(k)] < 3 || sec_ring_n[std::size_t(k)] < 3) continue;
    const double step = sec_in[std::size_t(k)] / sec_in_n[std::size_t(k)] - sec_ring[std::size_t(k)] / sec_ring_n[std::size_t(k)];
    steps += std::clamp(step / thickness, 0.0, 1.0), ++judged;
  }
  r.outline = judged >= kPlateSectors / 2 ? steps / judged : 0.0;
  // The outline's steps are the evidence; the mean step over the whole
  // footprint must reach half the thickness too.
  r.score = r.fit >= 0.5 ? r.coverage * r.outline : 0.0;
  return r;
}

// The plate's top face as a plane h = a + b x + c y over the footprint,
// (sigma: the per-pixel noise of the heights, mm)
// fitted to the mean heights of blocks of it and refitted without the blocks
// off the plane by more than their noise (a plate's surface is one plane: a
// plate tilted onto another one fits it; one partly under another plate, a
// thickness higher over a part of it, leaves those blocks off it).
struct SurfaceFit {
  double a = 0, b = 0, c = 0;  // height (mm) at the footprint origin, slopes
  double inlier_fraction = 0;  // of the inside points, those in blocks on the plane
};
SurfaceFit FitPlateSurface(const std::vector<Vec3d>& surface, double sigma, const Footprint& f, double block_mm,
                           double points_per_pixel, double thickness) {
  SurfaceFit out;
  out.a = thickness;
  if (surface.empty()) return out;
  const int bw = int(std::ceil(f.w * f.res / block_mm)) + 1, bh = int(std::ceil(f.h * f.res / block_mm)) + 1;
  struct Block {
    double x = 0, y = 0, h = 0;
    int n = 0;
  };
  std::vector<Block> blocks(std::size_t(bw) * std::size_t(bh));
  for (const Vec3d& p : surface) {
    const int i = std::clamp(int((p.x() - f.x0) / block_mm), 0, bw - 1), j = std::clamp(int((p.y() - f.y0) / block_mm), 0, bh - 1);
    Block& b = blocks[std::size_t(j) * std::size_t(bw) + std::size_t(i)];
    b.x += p.x(), b.y += p.y(), b.h += p.z(), ++b.n;
  }
  std::erase_if(blocks, [](const Block& b) { return b.n == 0; });
  for (Block& b : blocks) b.x /= b.n, b.y /= b.n, b.h /= b.n;
  std::vector<std::uint8_t> in(blocks.size(), 1);
  auto tolerance = [&](const Block& b) {
    return std::max(3.0 * sigma / std::sqrt(std::max(1.0, b.n / points_per_pixel)), 0.5 * thickness);
  };
  for (int it = 0; it < 5; ++it) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Vec3d rhs = Vec3d::Zero();
    for (std::size_t k = 0; k < blocks.size(); ++k) {
      if (!in[k]) continue;
      const Vec3d row(1, blocks[k].x, blocks[k].y);
      A += double(blocks[k].n) * row * row.transpose();
      rhs += double(blocks[k].n) * blocks[k].h * row;
    }
    Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
    if (ldlt.info() != Eigen::Success || std::abs(A.determinant()) < 1e-9 * std::pow(A.trace() + 1e-12, 3)) break;
    const Vec3d sol = ldlt.solve(rhs);
    out.a = sol[0], out.b = sol[1], out.c = sol[2];
    bool changed = false;
    for (std::size_t k = 0; k < blocks.size(); ++k) {
      const Block& b = blocks[k];
      const std::uint8_t now = std::abs(b.h - (out.a + out.b * b.x + out.c * b.y)) <= tolerance(b);
      changed |= now != in[k];
      in[k] = now;
    }
    if (!changed) break;
  }
  int on = 0, all = 0;
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    all += blocks[k].n;
    if (in[k]) on += blocks[k].n;
  }
  out.inlier_fraction = all ? double(on) / all : 0.0;
  return out;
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
  std::vector<Detection> out;
  const double thickness = double(model.bbox_size.minCoeff());
  if (!(thickness > 0) || scene.points.empty()) return out;
  const double tall = thickness + config.plates.tall_rel * model.sampling_step;
  HeightMap hm;
  hm.T_camera_support = support.T_camera_support;
  hm.K = scene.K;
  const Pose3d T_support_camera = support.T_camera_support.inverse();
  // Pixel size on the support, at its origin's depth.
  const double px_mm = std::max(0.25, support.T_camera_support.translation().norm() / scene.K.fx);

  // Heights above the support, in the depth band and over the support's extents.
  hm.h = Image<float>(scene.points.width, scene.points.height, kNaNf);
  double lo_x = 1e30, hi_x = -1e30, lo_y = 1e30, hi_y = -1e30;
  for (int v = 0; v < scene.points.height; ++v)
    for (int u = 0; u < scene.points.width; ++u) {
      const Vec3f& p = scene.points.at(u, v);
      if (!std::isfinite(p.z())) continue;
      if (roi.min_depth_mm > 0 && p.z() < roi.min_depth_mm) continue;
      if (roi.max_depth_mm > 0 && p.z() > roi.max_depth_mm + thickness) continue;
      const Vec3d q = T_support_camera * p.cast<double>();
      if (support.half_extent_mm.x() > 0 &&
          (std::abs(q.x()) > support.half_extent_mm.x() || std::abs(q.y()) > support.half_extent_mm.y()))
        continue;
      if (q.z() < -config.plates.below_support_rel * model.sampling_step) continue;  // a hole, not the support
      hm.h.at(u, v) = float(q.z());
      if (q.z() <= tall) {
        lo_x = std::min(lo_x, q.x()), hi_x = std::max(hi_x, q.x());
        lo_y = std::min(lo_y, q.y()), hi_y = std::max(hi_y, q.y());
      }
    }
  if (!(hi_x > lo_x) || !(hi_y > lo_y)) return out;

  // 1. Flat readings: face up, and face down unless its footprint is the same.
  const int thin = [&] {
    int a = 0;
    for (int k = 1; k < 3; ++k)
      if (model.bbox_size[k] < model.bbox_size[a]) a = k;
    return a;
  }();
  Mat3d R_up = Mat3d::Identity();  // the thin axis onto +z, a right-handed permutation
  R_up.row(2) = Mat3d::Identity().row(thin);
  R_up.row(0) = Mat3d::Identity().row((thin + 1) % 3);
  R_up.row(1) = Mat3d::Identity().row((thin + 2) % 3);
  const Mat3d R_down = Eigen::AngleAxisd(M_PI, Vec3d::UnitX()).toRotationMatrix() * R_up;
  const double ring_from = std::max(config.plates.outline_margin_px * px_mm, 0.5);
  const double ring_to = ring_from + std::max(2 * px_mm, model.sampling_step);
  // A pixel apart, and at most about 4000 points over the footprint (a large
  // sheet at a fine resolution would otherwise cost millions per look).
  const double area = double(model.bbox_size.maxCoeff()) *
                      double(model.bbox_size.sum() - model.bbox_size.minCoeff() - model.bbox_size.maxCoeff());
  const double spacing = std::max({px_mm, 0.5, std::sqrt(std::max(0.0, area) / 4000.0)});
  std::vector<Footprint> readings;
  readings.push_back(MakeFootprint(model, R_up, ring_from, ring_to, spacing));
  {
    Footprint down = MakeFootprint(model, R_down, ring_from, ring_to, spacing);
    const double same = std::max(FootprintOverlap(readings[0], down, 0.0), FootprintOverlap(readings[0], down, M_PI));
    if (same < 0.97 || FootprintOverlap(down, readings[0], 0.0) < 0.97) readings.push_back(std::move(down));
  }
  if (readings[0].cells_inside == 0 || readings[0].inside.empty()) return out;

  // 2. Coarse search over cells of an eighth of the plate's width.
  double cell = std::max(px_mm, readings[0].width / 8.0);
  while (((hi_x - lo_x) / cell + 1) * ((hi_y - lo_y) / cell + 1) > 250000) cell *= 1.5;
  const int gw = int((hi_x - lo_x) / cell) + 1, gh = int((hi_y - lo_y) / cell) + 1;
  std::vector<float> sum_h(std::size_t(gw) * std::size_t(gh), 0.f);
  std::vector<int> n_level(sum_h.size(), 0), n_tall(sum_h.size(), 0);
  for (int v = 0; v < hm.h.height; ++v)
    for (int u = 0; u < hm.h.width; ++u) {
      const float hv = hm.h.at(u, v);
      if (!std::isfinite(hv)) continue;
      const Vec3d q = T_support_camera * scene.points.at(u, v).cast<double>();
      const int gx = int((q.x() - lo_x) / cell), gy = int((q.y() - lo_y) / cell);
      if (gx < 0 || gy < 0 || gx >= gw || gy >= gh) continue;
      const std::size_t k = std::size_t(gy) * std::size_t(gw) + std::size_t(gx);
      if (hv > tall) {
        ++n_tall[k];
      } else {
        sum_h[k] += std::max(hv, float(-thickness));
        ++n_level[k];
      }
    }
  // The support as measured: a sensor reads a floor with an offset of its
  // own (a millimetre or so for a Kinect at 1 m, against the bin model), which
  // a plate's height would carry. The median of the cells near the support
  // level, refined twice to those under half a thickness above it.
  {
    std::vector<float> means;
    double level = 0;
    for (int pass = 0; pass < 3; ++pass) {
      means.clear();
      for (std::size_t k = 0; k < sum_h.size(); ++k)
        if (n_level[k] >= 2 && (pass == 0 || sum_h[k] / float(n_level[k]) < float(level + 0.5 * thickness)))
          means.push_back(sum_h[k] / float(n_level[k]));
      if (means.size() < 8) break;
      std::nth_element(means.begin(), means.begin() + std::ptrdiff_t(means.size() / 2), means.end());
      level = means[means.size() / 2];
    }
    level = std::clamp(level, -thickness, thickness);
    for (float& hv : hm.h.data)
      if (std::isfinite(hv)) hv -= float(level);
    for (std::size_t k = 0; k < sum_h.size(); ++k) sum_h[k] -= float(level) * float(n_level[k]);
  }
  // The heights' per-pixel noise: the RMS difference between horizontal
  // neighbours over sqrt 2 (a median would read a quantised sensor's steps),
  // steps beyond the plate band left out.
  double sigma_px = 0.3;
  {
    double sq = 0;
    std::size_t n = 0;
    for (int v = 0; v < hm.h.height; v += 2)
      for (int u = 0; u + 1 < hm.h.width; ++u) {
        const float a = hm.h.at(u, v), b = hm.h.at(u + 1, v);
        if (!std::isfinite(a) || !std::isfinite(b) || a > tall || b > tall) continue;
        sq += double(a - b) * double(a - b), ++n;
      }
    if (n >= 16) sigma_px = std::max(sigma_px, std::sqrt(sq / double(n) / 2));
  }
  struct Pose2 {
    int reading = 0;
    double x = 0, y = 0, yaw = 0, score = -1;
  };
  std::vector<std::pair<int, double>> yaws;  // (reading, yaw)
  for (int r = 0; r < int(readings.size()); ++r) {
    const Footprint& f = readings[std::size_t(r)];
    const bool half_turn = FootprintOverlap(f, f, M_PI) >= 0.97;
    const double span = half_turn ? M_PI : 2 * M_PI;
    const double step = std::clamp(0.5 * cell / std::max(f.radius, 1.0), M_PI / 360, M_PI / 12);
    const int n = int(std::ceil(span / step));
    for (int k = 0; k < n; ++k) yaws.emplace_back(r, span * k / n);
  }
  const double yaw_step = yaws.size() > 1 ? std::abs(yaws[1].second - yaws[0].second) : M_PI / 12;
  // Per yaw: the best coarse score at each cell.
  std::vector<std::vector<float>> score_at(yaws.size());
  ParallelFor(yaws.size(), config.threads, [&](std::size_t yi) {
    const Footprint& f = readings[std::size_t(yaws[yi].first)];
    const double c = std::cos(yaws[yi].second), s = std::sin(yaws[yi].second);
    std::vector<std::pair<int, int>> in_off, ring_off;
    const int R = int(std::ceil((f.radius + ring_to) / cell)) + 1;
    for (int dy = -R; dy <= R; ++dy)
      for (int dx = -R; dx <= R; ++dx) {
        const double x = dx * cell, y = dy * cell;
        const float d = f.At(c * x + s * y, -s * x + c * y);
        if (d >= 0.5 * cell) in_off.emplace_back(dx, dy);
        else if (-d >= 0.5 * cell + ring_from && -d <= 0.5 * cell + ring_to) ring_off.emplace_back(dx, dy);
      }
    std::vector<float>& sc = score_at[yi];
    sc.assign(sum_h.size(), -1.f);
    if (in_off.empty() || ring_off.empty()) return;
    for (int gy = 0; gy < gh; ++gy)
      for (int gx = 0; gx < gw; ++gx) {
        double in_sum = 0, ring_sum = 0;
        int in_n = 0, in_cells = 0, ring_n = 0;
        for (const auto& [dx, dy] : in_off) {
          const int x = gx + dx, y = gy + dy;
          if (x < 0 || y < 0 || x >= gw || y >= gh) continue;
          const std::size_t k = std::size_t(y) * std::size_t(gw) + std::size_t(x);
          in_sum += sum_h[k], in_n += n_level[k];
          in_cells += n_level[k] > n_tall[k];
        }
        for (const auto& [dx, dy] : ring_off) {
          const int x = gx + dx, y = gy + dy;
          if (x < 0 || y < 0 || x >= gw || y >= gh) continue;
          const std::size_t k = std::size_t(y) * std::size_t(gw) + std::size_t(x);
          ring_sum += sum_h[k], ring_n += n_level[k];
        }
        if (in_n == 0 || ring_n == 0) continue;
        const double fit = (in_sum / in_n - ring_sum / ring_n) / thickness;
        // Not capped at 1 here: a plate on a plate steps up twice from the
        // support, and capped scores would make one plateau of the two
        // readings, with one peak.
        sc[std::size_t(gy) * std::size_t(gw) + std::size_t(gx)] =
            float(std::clamp(fit, 0.0, 2.0) * double(in_cells) / double(in_off.size()));
      }
  }, 1);
  // Coarse peaks: local maxima over (x, y, yaw), the yaw cyclic within each
  // reading (ties to the lower index). One best yaw per cell would hide a
  // plate's true yaw behind a coarser fit of another at the same place.
  std::vector<std::size_t> prev_yaw(yaws.size()), next_yaw(yaws.size());
  for (std::size_t yi = 0; yi < yaws.size(); ++yi) {
    std::size_t first = yi, last = yi;
    while (first > 0 && yaws[first - 1].first == yaws[yi].first) --first;
    while (last + 1 < yaws.size() && yaws[last + 1].first == yaws[yi].first) ++last;
    prev_yaw[yi] = yi == first ? last : yi - 1;
    next_yaw[yi] = yi == last ? first : yi + 1;
  }
  std::vector<Pose2> seeds;
  const float seed_min = float(config.plates.seed_fraction * config.min_score);
  for (std::size_t yi = 0; yi < yaws.size(); ++yi)
    for (int gy = 0; gy < gh; ++gy)
      for (int gx = 0; gx < gw; ++gx) {
        const std::size_t k = std::size_t(gy) * std::size_t(gw) + std::size_t(gx);
        const float v = score_at[yi][k];
        if (v < seed_min) continue;
        bool peak = true;
        for (const std::size_t yj : {prev_yaw[yi], yi, next_yaw[yi]})
          for (int dy = -1; dy <= 1 && peak; ++dy)
            for (int dx = -1; dx <= 1 && peak; ++dx) {
              const int x = gx + dx, y = gy + dy;
              if ((!dx && !dy && yj == yi) || x < 0 || y < 0 || x >= gw || y >= gh) continue;
              const std::size_t j = std::size_t(y) * std::size_t(gw) + std::size_t(x);
              const float w = score_at[yj][j];
              peak = w < v || (w == v && (yj > yi || (yj == yi && j > k)));
            }
        if (!peak) continue;
        Pose2 p;
        p.reading = yaws[yi].first;
        p.yaw = yaws[yi].second;
        p.x = lo_x + (gx + 0.5) * cell, p.y = lo_y + (gy + 0.5) * cell;
        p.score = v;
        seeds.push_back(p);
      }
  std::stable_sort(seeds.begin(), seeds.end(), [](const Pose2& a, const Pose2& b) { return a.score > b.score; });
  if (seeds.size() > std::size_t(std::max(0, config.plates.max_seeds))) seeds.resize(std::size_t(std::max(0, config.plates.max_seeds)));

  // 3. Refinement in the image: a pattern search over (x, y, yaw) on the
  // contrast (fit x coverage, not capped: the score's sectors saturate at a
  // thickness each and leave a plateau around the pose), the best of the six
  // moves each step, the steps halved when none improves.
  auto objective = [](const PlateFit& t) { return t.outline > 0 ? t.fit * t.coverage : -1.0; };
  std::vector<PlateFit> fits(seeds.size());
  std::vector<SurfaceFit> surfaces(seeds.size());
  const auto refine = [&](std::size_t i) {
    Pose2& p = seeds[i];
    const Footprint& f = readings[std::size_t(p.reading)];
    // Every third point while the steps exceed a pixel.
    const auto stride_at = [&](double dxy) { return dxy > px_mm ? std::size_t(3) : std::size_t(1); };
    double dxy = 0.5 * cell, dyaw = 0.5 * yaw_step;
    PlateFit cur = FitAt(hm, f, p.x, p.y, p.yaw, thickness, tall, nullptr, stride_at(dxy));
    for (int it = 0; it < 60 && dxy >= 0.25 * px_mm; ++it) {
      // Hopeless: a contrast under half the thickness after a few moves, or
      // once the steps are fine.
      if ((it >= 6 || dxy <= px_mm) && objective(cur) < 0.5) {
        p.score = -1;
        return;
      }
      const std::size_t stride = stride_at(dxy);
      double best_j = objective(cur);
      std::array<double, 3> best_move{0, 0, 0};
      for (const auto& [mx, my, mt] : {std::array{1, 0, 0}, std::array{-1, 0, 0}, std::array{0, 1, 0},
                                       std::array{0, -1, 0}, std::array{0, 0, 1}, std::array{0, 0, -1}}) {
        const PlateFit t = FitAt(hm, f, p.x + mx * dxy, p.y + my * dxy, p.yaw + mt * dyaw, thickness, tall, nullptr, stride);
        if (objective(t) > best_j + 1e-9) best_j = objective(t), best_move = {mx * dxy, my * dxy, mt * dyaw};
      }
      if (best_move == std::array<double, 3>{0, 0, 0}) {
        dxy *= 0.5, dyaw *= 0.5;
        cur = FitAt(hm, f, p.x, p.y, p.yaw, thickness, tall, nullptr, stride_at(dxy));
        continue;
      }
      p.x += best_move[0], p.y += best_move[1], p.yaw += best_move[2];
      cur = FitAt(hm, f, p.x, p.y, p.yaw, thickness, tall, nullptr, stride);
    }
    // The top face: one plane over the footprint.
    std::vector<Vec3d> surface;
    cur = FitAt(hm, f, p.x, p.y, p.yaw, thickness, tall, &surface);
    const SurfaceFit sf = FitPlateSurface(surface, sigma_px, f, std::max(f.width / 4, 3 * px_mm),
                                          std::pow(px_mm / spacing, 2), thickness);
    cur.score *= sf.inlier_fraction;
    cur.coverage *= sf.inlier_fraction;
    p.score = cur.score;
    fits[i] = cur;
    surfaces[i] = sf;
  };
  // In batches of a fixed size (the result does not depend on the threads),
  // best coarse score first; a seed well inside a plate refined in an earlier
  // batch is that plate again and is not refined (a full bin of cards has a
  // few hundred seeds, and the refinement is the costly step).
  std::vector<Eigen::Vector2d> known_xy;
  for (const Vec3d& k : known) known_xy.push_back((T_support_camera * k).head<2>());
  constexpr std::size_t kBatch = 16;
  std::vector<std::size_t> found;  // refined seeds reaching min_score
  for (std::size_t b0 = 0; b0 < seeds.size(); b0 += kBatch) {
    const std::size_t b1 = std::min(seeds.size(), b0 + kBatch);
    std::vector<std::size_t> todo;
    for (std::size_t i = b0; i < b1; ++i) {
      const bool known = std::any_of(found.begin(), found.end(), [&](std::size_t a) {
        const Pose2& q = seeds[a];
        const double c = std::cos(q.yaw), s = std::sin(q.yaw);
        const double x = seeds[i].x - q.x, y = seeds[i].y - q.y;
        return readings[std::size_t(q.reading)].At(c * x + s * y, -s * x + c * y) > ring_to;
      });
      const bool found_before = std::any_of(known_xy.begin(), known_xy.end(), [&](const Eigen::Vector2d& k) {
        return std::hypot(seeds[i].x - k.x(), seeds[i].y - k.y()) < 0.25 * model.diameter;
      });
      if (known || found_before) seeds[i].score = -1;
      else todo.push_back(i);
    }
    ParallelFor(todo.size(), config.threads, [&](std::size_t k) { refine(todo[k]); }, 1);
    for (std::size_t i : todo)
      if (seeds[i].score >= config.min_score) found.push_back(i);
  }

  // 4. Best first; a footprint mostly on an accepted one is the same plate.
  std::vector<std::size_t> order(seeds.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return seeds[a].score > seeds[b].score; });
  std::vector<std::size_t> accepted;
  for (std::size_t i : order) {
    const Pose2& p = seeds[i];
    if (p.score < config.min_score) break;
    const Footprint& f = readings[std::size_t(p.reading)];
    bool overlaps = false;
    for (std::size_t a : accepted) {
      const Pose2& q = seeds[a];
      const Footprint& g = readings[std::size_t(q.reading)];
      const double c = std::cos(p.yaw), s = std::sin(p.yaw), cq = std::cos(q.yaw), sq = std::sin(q.yaw);
      int on = 0;
      for (const Eigen::Vector2d& pt : f.inside) {
        const double x = c * pt.x() - s * pt.y() + p.x - q.x, y = s * pt.x() + c * pt.y() + p.y - q.y;
        on += g.At(cq * x + sq * y, -sq * x + cq * y) > 0;
      }
      overlaps = double(on) > config.conflicts.max_overlap * double(f.inside.size());
      if (overlaps) break;
    }
    if (overlaps) continue;
    accepted.push_back(i);
    const PlateFit& fit = fits[i];
    Detection d;
    d.model_index = model_index;
    d.part = model.name;
    // Lying flat, turned by the yaw, then tilted onto the fitted top face
    // about the footprint's origin, raised to it.
    const SurfaceFit& sf = surfaces[i];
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
    out.push_back(std::move(d));
  }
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

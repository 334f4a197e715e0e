#include "pick/bin.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "core/error.hpp"
#include "pick/bin_internal.hpp"

namespace binpick {

void BinModel::Validate(const std::string& source) const {
  for (int i = 0; i < 3; ++i)
    if (!(std::isfinite(inner_size_mm[i]) && inner_size_mm[i] > 0))
      throw InputError(source, "inner_size_mm must hold three positive numbers of mm (x, y, wall height)");
  if (!(std::isfinite(wall_thickness_mm) && wall_thickness_mm >= 0))
    throw InputError(source, "wall_thickness_mm must be a non-negative number of mm");
  if (!(std::isfinite(floor_thickness_mm) && floor_thickness_mm >= 0))
    throw InputError(source, "floor_thickness_mm must be a non-negative number of mm");
  if (!IsRotation(T_camera_bin.linear(), 1e-3) || !T_camera_bin.translation().allFinite())
    throw InputError(source, "T_camera_bin must be a rigid transform (R a rotation matrix, t finite, mm)");
}

namespace {

void AppendBox(TriangleMesh& mesh, const Vec3f& lo, const Vec3f& hi) {
  const int base = int(mesh.vertices.size());
  for (int i = 0; i < 8; ++i)
    mesh.vertices.emplace_back((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
  // Outward, counter-clockwise seen from outside.
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) mesh.faces.emplace_back(base + t[0], base + t[1], base + t[2]);
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const std::size_t k = std::min(v.size() - 1, std::size_t(std::max(0.0, q) * double(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

// Least-squares plane through points: (unit normal with n.z < 0, i.e. towards the camera, centroid, rms).
void FitPlane(const std::vector<Vec3d>& pts, Vec3d& normal, Vec3d& centroid, double& rms) {
  centroid = Vec3d::Zero();
  for (const Vec3d& p : pts) centroid += p;
  centroid /= double(std::max<std::size_t>(pts.size(), 1));
  Mat3d C = Mat3d::Zero();
  for (const Vec3d& p : pts) C += (p - centroid) * (p - centroid).transpose();
  Eigen::SelfAdjointEigenSolver<Mat3d> es(C);
  normal = es.eigenvectors().col(0);
  if (normal.z() > 0) normal = -normal;
  rms = std::sqrt(std::max(0.0, es.eigenvalues()(0)) / double(std::max<std::size_t>(pts.size(), 1)));
}

// The fraction of the rim band (between the outer rectangle `o` and the inner
// one `i`, each {x0, x1, y0, y1} along ax / ay from c0 in the plane with
// normal n) whose pixels lie on the plane, among those measured in the image
// at the plane or below it; pixels above it (a part standing over the rim)
// are not counted. Cells of about 2 % of the band's perimeter.
double RimCoverage(const DepthImage& depth, const CameraIntrinsics& K, const Vec3d& c0, const Vec3d& n, const Vec3d& ax,
                   const Vec3d& ay, const std::array<double, 4>& o, const std::array<double, 4>& i, double tol_mm) {
  const double perimeter = 2 * ((o[1] - o[0]) + (o[3] - o[2]));
  const double cell = std::max(1.0, perimeter / 200);
  std::size_t on = 0, counted = 0;
  for (double a = o[0] + 0.5 * cell; a < o[1]; a += cell)
    for (double b = o[2] + 0.5 * cell; b < o[3]; b += cell) {
      if (a > i[0] && a < i[1] && b > i[2] && b < i[3]) continue;  // the open inside
      const Vec3d p = c0 + a * ax + b * ay;
      if (p.z() <= 0) continue;
      const int u = int(std::lround(K.fx * p.x() / p.z() + K.cx)), v = int(std::lround(K.fy * p.y() / p.z() + K.cy));
      if (!depth.Contains(u, v)) continue;
      const double z = depth.at(u, v);
      if (!(z > 0)) continue;
      const Vec3d q((u - K.cx) * z / K.fx, (v - K.cy) * z / K.fy, z);
      const double h = (q - c0).dot(n);  // + towards the camera
      if (h > tol_mm) continue;
      ++counted;
      on += h >= -tol_mm;
    }
  return counted ? double(on) / double(counted) : 0.0;
}

// The rim's rectangle in its plane: the axes of the minimum-area bounding
// rectangle of the ring, its outer edges and its inner edges, as coordinates
// along ax and ay from the plane's point c0.
struct RimRectangle {
  Vec3d ax = Vec3d::UnitX(), ay = Vec3d::UnitY();
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;      // outer edges
  double ix0 = 0, ix1 = 0, iy0 = 0, iy1 = 0;  // inner edges
};

// The angle (from e1 towards e2, radians) of the minimum-area bounding
// rectangle of the ring's points q (plane coordinates), at 0.2 % / 99.8 %
// quantiles: every degree of a quarter turn, then tenths about the best.
double MinAreaAngle(const std::vector<Eigen::Vector2d>& q) {
  auto area_at = [&](double th) {
    const double cs = std::cos(th), sn = std::sin(th);
    std::vector<double> xs, ys;
    for (const auto& v : q) xs.push_back(cs * v.x() + sn * v.y()), ys.push_back(-sn * v.x() + cs * v.y());
    return (Quantile(xs, 0.998) - Quantile(xs, 0.002)) * (Quantile(ys, 0.998) - Quantile(ys, 0.002));
  };
  double best_th = 0, best_area = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 90; ++k) {
    const double th = k * M_PI / 180.0, a = area_at(th);
    if (a < best_area) best_area = a, best_th = th;
  }
  for (int k = -10; k <= 10; ++k) {
    const double th = best_th + k * 0.1 * M_PI / 180.0, a = area_at(th);
    if (a < best_area) best_area = a, best_th = th;
  }
  return best_th;
}

// The ring's inner boundary on one side of the rectangle r (its outer edges
// set; xs, ys: the ring's coordinates), from the side's middle half; the
// outer edge when the side has under 5 points there.
double SideInner(const std::vector<double>& xs, const std::vector<double>& ys, const RimRectangle& r, bool along_x,
                 bool low) {
  std::vector<double> v;
  const double lo = along_x ? r.x0 : r.y0, hi = along_x ? r.x1 : r.y1;
  const double olo = along_x ? r.y0 : r.x0, ohi = along_x ? r.y1 : r.x1;
  const double quarter = 0.25 * (hi - lo);
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const double a = along_x ? xs[i] : ys[i], o = along_x ? ys[i] : xs[i];
    if (o < olo + 0.25 * (ohi - olo) || o > ohi - 0.25 * (ohi - olo)) continue;
    if (low ? a < lo + quarter : a > hi - quarter) v.push_back(a);
  }
  if (v.size() < 5) return low ? lo : hi;
  return low ? Quantile(v, 0.99) : Quantile(v, 0.01);
}

// Step 2: the rim's rectangle, the minimum-area bounding rectangle of the
// ring in its plane (normal n through c0).
RimRectangle FitRimRectangle(const std::vector<Vec3d>& ring, const Vec3d& n, const Vec3d& c0) {
  const Vec3d e1 = (Vec3d::UnitX() - Vec3d::UnitX().dot(n) * n).normalized();
  const Vec3d e2 = n.cross(e1);
  // The orientation search runs on at most 4000 ring points (fixed stride).
  std::vector<Eigen::Vector2d> q;
  const std::size_t ring_stride = std::max<std::size_t>(1, ring.size() / 4000);
  for (std::size_t i = 0; i < ring.size(); i += ring_stride) q.emplace_back((ring[i] - c0).dot(e1), (ring[i] - c0).dot(e2));
  const double best_th = MinAreaAngle(q);
  RimRectangle r;
  r.ax = std::cos(best_th) * e1 + std::sin(best_th) * e2;
  r.ay = n.cross(r.ax);
  std::vector<double> xs, ys;
  for (const Vec3d& p : ring) xs.push_back((p - c0).dot(r.ax)), ys.push_back((p - c0).dot(r.ay));
  r.x0 = Quantile(xs, 0.002), r.x1 = Quantile(xs, 0.998), r.y0 = Quantile(ys, 0.002), r.y1 = Quantile(ys, 0.998);
  // Inner edges: the ring's inner boundary on each side, from the side's middle half.
  r.ix0 = SideInner(xs, ys, r, true, true), r.ix1 = SideInner(xs, ys, r, true, false);
  r.iy0 = SideInner(xs, ys, r, false, true), r.iy1 = SideInner(xs, ys, r, false, false);
  return r;
}

// The points of `valid` inside the inner rectangle (5 mm in from its edges)
// that stand below the rim (beyond the plane tolerance), and how far below it.
void PointsBelowRim(const std::vector<Vec3d>& valid, const Vec3d& rim_centre, const Vec3d& n, const RimRectangle& r,
                    const BinDetectConfig& config, std::vector<Vec3d>& inside, std::vector<double>& below) {
  for (const Vec3d& p : valid) {
    const Vec3d d = p - rim_centre;
    const double a = d.dot(r.ax), b = d.dot(r.ay), h = -d.dot(n);
    if (std::abs(a) > 0.5 * (r.ix1 - r.ix0) - 5 || std::abs(b) > 0.5 * (r.iy1 - r.iy0) - 5 || h < config.plane_tolerance_mm) continue;
    inside.push_back(p);
    below.push_back(h);
  }
}

// The floor's bin in the histogram of the depths below the rim: the farthest
// level with config.min_floor_points (two neighbouring bins together, so a
// level split across a bin edge still counts); -1 when none has.
int FloorBin(const std::vector<double>& below, const BinDetectConfig& config) {
  const double hmax = *std::max_element(below.begin(), below.end());
  const int bins = int(hmax / config.histogram_bin_mm) + 1;
  std::vector<int> hist(std::size_t(bins), 0);
  for (double h : below) ++hist[std::size_t(std::min(bins - 1, int(h / config.histogram_bin_mm)))];
  for (int k = bins - 1; k >= 0; --k) {
    const int cnt = hist[std::size_t(k)] + (k > 0 ? hist[std::size_t(k - 1)] : 0);
    if (cnt >= config.min_floor_points) return k;
  }
  return -1;
}

// The bin of rim rectangle r (plane normal n, up), its rim centre at
// rim_centre, its floor `height` below it.
BinModel BinOfRim(const RimRectangle& r, const Vec3d& n, const Vec3d& rim_centre, double height, double wall) {
  BinModel bin;
  bin.T_camera_bin.setIdentity();
  bin.T_camera_bin.linear().col(0) = r.ax;
  bin.T_camera_bin.linear().col(1) = n.cross(r.ax);
  bin.T_camera_bin.linear().col(2) = n;  // up, towards the camera
  bin.T_camera_bin.translation() = rim_centre - height * n;
  bin.inner_size_mm = Vec3d(r.ix1 - r.ix0, r.iy1 - r.iy0, height);
  bin.wall_thickness_mm = std::max(0.0, wall);
  return bin;
}

// Steps 2 and 3 on one ring of rim points: its rectangle, the rim's
// continuity, and the floor inside it.
BinDetectResult FitBinToRing(const std::vector<Vec3d>& ring, const std::vector<Vec3d>& valid, const DepthImage& depth,
                             const CameraIntrinsics& K, const BinDetectConfig& config) {
  BinDetectResult res;
  Vec3d n, c0;
  FitPlane(ring, n, c0, res.rim_rms_mm);
  res.rim_inliers = ring.size();
  // 2. The rim's rectangle: minimum-area bounding rectangle of the ring in the plane.
  const RimRectangle r = FitRimRectangle(ring, n, c0);
  if (!(r.ix1 - r.ix0 > 10 && r.iy1 - r.iy0 > 10)) {
    res.message = "the rim ring has no open inside";
    return res;
  }
  const double wall = 0.25 * ((r.ix0 - r.x0) + (r.x1 - r.ix1) + (r.iy0 - r.y0) + (r.y1 - r.iy1));
  const Vec3d rim_centre = c0 + 0.5 * (r.ix0 + r.ix1) * r.ax + 0.5 * (r.iy0 + r.iy1) * r.ay;
  // A rim is one continuous band at one height: the top faces of a pile (cups
  // heaped on a table) also give a plane near the camera with a gap inside,
  // but their band is broken by gaps down to what lies below.
  res.rim_coverage = RimCoverage(depth, K, c0, n, r.ax, r.ay, {r.x0, r.x1, r.y0, r.y1}, {r.ix0, r.ix1, r.iy0, r.iy1},
                                 config.plane_tolerance_mm);
  if (res.rim_coverage < config.min_rim_coverage) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "the nearest plane's ring is no continuous rim (%.0f %% of its band at its height, %.0f %% needed)",
                  100 * res.rim_coverage, 100 * config.min_rim_coverage);
    res.message = buf;
    return res;
  }
  // 3. The floor: the farthest well-populated level below the rim inside the inner rectangle.
  std::vector<Vec3d> inside;
  std::vector<double> below;
  PointsBelowRim(valid, rim_centre, n, r, config, inside, below);
  if (double(inside.size()) < config.min_floor_points) {
    res.message = "no floor visible inside the rim";
    return res;
  }
  const int floor_bin = FloorBin(below, config);
  if (floor_bin < 0) {
    res.message = "no floor level with enough points";
    return res;
  }
  const double level = (floor_bin + 0.5) * config.histogram_bin_mm;
  std::vector<Vec3d> floor_pts;
  for (std::size_t i = 0; i < inside.size(); ++i)
    if (std::abs(below[i] - level) <= config.histogram_bin_mm + config.plane_tolerance_mm) floor_pts.push_back(inside[i]);
  Vec3d fn, fc;
  FitPlane(floor_pts, fn, fc, res.floor_rms_mm);
  res.floor_inliers = floor_pts.size();
  const double height = -(fc - rim_centre).dot(n);
  // A bin's walls stand high over its opening; a ring a few mm above what it
  // bounds is a step (the top face of a part tilted in a pile, a tray's lip).
  if (height < config.min_wall_height_rel * std::min(r.ix1 - r.ix0, r.iy1 - r.iy0)) {
    char why[160];
    std::snprintf(why, sizeof why, "the ring stands %.0f mm above what it bounds (%.0f x %.0f mm): a step, no bin's walls",
                  height, r.ix1 - r.ix0, r.iy1 - r.iy0);
    res.message = why;
    return res;
  }
  const BinModel bin = BinOfRim(r, n, rim_centre, height, wall);
  res.bin = bin;
  char buf[160];
  std::snprintf(buf, sizeof buf, "bin %.0f x %.0f x %.0f mm, rim %zu points (rms %.2f mm), floor %zu points (rms %.2f mm)",
                bin.inner_size_mm.x(), bin.inner_size_mm.y(), bin.inner_size_mm.z(), res.rim_inliers, res.rim_rms_mm,
                res.floor_inliers, res.floor_rms_mm);
  res.message = buf;
  return res;
}

// Points inside the bin's inner footprint standing clear of its floor: what
// the bin holds.
std::size_t PointsHeld(const BinModel& bin, const std::vector<Vec3d>& valid, double tol_mm) {
  const Pose3d T_bin_camera = bin.T_camera_bin.inverse();
  std::size_t n = 0;
  for (const Vec3d& p : valid) {
    const Vec3d q = T_bin_camera * p;
    n += std::abs(q.x()) < 0.5 * bin.inner_size_mm.x() && std::abs(q.y()) < 0.5 * bin.inner_size_mm.y() &&
         q.z() > 2 * tol_mm && q.z() < bin.inner_size_mm.z();
  }
  return n;
}

// Steps 2 and 3 with the rim on the plane through plane_p with normal
// plane_n: its ring among `near`, the bin that ring bounds, and failing that
// the bins in the plane's openings (several bins in view).
BinDetectResult BinOnRimPlane(const Vec3d& plane_n, const Vec3d& plane_p, const std::vector<Vec3d>& near,
                              const std::vector<Vec3d>& valid, const DepthImage& depth, const CameraIntrinsics& K, int s,
                              const BinDetectConfig& config) {
  BinDetectResult res;
  std::vector<Vec3d> ring;
  for (const Vec3d& p : near)
    if (std::abs((p - plane_p).dot(plane_n)) <= config.plane_tolerance_mm) ring.push_back(p);
  if (double(ring.size()) < config.min_ring_fraction * double(valid.size())) {
    res.message = "the nearest plane holds too few points to be a bin rim";
    return res;
  }
  if (double(ring.size()) > 0.6 * double(valid.size())) {
    res.message = "one plane fills most of the view: no bin rim";
    return res;
  }
  res = FitBinToRing(ring, valid, depth, K, config);
  if (res.bin) return res;
  // Several bins in view (a kitting rack): their rims share the plane, and
  // the plane's ring is none of them. The ring around each opening of the
  // plane is tried alone; when two or more are bins (FitBinToRing: walls at
  // least min_wall_height_rel of their shorter side high), all are listed and the
  // one holding the most points above its floor is taken (the parts' models
  // choose better: LayeredSearch). Otherwise the whole ring's reason stands:
  // one ring alone is no rack, and no more a bin than the whole was.
  Vec3d rim_n, rim_c;
  double rim_rms = 0;
  FitPlane(ring, rim_n, rim_c, rim_rms);
  std::vector<std::pair<BinDetectResult, std::size_t>> found;
  for (const std::vector<Vec3d>& around :
       pick_internal::RimOpenings(depth, K, s, config.pixels, rim_n, rim_c, config.plane_tolerance_mm,
                                  config.opening_ring_mm, config.max_opening_mm)) {
    if (double(around.size()) < 0.25 * config.min_ring_fraction * double(valid.size())) break;
    BinDetectResult r = FitBinToRing(around, valid, depth, K, config);
    if (!r.bin) continue;
    const Vec3d size = r.bin->inner_size_mm;
    // A gap between a rack and what stands beside it is long and narrow.
    if (std::max(size.x(), size.y()) > config.max_opening_aspect * std::min(size.x(), size.y())) continue;
    const std::size_t held = PointsHeld(*r.bin, valid, config.plane_tolerance_mm);
    found.emplace_back(std::move(r), held);
  }
  if (found.empty()) return res;  // one bin alone is found so: its own ring passed every test a bin's does
  std::stable_sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  BinDetectResult held = found.front().first;
  for (const auto& [r, n] : found) held.bins_in_view.push_back(*r.bin);
  held.message += "; the one of " + std::to_string(found.size()) + " bins in view holding the most";
  return held;
}

// RANSAC: the plane with the most of `cand` within plane_tolerance_mm, its
// normal within acos(cos_tilt) of the optical axis (n of either sign, p a
// point on it); count 0 when none was drawn.
struct FacingPlane {
  std::size_t count = 0;
  Vec3d n = Vec3d::Zero(), p = Vec3d::Zero();
};
FacingPlane LargestFacingPlane(const std::vector<Vec3d>& cand, double cos_tilt, const BinDetectConfig& config,
                               std::uint64_t seed) {
  FacingPlane best;
  std::mt19937 rng(static_cast<std::mt19937::result_type>(seed));
  std::uniform_int_distribution<std::size_t> pick(0, cand.size() - 1);
  for (int it = 0; it < config.ransac_iterations; ++it) {
    const Vec3d &a = cand[pick(rng)], &b = cand[pick(rng)], &c = cand[pick(rng)];
    Vec3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-9) continue;
    n.normalize();
    if (std::abs(n.z()) < cos_tilt) continue;
    std::size_t count = 0;
    for (const Vec3d& q : cand) count += std::abs((q - a).dot(n)) <= config.plane_tolerance_mm;
    if (count > best.count) best = {count, n, a};
  }
  return best;
}

// Candidate rim planes from the levels of what the camera sees: the largest
// plane facing it (RANSAC, within max_tilt_deg) gives "up"; the heights of
// the points along it are histogrammed (histogram_bin_mm), and every level
// holding at least min_ring_fraction / 2 of them, other than that plane
// itself, is refitted (least squares over its points) and returned, nearest
// to the camera first, at most rim_levels_tried of them.
std::vector<std::pair<Vec3d, Vec3d>> RimLevels(const std::vector<Vec3d>& valid, const BinDetectConfig& config) {
  // Every point counts: a wall seen edge-on spreads over all heights and
  // makes no level.
  const std::vector<Vec3d>& facing = valid;
  const double cos_tilt = std::cos(config.max_tilt_deg * M_PI / 180.0);
  if (facing.size() < 100) return {};
  // The largest facing plane.
  std::vector<Vec3d> cand;
  const std::size_t stride = std::max<std::size_t>(1, facing.size() / 20000);
  for (std::size_t i = 0; i < facing.size(); i += stride) cand.push_back(facing[i]);
  const FacingPlane largest = LargestFacingPlane(cand, cos_tilt, config, config.seed + 1);
  if (largest.count == 0) return {};
  Vec3d up = largest.n.z() < 0 ? largest.n : Vec3d(-largest.n), base = largest.p;  // up: towards the camera
  {  // refined by least squares over its inliers: a degree off tilts a rim 300 mm away by 5 mm
    std::vector<Vec3d> on;
    for (const Vec3d& p : facing)
      if (std::abs((p - base).dot(up)) <= config.plane_tolerance_mm) on.push_back(p);
    double rms = 0;
    Vec3d n, c;
    FitPlane(on, n, c, rms);
    up = n, base = c;  // FitPlane's normal points towards the camera
  }
  // Levels above and below it.
  std::vector<double> h;
  h.reserve(facing.size());
  double lo = 0, hi = 0;
  for (const Vec3d& p : facing) {
    h.push_back((p - base).dot(up));
    lo = std::min(lo, h.back()), hi = std::max(hi, h.back());
  }
  const double bin_mm = config.histogram_bin_mm;
  const int bins = int((hi - lo) / bin_mm) + 2;
  if (bins > 200000) return {};
  std::vector<int> hist(std::size_t(bins), 0);
  for (double x : h) ++hist[std::size_t((x - lo) / bin_mm)];
  const double need = 0.5 * config.min_ring_fraction * double(valid.size());
  std::vector<std::pair<Vec3d, Vec3d>> out;
  for (int k = bins - 1; k >= 0 && int(out.size()) < config.rim_levels_tried; --k) {
    const int here = hist[std::size_t(k)] + (k > 0 ? hist[std::size_t(k - 1)] : 0);
    const int above = k + 1 < bins ? hist[std::size_t(k + 1)] + hist[std::size_t(k)] : 0;
    if (here < need || here < above) continue;  // not a level, or not its peak
    const double level = lo + (k + 0.0) * bin_mm;
    if (std::abs(level) < 2 * config.plane_tolerance_mm) continue;  // the largest plane itself: a floor or a table
    std::vector<Vec3d> on;
    for (std::size_t i = 0; i < facing.size(); ++i)
      if (std::abs(h[i] - level) <= config.plane_tolerance_mm) on.push_back(facing[i]);
    Vec3d n, c;
    double rms = 0;
    FitPlane(on, n, c, rms);
    out.emplace_back(n, c);
    k -= int(std::ceil(2 * config.plane_tolerance_mm / bin_mm));  // the next level lies clear of this one
  }
  return out;
}

}  // namespace

TriangleMesh MakeBinMesh(const BinModel& bin) {
  TriangleMesh mesh;
  const float sx = float(bin.inner_size_mm.x()), sy = float(bin.inner_size_mm.y()), sz = float(bin.inner_size_mm.z());
  const float t = float(bin.wall_thickness_mm), ft = float(bin.floor_thickness_mm);
  AppendBox(mesh, Vec3f(-sx / 2 - t, -sy / 2 - t, -ft), Vec3f(sx / 2 + t, sy / 2 + t, 0));
  AppendBox(mesh, Vec3f(sx / 2, -sy / 2 - t, 0), Vec3f(sx / 2 + t, sy / 2 + t, sz));
  AppendBox(mesh, Vec3f(-sx / 2 - t, -sy / 2 - t, 0), Vec3f(-sx / 2, sy / 2 + t, sz));
  AppendBox(mesh, Vec3f(-sx / 2, sy / 2, 0), Vec3f(sx / 2, sy / 2 + t, sz));
  AppendBox(mesh, Vec3f(-sx / 2, -sy / 2 - t, 0), Vec3f(sx / 2, -sy / 2, sz));
  return mesh;
}

BinDetectResult DetectBin(const DepthImage& depth, const CameraIntrinsics& K, const BinDetectConfig& config) {
  BinDetectResult res;
  if (depth.width != K.width || depth.height != K.height || depth.data.size() != std::size_t(depth.width) * depth.height)
    throw InputError("depth", "depth image is " + std::to_string(depth.width) + "x" + std::to_string(depth.height) +
                                  " but the intrinsics are for " + std::to_string(K.width) + "x" + std::to_string(K.height));
  int s = 1;
  while (config.max_pixels > 0 &&
         std::size_t((depth.width + s - 1) / s) * std::size_t((depth.height + s - 1) / s) > config.max_pixels)
    ++s;
  // Back-projected as BackProject does it, every s-th pixel.
  std::vector<Vec3d> valid;
  const double ifx = 1.0 / K.fx, ify = 1.0 / K.fy;
  for (int v = 0; v < depth.height; v += s)
    for (int u = 0; u < depth.width; u += s) {
      const float z = depth.at(u, v);
      if (!(z > 0) || !std::isfinite(z)) continue;
      if (config.pixels && !config.pixels->Contains(u, v)) continue;
      valid.push_back(Vec3f(float((u - K.cx) * z * ifx), float((v - K.cy) * z * ify), z).cast<double>());
    }
  if (valid.size() < 100) {
    res.message = "fewer than 100 valid depth pixels";
    return res;
  }
  // 1. The rim: a RANSAC plane over the nearest points.
  std::vector<double> zs;
  zs.reserve(valid.size());
  for (const Vec3d& p : valid) zs.push_back(p.z());
  const double z_cut = Quantile(zs, config.nearest_fraction);
  std::vector<Vec3d> near;
  for (const Vec3d& p : valid)
    if (p.z() <= z_cut) near.push_back(p);
  const std::size_t stride = std::max<std::size_t>(1, near.size() / 20000);
  std::vector<Vec3d> cand;
  for (std::size_t i = 0; i < near.size(); i += stride) cand.push_back(near[i]);
  if (cand.size() < 3) {
    res.message = "too few points near the camera";
    return res;
  }
  const double cos_tilt = std::cos(config.max_tilt_deg * M_PI / 180.0);
  const FacingPlane nearest = LargestFacingPlane(cand, cos_tilt, config, config.seed);
  const std::size_t best_count = nearest.count;
  const Vec3d best_n = nearest.n, best_p = nearest.p;
  if (best_count == 0) {
    res.message = "no plane facing the camera among the nearest points";
    return res;
  }
  BinDetectResult first = BinOnRimPlane(best_n, best_p, near, valid, depth, K, s, config);
  if (first.bin) return first;
  // A wall or a rack behind the bins can stand nearer than their rims and
  // fill the nearest points: the levels of the surfaces facing the camera,
  // measured up from the largest of them (a table, a floor), are tried as
  // the rim instead, nearest first.
  for (const auto& [n, p] : RimLevels(valid, config)) {
    BinDetectResult r = BinOnRimPlane(n, p, valid, valid, depth, K, s, config);
    if (r.bin) {
      r.message += "; its rim at the " + std::string("level of the surfaces facing the camera (the nearest points were not on it)");
      return r;
    }
  }
  return first;
}

}  // namespace binpick

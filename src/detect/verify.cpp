// Hypothesis verification: how well does the scene explain the model at this
// pose? The model points expected visible (nearest trained view, front-facing,
// inside the image) are compared with the measured depth along their pixel
// ray: within the tolerance (and with agreeing normals) they are explained;
// where the scene is farther, the model would block the camera's view of a
// measured surface (a free-space violation); where it is nearer, the point is
// occluded and neutral.
#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>

#include "detect/internal.hpp"

namespace binpick {
namespace {

// Sorts `v` and drops repeats, as std::sort + std::unique do. The claimed
// cells of one pose lie in a small window of the image, and every explained
// model point pushes its cell (several per cell): a bitmap over the window
// replaces the sort, which took 5 % of a bin's detection.
void SortUniqueCells(std::vector<std::uint32_t>& v) {
  if (v.size() < 2) return;
  const auto [lo_it, hi_it] = std::minmax_element(v.begin(), v.end());
  const std::uint32_t lo = *lo_it;
  const std::size_t range = std::size_t(*hi_it - lo) + 1;
  if (range > 256 * v.size()) {  // sparse: the sort is cheaper
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    return;
  }
  thread_local std::vector<std::uint64_t> bits;
  bits.assign((range + 63) / 64, 0);
  for (std::uint32_t x : v) bits[(x - lo) >> 6] |= std::uint64_t(1) << ((x - lo) & 63);
  v.clear();
  for (std::size_t w = 0; w < bits.size(); ++w)
    for (std::uint64_t word = bits[w]; word; word &= word - 1)
      v.push_back(lo + std::uint32_t(w * 64 + std::size_t(std::countr_zero(word))));
}

}  // namespace

namespace detect_internal {

Vec3f ModelCentre(const PartModel& model) {
  Vec3f c = Vec3f::Zero();
  if (model.samples.empty()) return c;
  for (const Vec3f& p : model.samples.positions) c += p;
  return c / float(model.samples.size());
}

const std::vector<std::uint32_t>& VisibleSamples(const PartModel& model, const Mat3f& R_camera_object,
                                                 const Vec3f& to_camera, std::vector<std::uint32_t>& all_storage) {
  const auto& views = model.views;
  if (!views.view_dirs.empty() && views.visible.size() == views.view_dirs.size()) {
    const Vec3f dir_obj = R_camera_object.transpose() * to_camera;
    std::size_t best = 0;
    float best_dot = -2;
    for (std::size_t v = 0; v < views.view_dirs.size(); ++v) {
      const float d = views.view_dirs[v].dot(dir_obj);
      if (d > best_dot) {
        best_dot = d;
        best = v;
      }
    }
    return views.visible[best];
  }
  if (all_storage.size() != model.samples.size()) {
    all_storage.resize(model.samples.size());
    std::iota(all_storage.begin(), all_storage.end(), 0u);
  }
  return all_storage;
}

int MinExpected(const PartModel& model, const DetectConfig& config) {
  int need = std::max(1, config.verify.min_expected_points);
  const auto& vis = model.views.visible;
  if (!vis.empty()) {
    std::vector<std::size_t> sizes;
    sizes.reserve(vis.size());
    for (const auto& v : vis) sizes.push_back(v.size());
    std::nth_element(sizes.begin(), sizes.begin() + sizes.size() / 2, sizes.end());
    need = std::max(need, int(config.verify.min_expected_view_fraction * double(sizes[sizes.size() / 2])));
  }
  return need;
}

int ClaimCellPixels(const OrganizedScene& scene, double step_mm) {
  const double px = step_mm * scene.K.fx / std::max(scene.median_depth_mm, 1.0);
  return std::clamp(int(std::lround(px)), 1, 16);
}


// A pose whose explained points all lie on one plane while the model expects
// a good share of its visible surface off that plane is a flat-patch match
// (a part "sunk" into a floor or wall with one face coplanar). Returns the
// factor (0..1] applied to the score.
double PlanarOnlyFactor(const std::vector<Vec3f>& expected_normals, const std::vector<Vec3f>& explained_normals) {
  if (explained_normals.empty() || expected_normals.empty()) return 1.0;
  Vec3f mean = Vec3f::Zero();
  for (const Vec3f& n : explained_normals) mean += n;
  if (!(mean.norm() > 1e-6f)) return 1.0;
  mean.normalize();
  const float c = std::cos(float(30.0 * M_PI / 180.0));
  auto off_fraction = [&](const std::vector<Vec3f>& ns) {
    std::size_t off = 0;
    for (const Vec3f& n : ns) off += n.dot(mean) < c;
    return double(off) / double(ns.size());
  };
  const double expected_off = off_fraction(expected_normals);
  if (expected_off < 0.15) return 1.0;  // the visible part is itself mostly flat
  const double ratio = off_fraction(explained_normals) / expected_off;
  return std::clamp(ratio / 0.5, 0.0, 1.0);
}

}  // namespace detect_internal

namespace {

// The model's silhouette on a grid of image cells (`cell` pixels a side, cell
// (0, 0)'s corner at pixel (u0, v0)): per cell the nearest sample's depth
// (kEmptyCell where none), the surface seen there (its normal, cosine
// towards the camera and point), and whether it is inside the silhouette.
struct SilhouetteGrid {
  int cell = 0, u0 = 0, v0 = 0, gw = 0, gh = 0;
  std::vector<float> zmin, front_cos;
  std::vector<Vec3f> front_normal, front_point;
  std::vector<std::uint8_t> inside;

  std::size_t At(int gx, int gy) const { return std::size_t(gy) * std::size_t(gw) + std::size_t(gx); }
};
constexpr float kEmptyCell = std::numeric_limits<float>::infinity();

// The samples at pose T (camera frame) and their pixels; false when the part
// reaches behind the camera.
bool ProjectSamples(const PartModel& model, const Pose3f& T, const CameraIntrinsics& K, std::vector<Vec3f>& pts,
                    std::vector<Eigen::Vector2f>& uv) {
  const float fx = float(K.fx), fy = float(K.fy), cx = float(K.cx), cy = float(K.cy);
  pts.resize(model.samples.size());
  uv.resize(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    pts[i] = T * model.samples.positions[i];
    if (!(pts[i].z() > 0)) return false;
    const float u = fx * pts[i].x() / pts[i].z() + cx, v = fy * pts[i].y() / pts[i].z() + cy;
    uv[i] = Eigen::Vector2f(u, v);
  }
  return true;
}

// The grid over the pixels uv with a margin of 3 cells, each sample's cell
// (cell_of) and the cells' nearest depths; false when it would be empty or
// over 4 million cells.
bool NearestDepths(const std::vector<Vec3f>& pts, const std::vector<Eigen::Vector2f>& uv, int cell,
                   SilhouetteGrid& g, std::vector<std::uint32_t>& cell_of) {
  float umin = 1e30f, vmin = 1e30f, umax = -1e30f, vmax = -1e30f;
  for (const Eigen::Vector2f& p : uv) {
    const float u = p.x(), v = p.y();
    umin = std::min(umin, u), umax = std::max(umax, u), vmin = std::min(vmin, v), vmax = std::max(vmax, v);
  }
  constexpr int kMargin = 3;
  g.cell = cell;
  g.u0 = int(std::floor(umin)) - kMargin * cell, g.v0 = int(std::floor(vmin)) - kMargin * cell;
  g.gw = int(std::ceil((umax - float(g.u0)) / float(cell))) + kMargin + 1;
  g.gh = int(std::ceil((vmax - float(g.v0)) / float(cell))) + kMargin + 1;
  if (g.gw <= 0 || g.gh <= 0 || std::int64_t(g.gw) * g.gh > 4'000'000) return false;
  g.zmin.assign(std::size_t(g.gw) * g.gh, kEmptyCell);
  cell_of.resize(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const int gx = std::clamp(int((uv[i].x() - float(g.u0)) / float(cell)), 0, g.gw - 1);
    const int gy = std::clamp(int((uv[i].y() - float(g.v0)) / float(cell)), 0, g.gh - 1);
    cell_of[i] = std::uint32_t(g.At(gx, gy));
    g.zmin[cell_of[i]] = std::min(g.zmin[cell_of[i]], pts[i].z());
  }
  return true;
}

// The surface seen at each cell: of the samples near its front depth, the
// one facing the camera most (a face's sample rather than its rim's).
void FrontSurfaces(const PartModel& model, const Mat3f& R, const std::vector<Vec3f>& pts,
                   const std::vector<std::uint32_t>& cell_of, SilhouetteGrid& g) {
  g.front_normal.assign(g.zmin.size(), Vec3f::Zero());
  g.front_cos.assign(g.zmin.size(), -2.f);
  g.front_point.assign(g.zmin.size(), Vec3f::Zero());
  const float near_band = 0.5f * float(model.sampling_step);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const std::uint32_t c = cell_of[i];
    if (pts[i].z() > g.zmin[c] + near_band) continue;
    const Vec3f n = R * model.samples.normals[i];
    const float facing = -n.dot(pts[i].normalized());
    if (facing > g.front_cos[c]) g.front_cos[c] = facing, g.front_normal[c] = n, g.front_point[c] = pts[i];
  }
}

// The silhouette: the cells with a sample, and the single empty cells
// between two of them (in a row or a column).
void FillSilhouette(SilhouetteGrid& g) {
  g.inside.assign(g.zmin.size(), 0);
  for (std::size_t k = 0; k < g.zmin.size(); ++k) g.inside[k] = g.zmin[k] < kEmptyCell;
  const auto full = [&](int gx, int gy) { return g.zmin[g.At(gx, gy)] < kEmptyCell; };
  for (int gy = 1; gy + 1 < g.gh; ++gy)
    for (int gx = 1; gx + 1 < g.gw; ++gx)
      if (g.zmin[g.At(gx, gy)] == kEmptyCell &&
          ((full(gx - 1, gy) && full(gx + 1, gy)) || (full(gx, gy - 1) && full(gx, gy + 1))))
        g.inside[g.At(gx, gy)] = 1;
}

// Measured depth over a cell's pixels (0 = too few measured): the mean of
// those within `tol` of their median. A median alone snaps to the sensor's
// depth quantisation (about 3 mm for a Kinect at 1 m). `buf` is scratch.
float CellDepth(const OrganizedScene& scene, const SilhouetteGrid& g, int gx, int gy, float tol,
                std::vector<float>& buf) {
  const int W = scene.depth.width, H = scene.depth.height, cell = g.cell;
  buf.clear();
  const int pu = g.u0 + gx * cell, pv = g.v0 + gy * cell;
  for (int v = std::max(0, pv); v < std::min(H, pv + cell); ++v)
    for (int u = std::max(0, pu); u < std::min(W, pu + cell); ++u) {
      const float z = scene.depth.at(u, v);
      if (z > 0 && std::isfinite(z)) buf.push_back(z);
    }
  // A quarter of the cell suffices: a steep wall or a metal face drops
  // half its pixels, and the rest still give its depth.
  if (buf.size() < 2 || buf.size() * 4 < std::size_t(cell) * std::size_t(cell)) return 0.f;
  std::nth_element(buf.begin(), buf.begin() + buf.size() / 2, buf.end());
  const float median = buf[buf.size() / 2];
  double sum = 0;
  int n = 0;
  for (float z : buf)
    if (std::abs(z - median) <= tol) sum += z, ++n;
  return float(sum / n);
}

// The ray (z = 1) through a cell's centre.
Vec3f CellRay(const CameraIntrinsics& K, const SilhouetteGrid& g, int gx, int gy) {
  const float fx = float(K.fx), fy = float(K.fy), cx = float(K.cx), cy = float(K.cy);
  const float u = float(g.u0) + (float(gx) + 0.5f) * float(g.cell);
  const float v = float(g.v0) + (float(gy) + 0.5f) * float(g.cell);
  return Vec3f((u - cx) / fx, (v - cy) / fy, 1.f);
}

// What a probe from outline cell (gx, gy) to the cell (bx, by) two cells out
// finds: nothing judged (the outline or the probe not measured, the outline
// not seen at the face's depth, the probe's ray along the face), the scene
// flush with the face's plane, a step down from it, or something nearer.
enum class Probe { kUnjudged, kFlush, kStep, kNearer };
Probe ProbeOutward(const OrganizedScene& scene, const SilhouetteGrid& g, int gx, int gy, int bx, int by, float tol,
                   float flush_tol, std::vector<float>& buf) {
  const std::size_t c = g.At(gx, gy);
  const float z_in = CellDepth(scene, g, gx, gy, tol, buf);
  if (!(z_in > 0)) return Probe::kUnjudged;
  // The face's depth at the cell's centre (a steep face spans many
  // millimetres of depth across one cell; its nearest sample does not
  // stand for the cell's measured mean).
  const Vec3f& n = g.front_normal[c];
  const Vec3f r_in = CellRay(scene.K, g, gx, gy);
  const float denom_in = n.dot(r_in);
  const float z_face = std::abs(denom_in) < 1e-3f ? g.zmin[c] : n.dot(g.front_point[c]) / denom_in;
  if (std::abs(z_in - z_face) > tol) return Probe::kUnjudged;  // the outline itself is not seen
  const float z_out = CellDepth(scene, g, bx, by, tol, buf);
  if (!(z_out > 0)) return Probe::kUnjudged;
  // The measured surface at the outline, continued to the probe in the
  // plane of the model's face there (the pose's tilt fitted over the
  // whole face; the measured depth anchors it).
  const Vec3f P = r_in * z_in;
  const Vec3f r = CellRay(scene.K, g, bx, by);
  const float denom = n.dot(r);
  if (std::abs(denom) < 1e-3f) return Probe::kUnjudged;
  const float z_plane = n.dot(P) / denom;
  const float dz = z_out - z_plane;
  if (std::abs(dz) <= flush_tol) return Probe::kFlush;
  return dz > 0 ? Probe::kStep : Probe::kNearer;
}

}  // namespace

OutlineContrast MeasureOutlineContrast(const OrganizedScene& scene, const PartModel& model,
                                       const Pose3d& T_camera_object, const DetectConfig& config) {
  OutlineContrast out;
  if (model.samples.empty() || scene.depth.empty()) return out;
  const Pose3f T = T_camera_object.cast<float>();
  const Vec3f centre = T * detect_internal::ModelCentre(model);
  if (!(centre.z() > 0)) return out;
  // Cells of about 1.5 sampling steps at the part's depth: the projected
  // samples (about a step apart on the surface, closer where it is tilted)
  // leave few cells of the part's silhouette empty; single gaps are closed.
  const float step_px = float(model.sampling_step) * float(scene.K.fx) / centre.z();
  const int cell = std::clamp(int(std::lround(1.5f * step_px)), 2, 24);
  std::vector<Vec3f> pts;
  std::vector<Eigen::Vector2f> uv;
  if (!ProjectSamples(model, T, scene.K, pts, uv)) return out;  // the part reaches behind the camera
  SilhouetteGrid g;
  std::vector<std::uint32_t> cell_of;
  if (!NearestDepths(pts, uv, cell, g, cell_of)) return out;
  FrontSurfaces(model, T.linear(), pts, cell_of, g);
  FillSilhouette(g);
  const float tol = float(config.verify.tolerance_rel * model.sampling_step);
  const float flush_tol = float(detect_internal::FlushTolerance(config, model.sampling_step));
  // Faces seen up to the incidence verification scores (a bin's wall seen
  // at 70 deg holds a ring laid into it as well as a floor does).
  const float cos_grazing = std::cos(float(config.verify.max_incidence_deg * M_PI / 180.0));
  constexpr int kDx[4] = {1, -1, 0, 0}, kDy[4] = {0, 0, 1, -1};
  std::vector<float> buf;
  for (int gy = 2; gy + 2 < g.gh; ++gy)
    for (int gx = 2; gx + 2 < g.gw; ++gx) {
      const std::size_t c = g.At(gx, gy);
      if (g.zmin[c] == kEmptyCell || g.front_cos[c] < cos_grazing) continue;  // no face here, or seen edge-on
      for (int d = 0; d < 4; ++d) {
        // Probe two cells out, past the mixed pixels of the outline itself.
        const int ax = gx + kDx[d], ay = gy + kDy[d], bx = gx + 2 * kDx[d], by = gy + 2 * kDy[d];
        if (g.inside[g.At(ax, ay)] || g.inside[g.At(bx, by)]) continue;
        ++out.outline;
        switch (ProbeOutward(scene, g, gx, gy, bx, by, tol, flush_tol, buf)) {
          case Probe::kUnjudged: break;
          case Probe::kFlush: ++out.flush; break;
          case Probe::kStep: ++out.step; break;
          case Probe::kNearer: ++out.nearer; break;
        }
      }
    }
  return out;
}

namespace detect_internal {

double FloorPenetration(const PartModel& model, const Pose3d& T_camera_object, const Floor3d& floor) {
  double deepest = 0;
  for (const Vec3f& p : model.samples.positions)
    deepest = std::max(deepest, floor.offset - floor.up.dot(T_camera_object * p.cast<double>()));
  return deepest;
}

bool OutlineContinuesFlush(const OrganizedScene& scene, const PartModel& model, const Pose3d& T_camera_object,
                           const DetectConfig& config) {
  if (!(config.verify.max_flush_outline_fraction < 1)) return false;
  // A part thinner than twice the flush tolerance lying on a surface looks
  // flush at its true pose: the rule cannot tell it from a face in the floor.
  const double thickness = double(model.bbox_size.minCoeff());
  if (thickness < 2 * detect_internal::FlushTolerance(config, model.sampling_step)) return false;
  const OutlineContrast c = MeasureOutlineContrast(scene, model, T_camera_object, config);
  const int judged = c.flush + c.step;
  if (judged < config.verify.min_outline_probes || double(judged) < 0.25 * double(c.outline)) return false;
  return double(c.flush) > config.verify.max_flush_outline_fraction * double(judged);
}

}  // namespace detect_internal

using namespace detect_internal;

VerifyResult VerifyOrganized(const OrganizedScene& scene, const PartModel& model, const Pose3d& T_camera_object,
                             const DetectConfig& config) {
  VerifyResult r;
  const Pose3f T = T_camera_object.cast<float>();
  const Mat3f R = T.linear();
  std::vector<std::uint32_t> all;
  const Vec3f centre = ModelCentre(model);
  const auto& visible = VisibleSamples(model, R, -(T * centre).normalized(), all);
  const float tol = float(config.verify.tolerance_rel * model.sampling_step);
  const float cos_normal = float(std::cos(config.verify.normal_deg * M_PI / 180.0));
  const float cos_incidence = float(std::cos(config.verify.max_incidence_deg * M_PI / 180.0));
  const float fx = float(scene.K.fx), fy = float(scene.K.fy), cx = float(scene.K.cx), cy = float(scene.K.cy);
  const int W = scene.depth.width, H = scene.depth.height;
  const int cell = scene.claim_cell_px > 0 ? scene.claim_cell_px : ClaimCellPixels(scene, model.sampling_step);
  const int cells_w = (W + cell - 1) / cell;
  const double centre_z = std::max(1.0, double((T * centre).z()));
  const int radius = std::clamp(
      std::max(config.verify.pixel_radius, int(std::lround(config.verify.pixel_radius_min_mm * scene.K.fx / centre_z))), 0, 8);
  int violations = 0, occluded = 0, facing = 0;
  double weighted_explained = 0;
  const double outside_weight = std::clamp(config.verify.outside_box_weight, 0.0, 1.0);
  std::vector<Vec3f> expected_normals, explained_normals;
  for (std::uint32_t i : visible) {
    if (i >= model.samples.size()) continue;
    const Vec3f p = T * model.samples.positions[i];
    const Vec3f n = R * model.samples.normals[i];
    if (!(p.z() > 0) || n.dot(p) > -cos_incidence * p.norm()) continue;  // behind, back-facing or grazing
    ++facing;
    const int u = int(std::lround(fx * p.x() / p.z() + cx));
    const int v = int(std::lround(fy * p.y() / p.z() + cy));
    if (u < 0 || v < 0 || u >= W || v >= H) continue;
    // The pixel and its neighbours within `radius`: a projection off by a
    // pixel (pose quantisation, mixed pixels at the part's rim) must not turn
    // a true surface into free space.
    // Something in front at the pixel itself is an occlusion whatever the
    // neighbours show (a thin feature standing on the surface); the point is
    // measured (expected, occluded), not unknown: skipping it had a disc half
    // under a plate fail verify.min_measured_fraction and report nothing occluded.
    const float z0 = scene.depth.at(u, v);
    const bool centre_nearer = z0 > 0 && std::isfinite(z0) && z0 - p.z() < -tol;
    bool any_valid = centre_nearer, explained = false, explained_outside = false, nearer = centre_nearer,
         farther_only = !centre_nearer;
    for (int dv = -radius; dv <= radius && !explained && !centre_nearer; ++dv)
      for (int du = -radius; du <= radius; ++du) {
        const int uu = u + du, vv = v + dv;
        if (uu < 0 || vv < 0 || uu >= W || vv >= H) continue;
        const float zs = scene.depth.at(uu, vv);
        if (!(zs > 0) || !std::isfinite(zs)) continue;  // no measurement: unknown
        any_valid = true;
        const float dz = zs - p.z();
        if (std::abs(dz) <= tol) {
          farther_only = false;
          const Vec3f& ns = scene.normals.at(uu, vv);
          if (std::isfinite(ns.x()) && ns.dot(n) < cos_normal) continue;  // a different surface
          if (!scene.in_box.empty() && !scene.in_box.at(uu, vv)) {
            explained_outside = true;  // keep looking for a pixel inside the box
            continue;
          }
          explained = true;
          break;
        }
        if (dz < -tol) nearer = true, farther_only = false;
      }
    if (!any_valid) continue;
    ++r.expected;
    expected_normals.push_back(n);
    if (explained) {
      ++r.explained;
      weighted_explained += 1.0;
      explained_normals.push_back(n);
      r.claimed.push_back(std::uint32_t((v / cell) * cells_w + u / cell));
    } else if (explained_outside) {
      weighted_explained += outside_weight;  // supports the score, claims nothing
    } else if (nearer) {
      ++occluded;
    } else if (farther_only) {
      ++violations;
    }
  }
  // Too little of the facing surface measured (outside the image, no depth):
  // not enough evidence either way.
  if (r.expected < MinExpected(model, config) || double(r.expected) < config.verify.min_measured_fraction * double(facing)) {
    r.claimed.clear();
    r.explained = 0;
    return r;
  }
  r.visible_fraction = double(r.explained) / r.expected;
  r.free_space_violation = double(violations) / r.expected;
  r.occluded_fraction = double(occluded) / r.expected;
  const double credit = std::clamp(config.verify.occlusion_credit, 0.0, 1.0);
  const double denominator = std::max(1.0, double(r.expected) - credit * double(occluded));
  r.score = std::clamp((weighted_explained - config.verify.free_space_weight * double(violations)) / denominator, 0.0, 1.0) *
            PlanarOnlyFactor(expected_normals, explained_normals) *
            std::min(1.0, double(r.expected) / (std::max(1e-3, config.verify.full_coverage_fraction) * double(facing)));
  // A face laid into a larger surface (a ring's top face fitted into the bin
  // floor, its body below it, hidden): the scene continues flush past the
  // outline where a real part ends in a depth step.
  if (r.score >= config.min_score && OutlineContinuesFlush(scene, model, T_camera_object, config)) {
    r.score = 0;
    r.outline_flush = true;
  }
  SortUniqueCells(r.claimed);
  return r;
}

VerifyResult VerifyCloud(const ScenePoints& scene, const SceneKdTree& tree, const PartModel& model,
                         const Pose3d& T_camera_object, const DetectConfig& config) {
  VerifyResult r;
  const Pose3f T = T_camera_object.cast<float>();
  const Mat3f R = T.linear();
  std::vector<std::uint32_t> all;
  const Vec3f& to_sensor = scene.towards_sensor;
  const auto& visible = VisibleSamples(model, R, to_sensor, all);
  const float tol = float(config.verify.tolerance_rel * model.sampling_step);
  const float cos_normal = float(std::cos(config.verify.normal_deg * M_PI / 180.0));
  std::vector<Vec3f> expected_normals, explained_normals;
  for (std::uint32_t i : visible) {
    if (i >= model.samples.size()) continue;
    const Vec3f p = T * model.samples.positions[i];
    const Vec3f n = R * model.samples.normals[i];
    if (n.dot(to_sensor) <= 0) continue;  // back-facing
    ++r.expected;
    expected_normals.push_back(n);
    std::uint32_t j = 0;
    float d2 = 0;
    if (!tree.Nearest(p, j, d2) || d2 > tol * tol) continue;
    const Vec3f& ns = scene.normals[j];
    if (std::isfinite(ns.x()) && std::abs(ns.dot(n)) < cos_normal) continue;
    ++r.explained;
    explained_normals.push_back(n);
    r.claimed.push_back(j);
  }
  if (r.expected < MinExpected(model, config)) {
    r.claimed.clear();
    r.explained = 0;
    return r;
  }
  r.visible_fraction = double(r.explained) / r.expected;
  r.score = r.visible_fraction * PlanarOnlyFactor(expected_normals, explained_normals);
  SortUniqueCells(r.claimed);
  return r;
}

}  // namespace binpick

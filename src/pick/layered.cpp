// Seed 000, Algorithm 1 ("multilayer adaptive threshold picking strategy"),
// read top-down as the paper's text describes it (§III-C, Fig. 7): detect only
// in the depth band [C - H + (n-1) L, C - H + n L] of layer n, widen the band by
// Delta on both sides while nothing scores above S_min, and step down one layer
// when the current one gives nothing to pick. C: camera-to-floor distance,
// H: bin height, L: the part's largest extent (every part in the top layer lies
// within L of the pile's top). Layer 1 also reaches up to the nearest surface in
// the bin, less 3 sigma of depth noise: nothing lies above the top layer, and a
// part standing out of the pile must not be cut.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

#include "detect/scene.hpp"
#include "detect/support_height.hpp"
#include "pick/pick.hpp"
#include "pick/sweep.hpp"

namespace binpick {
namespace {

// RendersShareSpace: the overlap, of the smaller silhouette, that makes two
// readings one part.
constexpr double kSameSpaceOverlap = 0.5;

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

double LayerHeight(const std::vector<const PartModel*>& models, const LayerSearchConfig& lc) {
  if (lc.layer_height_mm > 0) return lc.layer_height_mm;
  double L = 0;
  for (const PartModel* m : models)
    if (m) L = std::max(L, m->diameter);
  return L;
}

DetectRoi WithPixels(DetectRoi roi, const std::optional<PixelRect>& pixels) {
  roi.pixels = pixels;
  return roi;
}

// How far above the floor the detection ROI starts (LayerSearchConfig::floor_margin_steps).
double FloorMargin(const std::vector<const PartModel*>& models, const LayerSearchConfig& lc, double noise_mm) {
  double step = 0;
  for (const PartModel* m : models)
    if (m && m->sampling_step > 0) step = step > 0 ? std::min(step, m->sampling_step) : m->sampling_step;
  return std::max(0.0, lc.floor_margin_steps) * step + 2 * noise_mm;
}

// Depth range [top, bottom] (camera z, mm) the pile can occupy, and the pile's top.
struct DepthFrame {
  double rim_z = 0;    // C - H
  double floor_z = 0;  // C
  double pile_top_z = 0;
  double nearest_z = 0;  // the top_layer_pixels-th nearest in-bin pixel on a surface
  double occupied_mm2 = 0;  // bin: the area of the surfaces standing above the floor margin
};

// A bin is not empty while surfaces of at least this times the smallest
// part's squared diameter stand above its floor margin (the bracket: 600 mm^2,
// a 25 x 25 mm patch; the floor margin is about 4 sigma of noise, so the
// floor's own pixels above it cover a few tens of mm^2).
constexpr double kOccupiedFractionOfPart = 0.1;
constexpr double kSurfaceStepMm = 5;  // neighbouring pixels of one surface differ by less than this in depth
constexpr double kWallMarginMm = 5;   // points this close to the walls' or the floor's plane are the bin's

// Only the pixels inside `roi` (when given) are the pile's.
DepthFrame MeasureDepthFrame(const PickScene& scene, const std::optional<BinModel>& bin, const LayerSearchConfig& lc,
                             const std::optional<PixelRect>& roi, double floor_margin_mm) {
  DepthFrame f;
  std::vector<float> zs;
  zs.reserve(scene.cloud.positions.size());
  std::optional<Pose3d> T_bin_camera;
  if (bin) T_bin_camera = bin->T_camera_bin.inverse();
  const PointCloud& c = scene.cloud;
  const int W = int(c.width), H = int(c.height);
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const Vec3f& p = c.positions[std::size_t(v) * c.width + std::size_t(u)];
      if (!PointCloud::IsValid(p) || (roi && !roi->Contains(u, v))) continue;
      // A pixel on a surface: its 4-neighbours measured within a few mm of it.
      // Mixed pixels along the rim's edge float between the rim and what lies
      // below it and would set the pile top at the rim.
      bool smooth = u > 0 && v > 0 && u + 1 < W && v + 1 < H;
      for (const auto& [du, dv] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
        if (!smooth) break;
        const Vec3f& n = c.positions[std::size_t(v + dv) * c.width + std::size_t(u + du)];
        smooth = PointCloud::IsValid(n) && std::abs(n.z() - p.z()) < kSurfaceStepMm;
      }
      if (!smooth) continue;
      if (bin) {
        // The pile is what lies over the floor inside the walls' footprint, at
        // any height: the rim's own points and whatever is outside the bin do not count.
        const Vec3d q = *T_bin_camera * p.cast<double>();
        if (q.z() < kWallMarginMm || std::abs(q.x()) > 0.5 * bin->inner_size_mm.x() - kWallMarginMm ||
            std::abs(q.y()) > 0.5 * bin->inner_size_mm.y() - kWallMarginMm)
          continue;
        if (q.z() > floor_margin_mm) {
          const double footprint = double(p.z()) / std::min(scene.K.fx, scene.K.fy);
          f.occupied_mm2 += footprint * footprint;
        }
      }
      zs.push_back(p.z());
    }
  }
  if (zs.empty()) {
    // Nothing stands above the floor by the wall margin (plates lying on it,
    // or an empty bin): the pile is the floor.
    if (bin) {
      f.floor_z = bin->T_camera_bin.translation().z();
      f.rim_z = (bin->T_camera_bin * Vec3d(0, 0, bin->inner_size_mm.z())).z();
      // Whatever lies there is within the wall margin of the floor: the
      // band reaches up to it (a card's top, not cut by the band's edge).
      f.pile_top_z = f.floor_z;
      f.nearest_z = (bin->T_camera_bin * Vec3d(0, 0, kWallMarginMm)).z();
    }
    return f;
  }
  // Order statistics by selection (linear), not a full sort of the image.
  const auto at = [&](double q) {
    const auto k = zs.begin() + std::ptrdiff_t(std::min(zs.size() - 1, std::size_t(q * double(zs.size() - 1))));
    std::nth_element(zs.begin(), k, zs.end());
    return double(*k);
  };
  f.pile_top_z = at(lc.pile_top_percentile);
  {
    const auto k = zs.begin() + std::ptrdiff_t(std::min(zs.size() - 1, std::size_t(std::max(1, lc.top_layer_pixels) - 1)));
    std::nth_element(zs.begin(), k, zs.end());
    f.nearest_z = double(*k);
  }
  if (bin) {
    // The floor centre's depth and the rim's, along the optical axis.
    f.floor_z = bin->T_camera_bin.translation().z();
    f.rim_z = (bin->T_camera_bin * Vec3d(0, 0, bin->inner_size_mm.z())).z();
  } else {
    f.floor_z = at(0.999);
    f.rim_z = *std::min_element(zs.begin(), zs.end());
  }
  return f;
}

// Whether two detections of one part are the same part read twice, by their
// centres: within 0.1 d (RendersShareSpace tells the rest).
bool SameInstance(const Detection& a, const Detection& b, const std::vector<const PartModel*>& models) {
  if (a.model_index != b.model_index) return false;
  const double d = models[a.model_index]->diameter;
  return (a.T_camera_object.translation() - b.T_camera_object.translation()).norm() < 0.1 * std::max(d, 1.0);
}

// The detections of one band added to those of the bands before it: one that
// is the same part as an earlier band's (SameInstance, RendersShareSpace) replaces it
// when it scores higher, else it is dropped (one band's own detections were
// told apart by the detection). `renders` holds the renders made so far
// (empty where none was needed yet). Returns how many were added.
std::size_t MergeDetections(const DetectResult& found, int layer, const PickScene& ps,
                            const std::vector<const PartModel*>& models, DetectResult& all,
                            std::vector<InstanceRender>& renders, std::vector<int>& layer_of) {
  const std::size_t before = all.instances.size();
  const auto render = [&](std::size_t j) -> const InstanceRender& {
    if (renders[j].empty()) {
      const Detection& e = all.instances[j];
      renders[j] = RenderDetection(*models[e.model_index], e.T_camera_object, ps.K);
    }
    return renders[j];
  };
  std::size_t added = 0;
  for (const Detection& d : found.instances) {
    std::optional<InstanceRender> rd;
    std::size_t same = before;
    for (std::size_t j = 0; j < before && same == before; ++j) {
      const Detection& e = all.instances[j];
      if (e.model_index != d.model_index) continue;
      if (SameInstance(d, e, models)) {
        same = j;
        continue;
      }
      if (!rd) rd = RenderDetection(*models[d.model_index], d.T_camera_object, ps.K);
      if (RendersShareSpace(*rd, render(j), *models[d.model_index])) same = j;
    }
    if (same < before) {
      if (d.score > all.instances[same].score)
        all.instances[same] = d, renders[same] = rd ? *rd : InstanceRender{}, layer_of[same] = layer;
      continue;
    }
    all.instances.push_back(d);
    renders.push_back(rd ? *rd : InstanceRender{});
    layer_of.push_back(layer);
    ++added;
  }
  return added;
}

// The layers of one bin (Algorithm 1): their height L, the depth frame, the
// depth (mm) the first starts at, how many there are, and the ROI every band
// narrows in depth.
struct LayerPlan {
  double L = 0;
  DepthFrame f;
  double start = 0;
  int n_layers = 1;
  DetectRoi roi_base;
};

// The layers of the bin cfg.bin (or of the whole view), with cfg.depth_noise_mm resolved.
LayerPlan PlanLayers(const PickScene& ps, const std::vector<const PartModel*>& models, const PickConfig& cfg) {
  const LayerSearchConfig& lc = cfg.layers;
  LayerPlan lp;
  lp.L = LayerHeight(models, lc);
  lp.f = MeasureDepthFrame(ps, cfg.bin, lc, cfg.roi_px, FloorMargin(models, lc, cfg.depth_noise_mm));
  lp.start = lc.start_at_pile_top ? std::max(lp.f.rim_z, lp.f.pile_top_z) : lp.f.rim_z;
  lp.n_layers = lp.L > 0 ? std::max(1, int(std::ceil((lp.f.floor_z - lp.start) / lp.L))) : 1;
  lp.roi_base = WithPixels(cfg.bin ? BinRoi(*cfg.bin, lp.L, FloorMargin(models, lc, cfg.depth_noise_mm)) : DetectRoi{},
                           cfg.roi_px);
  return lp;
}

// What the search has found so far: the detections of all bands (with their
// renders, where made, and their layers), the latest plan, the bands'
// statistics and the time spent detecting.
struct LayerSearchState {
  DetectResult all;
  std::vector<InstanceRender> renders;  // of all.instances
  std::vector<int> layer_of;
  PickResult result;
  std::vector<LayerStats> stats;
  double detect_ms = 0;
};

// The detections in one band: none where the band has no measured pixel (an
// empty layer, not an error; plates on the floor count).
DetectResult DetectBand(const PickScene& ps, const DetectFn& detect, const DetectRoi& roi, double noise_mm) {
  const Mask band = SelectRoi(ps.depth, ps.K, SupportBandRoi(roi));
  const bool empty_band = std::none_of(band.data.begin(), band.data.end(), [](std::uint8_t m) { return m != 0; });
  return empty_band ? DetectResult{} : detect(roi, noise_mm);
}

// The detections in the band [lo, hi] (mm from the camera), widened by
// lc.delta_mm on both sides until its best score passes lc.s_min, after
// lc.max_widenings, or once it covers the whole bin; `st` gets the band's
// depths, widenings, detection time and best score.
DetectResult SearchBand(const PickScene& ps, const DetectFn& detect, const LayerPlan& lp, const LayerSearchConfig& lc,
                        double noise_mm, double lo, double hi, LayerStats& st) {
  DetectResult found;
  for (int w = 0;; ++w) {
    DetectRoi roi = lp.roi_base;
    roi.min_depth_mm = std::max(1.0, lo - w * lc.delta_mm);
    roi.max_depth_mm = hi + w * lc.delta_mm;
    st.min_depth_mm = roi.min_depth_mm, st.max_depth_mm = roi.max_depth_mm, st.widenings = w;
    const auto t0 = Clock::now();
    found = DetectBand(ps, detect, roi, noise_mm);
    st.detect_ms += Ms(t0, Clock::now());
    st.best_score = 0;
    for (const Detection& d : found.instances) st.best_score = std::max(st.best_score, d.score);
    const bool covers_all = roi.min_depth_mm <= lp.start && roi.max_depth_mm >= lp.f.floor_z;
    if (st.best_score > lc.s_min || w >= lc.max_widenings || covers_all) break;
  }
  return found;
}

// Whether a plan holds a pick that is clear (not tight, no pose conflict).
bool HasClearPick(const PickResult& r) {
  return std::any_of(r.picks.begin(), r.picks.end(),
                     [](const Pick& p) { return !p.tight_clearance && p.conflicting_instance < 0; });
}

// The picks planned over all detections so far, timed into `st`.
void Replan(const DetectScene& scene, const std::vector<const PartModel*>& models, const PickConfig& cfg,
            LayerSearchState& s, LayerStats& st) {
  const auto t0 = Clock::now();
  s.result = PlanPicks(scene, models, s.all, cfg, s.layer_of);
  st.plan_ms = Ms(t0, Clock::now());
  st.feasible_picks = s.result.picks.size();
}

// The layers top down: each band's detections merged into those above it, the
// picks planned when the band found a part; the search stops at the first
// layer with a clear pick (LayerSearchConfig::stop_at_first_pick).
void SearchBands(const DetectScene& scene, const PickScene& ps, const std::vector<const PartModel*>& models,
                 const DetectFn& detect, const PickConfig& cfg, const LayerPlan& lp, LayerSearchState& s) {
  const LayerSearchConfig& lc = cfg.layers;
  for (int k = 1; k <= lp.n_layers; ++k) {
    LayerStats st;
    st.layer = k;
    // Nothing lies above the top layer: its band reaches up to the nearest
    // surface, and beyond it by the noise that scatters that surface's pixels.
    const double top =
        std::min(lp.start, lp.f.nearest_z) - std::max(0.0, lc.top_edge_noise_sigmas) * cfg.depth_noise_mm;
    const double lo = k == 1 ? top : lp.start + (k - 1) * lp.L, hi = lp.start + k * lp.L;
    const DetectResult found = SearchBand(ps, detect, lp, lc, cfg.depth_noise_mm, lo, hi, st);
    s.detect_ms += st.detect_ms;
    st.detections = found.instances.size();
    MergeDetections(found, k, ps, models, s.all, s.renders, s.layer_of);
    for (const std::string& w : found.warnings) s.all.warnings.push_back("layer " + std::to_string(k) + ": " + w);
    if (st.best_score > lc.s_min) Replan(scene, models, cfg, s, st);
    s.stats.push_back(st);
    // A layer whose picks are all tight (PickConfig::clearance_*) does not stop
    // the search: a clear pick further down ranks before them.
    if (HasClearPick(s.result) && lc.stop_at_first_pick) break;
  }
}

// Nothing clear to pick: a part lying flat on the floor may be thinner than
// the floor margin. The bottom layer once more, down to the floor (with
// LayerSearchConfig::floor_pass_margin_steps), in a bin only.
void FloorPass(const DetectScene& scene, const PickScene& ps, const std::vector<const PartModel*>& models,
               const DetectFn& detect, const PickConfig& cfg, const LayerPlan& lp, LayerSearchState& s) {
  const LayerSearchConfig& lc = cfg.layers;
  const double floor_margin = FloorMargin(models, lc, cfg.depth_noise_mm);
  LayerSearchConfig floor_lc = lc;
  floor_lc.floor_margin_steps = lc.floor_pass_margin_steps;
  const double floor_pass_margin = FloorMargin(models, floor_lc, cfg.depth_noise_mm);
  if (!(cfg.bin && floor_pass_margin < floor_margin &&
        !(s.result.detections.size() == s.all.instances.size() && HasClearPick(s.result))))
    return;
  LayerStats st;
  st.layer = lp.n_layers + 1;
  DetectRoi roi = WithPixels(BinRoi(*cfg.bin, lp.L, floor_pass_margin), cfg.roi_px);
  roi.min_depth_mm = std::max(1.0, lp.start + (lp.n_layers - 1) * lp.L);
  roi.max_depth_mm = lp.f.floor_z + lp.L;
  st.min_depth_mm = roi.min_depth_mm, st.max_depth_mm = roi.max_depth_mm;
  const auto t0 = Clock::now();
  const DetectResult found = DetectBand(ps, detect, roi, cfg.depth_noise_mm);
  st.detect_ms = Ms(t0, Clock::now());
  s.detect_ms += st.detect_ms;
  st.detections = found.instances.size();
  for (const Detection& d : found.instances) st.best_score = std::max(st.best_score, d.score);
  const std::size_t added = MergeDetections(found, st.layer, ps, models, s.all, s.renders, s.layer_of);
  for (const std::string& w : found.warnings) s.all.warnings.push_back("floor pass: " + w);
  if (added > 0) Replan(scene, models, cfg, s, st);
  s.stats.push_back(st);
}

// Nothing detected in a bin that is not empty (a part standing on edge
// against a wall, in a pose the model does not match as it lies): the
// advice is to stir.
void AdviseStirring(const std::vector<const PartModel*>& models, const PickConfig& cfg, const DepthFrame& f,
                    PickResult& result) {
  double d_min = 0;
  for (const PartModel* m : models)
    if (m && m->diameter > 0) d_min = d_min > 0 ? std::min(d_min, m->diameter) : m->diameter;
  if (result.advice.action == CellAction::kEmpty && cfg.bin && d_min > 0 &&
      f.occupied_mm2 >= kOccupiedFractionOfPart * d_min * d_min) {
    result.advice.action = CellAction::kStir;
    char buf[160];
    std::snprintf(buf, sizeof buf, "nothing detected, but %.0f mm^2 of the bin stand above its floor: parts the model does not match as they lie",
                  f.occupied_mm2);
    result.advice.reason = buf;
  }
}

// Algorithm 1 in one bin (or, without one, in the whole view): config.bin is
// the bin, config.detect_bin is off. `occupied_mm2` gets what stands above
// its floor (MeasureDepthFrame).
PickResult SearchLayers(const DetectScene& scene, const PickScene& ps, const std::vector<const PartModel*>& models,
                        const DetectFn& detect, const PickConfig& config, double* occupied_mm2) {
  PickConfig cfg = config;
  bool noise_estimated = false;
  cfg.depth_noise_mm = ResolveDepthNoise(ps, cfg.bin, config, &noise_estimated);
  const LayerPlan lp = PlanLayers(ps, models, cfg);
  LayerSearchState s;
  SearchBands(scene, ps, models, detect, cfg, lp, s);
  FloorPass(scene, ps, models, detect, cfg, lp, s);
  if (!cfg.layers.stop_at_first_pick || s.result.detections.size() != s.all.instances.size())
    s.result = PlanPicks(scene, models, s.all, cfg, s.layer_of);
  PickResult result = std::move(s.result);
  result.layers = std::move(s.stats);
  result.depth_noise_mm = cfg.depth_noise_mm;
  result.depth_noise_estimated = noise_estimated;
  for (const std::string& w : s.all.warnings) result.warnings.push_back(w);
  result.timings.detect_ms = s.detect_ms;
  if (occupied_mm2) *occupied_mm2 = lp.f.occupied_mm2;
  result.advice = AdviseCell(result);
  AdviseStirring(models, cfg, lp.f, result);
  return result;
}

// The image rectangle a bin's inner volume projects to (rim and floor
// corners), within `roi` when given.
std::optional<PixelRect> BinPixels(const BinModel& bin, const CameraIntrinsics& K, const std::optional<PixelRect>& roi) {
  double u0 = 1e30, v0 = 1e30, u1 = -1e30, v1 = -1e30;
  for (int k = 0; k < 8; ++k) {
    const Vec3d c = bin.T_camera_bin * Vec3d((k & 1 ? 0.5 : -0.5) * bin.inner_size_mm.x(),
                                             (k & 2 ? 0.5 : -0.5) * bin.inner_size_mm.y(), k & 4 ? bin.inner_size_mm.z() : 0.0);
    if (!(c.z() > 0)) return roi;
    const double u = K.fx * c.x() / c.z() + K.cx, v = K.fy * c.y() / c.z() + K.cy;
    u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
  }
  PixelRect r;
  r.x = std::max(0, int(std::floor(u0)) - 2), r.y = std::max(0, int(std::floor(v0)) - 2);
  const int x1 = std::min(K.width, int(std::ceil(u1)) + 3), y1 = std::min(K.height, int(std::ceil(v1)) + 3);
  if (roi) {
    const int rx1 = std::min(x1, roi->x + roi->w), ry1 = std::min(y1, roi->y + roi->h);
    r.x = std::max(r.x, roi->x), r.y = std::max(r.y, roi->y);
    r.w = std::max(0, rx1 - r.x), r.h = std::max(0, ry1 - r.y);
  } else {
    r.w = std::max(0, x1 - r.x), r.h = std::max(0, y1 - r.y);
  }
  return r;
}

// How well a bin's instances say it holds the parts: the surface they
// explain (scene points at their model's sampling step) over the surface
// standing above its floor. A rack's other bins hold other parts: fits there
// explain a pulley's rim or a motor's edge, not the pulley or the motor. A
// bin with less than kOccupiedFractionOfPart of a part above its floor holds
// nothing.
double HoldsTheParts(const std::vector<Detection>& detections, const std::vector<const PartModel*>& models,
                     double occupied_mm2) {
  double explained = 0, d_min = 0;
  for (const PartModel* m : models)
    if (m && m->diameter > 0) d_min = d_min > 0 ? std::min(d_min, m->diameter) : m->diameter;
  if (!(occupied_mm2 >= kOccupiedFractionOfPart * d_min * d_min) || !(occupied_mm2 > 0)) return 0;
  for (const Detection& d : detections) {
    const PartModel* m = d.model_index >= 0 && std::size_t(d.model_index) < models.size() ? models[std::size_t(d.model_index)] : nullptr;
    if (m) explained += double(d.inlier_count) * m->sampling_step * m->sampling_step;
  }
  return std::min(1.0, explained / occupied_mm2);
}

// Of several bins in view, the one holding the parts: the parts are
// detected in each (one search over its whole volume), and the bin whose
// instances explain its content best (HoldsTheParts) is taken. `held` gets
// each bin's explained fraction, `detect_ms` the time the detections took,
// `found` (when given) each bin's detections.
int ChooseBinHoldingTheParts(const PickScene& ps, const std::vector<const PartModel*>& models, const DetectFn& detect,
                             const PickConfig& config, const std::vector<BinModel>& bins, std::vector<double>* held,
                             double* detect_ms, std::vector<DetectResult>* found_in_bin = nullptr) {
  double best = -1;
  int chosen = 0;
  for (std::size_t k = 0; k < bins.size(); ++k) {
    const BinModel& bin = bins[k];
    const std::optional<PixelRect> pixels = BinPixels(bin, ps.K, config.roi_px);
    const double noise = ResolveDepthNoise(ps, bin, config, nullptr);
    const double margin = FloorMargin(models, config.layers, noise);
    const DepthFrame f = MeasureDepthFrame(ps, bin, config.layers, pixels, margin);
    const auto t0 = Clock::now();
    const DetectResult found = detect(WithPixels(BinRoi(bin, LayerHeight(models, config.layers), margin), pixels), noise);
    *detect_ms += Ms(t0, Clock::now());
    const double h = HoldsTheParts(found.instances, models, f.occupied_mm2);
    held->push_back(h);
    if (h > best) best = h, chosen = int(k);
    if (found_in_bin) found_in_bin->push_back(found);
  }
  return chosen;
}

// The message of a choice among several bins in view.
std::string DescribeBinChoice(const std::vector<BinModel>& bins, int chosen, const std::vector<double>& held) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "%zu bins in view: the parts were searched in each, and bin %d (%.0f x %.0f mm) holds them",
                bins.size(), chosen + 1, bins[std::size_t(chosen)].inner_size_mm.x(),
                bins[std::size_t(chosen)].inner_size_mm.y());
  std::string msg = buf;
  msg += " (surface explained:";
  for (double h : held) std::snprintf(buf, sizeof buf, " %.0f %%", 100 * h), msg += buf;
  return msg + ")";
}

// What both searches start from: the scene, and the bin resolved once.
struct SearchStart {
  PickScene ps;
  PickConfig cfg;  // with the bin resolved (detect_bin off)
  bool bin_detected = false;
  std::vector<std::string> warnings;
  std::vector<BinModel> bins_in_view;
  double bin_ms = 0;
};
SearchStart StartSearch(const DetectScene& scene, const PickConfig& config) {
  SearchStart s;
  s.ps = MakePickScene(scene);
  s.cfg = config;
  const auto t0 = Clock::now();
  s.cfg.bin = ResolveBin(s.ps, config, &s.bin_detected, &s.warnings, &s.bins_in_view);
  s.bin_ms = Ms(t0, Clock::now());
  s.cfg.detect_bin = false;
  return s;
}

}  // namespace

bool RendersShareSpace(const InstanceRender& a, const InstanceRender& b, const PartModel& model) {
  if (a.empty() || b.empty()) return false;
  if (a.u0 >= b.u0 + b.depth.width || b.u0 >= a.u0 + a.depth.width || a.v0 >= b.v0 + b.depth.height ||
      b.v0 >= a.v0 + a.depth.height)
    return false;  // the crops do not meet
  const float near = float(0.5 * model.bbox_size.minCoeff());
  int pixels_a = 0, pixels_b = 0, shared = 0;
  for (int y = 0; y < a.depth.height; ++y)
    for (int x = 0; x < a.depth.width; ++x) {
      const float za = a.depth.at(x, y);
      if (!(za > 0)) continue;
      ++pixels_a;
      const float zb = b.At(x + a.u0, y + a.v0);
      shared += zb > 0 && std::abs(za - zb) < near;
    }
  for (const float z : b.depth.data) pixels_b += z > 0;
  const int smaller = std::min(pixels_a, pixels_b);
  return smaller > 0 && shared > kSameSpaceOverlap * smaller;
}

PickResult LayeredSearch(const DetectScene& scene, const std::vector<const PartModel*>& models, const DetectFn& detect,
                         const PickConfig& config) {
  const auto t_start = Clock::now();
  SearchStart start = StartSearch(scene, config);
  const PickScene& ps = start.ps;
  PickConfig& cfg = start.cfg;
  std::vector<std::string>& warnings = start.warnings;
  const std::vector<BinModel>& bins_in_view = start.bins_in_view;
  PickResult result;
  if (bins_in_view.size() < 2) {
    result = SearchLayers(scene, ps, models, detect, cfg, nullptr);
  } else {
    // Several bins in view: Algorithm 1 runs in the one holding the parts.
    std::vector<double> held;
    double screen_ms = 0;
    const int chosen = ChooseBinHoldingTheParts(ps, models, detect, config, bins_in_view, &held, &screen_ms);
    cfg.bin = bins_in_view[std::size_t(chosen)];
    cfg.roi_px = BinPixels(*cfg.bin, ps.K, config.roi_px);
    result = SearchLayers(scene, ps, models, detect, cfg, nullptr);
    result.timings.detect_ms += screen_ms;
    result.bin = bins_in_view[std::size_t(chosen)];
    result.bins_in_view = bins_in_view;
    result.bins_explained = held;
    warnings.push_back(DescribeBinChoice(bins_in_view, chosen, held));
  }
  result.bin_detected = start.bin_detected;
  for (auto it = warnings.rbegin(); it != warnings.rend(); ++it) result.warnings.insert(result.warnings.begin(), *it);
  result.timings.bin_ms += start.bin_ms;
  result.timings.total_ms = Ms(t_start, Clock::now());
  return result;
}

int ChooseBinHoldingTheParts(const DetectScene& scene, const std::vector<const PartModel*>& models, const DetectFn& detect,
                             const PickConfig& config, const std::vector<BinModel>& bins, std::vector<double>* explained) {
  if (bins.empty()) return -1;
  std::vector<double> held;
  double detect_ms = 0;
  const int chosen = ChooseBinHoldingTheParts(MakePickScene(scene), models, detect, config, bins, &held, &detect_ms);
  if (explained) *explained = std::move(held);
  return chosen;
}

namespace {

// The bin a search runs in: given, detected, or of several in view the one
// holding the parts (its box search kept in `chosen_by_box`), with the noise measured
// inside it.
struct SearchBin {
  BinSearchResult r;  // all but `found`
  std::optional<DetectResult> chosen_by_box;  // several bins: the chosen one's box search
};

SearchBin ResolveSearchBin(const PickScene& ps, const SearchStart& start, const std::vector<const PartModel*>& models,
                           const DetectFn& detect, const PickConfig& config) {
  SearchBin s;
  BinSearchResult& out = s.r;
  out.bin_detected = start.bin_detected;
  out.warnings = start.warnings;
  out.bins_in_view = start.bins_in_view;
  out.bin_ms = start.bin_ms;
  out.pixels = config.roi_px;
  out.bin = start.cfg.bin;
  if (start.bins_in_view.size() > 1) {
    std::vector<DetectResult> found_in_bin;
    double detect_ms = 0;
    const int chosen = ChooseBinHoldingTheParts(ps, models, detect, config, start.bins_in_view, &out.bins_explained,
                                                &detect_ms, &found_in_bin);
    out.bin = start.bins_in_view[std::size_t(chosen)];
    out.pixels = BinPixels(*out.bin, ps.K, config.roi_px);
    out.warnings.push_back(DescribeBinChoice(start.bins_in_view, chosen, out.bins_explained));
    s.chosen_by_box = std::move(found_in_bin[std::size_t(chosen)]);
    out.bin_ms += detect_ms - s.chosen_by_box->timings.total_ms;  // the other bins' searches chose this one
  }
  out.depth_noise_mm = ResolveDepthNoise(ps, out.bin, config, &out.depth_noise_estimated);
  return s;
}

// Whether the part at its pose lies where a part can be: not further into
// the bin's floor or walls than the pick planner allows (PlanPicks' outside_bin).
bool InsideBin(const PartModel& model, const Pose3d& T_camera_object, const BinModel& bin, const PickConfig& config,
               double depth_noise_mm) {
  const BinPenetration pen = MeasureBinPenetration(model, T_camera_object, bin);
  const double tol = config.max_bin_penetration_mm + 2 * depth_noise_mm;
  return pen.floor_mm <= tol && pen.wall_mm <= tol;
}

}  // namespace

BinSearchResult DetectInBin(const DetectScene& scene, const std::vector<const PartModel*>& models, const DetectFn& detect,
                            const PickConfig& config) {
  const SearchStart start = StartSearch(scene, config);
  SearchBin s = ResolveSearchBin(start.ps, start, models, detect, config);
  BinSearchResult out = std::move(s.r);
  if (!out.bin) {
    out.found = detect(WithPixels(DetectRoi{}, config.roi_px), out.depth_noise_mm);
    return out;
  }
  // The bin's image rectangle searched as a scene of its own (the floor and
  // the walls found as planes and kept out of the voting, the parts lying on
  // the floor whole); then every pose the bin makes impossible goes (a ring
  // fitted into the rim, a part sunk into a wall).
  const std::optional<PixelRect> pixels = BinPixels(*out.bin, start.ps.K, config.roi_px);
  DetectResult found = detect(WithPixels(DetectRoi{}, pixels), out.depth_noise_mm);
  std::vector<Detection> inside;
  for (Detection& d : found.instances)
    if (InsideBin(*models[std::size_t(d.model_index)], d.T_camera_object, *out.bin, config, out.depth_noise_mm))
      inside.push_back(std::move(d));
  found.instances = std::move(inside);
  out.found = std::move(found);
  if (out.bin_detected && out.found.instances.empty()) {
    // A bin found but nothing in it: the parts may lie beside it (a table,
    // a tray the detector did not take for the bin).
    DetectResult whole = detect(WithPixels(DetectRoi{}, config.roi_px), out.depth_noise_mm);
    if (!whole.instances.empty()) {
      out.warnings.push_back("the detected bin holds no part: the whole scene was searched");
      out.bin.reset();
      out.bin_detected = false;
      out.bins_in_view.clear();
      out.bins_explained.clear();
      out.found = std::move(whole);
      return out;
    }
  }
  out.pixels = pixels;
  return out;
}

PickResult FullSearch(const DetectScene& scene, const std::vector<const PartModel*>& models, const DetectFn& detect,
                      const PickConfig& config) {
  const auto t_start = Clock::now();
  const SearchStart start = StartSearch(scene, config);
  SearchBin s = ResolveSearchBin(start.ps, start, models, detect, config);
  const BinSearchResult& b = s.r;
  DetectResult found;
  if (s.chosen_by_box) {
    found = std::move(*s.chosen_by_box);
  } else {
    found = detect(WithPixels(b.bin ? BinRoi(*b.bin, LayerHeight(models, config.layers),
                                             FloorMargin(models, config.layers, b.depth_noise_mm))
                                    : DetectRoi{},
                              config.roi_px),
                   b.depth_noise_mm);
  }
  PickConfig cfg = config;
  cfg.bin = b.bin;
  cfg.detect_bin = false;
  cfg.roi_px = b.pixels;
  cfg.depth_noise_mm = b.depth_noise_mm;
  PickResult result = PlanPicks(scene, models, found, cfg);
  result.bin_detected = b.bin_detected;
  result.bins_in_view = b.bins_in_view;
  result.bins_explained = b.bins_explained;
  result.depth_noise_mm = b.depth_noise_mm;
  result.depth_noise_estimated = b.depth_noise_estimated;
  for (auto it = b.warnings.rbegin(); it != b.warnings.rend(); ++it) result.warnings.insert(result.warnings.begin(), *it);
  for (const std::string& w : found.warnings) result.warnings.push_back(w);
  result.timings.detect_ms = found.timings.total_ms;
  result.timings.bin_ms += b.bin_ms;
  result.timings.total_ms = Ms(t_start, Clock::now());
  return result;
}

}  // namespace binpick

// Occlusion from depth (the depth-image counterpart of 003's occlusion-free
// detector and 004's occlusion CNN): the instance's rendered surface against
// the observed depth. A pixel of the silhouette is occluded when the scene is
// nearer than the model surface by more than the tolerance there, or when it
// is level with it but another detection lying in front explains it better
// (a thin part on top of the target).
#include <cmath>
#include <cstdio>
#include <limits>
#include <deque>
#include <map>

#include "pick/pick.hpp"

namespace binpick {

namespace {

// A detected part lies in front of the target only by more than
// occluder_in_front_sigmas x the depth noise (and at least 1 mm): touching
// neighbours meet the target at the same depth along its rim.
float InFrontMargin(const PickConfig& config) {
  return float(std::max(1.0, std::max(0.0, config.occluder_in_front_sigmas) * config.depth_noise_mm));
}

// Other renders whose crops overlap the target's.
std::vector<int> OverlappingRenders(const std::vector<InstanceRender>& renders, int target) {
  const InstanceRender& rt = renders[target];
  std::vector<int> others;
  for (std::size_t j = 0; j < renders.size(); ++j) {
    const InstanceRender& r = renders[j];
    if (int(j) == target || r.empty()) continue;
    if (r.u0 > rt.u0 + rt.depth.width - 1 || rt.u0 > r.u0 + r.depth.width - 1) continue;
    if (r.v0 > rt.v0 + rt.depth.height - 1 || rt.v0 > r.v0 + r.depth.height - 1) continue;
    others.push_back(int(j));
  }
  return others;
}

// The silhouette's rim (pose error, mixed pixels) is left out.
bool InsideEroded(const InstanceRender& r, int u, int v, int e) {
  return e <= 0 || (r.At(u - e, v) > 0 && r.At(u + e, v) > 0 && r.At(u, v - e) > 0 && r.At(u, v + e) > 0);
}

// Per crop pixel of the silhouette, the distance (8-connected steps) to the
// nearest pixel outside it (the crop's border counts as outside); 0 outside.
std::vector<int> OutlineDistance(const InstanceRender& r) {
  const int w = r.depth.width, h = r.depth.height;
  std::vector<int> dist(std::size_t(w) * h, -1);
  std::deque<int> queue;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (!(r.depth.at(x, y) > 0)) dist[std::size_t(y) * w + x] = 0, queue.push_back(y * w + x);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      int& d = dist[std::size_t(y) * w + x];
      if (d < 0 && (x == 0 || y == 0 || x == w - 1 || y == h - 1)) d = 1, queue.push_back(y * w + x);
    }
  while (!queue.empty()) {
    const int i = queue.front();
    queue.pop_front();
    const int x = i % w, y = i / w;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int xx = x + dx, yy = y + dy;
        if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
        int& d = dist[std::size_t(yy) * w + xx];
        if (d < 0) d = dist[std::size_t(i)] + 1, queue.push_back(yy * w + xx);
      }
  }
  return dist;
}

struct RegionStats {
  OccludedRegion region;
  int min_distance = 0, max_distance = 0;  // to the outline (OutlineDistance)
  int unexplained = 0;                     // pixels no detection explains
  std::map<int, int> by_occluder;
};

// 8-connected regions of occluded pixels (occluder >= -1), in scan order.
std::vector<RegionStats> GroupRegions(const std::vector<int>& occluder, const std::vector<int>& distance,
                                      const InstanceRender& r) {
  const int w = r.depth.width, h = r.depth.height;
  std::vector<std::uint8_t> seen(occluder.size(), 0);
  std::vector<RegionStats> out;
  std::vector<int> stack;
  for (int start = 0; start < w * h; ++start) {
    if (occluder[std::size_t(start)] < -1 || seen[std::size_t(start)]) continue;
    RegionStats st;
    st.min_distance = std::numeric_limits<int>::max();
    double su = 0, sv = 0;
    stack.assign(1, start);
    seen[std::size_t(start)] = 1;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      const int x = i % w, y = i / w;
      ++st.region.pixels;
      su += x + r.u0, sv += y + r.v0;
      st.min_distance = std::min(st.min_distance, distance[std::size_t(i)]);
      st.max_distance = std::max(st.max_distance, distance[std::size_t(i)]);
      const int who = occluder[std::size_t(i)];
      if (who >= 0)
        ++st.by_occluder[who];
      else
        ++st.unexplained;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
          const int j = yy * w + xx;
          if (occluder[std::size_t(j)] >= -1 && !seen[std::size_t(j)]) seen[std::size_t(j)] = 1, stack.push_back(j);
        }
    }
    st.region.u = su / st.region.pixels, st.region.v = sv / st.region.pixels;
    int best = 0;
    for (const auto& [who, n] : st.by_occluder)
      if (n > best) best = n, st.region.occluder = who;
    if (2 * best < st.region.pixels) st.region.occluder = -1;
    out.push_back(std::move(st));
  }
  return out;
}

}  // namespace

OcclusionEstimate EstimateOcclusion(const PickScene& scene, const std::vector<InstanceRender>& renders, int target,
                                    const PickConfig& config) {
  OcclusionEstimate occ;
  if (target < 0 || std::size_t(target) >= renders.size()) return occ;
  const InstanceRender& rt = renders[target];
  if (rt.empty()) return occ;
  const float tol = float(config.occlusion_tolerance_mm + 2 * config.depth_noise_mm);
  const float own_tol = float(std::max(config.own_point_tolerance_mm, config.occlusion_tolerance_mm) + 2 * config.depth_noise_mm);
  const int e = std::max(0, config.occlusion_edge_erosion_px);
  const float in_front = InFrontMargin(config);
  const std::vector<int> others = OverlappingRenders(renders, target);
  const int w = rt.depth.width, h = rt.depth.height;
  // Per crop pixel: the detection explaining it when occluded (-1 none), -2 not occluded.
  std::vector<int> occluder(std::size_t(w) * h, -2);
  std::vector<int> behind;  // crop pixels seen behind the target (off the eroded rim)
  double depth_sum = 0;
  int depth_n = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float d = rt.depth.at(x, y);
      if (!(d > 0)) continue;
      depth_sum += d, ++depth_n;
      const int u = x + rt.u0, v = y + rt.v0;
      // The silhouette's rim (pose error, mixed pixels) counts where the
      // measurement is not behind the target: a part resting on the
      // target's edge covers it there first. A rim pixel seen behind the
      // target has the background mixed in, and one without depth says
      // nothing: both are left out.
      const bool rim = !InsideEroded(rt, u, v, e);
      const float z = scene.depth.at(u, v);
      if (!(z > 0)) {
        if (!rim) ++occ.missing_pixels;
        continue;
      }
      if (rim && z > d + tol) continue;
      ++occ.silhouette_pixels;
      int& who = occluder[std::size_t(y) * w + x];
      if (z > d + tol) {
        behind.push_back(y * w + x);
      } else if (z >= d - tol) {
        // Level with the target's surface within the tolerance, yet a thin
        // part lying on it (a 2-4 mm plate) looks the same: the pixel is that
        // part's when another detection's surface lies in front of the
        // target's there and explains the measurement better.
        float best = std::abs(z - d);
        for (int j : others) {
          const float dj = renders[j].At(u, v);
          if (dj > 0 && dj < d - in_front && std::abs(dj - z) < best) best = std::abs(dj - z), who = j;
        }
        if (who < 0) ++occ.visible_pixels, who = -2;
      } else {
        who = -1;
        float best = own_tol;
        for (int j : others) {
          const float dj = renders[j].At(u, v);
          if (dj > 0 && dj < d && std::abs(dj - z) <= best) best = std::abs(dj - z), who = j;
        }
      }
    }
  }
  // The band along the outline, in pixels at the part's mean depth.
  const double z_mean = depth_n ? depth_sum / depth_n : 1000.0;
  const int band = std::max(e + 1, int(std::ceil(std::max(0.0, config.occlusion_rim_mm) * scene.K.fx / z_mean)));
  const std::vector<int> distance = OutlineDistance(rt);
  const int see_band = int(std::lround(std::max(0.0, config.seen_through_rim_mm) * scene.K.fx / z_mean));
  for (const int i : behind) occ.behind_pixels += see_band <= e || distance[std::size_t(i)] > see_band;
  std::map<int, int> by_occluder;
  for (RegionStats& r : GroupRegions(occluder, distance, rt)) {
    if (r.region.occluder < 0 && r.max_distance <= band)
      r.region.counted = false, r.region.ignored_as = "rim";
    else if (r.region.occluder < 0 && r.min_distance > band &&
             r.region.pixels <= config.max_interior_occlusion * occ.silhouette_pixels)
      r.region.counted = false, r.region.ignored_as = "interior";
    if (r.region.counted) {
      occ.occluded_pixels += r.region.pixels;
      occ.unexplained_pixels += r.unexplained;
      for (const auto& [who, n] : r.by_occluder) by_occluder[who] += n;
    } else {
      occ.ignored_pixels += r.region.pixels;
    }
    occ.regions.push_back(std::move(r.region));
  }
  std::stable_sort(occ.regions.begin(), occ.regions.end(),
                   [](const OccludedRegion& a, const OccludedRegion& b) { return a.pixels > b.pixels; });
  for (const auto& [who, n] : by_occluder)
    if (n > occ.main_occluder_pixels) occ.main_occluder = who, occ.main_occluder_pixels = n;
  if (occ.silhouette_pixels > 0) {
    occ.occluded_fraction = double(occ.occluded_pixels) / occ.silhouette_pixels;
    occ.seen_through_fraction = double(occ.behind_pixels) / occ.silhouette_pixels;
  }
  return occ;
}

std::string DescribeOcclusion(const OcclusionEstimate& occ) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "occluded %.0f %%", 100.0 * occ.occluded_fraction);
  std::string s = buf;
  if (occ.main_occluder >= 0 && occ.main_occluder_pixels >= occ.unexplained_pixels)
    s += " by instance " + std::to_string(occ.main_occluder);
  else if (occ.occluded_pixels > 0)
    s += " by unexplained scene points";
  return s;
}

PoseConflict MeasurePoseConflict(const std::vector<InstanceRender>& renders, int target, const PickConfig& config) {
  PoseConflict conflict;
  if (target < 0 || std::size_t(target) >= renders.size() || renders[target].empty()) return conflict;
  const InstanceRender& rt = renders[target];
  const float margin = InFrontMargin(config);
  const int e = std::max(0, config.occlusion_edge_erosion_px);
  const std::vector<int> others = OverlappingRenders(renders, target);
  std::map<int, int> coincide;
  int silhouette = 0;
  for (int y = 0; y < rt.depth.height; ++y)
    for (int x = 0; x < rt.depth.width; ++x) {
      const float d = rt.depth.at(x, y);
      const int u = x + rt.u0, v = y + rt.v0;
      if (!(d > 0) || !InsideEroded(rt, u, v, e)) continue;
      ++silhouette;
      for (int j : others) {
        const float dj = renders[j].At(u, v);
        if (dj > 0 && std::abs(dj - d) <= margin) ++coincide[j];
      }
    }
  for (const auto& [j, n] : coincide)
    if (n > conflict.pixels) conflict.instance = j, conflict.pixels = n;
  if (silhouette > 0) conflict.fraction = double(conflict.pixels) / silhouette;
  return conflict;
}

}  // namespace binpick

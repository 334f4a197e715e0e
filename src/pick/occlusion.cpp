// Occlusion from depth (the depth-image counterpart of 003's occlusion-free
// detector and 004's occlusion CNN): the instance's rendered surface against
// the observed depth. A pixel of the silhouette is occluded when the scene is
// nearer than the model surface by more than the tolerance there, or when it
// is level with it but another detection lying in front explains it better
// (a thin part on top of the target).
#include <cmath>
#include <cstdio>
#include <limits>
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
  std::map<int, int> by_occluder;
  for (int y = 0; y < rt.depth.height; ++y) {
    for (int x = 0; x < rt.depth.width; ++x) {
      const float d = rt.depth.at(x, y);
      if (!(d > 0)) continue;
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
      if (z > d + tol) {
        ++occ.behind_pixels;
      } else if (z >= d - tol) {
        // Level with the target's surface within the tolerance, yet a thin
        // part lying on it (a 2-4 mm plate) looks the same: the pixel is that
        // part's when another detection's surface lies in front of the
        // target's there and explains the measurement better.
        int who = -1;
        float best = std::abs(z - d);
        for (int j : others) {
          const float dj = renders[j].At(u, v);
          if (dj > 0 && dj < d - in_front && std::abs(dj - z) < best) {
            best = std::abs(dj - z);
            who = j;
          }
        }
        if (who >= 0) {
          ++occ.occluded_pixels;
          ++by_occluder[who];
        } else {
          ++occ.visible_pixels;
        }
      } else {
        ++occ.occluded_pixels;
        int who = -1;
        float best = own_tol;
        for (int j : others) {
          const float dj = renders[j].At(u, v);
          if (dj > 0 && dj < d && std::abs(dj - z) <= best) {
            best = std::abs(dj - z);
            who = j;
          }
        }
        if (who >= 0)
          ++by_occluder[who];
        else
          ++occ.unexplained_pixels;
      }
    }
  }
  if (occ.silhouette_pixels > 0) occ.occluded_fraction = double(occ.occluded_pixels) / occ.silhouette_pixels;
  for (const auto& [who, n] : by_occluder)
    if (n > occ.main_occluder_pixels) occ.main_occluder = who, occ.main_occluder_pixels = n;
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

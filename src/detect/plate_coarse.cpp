// The coarse search of the plate search (step 3, see plate.cpp): every yaw of
// every flat reading slid over the heights binned into cells, and the local
// maxima in (x, y, yaw) as the seeds of the refinement.
#include <algorithm>
#include <cmath>

#include "core/parallel.hpp"
#include "detect/plate_internal.hpp"

namespace binpick::detect_internal {
namespace {

// The cells (dx, dy) from a footprint's origin cell inside its outline turned
// by the yaw (cos c, sin s), and those on its ring.
void CellOffsets(const Footprint& f, double c, double s, const CoarseGrid& g, const PlateScales& ps,
                 std::vector<std::pair<int, int>>& in_off, std::vector<std::pair<int, int>>& ring_off) {
  const double cell = g.cell;
  const int R = int(std::ceil((f.radius + ps.ring_to) / cell)) + 1;
  for (int dy = -R; dy <= R; ++dy)
    for (int dx = -R; dx <= R; ++dx) {
      const double x = dx * cell, y = dy * cell;
      const float d = f.At(c * x + s * y, -s * x + c * y);
      if (d >= 0.5 * cell) in_off.emplace_back(dx, dy);
      else if (-d >= 0.5 * cell + ps.ring_from && -d <= 0.5 * cell + ps.ring_to) ring_off.emplace_back(dx, dy);
    }
}

// The coarse score with the footprint's origin at cell (gx, gy): the mean
// height inside less the mean on the ring, in thicknesses, times the fraction
// of the inside cells mostly at the plate's level; -1 where a side has no
// height.
float CoarseScoreAt(const CoarseGrid& g, const std::vector<std::pair<int, int>>& in_off,
                    const std::vector<std::pair<int, int>>& ring_off, int gx, int gy, double thickness) {
  double in_sum = 0, ring_sum = 0;
  int in_n = 0, in_cells = 0, ring_n = 0;
  for (const auto& [dx, dy] : in_off) {
    const int x = gx + dx, y = gy + dy;
    if (x < 0 || y < 0 || x >= g.gw || y >= g.gh) continue;
    const std::size_t k = std::size_t(y) * std::size_t(g.gw) + std::size_t(x);
    in_sum += g.sum_h[k], in_n += g.n_level[k];
    in_cells += g.n_level[k] > g.n_tall[k];
  }
  for (const auto& [dx, dy] : ring_off) {
    const int x = gx + dx, y = gy + dy;
    if (x < 0 || y < 0 || x >= g.gw || y >= g.gh) continue;
    const std::size_t k = std::size_t(y) * std::size_t(g.gw) + std::size_t(x);
    ring_sum += g.sum_h[k], ring_n += g.n_level[k];
  }
  if (in_n == 0 || ring_n == 0) return -1.f;
  const double fit = (in_sum / in_n - ring_sum / ring_n) / thickness;
  // Not capped at 1 here: a plate on a plate steps up twice from the
  // support, and capped scores would make one plateau of the two
  // readings, with one peak.
  return float(std::clamp(fit, 0.0, 2.0) * double(in_cells) / double(in_off.size()));
}

// Per yaw index: the previous and the next yaw of the same reading, cyclic.
void CyclicYawNeighbours(const std::vector<std::pair<int, double>>& yaws, std::vector<std::size_t>& prev_yaw,
                         std::vector<std::size_t>& next_yaw) {
  prev_yaw.resize(yaws.size()), next_yaw.resize(yaws.size());
  for (std::size_t yi = 0; yi < yaws.size(); ++yi) {
    std::size_t first = yi, last = yi;
    while (first > 0 && yaws[first - 1].first == yaws[yi].first) --first;
    while (last + 1 < yaws.size() && yaws[last + 1].first == yaws[yi].first) ++last;
    prev_yaw[yi] = yi == first ? last : yi - 1;
    next_yaw[yi] = yi == last ? first : yi + 1;
  }
}

// Whether the score v at cell (gx, gy) of yaw yi is a local maximum over its
// neighbours in (x, y, yaw) (ties to the lower index).
bool IsCoarsePeak(const CoarseGrid& g, const std::vector<std::vector<float>>& score_at, std::size_t yi,
                  std::size_t prev_yi, std::size_t next_yi, int gx, int gy) {
  const std::size_t k = std::size_t(gy) * std::size_t(g.gw) + std::size_t(gx);
  const float v = score_at[yi][k];
  bool peak = true;
  for (const std::size_t yj : {prev_yi, yi, next_yi})
    for (int dy = -1; dy <= 1 && peak; ++dy)
      for (int dx = -1; dx <= 1 && peak; ++dx) {
        const int x = gx + dx, y = gy + dy;
        if ((!dx && !dy && yj == yi) || x < 0 || y < 0 || x >= g.gw || y >= g.gh) continue;
        const std::size_t j = std::size_t(y) * std::size_t(g.gw) + std::size_t(x);
        const float w = score_at[yj][j];
        peak = w < v || (w == v && (yj > yi || (yj == yi && j > k)));
      }
  return peak;
}

}  // namespace

std::vector<std::pair<int, double>> CoarseYaws(const std::vector<Footprint>& readings, double cell) {
  std::vector<std::pair<int, double>> yaws;
  for (int r = 0; r < int(readings.size()); ++r) {
    const Footprint& f = readings[std::size_t(r)];
    const bool half_turn = FootprintOverlap(f, f, M_PI) >= 0.97;
    const double span = half_turn ? M_PI : 2 * M_PI;
    const double step = std::clamp(0.5 * cell / std::max(f.radius, 1.0), M_PI / 360, M_PI / 12);
    const int n = int(std::ceil(span / step));
    for (int k = 0; k < n; ++k) yaws.emplace_back(r, span * k / n);
  }
  return yaws;
}

std::vector<std::vector<float>> CoarseScores(const CoarseGrid& g, const std::vector<Footprint>& readings,
                                             const std::vector<std::pair<int, double>>& yaws, const PlateScales& ps,
                                             int threads) {
  std::vector<std::vector<float>> score_at(yaws.size());
  ParallelFor(yaws.size(), threads, [&](std::size_t yi) {
    const Footprint& f = readings[std::size_t(yaws[yi].first)];
    const double c = std::cos(yaws[yi].second), s = std::sin(yaws[yi].second);
    std::vector<std::pair<int, int>> in_off, ring_off;
    CellOffsets(f, c, s, g, ps, in_off, ring_off);
    std::vector<float>& sc = score_at[yi];
    sc.assign(g.sum_h.size(), -1.f);
    if (in_off.empty() || ring_off.empty()) return;
    for (int gy = 0; gy < g.gh; ++gy)
      for (int gx = 0; gx < g.gw; ++gx)
        sc[std::size_t(gy) * std::size_t(g.gw) + std::size_t(gx)] =
            CoarseScoreAt(g, in_off, ring_off, gx, gy, ps.thickness);
  }, 1);
  return score_at;
}

std::vector<PlateSeed> CoarsePeaks(const CoarseGrid& g, const std::vector<std::pair<int, double>>& yaws,
                                   const std::vector<std::vector<float>>& score_at, const DetectConfig& config) {
  std::vector<std::size_t> prev_yaw, next_yaw;
  CyclicYawNeighbours(yaws, prev_yaw, next_yaw);
  std::vector<PlateSeed> seeds;
  const float seed_min = float(config.plates.seed_fraction * config.min_score);
  for (std::size_t yi = 0; yi < yaws.size(); ++yi)
    for (int gy = 0; gy < g.gh; ++gy)
      for (int gx = 0; gx < g.gw; ++gx) {
        const float v = score_at[yi][std::size_t(gy) * std::size_t(g.gw) + std::size_t(gx)];
        if (v < seed_min) continue;
        if (!IsCoarsePeak(g, score_at, yi, prev_yaw[yi], next_yaw[yi], gx, gy)) continue;
        PlateSeed p;
        p.reading = yaws[yi].first;
        p.yaw = yaws[yi].second;
        p.x = g.lo_x + (gx + 0.5) * g.cell, p.y = g.lo_y + (gy + 0.5) * g.cell;
        p.score = v;
        seeds.push_back(p);
      }
  std::stable_sort(seeds.begin(), seeds.end(), [](const PlateSeed& a, const PlateSeed& b) { return a.score > b.score; });
  if (seeds.size() > std::size_t(std::max(0, config.plates.max_seeds))) seeds.resize(std::size_t(std::max(0, config.plates.max_seeds)));
  return seeds;
}

}  // namespace binpick::detect_internal

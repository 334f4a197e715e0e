// The openings of the rim plane (RimOpenings, see bin_internal.hpp): the
// plane's pixels on a grid, the rim closed over glints, the cells the rim
// encloses, their connected regions, and the rim's ring around each.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

#include "pick/bin_internal.hpp"

namespace binpick::pick_internal {
namespace {

// The rim plane's grid (every s-th pixel, as read): per cell, its class (1 =
// on the rim plane, 0 = off it, 2 = not read: outside the rectangle), its
// point when on the plane, and whether it is rim once the rim is closed.
struct RimGrid {
  int gw = 0, gh = 0;
  std::vector<std::uint8_t> cls;
  std::vector<Vec3d> pt;
  std::vector<std::uint8_t> rim;
  std::size_t on_plane = 0;  // cells on the rim plane
  double cell_mm = 0;        // a cell's side at the rim's mean depth

  std::size_t At(int x, int y) const { return std::size_t(y) * std::size_t(gw) + std::size_t(x); }
};

// The grid's classes and points of the plane with normal n through c0 (within
// tol_mm of it), and the cell size (when a cell is on the plane).
RimGrid ClassifyRimPlane(const DepthImage& depth, const CameraIntrinsics& K, int s,
                         const std::optional<PixelRect>& pixels, const Vec3d& n, const Vec3d& c0, double tol_mm) {
  RimGrid g;
  g.gw = (depth.width + s - 1) / s, g.gh = (depth.height + s - 1) / s;
  g.cls.assign(std::size_t(g.gw) * g.gh, 0);
  g.pt.assign(g.cls.size(), Vec3d::Zero());
  double z_sum = 0;
  for (int y = 0; y < g.gh; ++y)
    for (int x = 0; x < g.gw; ++x) {
      const int u = x * s, v = y * s;
      if (pixels && !pixels->Contains(u, v)) {
        g.cls[g.At(x, y)] = 2;
        continue;
      }
      const float z = depth.at(u, v);
      if (!(z > 0) || !std::isfinite(z)) continue;
      const Vec3d p = Vec3f(float((u - K.cx) * z / K.fx), float((v - K.cy) * z / K.fy), z).cast<double>();
      if (std::abs((p - c0).dot(n)) <= tol_mm) {
        g.cls[g.At(x, y)] = 1, g.pt[g.At(x, y)] = p, z_sum += p.z(), ++g.on_plane;
      }
    }
  if (g.on_plane > 0) g.cell_mm = double(s) * (z_sum / double(g.on_plane)) / std::min(K.fx, K.fy);
  return g;
}

// The rim closed by one cell: a rim pixel lost to a glint must not join an
// opening to the outside.
void CloseRim(RimGrid& g) {
  g.rim.assign(g.cls.size(), 0);
  for (int y = 0; y < g.gh; ++y)
    for (int x = 0; x < g.gw; ++x) {
      if (g.cls[g.At(x, y)] == 1) {
        g.rim[g.At(x, y)] = 1;
        continue;
      }
      const bool lr = x > 0 && x + 1 < g.gw && g.cls[g.At(x - 1, y)] == 1 && g.cls[g.At(x + 1, y)] == 1;
      const bool ud = y > 0 && y + 1 < g.gh && g.cls[g.At(x, y - 1)] == 1 && g.cls[g.At(x, y + 1)] == 1;
      g.rim[g.At(x, y)] = lr || ud;
    }
}

// Enclosed: rim met along at least kEnclosingRays of 8 directions within
// max_opening_mm. A rack bin's front wall may stand lower than its rim (a
// sloped lip the hand reaches in over), so an opening is not always closed
// all round: its inside still meets the rim on the other three sides in 5
// directions or more, the outside beyond the lip in 3 or fewer.
constexpr int kEnclosingRays = 5;

// Per cell: the number of the 8 directions in which the rim lies within
// max_cells of it.
std::vector<std::uint8_t> EnclosingHits(const RimGrid& g, int max_cells) {
  const int gw = g.gw, gh = g.gh;
  std::vector<std::uint8_t> hits(g.cls.size(), 0);
  for (const auto& d : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}, std::pair{1, 1},
                        std::pair{-1, -1}, std::pair{1, -1}, std::pair{-1, 1}}) {
    const int dx = d.first, dy = d.second;  // not a structured binding: clang before 16 cannot capture one
    // Walk each line of the grid in the direction opposite to the ray,
    // remembering how far back the rim was last seen.
    const auto walk = [&](int x, int y) {
      int since = std::numeric_limits<int>::max() / 2;
      for (; x >= 0 && y >= 0 && x < gw && y < gh; x -= dx, y -= dy) {
        const std::size_t c = g.At(x, y);
        if (g.rim[c]) {
          since = 0;
          continue;
        }
        if (g.cls[c] == 2) since = std::numeric_limits<int>::max() / 2;
        ++since;
        hits[c] += since <= max_cells;
      }
    };
    // Starts: every cell on the border the walk begins from.
    for (int x = 0; x < gw; ++x)
      for (int y = 0; y < gh; ++y) {
        const bool start_x = dx == 0 ? false : (dx > 0 ? x == gw - 1 : x == 0);
        const bool start_y = dy == 0 ? false : (dy > 0 ? y == gh - 1 : y == 0);
        if (start_x || start_y) walk(x, y);
      }
  }
  return hits;
}

// The connected regions (4-neighbours) of enclosed cells off the rim, in
// order of their first cell; a region that reaches the border (a bin cut by
// it, or the outside) is left empty.
std::vector<std::vector<std::size_t>> EnclosedRegions(const RimGrid& g, const std::vector<std::uint8_t>& hits) {
  const int gw = g.gw, gh = g.gh;
  std::vector<int> label(g.cls.size(), -1);
  std::vector<std::vector<std::size_t>> regions;
  std::vector<std::size_t> stack;
  for (std::size_t start = 0; start < g.cls.size(); ++start) {
    if (g.rim[start] || g.cls[start] == 2 || hits[start] < kEnclosingRays || label[start] >= 0) continue;
    const int id = int(regions.size());
    std::vector<std::size_t> cells;
    bool open = false;  // reaches the border: a bin cut by it, or the outside
    label[start] = id;
    stack.assign(1, start);
    while (!stack.empty()) {
      const std::size_t c = stack.back();
      stack.pop_back();
      cells.push_back(c);
      const int x = int(c % std::size_t(gw)), y = int(c / std::size_t(gw));
      open |= x == 0 || y == 0 || x + 1 == gw || y + 1 == gh;
      for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
        const int xx = x + dx, yy = y + dy;
        if (xx < 0 || yy < 0 || xx >= gw || yy >= gh) continue;
        const std::size_t j = g.At(xx, yy);
        if (g.cls[j] == 2) open = true;
        if (g.rim[j] || g.cls[j] == 2 || hits[j] < kEnclosingRays || label[j] >= 0) continue;
        label[j] = id;
        stack.push_back(j);
      }
    }
    regions.push_back(open ? std::vector<std::size_t>{} : std::move(cells));
  }
  return regions;
}

// The ring of an opening (its cells): the rim points within `reach` cells of
// it (a distance transform from the opening, city-block in cells, bounded to
// the opening's box grown by reach; `dist` is scratch of the grid's size).
std::vector<Vec3d> OpeningRing(const RimGrid& g, const std::vector<std::size_t>& cells, int reach,
                               std::vector<int>& dist) {
  const int gw = g.gw, gh = g.gh;
  int x0 = gw, x1 = -1, y0 = gh, y1 = -1;
  for (std::size_t c : cells) {
    const int x = int(c % std::size_t(gw)), y = int(c / std::size_t(gw));
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  x0 = std::max(0, x0 - reach), y0 = std::max(0, y0 - reach);
  x1 = std::min(gw - 1, x1 + reach), y1 = std::min(gh - 1, y1 + reach);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) dist[g.At(x, y)] = reach + 1;
  std::vector<std::size_t> frontier(cells.begin(), cells.end()), next;
  for (std::size_t c : cells) dist[c] = 0;
  std::vector<Vec3d> ring;
  for (int d = 1; d <= reach && !frontier.empty(); ++d) {
    next.clear();
    for (std::size_t c : frontier) {
      const int x = int(c % std::size_t(gw)), y = int(c / std::size_t(gw));
      for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
        const int xx = x + dx, yy = y + dy;
        if (xx < x0 || yy < y0 || xx > x1 || yy > y1) continue;
        const std::size_t j = g.At(xx, yy);
        if (dist[j] <= d || !g.rim[j]) continue;
        dist[j] = d;
        next.push_back(j);
        if (g.cls[j] == 1) ring.push_back(g.pt[j]);
      }
    }
    frontier.swap(next);
  }
  return ring;
}

}  // namespace

std::vector<std::vector<Vec3d>> RimOpenings(const DepthImage& depth, const CameraIntrinsics& K, int s,
                                            const std::optional<PixelRect>& pixels, const Vec3d& n, const Vec3d& c0,
                                            double tol_mm, double ring_mm, double max_opening_mm) {
  RimGrid g = ClassifyRimPlane(depth, K, s, pixels, n, c0, tol_mm);
  if (g.on_plane == 0) return {};
  CloseRim(g);
  const std::vector<std::uint8_t> hits = EnclosingHits(g, int(std::ceil(max_opening_mm / g.cell_mm)));
  const std::vector<std::vector<std::size_t>> regions = EnclosedRegions(g, hits);
  // The ring of each opening: rim points within ring_mm of it.
  const int reach = std::max(1, int(std::ceil(ring_mm / g.cell_mm)));
  std::vector<std::vector<Vec3d>> out;
  std::vector<int> dist(g.cls.size());
  for (const auto& cells : regions)
    if (cells.size() >= 16) out.push_back(OpeningRing(g, cells, reach, dist));
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return out;
}

}  // namespace binpick::pick_internal

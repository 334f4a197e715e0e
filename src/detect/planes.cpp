// The planes kept out of the voting: the support plane by RANSAC (planes
// along a sample's normal and through three samples) and a least-squares
// refit, then the other planes too large to be a part's face, and the noise
// tails of those.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <unordered_map>

#include <Eigen/Eigenvalues>

#include "detect/planes.hpp"

namespace binpick {

double SupportPlaneMargin(double step_mm, const DetectConfig& config) {
  return std::max(config.planes.margin_rel * step_mm, 1.5 * std::max(0.0, config.depth_noise_mm));
}

double SupportPlaneNormalDeg(double step_mm, const DetectConfig& config) {
  const double sigma = std::max(0.0, config.depth_noise_mm);
  const double radius = std::max(1e-6, config.scene.normal_radius_rel * step_mm);
  return std::max(config.planes.normal_deg, std::atan(1.5 * sigma / radius) * 180.0 / M_PI);
}

std::optional<SupportPlane> FindSupportPlane(const ScenePoints& samples, double step_mm, double min_area_mm2,
                                             const DetectConfig& config) {
  if (!(config.planes.support_min_fraction > 0) || samples.size() < 3) return std::nullopt;
  const float margin = float(SupportPlaneMargin(step_mm, config));
  const float cos_normal = float(std::cos(SupportPlaneNormalDeg(step_mm, config) * M_PI / 180.0));
  // Candidates: planes through one sample along its normal, scored on a fixed
  // subset (1-point RANSAC; a fixed seed and the samples' order make it
  // deterministic).
  const std::size_t n = samples.size();
  constexpr std::size_t kProbe = 4000;
  std::vector<std::uint32_t> probe;
  for (std::size_t k = 0; k < std::min(n, kProbe); ++k) probe.push_back(std::uint32_t(k * n / std::min(n, kProbe)));
  std::mt19937 rng(20261217u);
  std::uniform_int_distribution<std::size_t> pick(0, n - 1);
  const auto on = [&](const Vec3f& normal, float offset, std::size_t i) {
    return std::abs(normal.dot(samples.positions[i]) - offset) <= margin && normal.dot(samples.normals[i]) >= cos_normal;
  };
  const auto count = [&](const Vec3f& normal, float offset, const std::vector<std::uint32_t>& over) {
    std::size_t c = 0;
    for (std::uint32_t i : over) c += on(normal, offset, i);
    return c;
  };
  Vec3f best_n = Vec3f::Zero();
  float best_d = 0;
  std::size_t best = 0;
  for (int it = 0; it < 200; ++it) {
    const std::size_t i = pick(rng);
    const Vec3f& nn = samples.normals[i];
    if (!std::isfinite(nn.x()) || (!samples.edge.empty() && samples.edge[i])) continue;
    const float d = nn.dot(samples.positions[i]);
    const std::size_t c = count(nn, d, probe);
    if (c > best) best = c, best_n = nn, best_d = d;
  }
  // And planes through three samples: at a noise much larger than the normals'
  // radius the samples' own normals scatter by 40-60 deg (a Kinect floor at
  // 1.25 m), and no plane along one of them holds the floor.
  for (int it = 0; it < 200; ++it) {
    const Vec3f& a = samples.positions[pick(rng)];
    const Vec3f& b = samples.positions[pick(rng)];
    const Vec3f& c = samples.positions[pick(rng)];
    Vec3f nn = (b - a).cross(c - a);
    if (!(nn.norm() > 1e-3f)) continue;
    nn.normalize();
    if (nn.dot(samples.towards_sensor) < 0) nn = -nn;
    const float d = nn.dot(a);
    const std::size_t k = count(nn, d, probe);
    if (k > best) best = k, best_n = nn, best_d = d;
  }
  if (best == 0) return std::nullopt;
  // Least-squares refit over all inliers, twice.
  SupportPlane plane;
  Vec3f normal = best_n;
  float offset = best_d;
  for (int pass = 0; pass < 2; ++pass) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    std::size_t m = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (on(normal, offset, i)) mean += samples.positions[i].cast<double>(), ++m;
    if (m < 3) return std::nullopt;
    mean /= double(m);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < n; ++i)
      if (on(normal, offset, i)) {
        const Eigen::Vector3d q = samples.positions[i].cast<double>() - mean;
        cov += q * q.transpose();
      }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    Eigen::Vector3d nd = es.eigenvectors().col(0);
    if (nd.dot(normal.cast<double>()) < 0) nd = -nd;
    normal = nd.cast<float>();
    offset = float(nd.dot(mean));
  }
  plane.normal = normal.cast<double>();
  plane.offset = offset;
  plane.on_plane.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (on(normal, offset, i)) {
      plane.on_plane[i] = 1;
      ++plane.points;
    }
  // Only a surface much larger than the parts is a support: a large flat part
  // filling the view is not removed.
  const double area = double(plane.points) * step_mm * step_mm * config.scene.sampling_rel * config.scene.sampling_rel;
  if (double(plane.points) < config.planes.support_min_fraction * double(n) || area < min_area_mm2) return std::nullopt;
  return plane;
}

ScenePoints WithoutPlane(const ScenePoints& samples, const SupportPlane& plane) {
  ScenePoints out;
  out.towards_sensor = samples.towards_sensor;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (i < plane.on_plane.size() && plane.on_plane[i]) continue;
    out.positions.push_back(samples.positions[i]);
    out.normals.push_back(samples.normals[i]);
    if (!samples.edge.empty()) out.edge.push_back(samples.edge[i]);
  }
  return out;
}

void ExcludePlaneFromBox(OrganizedScene& scene, const SupportPlane& plane, double margin_mm) {
  if (scene.in_box.empty()) return;
  const Vec3f n = plane.normal.cast<float>();
  const float d = float(plane.offset), m = float(margin_mm);
  for (std::size_t i = 0; i < scene.in_box.data.size(); ++i) {
    const Vec3f& p = scene.points.data[i];
    if (scene.in_box.data[i] && std::isfinite(p.x()) && std::abs(n.dot(p) - d) <= m) scene.in_box.data[i] = 0;
  }
}

// The samples flagged in `on` that form the largest piece connected at
// `link_mm` (grid cells of that size, 26 neighbours).
std::vector<std::uint32_t> LargestConnectedPiece(const ScenePoints& samples, const std::vector<std::uint8_t>& on,
                                                 double link_mm) {
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> grid;
  const auto key = [](std::int64_t x, std::int64_t y, std::int64_t z) { return (x * 73856093) ^ (y * 19349663) ^ (z * 83492791); };
  const auto cell_of = [&](const Vec3f& p) {
    return std::array<std::int64_t, 3>{std::int64_t(std::floor(p.x() / link_mm)), std::int64_t(std::floor(p.y() / link_mm)),
                                       std::int64_t(std::floor(p.z() / link_mm))};
  };
  for (std::uint32_t i = 0; i < samples.size(); ++i)
    if (on[i]) {
      const auto c = cell_of(samples.positions[i]);
      grid[key(c[0], c[1], c[2])].push_back(i);
    }
  std::vector<std::uint8_t> seen(samples.size(), 0);
  std::vector<std::uint32_t> best, piece, stack;
  const float link2 = float(link_mm * link_mm);
  for (std::uint32_t s = 0; s < samples.size(); ++s) {
    if (!on[s] || seen[s]) continue;
    piece.clear();
    stack.assign(1, s);
    seen[s] = 1;
    while (!stack.empty()) {
      const std::uint32_t i = stack.back();
      stack.pop_back();
      piece.push_back(i);
      const auto c = cell_of(samples.positions[i]);
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const auto it = grid.find(key(c[0] + dx, c[1] + dy, c[2] + dz));
            if (it == grid.end()) continue;
            for (const std::uint32_t j : it->second)
              if (!seen[j] && (samples.positions[j] - samples.positions[i]).squaredNorm() <= link2)
                seen[j] = 1, stack.push_back(j);
          }
    }
    if (piece.size() > best.size()) best = piece;
  }
  std::sort(best.begin(), best.end());
  return best;
}

namespace {

// Whether `p` lies parallel to one of `planes` (normal, offset) within the
// sensor's noise of it: that plane's noise tail.
bool IsNoiseTail(const SupportPlane& p, const std::vector<std::pair<Vec3f, float>>& planes, double cos_parallel,
                 double band) {
  for (const auto& [n, offset] : planes)
    if (p.normal.dot(n.cast<double>()) >= cos_parallel && std::abs(p.offset - offset) <= band) return true;
  return false;
}

// The further planes: each found among the samples no plane holds yet, kept
// out as its largest connected piece when that is large enough.
void KeepOtherPlanesOut(PreparedScene& prepared, double min_area, double step, const DetectConfig& config,
                        PlanesKeptOut& out) {
  DetectConfig any_share = config;
  any_share.planes.support_min_fraction = 1e-9;
  // Off with the support plane (planes.support_min_fraction 0).
  const int other_planes = config.planes.support_min_fraction > 0 ? config.planes.max_others : 0;
  // The samples of every plane found so far, kept out or not, are not
  // searched again: the search goes on past a plane of level part tops to
  // the walls behind it, and a plane kept out is not found twice.
  SupportPlane searched = out.excluded;
  const double cos_parallel = std::cos(SupportPlaneNormalDeg(step, config) * M_PI / 180.0);
  const double tail_band = SupportPlaneMargin(step, config) + 2.5 * config.depth_noise_mm;
  std::vector<std::pair<Vec3f, float>> tail_of = out.planes;
  if (out.support) tail_of.insert(tail_of.begin(), {out.support->normal.cast<float>(), float(out.support->offset)});
  constexpr int kMaxNoiseTails = 4;
  for (int k = 0, tries = 0, tails = 0; k < other_planes && tries < 2 * other_planes; ++tries) {
    std::vector<std::uint32_t> index;
    for (std::size_t i = 0; i < prepared.samples.size(); ++i)
      if (!searched.on_plane[i]) index.push_back(std::uint32_t(i));
    const ScenePoints left = WithoutPlane(prepared.samples, searched);  // in the order of `index`
    std::optional<SupportPlane> wall = FindSupportPlane(left, step, min_area, any_share);
    if (!wall) break;
    for (std::size_t j = 0; j < left.size(); ++j)
      if (wall->on_plane[j]) searched.on_plane[index[j]] = 1;
    const bool tail = IsNoiseTail(*wall, tail_of, cos_parallel, tail_band) && tails < kMaxNoiseTails;
    if (tail) ++tails, --tries;
    const std::vector<std::uint32_t> piece = LargestConnectedPiece(left, wall->on_plane, 1.5 * step);
    if (double(piece.size()) * step * step * config.scene.sampling_rel * config.scene.sampling_rel < min_area) continue;
    for (const std::uint32_t j : piece) out.excluded.on_plane[index[j]] = 1, ++out.excluded.points;
    if (prepared.organized) ExcludePlaneFromBox(*prepared.organized, *wall, SupportPlaneMargin(step, config));
    out.planes.emplace_back(wall->normal.cast<float>(), float(wall->offset));
    tail_of.emplace_back(wall->normal.cast<float>(), float(wall->offset));
    if (!tail) ++out.other_planes, ++k;
  }
}

}  // namespace

PlanesKeptOut KeepPlanesOut(PreparedScene& prepared, double largest_diameter_mm, double step_mm,
                            const DetectConfig& config) {
  PlanesKeptOut out;
  const double min_area = config.planes.min_area_diam2 * largest_diameter_mm * largest_diameter_mm;
  out.support = FindSupportPlane(prepared.samples, step_mm, min_area, config);
  out.excluded.on_plane.assign(prepared.samples.size(), 0);
  if (out.support) out.excluded.on_plane = out.support->on_plane;
  KeepOtherPlanesOut(prepared, min_area, step_mm, config, out);
  if (!out.any()) return out;
  if (out.support) {
    out.excluded.points += out.support->points;
    if (prepared.organized) ExcludePlaneFromBox(*prepared.organized, *out.support, SupportPlaneMargin(step_mm, config));
    out.planes.emplace_back(out.support->normal.cast<float>(), float(out.support->offset));
  }
  out.off_plane = WithoutPlane(prepared.samples, out.excluded);
  return out;
}

}  // namespace binpick

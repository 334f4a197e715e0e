#include "core/depth_noise.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

namespace binpick {
namespace {

// A window counts as smooth within this factor of the 10th-percentile spread:
// the spread of n = 49 residuals of pure noise varies by about 10 %, a depth
// step or a fold lifts it many times.
constexpr double kSmoothFactor = 2.0;
constexpr double kLowQuantile = 0.1;

double Quantile(std::vector<double> v, double q) {
  const auto k = v.begin() + std::ptrdiff_t(std::min(v.size() - 1, std::size_t(q * double(v.size() - 1))));
  std::nth_element(v.begin(), k, v.end());
  return *k;
}

bool Use(const DepthImage& depth, const Mask& roi, int u, int v) {
  return depth.at(u, v) > 0 && (roi.empty() || roi.at(u, v) != 0);
}

// The smallest positive depth step between horizontal neighbours.
double DepthQuantum(const DepthImage& depth, const Mask& roi) {
  double q = 0;
  for (int v = 0; v < depth.height; ++v)
    for (int u = 0; u + 1 < depth.width; ++u) {
      if (!Use(depth, roi, u, v) || !Use(depth, roi, u + 1, v)) continue;
      const double d = std::abs(double(depth.at(u + 1, v)) - double(depth.at(u, v)));
      if (d > 1e-6 && (q == 0 || d < q)) q = d;
    }
  return q;
}

struct WindowFit {
  double spread = 0, depth = 0;
};

// Least-squares plane z = a + b du + c dv over the window at (u0, v0); false
// when too few pixels have depth.
bool FitWindow(const DepthImage& depth, const Mask& roi, int u0, int v0, const DepthNoiseConfig& cfg, WindowFit& out) {
  const int w = cfg.window_px;
  const int half = w / 2;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double zsum = 0, zsq = 0;
  int n = 0;
  const double z0 = depth.at(u0 + half, v0 + half) > 0 ? depth.at(u0 + half, v0 + half) : 0;
  double ref = z0;
  for (int y = 0; y < w; ++y)
    for (int x = 0; x < w; ++x) {
      const int u = u0 + x, v = v0 + y;
      if (!Use(depth, roi, u, v)) continue;
      if (ref == 0) ref = depth.at(u, v);
      const double z = double(depth.at(u, v)) - ref;  // centred for precision
      const Eigen::Vector3d r(1.0, double(x - half), double(y - half));
      A += r * r.transpose();
      b += r * z;
      zsum += z, zsq += z * z;
      ++n;
    }
  if (n < std::max(4, int(std::ceil(cfg.min_valid_fraction * w * w)))) return false;
  const Eigen::Vector3d p = A.ldlt().solve(b);
  // Sum of squared residuals = z.z - p.(A p) for the least-squares solution.
  const double ssr = std::max(0.0, zsq - p.dot(b));
  out.spread = std::sqrt(ssr / double(n - 3));
  out.depth = ref + zsum / n;
  return true;
}

}  // namespace

DepthNoiseEstimate EstimateDepthNoise(const DepthImage& depth, const Mask& roi, const DepthNoiseConfig& config) {
  DepthNoiseEstimate est;
  DepthNoiseConfig cfg = config;
  cfg.window_px = std::max(3, cfg.window_px | 1);
  const int w = cfg.window_px;
  if (depth.width < w || depth.height < w) return est;
  if (!roi.empty() && (roi.width != depth.width || roi.height != depth.height)) return est;
  const std::size_t tiles_u = std::size_t(depth.width / w), tiles_v = std::size_t(depth.height / w);
  std::size_t k = 1;
  while (cfg.max_windows > 0 && (tiles_u / k) * (tiles_v / k) > cfg.max_windows) ++k;
  std::vector<double> spreads, depths;
  for (std::size_t ty = 0; ty < tiles_v; ty += k)
    for (std::size_t tx = 0; tx < tiles_u; tx += k) {
      WindowFit f;
      if (!FitWindow(depth, roi, int(tx) * w, int(ty) * w, cfg, f)) continue;
      spreads.push_back(f.spread);
      depths.push_back(f.depth);
    }
  if (spreads.size() < cfg.min_windows) return est;
  est.quantum_mm = DepthQuantum(depth, roi);
  const double floor_mm = est.quantum_mm / std::sqrt(12.0);
  const double limit = kSmoothFactor * std::max(Quantile(spreads, kLowQuantile), floor_mm);
  std::vector<double> smooth, smooth_depth;
  for (std::size_t i = 0; i < spreads.size(); ++i)
    if (spreads[i] <= limit) smooth.push_back(spreads[i]), smooth_depth.push_back(depths[i]);
  if (smooth.size() < cfg.min_windows) return est;
  est.windows = smooth.size();
  est.sigma_mm = std::max(Quantile(smooth, 0.5), floor_mm);
  est.depth_mm = Quantile(smooth_depth, 0.5);
  return est;
}

}  // namespace binpick

#include "sim/noise.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/error.hpp"

namespace binpick::sim {
namespace {

// Effect 1: the projector sits at (b, 0, 0) in the camera frame with the same
// orientation and intrinsics, so epipolar lines are image rows. Each row is
// re-rasterised as seen from the projector (1D z-buffer over projector columns,
// spans between neighbouring pixels of one surface filled); a pixel is in
// shadow when the projector sees something nearer along its ray.
void ApplyShadow(DepthImage& depth, const CameraIntrinsics& K, double b) {
  const int W = depth.width;
  std::vector<double> zbuf(std::size_t(W), 0);
  std::vector<double> up(static_cast<std::size_t>(W));
  std::vector<char> shadow(static_cast<std::size_t>(W));
  for (int v = 0; v < depth.height; ++v) {
    std::fill(zbuf.begin(), zbuf.end(), std::numeric_limits<double>::infinity());
    for (int u = 0; u < W; ++u) {
      const double z = depth.at(u, v);
      // Projector column of the point: fx (X - b) / z + cx, with X = (u - cx) z / fx.
      up[u] = z > 0 ? u - K.fx * b / z : std::nan("");
    }
    auto splat = [&](double col, double z) {
      const int c = int(std::lround(col));
      if (c >= 0 && c < W) zbuf[c] = std::min(zbuf[c], z);
    };
    for (int u = 0; u < W; ++u) {
      const double z = depth.at(u, v);
      if (!(z > 0)) continue;
      splat(up[u], z);
      if (u + 1 < W) {
        const double z1 = depth.at(u + 1, v);
        if (z1 > 0 && std::abs(z1 - z) < 0.02 * z) {
          const double a = up[u], c = up[u + 1];
          const int c0 = int(std::ceil(std::min(a, c))), c1 = int(std::floor(std::max(a, c)));
          for (int k = std::max(c0, 0); k <= std::min(c1, W - 1); ++k) {
            const double t = c != a ? (k - a) / (c - a) : 0.0;
            zbuf[k] = std::min(zbuf[k], 1.0 / ((1 - t) / z + t / z1));
          }
        }
      }
    }
    for (int u = 0; u < W; ++u) {
      const double z = depth.at(u, v);
      shadow[u] = 0;
      if (!(z > 0)) continue;
      const int c = int(std::lround(up[u]));
      if (c >= 0 && c < W && zbuf[c] < z - (1.0 + 0.005 * z)) shadow[u] = 1;
    }
    for (int u = 0; u < W; ++u)
      if (shadow[u]) depth.at(u, v) = 0;
  }
}

}  // namespace

double IncidenceAngle(const CameraIntrinsics& K, int u, int v, const Vec3f& n) {
  const Vec3d ray = Vec3d((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0).normalized();
  const double c = std::abs(ray.dot(n.cast<double>()));
  return std::acos(std::clamp(c, 0.0, 1.0));
}

DepthImage ApplySensorNoise(const DepthImage& clean, const Image<Vec3f>& normals, const CameraIntrinsics& K,
                            const NoiseModel& m, std::mt19937_64& rng) {
  if (!m.enabled) return clean;
  if (clean.width != K.width || clean.height != K.height)
    throw InputError("ApplySensorNoise", "depth image is " + std::to_string(clean.width) + "x" + std::to_string(clean.height) +
                                             " but the intrinsics are " + std::to_string(K.width) + "x" + std::to_string(K.height));
  if (normals.width != clean.width || normals.height != clean.height)
    throw InputError("ApplySensorNoise", "the normal image does not match the depth image size (render with want_normals)");
  DepthImage d = clean;
  if (m.shadow_baseline_mm != 0) ApplyShadow(d, K, m.shadow_baseline_mm);

  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double start = m.dropout_start_deg * M_PI / 180, full = m.dropout_full_deg * M_PI / 180;
  DepthImage out = d;
  for (int v = 0; v < d.height; ++v)
    for (int u = 0; u < d.width; ++u) {
      const double z = d.at(u, v);
      if (!(z > 0)) continue;
      // Effect 2.
      const double theta = IncidenceAngle(K, u, v, normals.at(u, v));
      if (theta > start) {
        const double p = full > start ? (theta - start) / (full - start) : 1.0;
        if (uni(rng) < p) {
          out.at(u, v) = 0;
          continue;
        }
      }
      // Effect 3: the largest jump to a 4-neighbour that has depth.
      double other = 0, jump = 0;
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int uu = u + du[k], vv = v + dv[k];
        if (!d.Contains(uu, vv)) continue;
        const double zn = d.at(uu, vv);
        if (zn > 0 && std::abs(zn - z) > jump) {
          jump = std::abs(zn - z);
          other = zn;
        }
      }
      double zv = z;
      if (jump > m.edge_jump_mm + m.edge_jump_rel * z) {
        const double r = uni(rng);
        if (r < m.edge_hole_prob) {
          out.at(u, v) = 0;
          continue;
        }
        if (r < m.edge_hole_prob + m.mixed_pixel_prob) {
          const double a = uni(rng);
          zv = (1 - a) * z + a * other;
        }
      }
      // Effect 4.
      const double th = std::min(theta, 0.5 * M_PI - 0.05);
      const double sigma = m.sigma_a_mm + m.sigma_b_per_mm * (zv - m.sigma_z0_mm) * (zv - m.sigma_z0_mm) +
                           m.sigma_theta_mm * th * th / ((0.5 * M_PI - th) * (0.5 * M_PI - th)) / std::sqrt(zv / 1000.0);
      if (sigma > 0) zv += sigma * gauss(rng);
      // Effect 5.
      if (m.quant_fb_mm_px > 0 && zv > 0) {
        const double disparity = m.quant_fb_mm_px / zv;
        const double q = std::round(disparity * m.disparity_subpixel) / m.disparity_subpixel;
        zv = q > 0 ? m.quant_fb_mm_px / q : 0;
      }
      if (m.output_step_mm > 0) zv = std::round(zv / m.output_step_mm) * m.output_step_mm;
      out.at(u, v) = zv > 0 ? float(zv) : 0.f;
    }
  return out;
}

}  // namespace binpick::sim

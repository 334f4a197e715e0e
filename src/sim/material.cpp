#include "sim/material.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/error.hpp"
#include "sim/noise.hpp"

namespace binpick::sim {

MaterialResponse MaterialResponseFor(Material m) {
  MaterialResponse r;
  r.material = m;
  if (m == Material::kMetal) {
    // Set to reproduce the Zivid scan of steel pins (../shared/data/wrs-pins,
    // 0.27 mm pixels at 0.5 m): no depth along each pin's top line, its sides
    // lost from about 50 deg of incidence, the floor beside it read raised by
    // up to most of the pin's height within 5-15 mm of its outline.
    r.highlight_deg = 12;
    r.highlight_dropout = 0.85;
    r.grazing_start_deg = 50;
    r.grazing_full_deg = 75;
    r.interreflection_mm = 5;
    r.interreflection_min = 0.3;
    r.interreflection_max = 0.8;
  } else if (m == Material::kPlastic) {
    // Subsurface scattering of structured light in light-coloured plastics:
    // the pattern is decoded a fraction of a mm inside the part and blurred
    // over a few pixels. Order of magnitude only; not measured here (no
    // plastic part among the real scans in ../shared/data).
    r.subsurface_bias_mm = 0.5;
    r.subsurface_blur_px = 2;
  }
  return r;
}

Material ParseMaterial(const std::string& name) {
  if (name == "matte") return Material::kMatte;
  if (name == "plastic") return Material::kPlastic;
  if (name == "metal") return Material::kMetal;
  throw UsageError("unknown material '" + name + "'; known materials: matte, plastic, metal");
}

std::string MaterialName(Material m) {
  switch (m) {
    case Material::kMatte: return "matte";
    case Material::kPlastic: return "plastic";
    case Material::kMetal: return "metal";
  }
  return "?";
}

namespace {

// For every pixel, the index of the nearest seed pixel (a part's, with clean
// depth), by two raster passes over 8-neighbours carrying the seed (an
// approximate Euclidean distance transform); -1 where none was reached.
std::vector<std::int64_t> NearestSeed(const Image<std::int32_t>& instance, const DepthImage& clean) {
  const int W = instance.width, H = instance.height;
  std::vector<std::int64_t> seed(instance.data.size(), -1);
  std::vector<double> d2(instance.data.size(), std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < seed.size(); ++i)
    if (instance.data[i] >= 0 && clean.data[i] > 0) seed[i] = std::int64_t(i), d2[i] = 0;
  const auto relax = [&](int u, int v, int du, int dv) {
    const int uu = u + du, vv = v + dv;
    if (uu < 0 || vv < 0 || uu >= W || vv >= H) return;
    const std::size_t i = std::size_t(v) * std::size_t(W) + std::size_t(u), j = std::size_t(vv) * std::size_t(W) + std::size_t(uu);
    if (seed[j] < 0) return;
    const double su = double(seed[j] % W) - u, sv = double(seed[j] / W) - v;
    const double d = su * su + sv * sv;
    if (d < d2[i]) d2[i] = d, seed[i] = seed[j];
  };
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) relax(u, v, -1, 0), relax(u, v, 0, -1), relax(u, v, -1, -1), relax(u, v, 1, -1);
  for (int v = H - 1; v >= 0; --v)
    for (int u = W - 1; u >= 0; --u) relax(u, v, 1, 0), relax(u, v, 0, 1), relax(u, v, 1, 1), relax(u, v, -1, 1);
  return seed;
}

void ApplyMetal(DepthImage& out, const SceneImage& image, const CameraIntrinsics& K, const MaterialResponse& r,
                std::mt19937_64& rng) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  // One interreflection strength per part, drawn first, in instance order.
  int parts = 0;
  for (std::int32_t id : image.instance.data) parts = std::max(parts, id + 1);
  std::vector<double> strength(static_cast<std::size_t>(parts));
  for (double& a : strength) a = r.interreflection_min + (r.interreflection_max - r.interreflection_min) * uni(rng);
  // 3. Interreflection onto the bin beside the parts (before the parts' own
  // dropouts: the light is bounced whether or not the camera sees the part).
  if (r.interreflection_mm > 0 && parts > 0) {
    const std::vector<std::int64_t> seed = NearestSeed(image.instance, image.depth);
    const int W = out.width;
    for (std::size_t i = 0; i < out.data.size(); ++i) {
      const float z = out.data[i];
      if (image.instance.data[i] != -2 || !(z > 0) || seed[i] < 0) continue;
      const std::size_t s = std::size_t(seed[i]);
      const double zp = image.depth.data[s];
      if (!(zp < z)) continue;  // only onto what lies below the part
      const double du = double(s % std::size_t(W)) - double(i % std::size_t(W));
      const double dv = double(s / std::size_t(W)) - double(i / std::size_t(W));
      const double d_mm = std::sqrt(du * du + dv * dv) * z / std::min(K.fx, K.fy);
      if (d_mm > 4 * r.interreflection_mm) continue;
      const double a = strength[std::size_t(image.instance.data[s])] * std::exp(-d_mm / r.interreflection_mm);
      out.data[i] = float(z + (zp - z) * a);
    }
  }
  // 1 and 2. Highlights and grazing angles on the parts.
  const double hl = r.highlight_deg * M_PI / 180, g0 = r.grazing_start_deg * M_PI / 180, g1 = r.grazing_full_deg * M_PI / 180;
  for (int v = 0; v < out.height; ++v)
    for (int u = 0; u < out.width; ++u) {
      const std::size_t i = std::size_t(v) * std::size_t(out.width) + std::size_t(u);
      if (image.instance.data[i] < 0 || !(out.data[i] > 0)) continue;
      const double theta = IncidenceAngle(K, u, v, image.normals.data[i]);
      const double x = uni(rng);
      double p = 0;
      if (theta < hl) p = r.highlight_dropout;
      if (theta > g0) p = std::max(p, g1 > g0 ? std::min(1.0, (theta - g0) / (g1 - g0)) : 1.0);
      if (x < p) out.data[i] = 0;
    }
}

void ApplyPlastic(DepthImage& out, const SceneImage& image, const MaterialResponse& r) {
  for (std::size_t i = 0; i < out.data.size(); ++i)
    if (image.instance.data[i] >= 0 && out.data[i] > 0) out.data[i] += float(r.subsurface_bias_mm);
  if (r.subsurface_blur_px <= 0) return;
  const DepthImage biased = out;
  const int W = out.width, H = out.height, k = r.subsurface_blur_px;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const std::size_t i = std::size_t(v) * std::size_t(W) + std::size_t(u);
      const std::int32_t id = image.instance.data[i];
      if (id < 0 || !(biased.data[i] > 0)) continue;
      double sum = 0;
      int n = 0;
      for (int y = std::max(0, v - k); y <= std::min(H - 1, v + k); ++y)
        for (int x = std::max(0, u - k); x <= std::min(W - 1, u + k); ++x) {
          const std::size_t j = std::size_t(y) * std::size_t(W) + std::size_t(x);
          if (image.instance.data[j] == id && biased.data[j] > 0) sum += biased.data[j], ++n;
        }
      out.data[i] = float(sum / n);
    }
}

}  // namespace

DepthImage ApplyMaterial(const DepthImage& measured, const SceneImage& image, const CameraIntrinsics& K,
                         const MaterialResponse& response, std::mt19937_64& rng) {
  if (response.material == Material::kMatte) return measured;
  const std::size_t n = measured.data.size();
  if (measured.width != K.width || measured.height != K.height || image.instance.data.size() != n ||
      image.normals.data.size() != n || image.depth.data.size() != n)
    throw InputError("ApplyMaterial", "the measured depth, the rendered scene and the intrinsics differ in size");
  DepthImage out = measured;
  if (response.material == Material::kMetal) ApplyMetal(out, image, K, response, rng);
  if (response.material == Material::kPlastic) ApplyPlastic(out, image, response);
  return out;
}

}  // namespace binpick::sim

// The scene as pick planning sees it: the organized cloud, per-instance
// renders (cropped to their silhouettes) and which pixels belong to whom.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/depth_noise.hpp"
#include "core/error.hpp"
#include "core/render.hpp"
#include "pick/pick.hpp"

namespace binpick {

PickScene MakePickScene(const DetectScene& scene) {
  if (!scene.depth || !scene.K)
    throw InputError("scene", "pick planning needs a depth image with camera intrinsics (an unorganized cloud is not enough)");
  PickScene out;
  scene.K->Validate("scene intrinsics");
  out.depth = *scene.depth;
  out.K = *scene.K;
  out.cloud = BackProject(out.depth, out.K);  // throws on a size mismatch
  return out;
}

double ResolveDepthNoise(const PickScene& scene, const std::optional<BinModel>& bin, const PickConfig& config,
                         bool* estimated) {
  if (estimated) *estimated = config.depth_noise_mm < 0;
  if (config.depth_noise_mm >= 0) return config.depth_noise_mm;
  DepthNoiseEstimate est;
  if (bin) {
    // The pixels inside the walls' footprint, from the floor to the rim.
    Mask inside(scene.depth.width, scene.depth.height, 0);
    const Pose3d T_bin_camera = bin->T_camera_bin.inverse();
    for (int v = 0; v < scene.depth.height; ++v)
      for (int u = 0; u < scene.depth.width; ++u) {
        const Vec3f& p = scene.cloud.positions[std::size_t(v) * scene.cloud.width + std::size_t(u)];
        if (!PointCloud::IsValid(p)) continue;
        const Vec3d q = T_bin_camera * p.cast<double>();
        if (std::abs(q.x()) <= 0.5 * bin->inner_size_mm.x() && std::abs(q.y()) <= 0.5 * bin->inner_size_mm.y() &&
            q.z() > -bin->floor_thickness_mm && q.z() <= bin->inner_size_mm.z())
          inside.at(u, v) = 255;
      }
    est = EstimateDepthNoise(scene.depth, inside);
  }
  if (!est.valid() && config.roi_px) {
    Mask inside(scene.depth.width, scene.depth.height, 0);
    for (int v = 0; v < scene.depth.height; ++v)
      for (int u = 0; u < scene.depth.width; ++u) inside.at(u, v) = config.roi_px->Contains(u, v) ? 255 : 0;
    est = EstimateDepthNoise(scene.depth, inside);
  }
  if (!est.valid()) est = EstimateDepthNoise(scene.depth);
  return est.valid() ? est.sigma_mm : 0.0;
}

namespace {

// Point splatting for models without a mesh: each sample covers a disc of
// radius sampling_step / 2 facing the camera.
InstanceRender SplatSamples(const PartModel& model, const Pose3d& T_camera_object, const CameraIntrinsics& K) {
  InstanceRender r;
  const double radius = std::max(0.5 * model.sampling_step, 0.5);
  int umin = K.width, vmin = K.height, umax = -1, vmax = -1;
  std::vector<Vec3d> pts;
  pts.reserve(model.samples.size());
  for (const Vec3f& p : model.samples.positions) {
    const Vec3d c = T_camera_object * p.cast<double>();
    if (c.z() < 1.0) continue;
    pts.push_back(c);
    const double rp = K.fx * radius / c.z();
    const double u = K.fx * c.x() / c.z() + K.cx, v = K.fy * c.y() / c.z() + K.cy;
    umin = std::min(umin, int(std::floor(u - rp)));
    umax = std::max(umax, int(std::ceil(u + rp)));
    vmin = std::min(vmin, int(std::floor(v - rp)));
    vmax = std::max(vmax, int(std::ceil(v + rp)));
  }
  umin = std::max(umin, 0), vmin = std::max(vmin, 0), umax = std::min(umax, K.width - 1), vmax = std::min(vmax, K.height - 1);
  if (umax < umin || vmax < vmin) return r;
  r.u0 = umin, r.v0 = vmin;
  r.depth = DepthImage(umax - umin + 1, vmax - vmin + 1, 0.0f);
  for (const Vec3d& c : pts) {
    const double rp = K.fx * radius / c.z();
    const double u = K.fx * c.x() / c.z() + K.cx, v = K.fy * c.y() / c.z() + K.cy;
    for (int y = int(std::ceil(v - rp)); y <= int(std::floor(v + rp)); ++y)
      for (int x = int(std::ceil(u - rp)); x <= int(std::floor(u + rp)); ++x) {
        const int cx = x - r.u0, cy = y - r.v0;
        if (cx < 0 || cy < 0 || cx >= r.depth.width || cy >= r.depth.height) continue;
        float& d = r.depth.at(cx, cy);
        if (d == 0 || c.z() < d) d = float(c.z());
      }
  }
  return r;
}

}  // namespace

InstanceRender RenderDetection(const PartModel& model, const Pose3d& T_camera_object, const CameraIntrinsics& K) {
  if (model.mesh.vertices.empty() || model.mesh.faces.empty()) return SplatSamples(model, T_camera_object, K);
  InstanceRender r;
  double umin = std::numeric_limits<double>::infinity(), vmin = umin, umax = -umin, vmax = -umin;
  bool behind = false;
  for (const Vec3f& p : model.mesh.vertices) {
    const Vec3d c = T_camera_object * p.cast<double>();
    if (c.z() < 1.0) {
      behind = true;
      break;
    }
    const double u = K.fx * c.x() / c.z() + K.cx, v = K.fy * c.y() / c.z() + K.cy;
    umin = std::min(umin, u), umax = std::max(umax, u), vmin = std::min(vmin, v), vmax = std::max(vmax, v);
  }
  int u0 = 0, v0 = 0, u1 = K.width - 1, v1 = K.height - 1;
  if (!behind) {
    u0 = std::max(0, int(std::floor(umin))), v0 = std::max(0, int(std::floor(vmin)));
    u1 = std::min(K.width - 1, int(std::ceil(umax))), v1 = std::min(K.height - 1, int(std::ceil(vmax)));
  }
  if (u1 < u0 || v1 < v0) return r;
  // CameraIntrinsics::Validate wants the principal point within [-size, 2 size]
  // of the crop: grow the crop towards it where needed (at most about 2x).
  const auto grow = [](int& lo, int& hi, double c, int limit) {
    if (c - lo > 2.0 * (hi - lo + 1)) hi = std::min(limit - 1, std::max(hi, int(std::ceil(lo + (c - lo) / 2.0))));
    if (lo - c > double(hi - lo + 1)) lo = std::max(0, std::min(lo, int(std::floor((hi + 1 + c) / 2.0))));
  };
  grow(u0, u1, K.cx, K.width);
  grow(v0, v1, K.cy, K.height);
  // The crop is a camera with the principal point shifted (pixel centres stay integer).
  CameraIntrinsics crop = K;
  crop.cx = K.cx - u0;
  crop.cy = K.cy - v0;
  crop.width = u1 - u0 + 1;
  crop.height = v1 - v0 + 1;
  RenderOutput out = RenderDepth({RenderInstance{&model.mesh, T_camera_object}}, crop);
  r.u0 = u0, r.v0 = v0;
  r.depth = std::move(out.depth);
  return r;
}

Image<std::int32_t> AssignPixels(const PickScene& scene, const std::vector<InstanceRender>& renders,
                                 const PickConfig& config) {
  const int W = scene.depth.width, H = scene.depth.height;
  Image<std::int32_t> owner(W, H, -1);
  Image<float> best(W, H, std::numeric_limits<float>::infinity());
  const float tol = float(config.own_point_tolerance_mm + 2 * config.depth_noise_mm);
  for (std::size_t j = 0; j < renders.size(); ++j) {
    const InstanceRender& r = renders[j];
    if (r.empty()) continue;
    // The pose's error at the silhouette: the rendered depth is compared up to
    // own_point_halo_mm away, in pixels at the render's mean depth.
    double zsum = 0;
    int zn = 0;
    for (const float d : r.depth.data)
      if (d > 0) zsum += d, ++zn;
    if (zn == 0) continue;
    const double px_per_mm = std::min(scene.K.fx, scene.K.fy) * zn / zsum;
    const int window = std::max(1, int(std::ceil(std::max(0.0, config.own_point_halo_mm) * px_per_mm - 1e-9)));
    const int ua = std::max(0, r.u0 - window), ub = std::min(W - 1, r.u0 + r.depth.width - 1 + window);
    const int va = std::max(0, r.v0 - window), vb = std::min(H - 1, r.v0 + r.depth.height - 1 + window);
    // The rendered depths' minimum and maximum along each row over 2 window + 1
    // pixels (rows va - window .. vb + window). Off the silhouette, a measured
    // depth at or below the window's minimum (above its maximum) is nearest to
    // that extreme, so the (2 window + 1)^2 scan is needed only for depths
    // in between; the result is the scan's, bit for bit.
    constexpr float kInf = std::numeric_limits<float>::infinity();
    const int gw = ub - ua + 1, gh = vb - va + 1 + 2 * window;
    std::vector<float> row_min(std::size_t(gw) * std::size_t(gh), kInf), row_max(row_min.size(), -kInf);
    for (int y = 0; y < gh; ++y)
      for (int x = 0; x < gw; ++x) {
        float mn = kInf, mx = -kInf;
        for (int dx = -window; dx <= window; ++dx) {
          const float d = r.At(ua + x + dx, va - window + y);
          if (d > 0) mn = std::min(mn, d), mx = std::max(mx, d);
        }
        row_min[std::size_t(y) * gw + x] = mn, row_max[std::size_t(y) * gw + x] = mx;
      }
    for (int v = va; v <= vb; ++v) {
      for (int u = ua; u <= ub; ++u) {
        const float z = scene.depth.at(u, v);
        if (!(z > 0)) continue;
        float diff = kInf;
        const float centre = r.At(u, v);
        if (centre > 0) {
          diff = std::abs(z - centre);
        } else {
          float mn = kInf, mx = -kInf;
          for (int dy = 0; dy <= 2 * window; ++dy) {
            const std::size_t k = std::size_t(v - va + dy) * gw + std::size_t(u - ua);
            mn = std::min(mn, row_min[k]), mx = std::max(mx, row_max[k]);
          }
          if (mn == kInf) {
            // no rendered pixel within the window
          } else if (z <= mn) {
            diff = mn - z;
          } else if (z >= mx) {
            diff = z - mx;
          } else {
            for (int dy = -window; dy <= window; ++dy)
              for (int dx = -window; dx <= window; ++dx) {
                const float d = r.At(u + dx, v + dy);
                if (d > 0) diff = std::min(diff, std::abs(z - d));
              }
          }
        }
        if (diff <= tol && diff < best.at(u, v)) {
          best.at(u, v) = diff;
          owner.at(u, v) = std::int32_t(j);
        }
      }
    }
  }
  return owner;
}

}  // namespace binpick

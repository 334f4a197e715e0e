// CPU z-buffer rasteriser (see core/render.hpp for the contract).
//
// Method: every triangle is moved into the camera frame, clipped against the
// plane z = z_near (Sutherland-Hodgman on one plane), projected, and
// rasterised over its pixel bounding box with edge functions evaluated at the
// pixel centres (integer coordinates). Coverage is inclusive (a pixel centre
// exactly on an edge belongs to both triangles), so closed meshes have no
// cracks. Depth is perspective-correct: 1/z of a plane is affine in (u, v),
// so it is interpolated with the barycentric weights and inverted per pixel.
// Ties (equal depth) keep the triangle that comes first in (instance, face)
// order, which makes the result independent of the thread count.
//
// Parallelism: the image is split into fixed bands of rows; each band scans
// the list of projected triangles and draws the rows it owns. A pixel's value
// depends only on the triangles covering it, in their fixed order.
#include "core/render.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "core/parallel.hpp"

namespace binpick {
namespace {

struct ScreenTriangle {
  std::array<double, 3> u, v;   // pixel coordinates of the vertices
  std::array<double, 3> inv_z;  // 1 / z_camera of the vertices
  int v_min, v_max, u_min, u_max;  // inclusive pixel bounds, clamped to the image
  std::int32_t instance;
  Vec3f normal_camera;  // unit, towards the camera
};

// Clips the camera-frame triangle (a, b, c) against z >= z_near; returns the
// polygon (0, 3 or 4 vertices).
int ClipNear(const std::array<Vec3d, 3>& tri, double z_near, std::array<Vec3d, 4>& out) {
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const Vec3d& p = tri[i];
    const Vec3d& q = tri[(i + 1) % 3];
    const bool p_in = p.z() >= z_near;
    const bool q_in = q.z() >= z_near;
    if (p_in) out[n++] = p;
    if (p_in != q_in) {
      const double t = (z_near - p.z()) / (q.z() - p.z());
      Vec3d x = p + t * (q - p);
      x.z() = z_near;
      out[n++] = x;
    }
  }
  return n;
}

void AddScreenTriangle(const Vec3d& a, const Vec3d& b, const Vec3d& c, std::int32_t instance,
                       const Vec3f& normal_camera, const CameraIntrinsics& K, std::vector<ScreenTriangle>& out) {
  ScreenTriangle t;
  const std::array<const Vec3d*, 3> p{&a, &b, &c};
  for (int i = 0; i < 3; ++i) {
    t.inv_z[i] = 1.0 / p[i]->z();
    t.u[i] = K.fx * p[i]->x() * t.inv_z[i] + K.cx;
    t.v[i] = K.fy * p[i]->y() * t.inv_z[i] + K.cy;
  }
  const double area = (t.u[1] - t.u[0]) * (t.v[2] - t.v[0]) - (t.v[1] - t.v[0]) * (t.u[2] - t.u[0]);
  if (!(std::abs(area) > 1e-12)) return;  // edge-on or degenerate: covers no pixel centre robustly
  const double umin = std::min({t.u[0], t.u[1], t.u[2]});
  const double umax = std::max({t.u[0], t.u[1], t.u[2]});
  const double vmin = std::min({t.v[0], t.v[1], t.v[2]});
  const double vmax = std::max({t.v[0], t.v[1], t.v[2]});
  if (!(umax >= 0 && vmax >= 0 && umin <= K.width - 1 && vmin <= K.height - 1)) return;
  t.u_min = std::max(0, int(std::ceil(umin)));
  t.u_max = std::min(K.width - 1, int(std::floor(umax)));
  t.v_min = std::max(0, int(std::ceil(vmin)));
  t.v_max = std::min(K.height - 1, int(std::floor(vmax)));
  if (t.u_min > t.u_max || t.v_min > t.v_max) return;
  if (area < 0) {  // make the winding positive in pixel coordinates
    std::swap(t.u[1], t.u[2]);
    std::swap(t.v[1], t.v[2]);
    std::swap(t.inv_z[1], t.inv_z[2]);
  }
  t.instance = instance;
  t.normal_camera = normal_camera;
  out.push_back(t);
}

// Projects the triangles of one instance (in face order) into `out`.
void ProjectInstance(const RenderInstance& inst, std::int32_t index, const CameraIntrinsics& K, double z_near,
                     std::vector<ScreenTriangle>& out) {
  const TriangleMesh& mesh = *inst.mesh;
  std::vector<Vec3d> v_camera(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) v_camera[i] = inst.T_camera_object * mesh.vertices[i].cast<double>();
  const std::size_t nv = mesh.vertices.size();
  // Pixel coordinates of the vertices in front of z_near, as AddScreenTriangle
  // computes them: a triangle whose bounding box holds no pixel centre of the
  // image is dropped before its normal and clipping are computed (it would be
  // dropped there anyway). A fine CAD mesh seen small is mostly such triangles.
  std::vector<double> pu(nv), pv(nv);
  for (std::size_t i = 0; i < nv; ++i) {
    const Vec3d& c = v_camera[i];
    if (!(c.z() >= z_near)) continue;
    const double iz = 1.0 / c.z();
    pu[i] = K.fx * c.x() * iz + K.cx;
    pv[i] = K.fy * c.y() * iz + K.cy;
  }
  out.reserve(mesh.faces.size() / 4);
  for (const Vec3i& f : mesh.faces) {
    if (f[0] < 0 || f[1] < 0 || f[2] < 0 || std::size_t(f[0]) >= nv || std::size_t(f[1]) >= nv || std::size_t(f[2]) >= nv)
      throw InputError("RenderDepth", "instance " + std::to_string(index) + " has a face index outside its vertex list");
    const std::array<Vec3d, 3> tri{v_camera[f[0]], v_camera[f[1]], v_camera[f[2]]};
    if (tri[0].z() < z_near && tri[1].z() < z_near && tri[2].z() < z_near) continue;
    if (tri[0].z() >= z_near && tri[1].z() >= z_near && tri[2].z() >= z_near) {
      const double umin = std::min({pu[f[0]], pu[f[1]], pu[f[2]]}), umax = std::max({pu[f[0]], pu[f[1]], pu[f[2]]});
      const double vmin = std::min({pv[f[0]], pv[f[1]], pv[f[2]]}), vmax = std::max({pv[f[0]], pv[f[1]], pv[f[2]]});
      if (!(umax >= 0 && vmax >= 0 && umin <= K.width - 1 && vmin <= K.height - 1)) continue;
      if (std::max(0, int(std::ceil(umin))) > std::min(K.width - 1, int(std::floor(umax))) ||
          std::max(0, int(std::ceil(vmin))) > std::min(K.height - 1, int(std::floor(vmax))))
        continue;
    }
    Vec3d n = (tri[1] - tri[0]).cross(tri[2] - tri[0]);
    const double len = n.norm();
    if (!(len > 0)) continue;
    n /= len;
    if (n.dot(tri[0]) > 0) {
      if (inst.cull_back_faces) continue;
      n = -n;
    }  // n.p is constant over the plane: one test per face
    const Vec3f n_f = n.cast<float>();
    std::array<Vec3d, 4> poly;
    const int m = ClipNear(tri, z_near, poly);
    if (m < 3) continue;
    AddScreenTriangle(poly[0], poly[1], poly[2], index, n_f, K, out);
    if (m == 4) AddScreenTriangle(poly[0], poly[2], poly[3], index, n_f, K, out);
  }
}

// Draws rows [row_begin, row_end) of every triangle into the z-buffer (1/z,
// larger is nearer) and the triangle-index image.
void RasteriseBand(const std::vector<const ScreenTriangle*>& band_tris, int width, int row_begin, int row_end,
                   std::vector<double>& inv_depth, std::vector<const ScreenTriangle*>& hit) {
  for (const ScreenTriangle* tp : band_tris) {
    const ScreenTriangle& t = *tp;
    const int r0 = std::max(row_begin, t.v_min);
    const int r1 = std::min(row_end - 1, t.v_max);
    if (r0 > r1) continue;
    // Edge functions E_i(u, v) = A_i u + B_i v + C_i, positive inside.
    std::array<double, 3> A, B, C;
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3;
      A[i] = t.v[i] - t.v[j];
      B[i] = t.u[j] - t.u[i];
      C[i] = t.u[i] * t.v[j] - t.u[j] * t.v[i];
    }
    const double area = C[0] + C[1] + C[2];
    if (!(area > 0)) continue;
    const double inv_area = 1.0 / area;
    // Weight of vertex i is the edge opposite to it: E_{(i+1)%3}.
    for (int v = r0; v <= r1; ++v) {
      const std::size_t row = std::size_t(v) * width;
      for (int u = t.u_min; u <= t.u_max; ++u) {
        const double e0 = A[0] * u + B[0] * v + C[0];
        const double e1 = A[1] * u + B[1] * v + C[1];
        const double e2 = A[2] * u + B[2] * v + C[2];
        if (e0 < 0 || e1 < 0 || e2 < 0) continue;
        const double iz = (e1 * t.inv_z[0] + e2 * t.inv_z[1] + e0 * t.inv_z[2]) * inv_area;
        const std::size_t p = row + u;
        if (iz > inv_depth[p]) {
          inv_depth[p] = iz;
          hit[p] = tp;
        }
      }
    }
  }
}

}  // namespace

RenderOutput RenderDepth(const std::vector<RenderInstance>& instances, const CameraIntrinsics& K_full,
                         const RenderConfig& config, int threads) {
  K_full.Validate("RenderDepth");
  CameraIntrinsics K = K_full;
  const auto& w = config.window;
  if (w[0] != 0 || w[1] != 0 || w[2] != 0 || w[3] != 0) {
    if (w[0] < 0 || w[1] < 0 || w[2] <= 0 || w[3] <= 0 || w[0] + w[2] > K_full.width || w[1] + w[3] > K_full.height)
      throw InputError("RenderConfig.window", "the crop {" + std::to_string(w[0]) + ", " + std::to_string(w[1]) + ", " + std::to_string(w[2]) +
                                                  ", " + std::to_string(w[3]) + "} is not inside the " + std::to_string(K_full.width) + "x" +
                                                  std::to_string(K_full.height) + " image");
    K.cx -= w[0];
    K.cy -= w[1];
    K.width = w[2];
    K.height = w[3];
  }
  if (!(config.z_near_mm > 0) || !std::isfinite(config.z_near_mm))
    throw InputError("RenderConfig.z_near_mm", "must be a positive finite distance in mm");
  for (std::size_t i = 0; i < instances.size(); ++i)
    if (instances[i].mesh == nullptr)
      throw InputError("RenderDepth", "instance " + std::to_string(i) + " has no mesh");

  // Projection per instance in parallel, concatenated in instance order.
  std::vector<std::vector<ScreenTriangle>> per_instance(instances.size());
  ParallelFor(instances.size(), threads, [&](std::size_t i) {
    ProjectInstance(instances[i], std::int32_t(i), K, config.z_near_mm, per_instance[i]);
  }, 1);
  const int W = K.width, H = K.height;
  const std::size_t n = std::size_t(W) * H;
  std::vector<double> inv_depth(n, 0.0);
  std::vector<const ScreenTriangle*> hit(n, nullptr);
  constexpr int kBandRows = 16;
  const std::size_t bands = std::size_t((H + kBandRows - 1) / kBandRows);
  // Triangles per band, in (instance, face) order (keeps the tie rule).
  std::vector<std::vector<const ScreenTriangle*>> band_tris(bands);
  for (const auto& list : per_instance)
    for (const ScreenTriangle& t : list)
      for (int b = t.v_min / kBandRows; b <= t.v_max / kBandRows; ++b) band_tris[b].push_back(&t);
  ParallelFor(bands, threads, [&](std::size_t b) {
    const int r0 = int(b) * kBandRows;
    RasteriseBand(band_tris[b], W, r0, std::min(H, r0 + kBandRows), inv_depth, hit);
  }, 1);

  RenderOutput out;
  out.depth = DepthImage(W, H, 0.0f);
  out.instance = Image<std::int32_t>(W, H, -1);
  if (config.want_normals) out.normals = Image<Vec3f>(W, H, Vec3f::Zero());
  for (std::size_t p = 0; p < n; ++p) {
    const ScreenTriangle* t = hit[p];
    if (!t) continue;
    out.depth.data[p] = float(1.0 / inv_depth[p]);
    out.instance.data[p] = t->instance;
    if (config.want_normals) out.normals.data[p] = t->normal_camera;
  }
  return out;
}

}  // namespace binpick

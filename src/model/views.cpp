#include "model/views.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/parallel.hpp"

namespace binpick {
namespace {

// Orthonormal image axes (a, b) for a camera looking along -dir.
void ImageAxes(const Vec3f& dir, Vec3f& a, Vec3f& b) {
  const Vec3f helper = std::abs(dir.z()) < 0.9f ? Vec3f::UnitZ() : Vec3f::UnitX();
  a = helper.cross(dir).normalized();
  b = dir.cross(a);
}

struct ZBuffer {
  float u0 = 0, v0 = 0, inv_cell = 1;
  int w = 0, h = 0;
  std::vector<float> depth;  // larger = nearer the camera; -inf = empty
  bool Cell(float u, float v, int& iu, int& iv) const {
    iu = int(std::floor((u - u0) * inv_cell));
    iv = int(std::floor((v - v0) * inv_cell));
    return iu >= 0 && iv >= 0 && iu < w && iv < h;
  }
  void Put(int iu, int iv, float d) {
    float& z = depth[std::size_t(iv) * w + iu];
    z = std::max(z, d);
  }
};

void RasteriseTriangle(ZBuffer& zb, const Vec3f& p0, const Vec3f& p1, const Vec3f& p2) {
  // p = (u, v, depth). Cell (iu, iv) centre at u0 + (iu + 0.5) * cell.
  const float cell = 1.0f / zb.inv_cell;
  const float umin = std::min({p0.x(), p1.x(), p2.x()}), umax = std::max({p0.x(), p1.x(), p2.x()});
  const float vmin = std::min({p0.y(), p1.y(), p2.y()}), vmax = std::max({p0.y(), p1.y(), p2.y()});
  const int iu0 = std::max(0, int(std::floor((umin - zb.u0) * zb.inv_cell - 0.5f)));
  const int iu1 = std::min(zb.w - 1, int(std::ceil((umax - zb.u0) * zb.inv_cell - 0.5f)));
  const int iv0 = std::max(0, int(std::floor((vmin - zb.v0) * zb.inv_cell - 0.5f)));
  const int iv1 = std::min(zb.h - 1, int(std::ceil((vmax - zb.v0) * zb.inv_cell - 0.5f)));
  const float det = (p1.x() - p0.x()) * (p2.y() - p0.y()) - (p2.x() - p0.x()) * (p1.y() - p0.y());
  if (std::abs(det) < 1e-12f) return;  // edge-on: its neighbours in a closed mesh occlude instead
  const float inv_det = 1.0f / det;
  for (int iv = iv0; iv <= iv1; ++iv) {
    const float v = zb.v0 + (float(iv) + 0.5f) * cell;
    for (int iu = iu0; iu <= iu1; ++iu) {
      const float u = zb.u0 + (float(iu) + 0.5f) * cell;
      const float l1 = ((u - p0.x()) * (p2.y() - p0.y()) - (p2.x() - p0.x()) * (v - p0.y())) * inv_det;
      const float l2 = ((p1.x() - p0.x()) * (v - p0.y()) - (u - p0.x()) * (p1.y() - p0.y())) * inv_det;
      const float l0 = 1.0f - l1 - l2;
      if (l0 < -1e-6f || l1 < -1e-6f || l2 < -1e-6f) continue;
      zb.Put(iu, iv, l0 * p0.z() + l1 * p1.z() + l2 * p2.z());
    }
  }
}

}  // namespace

std::vector<Vec3f> SphereViewDirections(int count) {
  std::vector<Vec3f> dirs;
  if (count <= 0) return dirs;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < count; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / count;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden * i;
    dirs.emplace_back(float(r * std::cos(phi)), float(r * std::sin(phi)), float(z));
  }
  return dirs;
}

ViewSet ComputeViews(const PointCloud& samples, const TriangleMesh* mesh, const std::vector<Vec3f>& directions,
                     double step, int threads) {
  ViewSet views;
  views.view_dirs = directions;
  views.visible.assign(directions.size(), {});
  if (samples.empty() || !(step > 0)) return views;
  const bool use_mesh = mesh != nullptr && !mesh->faces.empty();
  const std::vector<Vec3f>& geometry = use_mesh ? mesh->vertices : samples.positions;
  Vec3f lo = geometry[0], hi = geometry[0];
  for (const Vec3f& p : geometry) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  for (const Vec3f& p : samples.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Vec3f centre = 0.5f * (lo + hi);
  const float radius = 0.5f * (hi - lo).norm() + float(step);
  const float cell = float(step) * 0.5f;
  const float tolerance = float(step) * 0.5f;

  ParallelFor(directions.size(), threads, [&](std::size_t v) {
    const Vec3f dir = directions[v].normalized();
    Vec3f a, b;
    ImageAxes(dir, a, b);
    ZBuffer zb;
    zb.inv_cell = 1.0f / cell;
    zb.u0 = a.dot(centre) - radius;
    zb.v0 = b.dot(centre) - radius;
    zb.w = zb.h = int(std::ceil(2.0f * radius / cell)) + 1;
    zb.depth.assign(std::size_t(zb.w) * zb.h, -std::numeric_limits<float>::infinity());
    auto project = [&](const Vec3f& p) { return Vec3f(a.dot(p), b.dot(p), dir.dot(p)); };
    if (use_mesh) {
      for (const Vec3i& t : mesh->faces)
        RasteriseTriangle(zb, project(mesh->vertices[t[0]]), project(mesh->vertices[t[1]]), project(mesh->vertices[t[2]]));
    } else {
      const int r = int(std::ceil(float(step) / cell));
      for (const Vec3f& p : samples.positions) {
        const Vec3f q = project(p);
        int iu, iv;
        zb.Cell(q.x(), q.y(), iu, iv);
        for (int dv = -r; dv <= r; ++dv)
          for (int du = -r; du <= r; ++du) {
            if (du * du + dv * dv > r * r) continue;
            const int x = iu + du, y = iv + dv;
            if (x >= 0 && y >= 0 && x < zb.w && y < zb.h) zb.Put(x, y, q.z());
          }
      }
    }
    std::vector<std::uint32_t>& out = views.visible[v];
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (!(samples.normals[i].dot(dir) > 0)) continue;
      const Vec3f q = project(samples.positions[i]);
      int iu, iv;
      if (!zb.Cell(q.x(), q.y(), iu, iv)) continue;
      // The sample's tangent plane, extended to the cell centre, gives the depth
      // its own surface has there (slanted surfaces would otherwise self-occlude).
      // Checked at its own cell and the four next to it, so that an occluder's
      // edge that misses the sample's cell centre still hides it.
      const Vec3f n = project(samples.normals[i]);
      bool visible = true;
      for (const auto& [du_cells, dv_cells] : {std::pair{0, 0}, {1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        const int x = iu + du_cells, y = iv + dv_cells;
        if (x < 0 || y < 0 || x >= zb.w || y >= zb.h) continue;
        const float du = zb.u0 + (float(x) + 0.5f) * cell - q.x(), dv = zb.v0 + (float(y) + 0.5f) * cell - q.y();
        const float shift = std::clamp(-(n.x() * du + n.y() * dv) / std::max(n.z(), 1e-3f), -float(step), float(step));
        if (q.z() + shift < zb.depth[std::size_t(y) * zb.w + x] - tolerance) {
          visible = false;
          break;
        }
      }
      if (visible) out.push_back(std::uint32_t(i));
    }
  }, 1);
  return views;
}

std::vector<std::uint64_t> VisibilityBits(const ViewSet& views, std::size_t sample_count, std::size_t& words_per_sample) {
  words_per_sample = (views.visible.size() + 63) / 64;
  std::vector<std::uint64_t> bits(sample_count * words_per_sample, 0);
  for (std::size_t v = 0; v < views.visible.size(); ++v)
    for (std::uint32_t i : views.visible[v])
      if (i < sample_count) bits[i * words_per_sample + v / 64] |= std::uint64_t(1) << (v % 64);
  return bits;
}

}  // namespace binpick

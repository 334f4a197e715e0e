#include "sim/mesh_builders.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include "core/error.hpp"

namespace binpick::sim {

TriangleMesh MakeBox(const Vec3f& size) {
  TriangleMesh m;
  const Vec3f h = 0.5f * size;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1 ? h.x() : -h.x(), i & 2 ? h.y() : -h.y(), i & 4 ? h.z() : -h.z());
  // Two triangles per face, counter-clockwise seen from outside.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.faces.emplace_back(q[0], q[1], q[2]);
    m.faces.emplace_back(q[0], q[2], q[3]);
  }
  m.normals = ComputeVertexNormals(m);
  return m;
}

void OrientOutward(TriangleMesh& mesh) {
  if (ComputeMeshStats(mesh).signed_volume < 0)
    for (Vec3i& f : mesh.faces) std::swap(f[1], f[2]);
}

TriangleMesh MakeLathe(const std::vector<Eigen::Vector2f>& profile, int segments) {
  if (segments < 3) throw UsageError("MakeLathe: need at least 3 segments");
  const std::size_t n = profile.size();
  if (n < 3) throw UsageError("MakeLathe: the profile needs at least 3 points");
  const bool solid = profile.front().x() == 0 && profile.back().x() == 0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool end = i == 0 || i + 1 == n;
    if (!(profile[i].x() > 0) && !(solid && end))
      throw UsageError("MakeLathe: profile point " + std::to_string(i) + " has r <= 0 away from the solid's poles");
  }
  TriangleMesh m;
  // ring_start[i]: first vertex of point i's ring (a pole has one vertex).
  std::vector<int> ring_start(n);
  for (std::size_t i = 0; i < n; ++i) {
    ring_start[i] = int(m.vertices.size());
    const float r = profile[i].x(), z = profile[i].y();
    if (r == 0) {
      m.vertices.emplace_back(0.f, 0.f, z);
      continue;
    }
    for (int s = 0; s < segments; ++s) {
      const double a = 2.0 * M_PI * s / segments;
      m.vertices.emplace_back(float(r * std::cos(a)), float(r * std::sin(a)), z);
    }
  }
  auto vid = [&](std::size_t i, int s) { return profile[i].x() == 0 ? ring_start[i] : ring_start[i] + (s % segments); };
  const std::size_t spans = solid ? n - 1 : n;
  for (std::size_t i = 0; i < spans; ++i) {
    const std::size_t j = (i + 1) % n;
    for (int s = 0; s < segments; ++s) {
      const int a = vid(i, s), b = vid(i, s + 1), c = vid(j, s + 1), d = vid(j, s);
      if (profile[i].x() != 0) m.faces.emplace_back(a, b, c);
      if (profile[j].x() != 0) m.faces.emplace_back(a, c, d);
      if (profile[i].x() == 0 && profile[j].x() == 0) throw UsageError("MakeLathe: two consecutive profile points on the axis");
    }
  }
  OrientOutward(m);
  m.normals = ComputeVertexNormals(m);
  return m;
}

float SdfBox(const Vec3f& p, const Vec3f& centre, const Vec3f& half) {
  const Vec3f q = (p - centre).cwiseAbs() - half;
  return q.cwiseMax(0.f).norm() + std::min(q.maxCoeff(), 0.f);
}

float SdfCylinder(const Vec3f& p, const Vec3f& centre, const Vec3f& axis, float radius, float half_length) {
  const Vec3f d = p - centre;
  const float along = d.dot(axis);
  const float radial = (d - along * axis).norm();
  const float qx = radial - radius, qy = std::abs(along) - half_length;
  return std::hypot(std::max(qx, 0.f), std::max(qy, 0.f)) + std::min(std::max(qx, qy), 0.f);
}

TriangleMesh MeshFromSdf(const SdfFn& sdf, const Vec3f& lo, const Vec3f& hi, float h) {
  if (!(h > 0)) throw UsageError("MeshFromSdf: cell size must be positive");
  const Vec3f span = hi - lo;
  const int nx = int(std::ceil(span.x() / h)) + 1, ny = int(std::ceil(span.y() / h)) + 1, nz = int(std::ceil(span.z() / h)) + 1;
  auto node = [&](int i, int j, int k) { return (std::int64_t(k) * ny + j) * nx + i; };
  auto pos = [&](std::int64_t id) {
    const int i = int(id % nx), j = int((id / nx) % ny), k = int(id / (std::int64_t(nx) * ny));
    return Vec3f(lo.x() + i * h, lo.y() + j * h, lo.z() + k * h);
  };
  std::vector<float> f(std::size_t(nx) * ny * nz);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        float v = sdf(Vec3f(lo.x() + i * h, lo.y() + j * h, lo.z() + k * h));
        if (v == 0.f) v = 1e-6f;  // no vertex exactly on the surface: keeps the output manifold
        f[node(i, j, k)] = v;
      }
  TriangleMesh m;
  std::unordered_map<std::uint64_t, int> edge_vertex;
  const std::uint64_t total = std::uint64_t(f.size());
  auto edge = [&](std::int64_t a, std::int64_t b) {
    if (a > b) std::swap(a, b);
    const std::uint64_t key = std::uint64_t(a) * total + std::uint64_t(b);
    auto it = edge_vertex.find(key);
    if (it != edge_vertex.end()) return it->second;
    const float fa = f[a], fb = f[b];
    const float t = fa / (fa - fb);
    m.vertices.push_back(pos(a) + t * (pos(b) - pos(a)));
    edge_vertex.emplace(key, int(m.vertices.size()) - 1);
    return int(m.vertices.size()) - 1;
  };
  auto emit = [&](int a, int b, int c, const Vec3f& outward) {
    const Vec3f n = (m.vertices[b] - m.vertices[a]).cross(m.vertices[c] - m.vertices[a]);
    if (n.dot(outward) >= 0) m.faces.emplace_back(a, b, c);
    else m.faces.emplace_back(a, c, b);
  };
  static constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};
  for (int k = 0; k + 1 < nz; ++k)
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i) {
        std::array<std::int64_t, 8> c;
        bool any_in = false, any_out = false;
        for (int b = 0; b < 8; ++b) {
          c[b] = node(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1));
          (f[c[b]] < 0 ? any_in : any_out) = true;
        }
        if (!any_in || !any_out) continue;
        for (const auto& tet : kTets) {
          std::array<std::int64_t, 4> in{}, out{};
          int ni = 0, no = 0;
          for (int q : tet) (f[c[q]] < 0 ? in[ni++] : out[no++]) = c[q];
          if (ni == 0 || no == 0) continue;
          Vec3f cin = Vec3f::Zero(), cout = Vec3f::Zero();
          for (int q = 0; q < ni; ++q) cin += pos(in[q]);
          for (int q = 0; q < no; ++q) cout += pos(out[q]);
          const Vec3f outward = cout / float(no) - cin / float(ni);
          if (ni == 1) {
            emit(edge(in[0], out[0]), edge(in[0], out[1]), edge(in[0], out[2]), outward);
          } else if (no == 1) {
            emit(edge(in[0], out[0]), edge(in[1], out[0]), edge(in[2], out[0]), outward);
          } else {
            const int a = edge(in[0], out[0]), b = edge(in[0], out[1]), cc = edge(in[1], out[1]), d = edge(in[1], out[0]);
            emit(a, b, cc, outward);
            emit(a, cc, d, outward);
          }
        }
      }
  m.normals = ComputeVertexNormals(m);
  return m;
}

}  // namespace binpick::sim

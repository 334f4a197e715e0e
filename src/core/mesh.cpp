#include "core/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>

#include "core/error.hpp"

namespace binpick {

Vec3f FaceNormal(const TriangleMesh& mesh, std::size_t f) {
  const Vec3i& t = mesh.faces[f];
  const Vec3f n = (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
  const float len = n.norm();
  return len > 0 ? Vec3f(n / len) : Vec3f::Zero();
}

double FaceArea(const TriangleMesh& mesh, std::size_t f) {
  const Vec3i& t = mesh.faces[f];
  const Vec3d a = mesh.vertices[t[0]].cast<double>();
  const Vec3d b = mesh.vertices[t[1]].cast<double>();
  const Vec3d c = mesh.vertices[t[2]].cast<double>();
  return 0.5 * (b - a).cross(c - a).norm();
}

double Diameter(const std::vector<Vec3f>& points) {
  const std::size_t n = points.size();
  if (n < 2) return 0.0;
  auto exact = [](const std::vector<Vec3f>& p) {
    double best = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i)
      for (std::size_t j = i + 1; j < p.size(); ++j) best = std::max(best, double((p[i] - p[j]).squaredNorm()));
    return std::sqrt(best);
  };
  if (n <= 3000) return exact(points);
  // Exact for any size: with c the bounding-box centre and R the largest
  // |p - c|, a pair farther apart than a known lower bound D0 needs both ends
  // with |p - c| > D0 - R (triangle inequality). D0 comes from points extreme
  // along fixed directions, which is already within a fraction of a percent,
  // so the filter keeps only a thin shell of candidates.
  Vec3f lo = points[0], hi = points[0];
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Vec3f c = 0.5f * (lo + hi);
  double R = 0;
  for (const auto& p : points) R = std::max(R, double((p - c).norm()));
  constexpr int kDirs = 200;
  std::vector<Vec3f> extreme;
  extreme.reserve(2 * kDirs);
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < kDirs; ++k) {
    const double z = 1.0 - 2.0 * (k + 0.5) / kDirs;
    const double r = std::sqrt(1.0 - z * z);
    const Vec3f d(float(r * std::cos(golden * k)), float(r * std::sin(golden * k)), float(z));
    std::size_t imin = 0, imax = 0;
    float vmin = d.dot(points[0]), vmax = vmin;
    for (std::size_t i = 1; i < n; ++i) {
      const float v = d.dot(points[i]);
      if (v < vmin) { vmin = v; imin = i; }
      if (v > vmax) { vmax = v; imax = i; }
    }
    extreme.push_back(points[imin]);
    extreme.push_back(points[imax]);
  }
  const double d0 = exact(extreme);
  const double shell = d0 - R - 1e-3;
  std::vector<Vec3f> cand;
  for (const auto& p : points)
    if (double((p - c).norm()) >= shell) cand.push_back(p);
  if (cand.size() > 20000) {
    // Degenerate spread (e.g. points on a sphere): fall back to the full O(n^2) scan.
    return exact(points);
  }
  return std::max(d0, exact(cand));
}

std::vector<Vec3f> ComputeVertexNormals(const TriangleMesh& mesh) {
  std::vector<Vec3f> acc(mesh.vertices.size(), Vec3f::Zero());
  for (const auto& t : mesh.faces) {
    const Vec3f n = (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    for (int k = 0; k < 3; ++k) acc[t[k]] += n;  // |n| = 2 * area: area weighting
  }
  for (auto& n : acc) {
    const float len = n.norm();
    n = len > 0 ? Vec3f(n / len) : Vec3f(0, 0, 1);
  }
  return acc;
}

namespace {

// Every edge shared by exactly two faces, in opposite directions.
bool EdgesPaired(const TriangleMesh& mesh) {
  if (mesh.faces.empty()) return false;
  std::unordered_map<std::uint64_t, int> directed;  // edge (a,b) -> count
  directed.reserve(mesh.faces.size() * 3);
  auto key = [](std::uint32_t a, std::uint32_t b) { return (std::uint64_t(a) << 32) | b; };
  for (const Vec3i& t : mesh.faces)
    for (int k = 0; k < 3; ++k) ++directed[key(std::uint32_t(t[k]), std::uint32_t(t[(k + 1) % 3]))];
  for (const auto& [k, count] : directed) {
    const std::uint32_t a = std::uint32_t(k >> 32), b = std::uint32_t(k & 0xffffffffu);
    auto it = directed.find(key(b, a));
    if (count != 1 || it == directed.end() || it->second != 1) return false;
  }
  return true;
}

// The face's share of the enclosed volume (the tetrahedron with the origin).
double SignedVolumeOf(const TriangleMesh& mesh, const Vec3i& t) {
  const Vec3d a = mesh.vertices[t[0]].cast<double>();
  const Vec3d b = mesh.vertices[t[1]].cast<double>();
  const Vec3d c = mesh.vertices[t[2]].cast<double>();
  return a.dot(b.cross(c)) / 6.0;
}

}  // namespace

bool IsClosedOutward(const TriangleMesh& mesh) {
  double volume = 0;
  for (const Vec3i& t : mesh.faces) volume += SignedVolumeOf(mesh, t);
  return volume > 0 && EdgesPaired(mesh);
}

MeshStats ComputeMeshStats(const TriangleMesh& mesh) {
  MeshStats s;
  if (!mesh.vertices.empty()) {
    s.min_corner = s.max_corner = mesh.vertices[0];
    for (const auto& v : mesh.vertices) {
      s.min_corner = s.min_corner.cwiseMin(v);
      s.max_corner = s.max_corner.cwiseMax(v);
    }
  }
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Vec3i& t = mesh.faces[f];
    const Vec3d a = mesh.vertices[t[0]].cast<double>();
    const Vec3d b = mesh.vertices[t[1]].cast<double>();
    const Vec3d c = mesh.vertices[t[2]].cast<double>();
    const double area = 0.5 * (b - a).cross(c - a).norm();
    if (area <= 1e-12) ++s.degenerate_faces;
    s.surface_area += area;
    s.signed_volume += SignedVolumeOf(mesh, t);
  }
  s.closed = EdgesPaired(mesh);
  s.diameter = Diameter(mesh.vertices);
  return s;
}

void TransformInPlace(TriangleMesh& mesh, const Pose3f& T) {
  const Mat3f R = T.linear();
  for (auto& v : mesh.vertices) v = T * v;
  for (auto& n : mesh.normals) n = R * n;
}

void AppendMesh(TriangleMesh& mesh, const TriangleMesh& other) {
  const int offset = static_cast<int>(mesh.vertices.size());
  const bool keep_n = (mesh.vertices.empty() || mesh.HasNormals()) && other.HasNormals();
  const bool keep_c = (mesh.vertices.empty() || mesh.HasColors()) && other.HasColors();
  mesh.vertices.insert(mesh.vertices.end(), other.vertices.begin(), other.vertices.end());
  if (keep_n) mesh.normals.insert(mesh.normals.end(), other.normals.begin(), other.normals.end());
  else mesh.normals.clear();
  if (keep_c) mesh.colors.insert(mesh.colors.end(), other.colors.begin(), other.colors.end());
  else mesh.colors.clear();
  for (const auto& f : other.faces) mesh.faces.push_back(f + Vec3i::Constant(offset));
}

TriangleMesh SubdivideLongEdges(const TriangleMesh& mesh, double max_edge_mm) {
  if (!(max_edge_mm > 0) || !std::isfinite(max_edge_mm))
    throw InputError("max_edge_mm", "the longest edge a subdivision leaves must be a positive number of mm");
  TriangleMesh out = mesh;
  const float max2 = float(max_edge_mm * max_edge_mm);
  for (;;) {
    const bool normals = out.HasNormals(), colors = out.HasColors();
    // One midpoint per long edge (keyed by its vertex pair, either order).
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const std::pair<int, int> key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      if ((out.vertices[std::size_t(a)] - out.vertices[std::size_t(b)]).squaredNorm() <= max2) return -1;
      const int m = int(out.vertices.size());
      out.vertices.push_back(0.5f * (out.vertices[std::size_t(a)] + out.vertices[std::size_t(b)]));
      if (normals) {
        const Vec3f n = out.normals[std::size_t(a)] + out.normals[std::size_t(b)];
        out.normals.push_back(n.norm() > 0 ? Vec3f(n.normalized()) : out.normals[std::size_t(a)]);
      }
      if (colors) {
        std::array<std::uint8_t, 3> c{};
        for (int k = 0; k < 3; ++k)
          c[std::size_t(k)] = std::uint8_t((int(out.colors[std::size_t(a)][std::size_t(k)]) +
                                            int(out.colors[std::size_t(b)][std::size_t(k)]) + 1) / 2);
        out.colors.push_back(c);
      }
      mid.emplace(key, m);
      return m;
    };
    std::vector<Vec3i> faces;
    faces.reserve(out.faces.size());
    bool split = false;
    for (const Vec3i& f : std::vector<Vec3i>(out.faces)) {
      // Edge k runs from corner k to corner k + 1; m[k] its midpoint or -1.
      int m[3];
      for (int k = 0; k < 3; ++k) m[k] = midpoint(f[k], f[(k + 1) % 3]);
      const int n = (m[0] >= 0) + (m[1] >= 0) + (m[2] >= 0);
      if (n == 0) {
        faces.push_back(f);
        continue;
      }
      split = true;
      if (n == 3) {
        faces.push_back({f[0], m[0], m[2]});
        faces.push_back({f[1], m[1], m[0]});
        faces.push_back({f[2], m[2], m[1]});
        faces.push_back({m[0], m[1], m[2]});
        continue;
      }
      // Rotate so that edge 0 is split (and, with two, edge 1 too or edge 2).
      int r = 0;
      if (n == 1) {
        while (m[r] < 0) ++r;
      } else {
        while (!(m[r] < 0)) ++r;  // the edge left whole
        r = (r + 1) % 3;          // the split edge after it
      }
      const int a = f[r], b = f[(r + 1) % 3], c = f[(r + 2) % 3];
      const int mab = m[r], mbc = m[(r + 1) % 3];
      if (n == 1) {
        faces.push_back({a, mab, c});
        faces.push_back({mab, b, c});
      } else {  // edges a-b and b-c split, c-a whole
        faces.push_back({a, mab, c});
        faces.push_back({mab, b, mbc});
        faces.push_back({mab, mbc, c});
      }
    }
    out.faces = std::move(faces);
    if (!split) return out;
  }
}

}  // namespace binpick

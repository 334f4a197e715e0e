#include "core/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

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

}  // namespace binpick

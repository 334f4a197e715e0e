#pragma once
// A distance oracle for the built-in parts' meshes, for the tests of their
// symmetries (tests/sim/test_sim_symmetries.cpp: the analytic lists of
// sim::BuiltinSymmetries) and of what training finds on them
// (tests/model/test_builtin_symmetries.cpp): how far a rotation moves a
// part's surface off itself, measured against the mesh's own triangles.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "core/types.hpp"
#include "model/point_index.hpp"
#include "model/sampling.hpp"
#include "sim/parts.hpp"

namespace binpick::sim::oracle {

inline constexpr double kDeg = M_PI / 180.0;

// A symmetry moves the surface samples by at most the tessellation error.
inline constexpr double kFitMeanMm = 0.3;
inline constexpr double kFitMaxMm = 1.0;
// A non-symmetry moves some of them by clearly more.
inline constexpr double kMissMaxMm = 1.5;

inline Pose3d Turn(const Vec3d& axis, double angle, const Vec3d& point = Vec3d::Zero()) {
  Pose3d T = Pose3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  T.translation() = point - T.linear() * point;
  return T;
}

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection §5.1.5).
inline Vec3d ClosestOnTriangle(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Vec3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// Area-weighted random points on the mesh, with the face each lies on.
struct FaceSamples {
  std::vector<Vec3f> points;
  std::vector<int> faces;
};
inline FaceSamples SampleFaces(const TriangleMesh& m, std::size_t count, std::uint64_t seed) {
  std::vector<double> cumulative;
  double total = 0;
  for (const Vec3i& f : m.faces) {
    const Vec3d a = m.vertices[f[0]].cast<double>(), b = m.vertices[f[1]].cast<double>(), c = m.vertices[f[2]].cast<double>();
    total += 0.5 * (b - a).cross(c - a).norm();
    cumulative.push_back(total);
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  FaceSamples out;
  for (std::size_t i = 0; i < count; ++i) {
    const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), u(rng) * total);
    const int fi = int(std::min<std::ptrdiff_t>(it - cumulative.begin(), std::ptrdiff_t(m.faces.size()) - 1));
    double s = u(rng), t = u(rng);
    if (s + t > 1) s = 1 - s, t = 1 - t;
    const Vec3i& f = m.faces[std::size_t(fi)];
    out.points.push_back(m.vertices[f[0]] + float(s) * (m.vertices[f[1]] - m.vertices[f[0]]) + float(t) * (m.vertices[f[2]] - m.vertices[f[0]]));
    out.faces.push_back(fi);
  }
  return out;
}

// Distance from a point to the mesh surface: exact distance to the faces
// under its nearest dense samples (0.4 mm apart), so never an underestimate
// and exact wherever the nearest face carries one of those samples.
class SurfaceDistance {
 public:
  explicit SurfaceDistance(const TriangleMesh& mesh) : mesh_(mesh) {
    double area = 0;
    for (const Vec3i& f : mesh.faces)
      area += 0.5 * (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]).norm();
    dense_ = SampleFaces(mesh, std::size_t(area / (0.4 * 0.4)), 7);
    tree_ = std::make_unique<model_detail::PointIndex>(dense_.points);
  }
  // Distance (mm) and the unit normal of the nearest face.
  double Query(const Vec3d& p, Vec3d* normal) const {
    constexpr std::size_t kK = 12;
    std::size_t idx[kK];
    float d2[kK];
    const std::size_t n = tree_->Knn(p.cast<float>(), kK, idx, d2);
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3i& f = mesh_.faces[std::size_t(dense_.faces[idx[i]])];
      const Vec3d a = mesh_.vertices[f[0]].cast<double>(), b = mesh_.vertices[f[1]].cast<double>(), c = mesh_.vertices[f[2]].cast<double>();
      const double d = (ClosestOnTriangle(p, a, b, c) - p).norm();
      if (d < best) {
        best = d;
        *normal = (b - a).cross(c - a).normalized();
      }
    }
    return best;
  }

 private:
  const TriangleMesh& mesh_;
  FaceSamples dense_;
  std::unique_ptr<model_detail::PointIndex> tree_;  // borrows dense_.points
};

struct Deviation {
  double mean_mm = 0, max_mm = 0;
  double flipped_fraction = 0;  // samples whose moved normal opposes the nearest face's (cos < 0.5)
};

// One built-in part: its mesh, a distance oracle and a probe sampling.
struct Part {
  std::string name;
  TriangleMesh mesh;
  std::unique_ptr<SurfaceDistance> distance;
  FaceSamples probe;
  Vec3d centroid;

  explicit Part(const std::string& n) : name(n), mesh(MakeBuiltinPart(n)) {
    distance = std::make_unique<SurfaceDistance>(mesh);
    probe = SampleFaces(mesh, 2500, 11);
    centroid = SurfaceCentroid(mesh);
  }
  // How far T_object_object' moves the surface off itself.
  Deviation Measure(const Pose3d& T) const {
    Deviation d;
    for (std::size_t i = 0; i < probe.points.size(); ++i) {
      const Vec3i& f = mesh.faces[std::size_t(probe.faces[i])];
      const Vec3d a = mesh.vertices[f[0]].cast<double>(), b = mesh.vertices[f[1]].cast<double>(), c = mesh.vertices[f[2]].cast<double>();
      const Vec3d n = T.linear() * (b - a).cross(c - a).normalized();
      Vec3d face_normal = Vec3d::Zero();
      const double e = distance->Query(T * probe.points[i].cast<double>(), &face_normal);
      d.mean_mm += e;
      d.max_mm = std::max(d.max_mm, e);
      if (n.dot(face_normal) < 0.5) d.flipped_fraction += 1;
    }
    d.mean_mm /= double(probe.points.size());
    d.flipped_fraction /= double(probe.points.size());
    return d;
  }
  bool Fits(const Pose3d& T) const {
    const Deviation d = Measure(T);
    return d.mean_mm < kFitMeanMm && d.max_mm < kFitMaxMm && d.flipped_fraction < 0.01;
  }
};

inline const Part& GetPart(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Part>> cache;
  auto& p = cache[name];
  if (!p) p = std::make_unique<Part>(name);
  return *p;
}

inline std::vector<std::string> Names() {
  std::vector<std::string> out;
  for (const BuiltinPartInfo& info : BuiltinParts()) out.push_back(info.name);
  return out;
}

inline std::string Describe(const Deviation& d) {
  return "mean " + std::to_string(d.mean_mm) + " mm, max " + std::to_string(d.max_mm) + " mm, flipped normals " +
         std::to_string(100 * d.flipped_fraction) + " %";
}

// Whether T is in the declared group: some declared discrete rotation D (or
// the identity) with D^-1 T a rotation about a declared axis (or the
// identity), its translation within `mm`.
inline bool Declared(const PartSymmetries& s, const Pose3d& T, double mm = 1e-6) {
  std::vector<Pose3d> group{Pose3d::Identity()};
  group.insert(group.end(), s.discrete.begin(), s.discrete.end());
  for (const Pose3d& D : group) {
    const Pose3d M = D.inverse() * T;
    if ((M.linear() - Mat3d::Identity()).norm() < 1e-6 && M.translation().norm() < mm) return true;
    for (const SymmetryAxis& a : s.continuous)
      if ((M.linear() * a.axis - a.axis).norm() < 1e-6 && (M * a.offset - a.offset).norm() < mm) return true;
  }
  return false;
}

}  // namespace binpick::sim::oracle

// Quasi-static resting poses on the convex hull (Bullet's btConvexHullComputer)
// and the grasps that reach the part in them.
#include "model/resting.hpp"

#include <LinearMath/btConvexHullComputer.h>

#include <algorithm>
#include <cmath>
#include <map>

namespace binpick {
namespace {

constexpr int kAzimuthBins = 96, kElevationBins = 48;

// The solid's centre of mass for a mesh that encloses a positive volume (an
// outward mesh; for one with small gaps, nearly), else the surface's.
Vec3d CentreOfMass(const TriangleMesh& mesh) {
  Vec3d solid = Vec3d::Zero(), surface = Vec3d::Zero();
  double volume = 0, area = 0;
  for (const auto& f : mesh.faces) {
    const Vec3d a = mesh.vertices[f[0]].cast<double>(), b = mesh.vertices[f[1]].cast<double>(),
                c = mesh.vertices[f[2]].cast<double>();
    const double v = a.dot(b.cross(c)) / 6.0;  // signed tetrahedron with the origin
    solid += v * (a + b + c) / 4.0;
    volume += v;
    const double s = 0.5 * (b - a).cross(c - a).norm();
    surface += s * (a + b + c) / 3.0;
    area += s;
  }
  if (volume > 0) return solid / volume;
  return area > 0 ? Vec3d(surface / area) : Vec3d::Zero();
}

// Solid angle of triangle (a, b, c) seen from the origin (Van Oosterom & Strackee 1983).
double SolidAngle(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const double la = a.norm(), lb = b.norm(), lc = c.norm();
  const double num = std::abs(a.dot(b.cross(c)));
  const double den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
  return 2.0 * std::atan2(num, den);
}

struct HullFace {
  std::vector<int> vertices;  // counter-clockwise seen from outside
  std::vector<int> across;    // per edge (vertices[i] -> vertices[i + 1]): the face on its other side
  Vec3d normal = Vec3d::Zero();
  double solid_angle = 0;
};

}  // namespace

std::vector<RestingPose> RestingPoses(const TriangleMesh& mesh) {
  if (mesh.vertices.size() < 4 || mesh.faces.empty()) return {};
  const Vec3d com = CentreOfMass(mesh);
  // The hull of the vertices farthest from the centre of mass in each of
  // kDirectionBins (azimuth x elevation) around it: a scanned or finely
  // tessellated part has tens of thousands, and Bullet's exact hull takes
  // tens of ms over them (the IC-BIN cup: 33 k vertices, 50 ms; 3 ms binned).
  std::vector<Vec3f> farthest(std::size_t(kAzimuthBins * kElevationBins));
  std::vector<double> reach(farthest.size(), -1);
  for (const Vec3f& v : mesh.vertices) {
    const Vec3d d = v.cast<double>() - com;
    const double r = d.norm();
    if (!(r > 0)) continue;
    const int a = std::clamp(int((std::atan2(d.y(), d.x()) + M_PI) / (2 * M_PI) * kAzimuthBins), 0, kAzimuthBins - 1);
    const int e = std::clamp(int(std::acos(std::clamp(d.z() / r, -1.0, 1.0)) / M_PI * kElevationBins), 0, kElevationBins - 1);
    const std::size_t k = std::size_t(e * kAzimuthBins + a);
    if (r > reach[k]) reach[k] = r, farthest[k] = v;
  }
  std::vector<Vec3f> points;
  for (std::size_t k = 0; k < farthest.size(); ++k)
    if (reach[k] >= 0) points.push_back(farthest[k]);
  if (points.size() < 4) return {};
  btConvexHullComputer hull;
  hull.compute(points[0].data(), int(sizeof(Vec3f)), int(points.size()), 0, 0);
  if (hull.faces.size() < 4) return {};
  std::vector<Vec3d> V(std::size_t(hull.vertices.size()));
  for (int i = 0; i < hull.vertices.size(); ++i)
    V[std::size_t(i)] = Vec3d(hull.vertices[i].x(), hull.vertices[i].y(), hull.vertices[i].z());
  // Faces and, per edge, the face it belongs to.
  std::vector<HullFace> faces(std::size_t(hull.faces.size()));
  std::vector<int> face_of_edge(std::size_t(hull.edges.size()), -1);
  const btConvexHullComputer::Edge* base = &hull.edges[0];
  for (int f = 0; f < hull.faces.size(); ++f) {
    const btConvexHullComputer::Edge* start = &hull.edges[hull.faces[f]];
    const btConvexHullComputer::Edge* e = start;
    do {
      faces[std::size_t(f)].vertices.push_back(e->getSourceVertex());
      face_of_edge[std::size_t(e - base)] = f;
      e = e->getNextEdgeOfFace();
    } while (e != start && faces[std::size_t(f)].vertices.size() <= V.size());
  }
  for (int f = 0; f < hull.faces.size(); ++f) {
    HullFace& face = faces[std::size_t(f)];
    const btConvexHullComputer::Edge* start = &hull.edges[hull.faces[f]];
    const btConvexHullComputer::Edge* e = start;
    do {
      face.across.push_back(face_of_edge[std::size_t(e->getReverseEdge() - base)]);
      e = e->getNextEdgeOfFace();
    } while (e != start && face.across.size() < face.vertices.size());
    // Newell's normal, turned outward (away from the centre of mass, inside the hull).
    const std::size_t n = face.vertices.size();
    Vec3d centroid = Vec3d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3d& p = V[std::size_t(face.vertices[i])];
      const Vec3d& q = V[std::size_t(face.vertices[(i + 1) % n])];
      face.normal += Vec3d((p.y() - q.y()) * (p.z() + q.z()), (p.z() - q.z()) * (p.x() + q.x()),
                           (p.x() - q.x()) * (p.y() + q.y()));
      centroid += p;
    }
    centroid /= double(n);
    if (face.normal.norm() < 1e-12) continue;
    face.normal.normalize();
    if (face.normal.dot(centroid - com) < 0) {
      face.normal = -face.normal;
      std::reverse(face.vertices.begin(), face.vertices.end());
      // Edge i now runs vertices[i] -> vertices[i + 1] of the reversed list:
      // the old edge n - 2 - i (mod n).
      std::vector<int> across(n);
      for (std::size_t i = 0; i < n; ++i) across[i] = face.across[(2 * n - 2 - i) % n];
      face.across = across;
    }
    for (std::size_t i = 1; i + 1 < n; ++i)
      face.solid_angle += SolidAngle(V[std::size_t(face.vertices[0])] - com, V[std::size_t(face.vertices[i])] - com,
                                     V[std::size_t(face.vertices[i + 1])] - com);
  }
  // Where each face's drops come to rest: over the edge the centre of mass
  // projects beyond, farthest, until it projects inside a face. Each roll
  // lowers the centre of mass, so the walk ends; the cap guards degenerate hulls.
  std::map<int, double> rest;
  double total = 0;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (!(faces[f].solid_angle > 0)) continue;
    int at = int(f);
    for (std::size_t step = 0; step < faces.size(); ++step) {
      const HullFace& face = faces[std::size_t(at)];
      const Vec3d p = com - (face.normal.dot(com - V[std::size_t(face.vertices[0])])) * face.normal;
      double worst = 0;
      int over = -1;
      const std::size_t n = face.vertices.size();
      for (std::size_t i = 0; i < n; ++i) {
        const Vec3d& a = V[std::size_t(face.vertices[i])];
        const Vec3d& b = V[std::size_t(face.vertices[(i + 1) % n])];
        const double len = (b - a).norm();
        if (len < 1e-9) continue;
        const double inside = face.normal.dot((b - a).cross(p - a)) / len;  // signed distance, > 0 inside
        if (inside < worst) worst = inside, over = face.across[i];
      }
      if (over < 0 || worst > -1e-6) break;
      at = over;
    }
    rest[at] += faces[f].solid_angle;
    total += faces[f].solid_angle;
  }
  std::vector<RestingPose> out;
  if (!(total > 0)) return out;
  for (const auto& [f, w] : rest) out.push_back({faces[std::size_t(f)].normal, w / total});
  std::stable_sort(out.begin(), out.end(), [](const RestingPose& a, const RestingPose& b) { return a.probability > b.probability; });
  return out;
}

GraspCoverage RestingGraspCoverage(const PartModel& model, const std::vector<RestingPose>& poses, double max_tilt_rad) {
  GraspCoverage c;
  const double cos_tilt = std::cos(max_tilt_rad), sin_tilt = std::sin(max_tilt_rad);
  for (const RestingPose& p : poses) {
    const Vec3f d = p.down_object.cast<float>();
    const bool suction = std::any_of(model.grasps.suction.begin(), model.grasps.suction.end(), [&](const SuctionGrasp& g) {
      return double(g.approach.normalized().dot(d)) >= cos_tilt;
    });
    const bool parallel = std::any_of(model.grasps.parallel.begin(), model.grasps.parallel.end(), [&](const ParallelGrasp& g) {
      return double(g.approach.normalized().dot(d)) >= cos_tilt ||
             (!model.grasps.user_defined && std::abs(double(g.closing_axis.normalized().dot(d))) <= sin_tilt);
    });
    c.suction += suction ? p.probability : 0.0;
    c.parallel += parallel ? p.probability : 0.0;
  }
  return c;
}

}  // namespace binpick

#include "sim/cad_mismatch.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace binpick::sim {
namespace {

Vec3d RandomDirection(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  for (;;) {
    const Vec3d d(g(rng), g(rng), g(rng));
    if (d.norm() > 1e-9) return d.normalized();
  }
}

// A point on the surface drawn by area, with its face's outward normal.
bool DrawSurfacePoint(const TriangleMesh& mesh, std::mt19937_64& rng, Vec3d& point, Vec3d& normal) {
  std::vector<double> cumulative;
  cumulative.reserve(mesh.faces.size());
  double total = 0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) cumulative.push_back(total += FaceArea(mesh, f));
  if (!(total > 0)) return false;
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double pick = uni(rng) * total;
  const std::size_t f = std::size_t(std::lower_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin());
  const Vec3i& t = mesh.faces[std::min(f, mesh.faces.size() - 1)];
  double a = uni(rng), b = uni(rng);
  if (a + b > 1) a = 1 - a, b = 1 - b;
  const Vec3d p0 = mesh.vertices[std::size_t(t[0])].cast<double>(), p1 = mesh.vertices[std::size_t(t[1])].cast<double>(),
              p2 = mesh.vertices[std::size_t(t[2])].cast<double>();
  point = p0 + a * (p1 - p0) + b * (p2 - p0);
  normal = FaceNormal(mesh, std::min(f, mesh.faces.size() - 1)).cast<double>();
  return true;
}

}  // namespace

CadMismatch DrawCadMismatch(const SimPartType& type, double pct, std::mt19937_64& rng) {
  if (!(pct >= 0 && pct < 50)) throw InputError("cad_mismatch", "the CAD mismatch must be in [0, 50) percent");
  CadMismatch m;
  if (pct == 0) return m;
  const double f = 0.01 * pct, R = type.radius_mm;
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  m.scale = 1.0 + f * (2 * uni(rng) - 1);
  if (!(R > 0)) return m;
  for (int k = 0; k < 3; ++k) {
    SurfaceWave w;
    const double wavelength = R * (2 + 2 * uni(rng));
    w.wave_vector = RandomDirection(rng) * (2 * M_PI / wavelength);
    w.phase = 2 * M_PI * uni(rng);
    w.displacement = RandomDirection(rng) * (f * R / 4);
    m.waves.push_back(w);
  }
  SurfaceDetail d;
  if (DrawSurfacePoint(type.mesh, rng, d.centre, d.normal)) {
    d.radius_mm = 0.1 * R;
    d.height_mm = (uni(rng) < 0.5 ? -1 : 1) * f * R * (1 + uni(rng));
    m.details.push_back(d);
  }
  return m;
}

Vec3d MismatchDisplacement(const CadMismatch& m, const Vec3d& p) {
  Vec3d d = Vec3d::Zero();
  for (const SurfaceWave& w : m.waves) d += w.displacement * std::sin(w.wave_vector.dot(p) + w.phase);
  for (const SurfaceDetail& s : m.details) {
    if (!(s.radius_mm > 0)) continue;
    const double r2 = (p - s.centre).squaredNorm() / (s.radius_mm * s.radius_mm);
    if (r2 < 25) d += s.normal * (s.height_mm * std::exp(-0.5 * r2));
  }
  return d;
}

SimPartType MismatchedSimPart(const SimPartType& type, const CadMismatch& m) {
  if (m.Exact()) return type;
  // The physics' part (collision shape, volume, bounding radius) is the CAD at
  // the drawn scale: the shape terms change what the camera sees, not how the
  // pile settles, so a bin with them is the same bin as with the scale alone.
  SimPartType t = ScaledSimPart(type, m.scale);
  if (m.waves.empty() && m.details.empty()) return t;
  double max_edge = std::numeric_limits<double>::infinity();
  for (const SurfaceWave& w : m.waves)
    if (w.wave_vector.norm() > 0) max_edge = std::min(max_edge, 2 * M_PI / w.wave_vector.norm() / 6);
  for (const SurfaceDetail& s : m.details)
    if (s.radius_mm > 0) max_edge = std::min(max_edge, s.radius_mm);
  TriangleMesh made = std::isfinite(max_edge) ? SubdivideLongEdges(type.mesh, max_edge) : type.mesh;
  for (Vec3f& v : made.vertices) v += MismatchDisplacement(m, v.cast<double>()).cast<float>();
  const float f = float(m.scale);
  for (Vec3f& v : made.vertices) v *= f;
  t.mesh = std::move(made);
  t.closed = ComputeMeshStats(t.mesh).closed;
  return t;
}

}  // namespace binpick::sim

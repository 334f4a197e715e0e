#include "model/sampling.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <queue>
#include <random>
#include <unordered_map>

namespace binpick {
namespace {

struct EdgeUse {
  std::uint64_t key;  // (min vertex << 32) | max vertex
  std::uint32_t face;
  bool forward;       // the face traverses the edge from min to max
};

std::vector<EdgeUse> CollectEdges(const TriangleMesh& mesh) {
  std::vector<EdgeUse> edges;
  edges.reserve(mesh.faces.size() * 3);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Vec3i& t = mesh.faces[f];
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = std::uint32_t(t[k]), b = std::uint32_t(t[(k + 1) % 3]);
      if (a == b) continue;
      const std::uint64_t lo = std::min(a, b), hi = std::max(a, b);
      edges.push_back({(lo << 32) | hi, std::uint32_t(f), a < b});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const EdgeUse& x, const EdgeUse& y) {
    return x.key != y.key ? x.key < y.key : x.face < y.face;
  });
  return edges;
}

double SignedVolume(const TriangleMesh& mesh, const std::vector<std::uint32_t>& faces, const Vec3d& origin) {
  double v = 0;
  for (std::uint32_t f : faces) {
    const Vec3i& t = mesh.faces[f];
    const Vec3d a = mesh.vertices[t[0]].cast<double>() - origin, b = mesh.vertices[t[1]].cast<double>() - origin,
                c = mesh.vertices[t[2]].cast<double>() - origin;
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

std::uint64_t CellKey(const Vec3f& p, float inv_cell, int dx = 0, int dy = 0, int dz = 0) {
  const auto c = [&](float x, int d) { return std::uint64_t(std::int64_t(std::floor(x * inv_cell)) + d + (1 << 20)) & 0x1FFFFF; };
  return (c(p.x(), dx) << 42) | (c(p.y(), dy) << 21) | c(p.z(), dz);
}

}  // namespace

OrientationRepair RepairOrientation(TriangleMesh& mesh) {
  OrientationRepair report;
  const std::size_t nf = mesh.faces.size();
  if (nf == 0) return report;
  const std::vector<EdgeUse> edges = CollectEdges(mesh);

  // Adjacency across manifold edges (exactly two uses); `same` = both faces
  // traverse the edge in the same direction, i.e. inconsistent winding.
  struct Link {
    std::uint32_t other;
    bool same;
  };
  std::vector<std::vector<Link>> links(nf);
  std::vector<bool> face_open(nf, false);
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j].key == edges[i].key) ++j;
    if (j - i == 2) {
      const EdgeUse &a = edges[i], &b = edges[i + 1];
      links[a.face].push_back({b.face, a.forward == b.forward});
      links[b.face].push_back({a.face, a.forward == b.forward});
    } else {
      for (std::size_t k = i; k < j; ++k) face_open[edges[k].face] = true;
    }
    i = j;
  }

  std::vector<int> component(nf, -1);
  std::vector<bool> flip(nf, false);
  std::vector<std::uint32_t> members;
  for (std::size_t seed = 0; seed < nf; ++seed) {
    if (component[seed] >= 0) continue;
    const int id = int(report.components++);
    members.clear();
    std::queue<std::uint32_t> queue;
    queue.push(std::uint32_t(seed));
    component[seed] = id;
    bool open = false;
    while (!queue.empty()) {
      const std::uint32_t f = queue.front();
      queue.pop();
      members.push_back(f);
      open = open || face_open[f];
      for (const Link& l : links[f]) {
        if (component[l.other] >= 0) continue;
        component[l.other] = id;
        flip[l.other] = l.same ? !flip[f] : flip[f];
        queue.push(l.other);
      }
    }
    // Keep the majority winding; then, for a closed component, make the volume positive.
    const std::size_t flipped = std::size_t(std::count_if(members.begin(), members.end(), [&](std::uint32_t f) { return flip[f]; }));
    if (2 * flipped > members.size())
      for (std::uint32_t f : members) flip[f] = !flip[f];
    for (std::uint32_t f : members)
      if (flip[f]) std::swap(mesh.faces[f][1], mesh.faces[f][2]);
    if (open) {
      ++report.open_components;
    } else {
      Vec3d centre = Vec3d::Zero();
      for (std::uint32_t f : members) centre += mesh.vertices[mesh.faces[f][0]].cast<double>();
      centre /= double(members.size());
      if (SignedVolume(mesh, members, centre) < 0) {
        for (std::uint32_t f : members) {
          std::swap(mesh.faces[f][1], mesh.faces[f][2]);
          flip[f] = !flip[f];
        }
      }
    }
  }
  report.flipped_faces = std::size_t(std::count(flip.begin(), flip.end(), true));
  if (report.flipped_faces == nf) {
    report.warnings.push_back("mesh faces were wound inward (negative volume); all " + std::to_string(nf) +
                              " faces were flipped to point outward");
  } else if (report.flipped_faces > 0) {
    report.warnings.push_back(std::to_string(report.flipped_faces) + " of " + std::to_string(nf) +
                              " faces had winding inconsistent with their neighbours or pointed inward; they were flipped");
  }
  if (report.open_components > 0) {
    report.warnings.push_back("mesh is not closed (" + std::to_string(report.open_components) + " of " +
                              std::to_string(report.components) +
                              " components have boundary or non-manifold edges): outward orientation there follows the majority face winding");
  }
  return report;
}

Vec3d SurfaceCentroid(const TriangleMesh& mesh) {
  Vec3d sum = Vec3d::Zero();
  double area = 0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const double a = FaceArea(mesh, f);
    const Vec3i& t = mesh.faces[f];
    sum += a * (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]).cast<double>() / 3.0;
    area += a;
  }
  return area > 0 ? Vec3d(sum / area) : Vec3d::Zero();
}

DenseSurface SampleSurfaceDense(const TriangleMesh& mesh, double spacing, std::uint64_t seed, std::size_t max_samples) {
  DenseSurface out;
  std::vector<double> areas(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    areas[f] = FaceArea(mesh, f);
    out.area += areas[f];
  }
  if (!(out.area > 0) || !(spacing > 0)) return out;
  spacing = std::max(spacing, std::sqrt(out.area / double(std::max<std::size_t>(max_samples, 1))));
  out.spacing = spacing;
  const double density = 1.0 / (spacing * spacing);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  out.positions.reserve(std::size_t(out.area * density * 1.05) + 16);
  out.normals.reserve(out.positions.capacity());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    if (!(areas[f] > 0)) continue;
    const double expected = areas[f] * density;
    const std::size_t n = std::size_t(std::floor(expected + uni(rng)));
    if (n == 0) continue;
    const Vec3i& t = mesh.faces[f];
    const Vec3d a = mesh.vertices[t[0]].cast<double>(), b = mesh.vertices[t[1]].cast<double>(),
                c = mesh.vertices[t[2]].cast<double>();
    const Vec3f normal = FaceNormal(mesh, f);
    for (std::size_t k = 0; k < n; ++k) {
      const double r1 = std::sqrt(uni(rng)), r2 = uni(rng);
      const Vec3d p = (1 - r1) * a + r1 * (1 - r2) * b + r1 * r2 * c;
      out.positions.push_back(p.cast<float>());
      out.normals.push_back(normal);
    }
  }
  return out;
}

PointCloud SubsampleUniform(const std::vector<Vec3f>& positions, const std::vector<Vec3f>& normals, double step,
                            double max_normal_angle, std::uint64_t seed) {
  PointCloud out;
  if (positions.empty() || !(step > 0)) return out;
  std::vector<std::uint32_t> order(positions.size());
  std::iota(order.begin(), order.end(), 0u);
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);

  const float inv_cell = float(1.0 / step);
  const float step2 = float(step * step);
  const float cos_max = float(std::cos(max_normal_angle));
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;  // cell -> kept dense indices
  std::vector<std::uint32_t> kept;
  auto compatible_neighbour = [&](const Vec3f& p, const Vec3f& n, float& best_d2) -> std::int64_t {
    std::int64_t best = -1;
    best_d2 = step2;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find(CellKey(p, inv_cell, dx, dy, dz));
          if (it == grid.end()) continue;
          for (std::uint32_t k : it->second) {
            const float d2 = (positions[k] - p).squaredNorm();
            if (d2 < best_d2 && normals[k].dot(n) >= cos_max) {
              best_d2 = d2;
              best = k;
            }
          }
        }
    return best;
  };
  for (std::uint32_t i : order) {
    float d2 = 0;
    if (compatible_neighbour(positions[i], normals[i], d2) >= 0) continue;
    grid[CellKey(positions[i], inv_cell)].push_back(i);
    kept.push_back(i);
  }
  std::sort(kept.begin(), kept.end());  // output order independent of the visiting order's hash layout
  std::unordered_map<std::uint32_t, std::uint32_t> slot;
  slot.reserve(kept.size());
  for (std::uint32_t s = 0; s < kept.size(); ++s) slot[kept[s]] = s;
  std::vector<Vec3d> sums(kept.size(), Vec3d::Zero());
  for (std::size_t i = 0; i < positions.size(); ++i) {
    float d2 = 0;
    std::int64_t k = compatible_neighbour(positions[i], normals[i], d2);
    if (slot.count(std::uint32_t(i))) k = std::int64_t(i);
    if (k >= 0) sums[slot[std::uint32_t(k)]] += normals[i].cast<double>();
  }
  out.positions.reserve(kept.size());
  out.normals.reserve(kept.size());
  for (std::size_t s = 0; s < kept.size(); ++s) {
    out.positions.push_back(positions[kept[s]]);
    const double len = sums[s].norm();
    out.normals.push_back(len > 1e-12 ? Vec3f((sums[s] / len).cast<float>()) : normals[kept[s]]);
  }
  out.width = int(out.positions.size());
  out.height = 1;
  return out;
}

}  // namespace binpick

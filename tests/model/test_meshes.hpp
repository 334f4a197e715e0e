#pragma once
// Hand-built test parts (mm, outward winding) for the model tests; no
// dependency on the simulator's parts library.
#include <cmath>
#include <map>
#include <tuple>

#include "core/mesh.hpp"

namespace binpick::testing {

inline TriangleMesh Box(float sx, float sy, float sz) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back(i & 1 ? sx / 2 : -sx / 2, i & 2 ? sy / 2 : -sy / 2, i & 4 ? sz / 2 : -sz / 2);
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (auto& t : f) m.faces.emplace_back(t[0], t[1], t[2]);
  return m;
}

inline TriangleMesh Cube(float s) { return Box(s, s, s); }

// Closed annulus extruded along z: outer radius ro, inner radius ri (0 = a
// solid cylinder), height h, centred at the origin; `segments` around.
inline TriangleMesh Annulus(float ro, float ri, float h, int segments) {
  TriangleMesh m;
  const bool solid = ri <= 0;
  for (int s = 0; s < segments; ++s) {
    const float a = float(2.0 * M_PI * s / segments);
    const float c = std::cos(a), d = std::sin(a);
    m.vertices.emplace_back(ro * c, ro * d, -h / 2);  // 4s + 0
    m.vertices.emplace_back(ro * c, ro * d, h / 2);   // 4s + 1
    m.vertices.emplace_back(ri * c, ri * d, -h / 2);  // 4s + 2
    m.vertices.emplace_back(ri * c, ri * d, h / 2);   // 4s + 3
  }
  const int bottom_centre = int(m.vertices.size());
  m.vertices.emplace_back(0, 0, -h / 2);
  m.vertices.emplace_back(0, 0, h / 2);
  for (int s = 0; s < segments; ++s) {
    const int a = 4 * s, b = 4 * ((s + 1) % segments);
    m.faces.emplace_back(a + 0, b + 0, b + 1);  // outer wall, normal away from the axis
    m.faces.emplace_back(a + 0, b + 1, a + 1);
    if (solid) {
      m.faces.emplace_back(a + 1, b + 1, bottom_centre + 1);  // top cap, +z
      m.faces.emplace_back(a + 0, bottom_centre, b + 0);      // bottom cap, -z
    } else {
      m.faces.emplace_back(a + 2, b + 3, b + 2);  // inner wall, normal towards the axis
      m.faces.emplace_back(a + 2, a + 3, b + 3);
      m.faces.emplace_back(a + 1, b + 1, b + 3);  // top, +z
      m.faces.emplace_back(a + 1, b + 3, a + 3);
      m.faces.emplace_back(a + 0, b + 2, b + 0);  // bottom, -z
      m.faces.emplace_back(a + 0, a + 2, b + 2);
    }
  }
  return m;
}

inline TriangleMesh Cylinder(float r, float h, int segments) { return Annulus(r, 0, h, segments); }

// Union of unit voxels (side `cell` mm) as a closed mesh of their boundary
// faces, outward wound. `occupied(x, y, z)` over [0, nx) x [0, ny) x [0, nz).
template <typename Occupied>
TriangleMesh Voxels(int nx, int ny, int nz, float cell, Occupied occupied) {
  TriangleMesh m;
  auto in = [&](int x, int y, int z) {
    return x >= 0 && y >= 0 && z >= 0 && x < nx && y < ny && z < nz && occupied(x, y, z);
  };
  auto quad = [&](Vec3f o, Vec3f u, Vec3f v) {  // normal = u x v
    const int i = int(m.vertices.size());
    m.vertices.push_back(o * cell);
    m.vertices.push_back((o + u) * cell);
    m.vertices.push_back((o + u + v) * cell);
    m.vertices.push_back((o + v) * cell);
    m.faces.emplace_back(i, i + 1, i + 2);
    m.faces.emplace_back(i, i + 2, i + 3);
  };
  const Vec3f X = Vec3f::UnitX(), Y = Vec3f::UnitY(), Z = Vec3f::UnitZ();
  for (int x = 0; x < nx; ++x)
    for (int y = 0; y < ny; ++y)
      for (int z = 0; z < nz; ++z) {
        if (!in(x, y, z)) continue;
        const Vec3f o{float(x), float(y), float(z)};
        if (!in(x + 1, y, z)) quad(o + X, Y, Z);
        if (!in(x - 1, y, z)) quad(o, Z, Y);
        if (!in(x, y + 1, z)) quad(o + Y, Z, X);
        if (!in(x, y - 1, z)) quad(o, X, Z);
        if (!in(x, y, z + 1)) quad(o + Z, X, Y);
        if (!in(x, y, z - 1)) quad(o, Y, X);
      }
  // Weld coincident corners so the mesh is closed (edge-connected).
  std::vector<Vec3f> welded;
  std::vector<int> remap(m.vertices.size());
  std::map<std::tuple<int, int, int>, int> index;
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const Vec3f& p = m.vertices[i];
    const auto key = std::make_tuple(int(std::lround(p.x() / cell)), int(std::lround(p.y() / cell)), int(std::lround(p.z() / cell)));
    auto it = index.find(key);
    if (it == index.end()) {
      it = index.emplace(key, int(welded.size())).first;
      welded.push_back(p);
    }
    remap[i] = it->second;
  }
  m.vertices = welded;
  for (Vec3i& f : m.faces) f = Vec3i(remap[f[0]], remap[f[1]], remap[f[2]]);
  return m;
}

// An L-bracket with unequal legs and a square hole through the long leg only:
// no rotational symmetry. Long leg 60 x 10 x 40 mm (x, y, z), short leg 10 x 50 x 40.
inline TriangleMesh LBracketWithHole() {
  return Voxels(12, 10, 8, 5.0f, [](int x, int y, int z) {
    const bool long_leg = y < 2;
    const bool short_leg = x < 2;
    const bool hole = long_leg && x >= 7 && x < 9 && z >= 2 && z < 4;
    return (long_leg || short_leg) && !hole;
  });
}

}  // namespace binpick::testing

// Wavefront OBJ reader/writer (geometry only: v, vn, f; everything else ignored).
// Face corners may be v, v/vt, v//vn or v/vt/vn, with 1-based or negative
// (relative) indices. Per-vertex normals are kept only when every vertex used
// by a face is given exactly one normal.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/detail/parse_util.hpp"
#include "io/mesh_io.hpp"

namespace binpick::io {
namespace {

// Resolves a 1-based or negative OBJ index against `count` items seen so far;
// returns -1 when it is 0 or not an integer. Range is checked by the caller.
long long ResolveIndex(std::string_view text, std::size_t count, bool& ok) {
  long long i = 0;
  ok = detail::ParseInt(text, i) && i != 0;
  if (!ok) return -1;
  return i > 0 ? i - 1 : static_cast<long long>(count) + i;
}

}  // namespace

TriangleMesh ParseObj(std::string_view bytes, const std::string& source) {
  TriangleMesh mesh;
  std::vector<Vec3f> normals;
  std::vector<std::array<std::uint8_t, 3>> colors;
  std::size_t colored = 0;
  struct Corner { long long v, n; std::size_t line; };
  std::vector<Corner> corners;      // every face corner, resolved
  std::vector<std::size_t> polys;   // start of each polygon in `corners`
  detail::LineReader lines{bytes};
  std::string_view line;
  while (lines.Next(line)) {
    const std::size_t ln = lines.line_number;
    const auto bad = [&](const std::string& what) { return InputError(source, "line " + std::to_string(ln) + ": " + what); };
    std::string_view rest = line;
    const std::string_view key = detail::NextWord(rest);
    if (key == "v" || key == "vn") {
      float c[6];
      int n = 0;
      for (std::string_view w = detail::NextWord(rest); !w.empty() && n < 6; w = detail::NextWord(rest)) {
        if (!detail::ParseFloat(w, c[n])) throw bad("bad number '" + std::string(w.substr(0, 40)) + "'");
        ++n;
      }
      if (n < 3) throw bad("'" + std::string(key) + "' needs 3 coordinates, found " + std::to_string(n));
      if (key == "vn") {
        normals.emplace_back(c[0], c[1], c[2]);
        continue;
      }
      if (!std::isfinite(c[0]) || !std::isfinite(c[1]) || !std::isfinite(c[2])) throw bad("vertex with non-finite coordinate");
      mesh.vertices.emplace_back(c[0], c[1], c[2]);
      // "v x y z r g b" (colours 0..1) is a common extension; "v x y z w" is not a colour.
      std::array<std::uint8_t, 3> rgb = {0, 0, 0};
      if (n == 6) {
        for (std::size_t k = 0; k < 3; ++k) rgb[k] = detail::ToColorChannel(c[k + 3], true);
        ++colored;
      }
      colors.push_back(rgb);
    } else if (key == "f") {
      const std::size_t start = corners.size();
      for (std::string_view w = detail::NextWord(rest); !w.empty(); w = detail::NextWord(rest)) {
        const std::size_t s1 = w.find('/');
        const std::string_view vtext = w.substr(0, s1);
        std::string_view ntext;
        if (s1 != std::string_view::npos) {
          const std::size_t s2 = w.find('/', s1 + 1);
          if (s2 != std::string_view::npos) ntext = w.substr(s2 + 1);
        }
        bool ok = false;
        const long long v = ResolveIndex(vtext, mesh.vertices.size(), ok);
        if (!ok) throw bad("bad face vertex '" + std::string(w.substr(0, 40)) + "'");
        if (v < 0)
          throw bad("face refers to vertex " + std::string(vtext) + " but only " + std::to_string(mesh.vertices.size()) +
                    " vertices precede it");
        long long n = -1;
        if (!ntext.empty()) {
          n = ResolveIndex(ntext, normals.size(), ok);
          if (!ok) throw bad("bad face normal index in '" + std::string(w.substr(0, 40)) + "'");
          if (n < 0 || static_cast<std::size_t>(n) >= normals.size())
            throw bad("face refers to normal " + std::string(ntext) + " but there are " + std::to_string(normals.size()) + " normals");
        }
        corners.push_back({v, n, ln});
      }
      if (corners.size() - start < 3) throw bad("face has " + std::to_string(corners.size() - start) + " vertices (needs at least 3)");
      polys.push_back(start);
    }
  }
  if (mesh.vertices.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw InputError(source, "too many vertices");
  // Forward references are accepted (some exporters write faces first), so the
  // range check runs once every vertex is known.
  const long long nv = static_cast<long long>(mesh.vertices.size());
  for (const Corner& c : corners)
    if (c.v < 0 || c.v >= nv)
      throw InputError(source, "line " + std::to_string(c.line) + ": face refers to vertex " + std::to_string(c.v + 1) +
                                   " but there are " + std::to_string(nv) + " vertices");
  polys.push_back(corners.size());
  for (std::size_t p = 0; p + 1 < polys.size(); ++p)
    for (std::size_t k = polys[p] + 1; k + 1 < polys[p + 1]; ++k)
      mesh.faces.emplace_back(static_cast<int>(corners[polys[p]].v), static_cast<int>(corners[k].v), static_cast<int>(corners[k + 1].v));

  // Per-vertex normals: consistent when every used vertex has one normal value.
  std::vector<long long> normal_of(mesh.vertices.size(), -1);
  bool consistent = !normals.empty();
  bool any_corner = false;
  for (const Corner& c : corners) {
    any_corner = true;
    long long& slot = normal_of[static_cast<std::size_t>(c.v)];
    if (c.n < 0) { consistent = false; break; }
    if (slot >= 0 && slot != c.n && normals[static_cast<std::size_t>(slot)] != normals[static_cast<std::size_t>(c.n)]) { consistent = false; break; }
    slot = c.n;
  }
  if (consistent && any_corner) {
    for (long long s : normal_of) if (s < 0) { consistent = false; break; }
    if (consistent)
      for (long long s : normal_of) mesh.normals.push_back(normals[static_cast<std::size_t>(s)]);
  } else if (!any_corner && normals.size() == mesh.vertices.size()) {
    mesh.normals = normals;  // a point cloud written as v/vn pairs
  }
  if (colored == mesh.vertices.size() && colored > 0) mesh.colors = std::move(colors);
  return mesh;
}

TriangleMesh ReadObj(const std::string& path) { return ParseObj(ReadFileBytes(path), path); }

void WriteObj(const std::string& path, const TriangleMesh& mesh) {
  const bool normals = mesh.HasNormals(), colors = mesh.HasColors();
  std::string out = "# binpick\n";
  out.reserve(mesh.vertices.size() * (normals ? 70 : 35) + mesh.faces.size() * 30);
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    out += 'v';
    for (int k = 0; k < 3; ++k) { out += ' '; detail::AppendFloat(out, mesh.vertices[i][k]); }
    if (colors)
      for (std::size_t k = 0; k < 3; ++k) { out += ' '; detail::AppendFloat(out, static_cast<float>(mesh.colors[i][k]) / 255.0f); }
    out += '\n';
  }
  if (normals)
    for (const Vec3f& n : mesh.normals) {
      out += "vn";
      for (int k = 0; k < 3; ++k) { out += ' '; detail::AppendFloat(out, n[k]); }
      out += '\n';
    }
  for (const Vec3i& f : mesh.faces) {
    out += 'f';
    for (int k = 0; k < 3; ++k) {
      if (f[k] < 0 || static_cast<std::size_t>(f[k]) >= mesh.vertices.size())
        throw InputError(path, "cannot write OBJ: face refers to vertex " + std::to_string(f[k]) + " but there are " +
                                   std::to_string(mesh.vertices.size()) + " vertices");
      out += ' ';
      detail::AppendInt(out, f[k] + 1);
      if (normals) { out += "//"; detail::AppendInt(out, f[k] + 1); }
    }
    out += '\n';
  }
  WriteFileAtomic(path, out);
}

}  // namespace binpick::io

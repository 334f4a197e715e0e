// STL reader/writer. Binary vs ascii is decided by size: a binary file is
// exactly 84 + 50 * n bytes where n is the count at byte 80, even when its
// 80-byte header starts with "solid" (many exporters do that).
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/detail/parse_util.hpp"
#include "io/mesh_io.hpp"

namespace binpick::io {
namespace {

struct BitsHash {
  std::size_t operator()(const std::array<std::uint32_t, 3>& k) const {
    std::uint64_t h = 1469598103934665603ull;
    for (std::uint32_t v : k) h = (h ^ v) * 1099511628211ull;
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};

// Merges bitwise-identical vertices (-0 and +0 are the same vertex).
class Welder {
 public:
  explicit Welder(TriangleMesh& mesh) : mesh_(mesh) {}
  int Add(const Vec3f& p) {
    std::array<std::uint32_t, 3> key;
    for (int k = 0; k < 3; ++k) {
      const float v = p[k] == 0.0f ? 0.0f : p[k];
      std::memcpy(&key[static_cast<std::size_t>(k)], &v, 4);
    }
    const auto [it, inserted] = index_.try_emplace(key, static_cast<int>(mesh_.vertices.size()));
    if (inserted) mesh_.vertices.push_back(p);
    return it->second;
  }

 private:
  TriangleMesh& mesh_;
  std::unordered_map<std::array<std::uint32_t, 3>, int, BitsHash> index_;
};

void CheckFinite(const Vec3f& p, std::size_t facet, const std::string& src) {
  for (int k = 0; k < 3; ++k) {
    if (std::isnan(p[k])) throw InputError(src, "facet " + std::to_string(facet) + ": vertex with NaN coordinate");
    if (!std::isfinite(p[k])) throw InputError(src, "facet " + std::to_string(facet) + ": vertex with infinite coordinate");
  }
}

TriangleMesh ParseBinary(std::string_view bytes, std::uint32_t n, const std::string& src) {
  TriangleMesh mesh;
  mesh.faces.reserve(n);
  Welder weld(mesh);
  for (std::size_t f = 0; f < n; ++f) {
    const char* rec = bytes.data() + 84 + 50 * f;
    int idx[3];
    for (int v = 0; v < 3; ++v) {
      const char* q = rec + 12 + 12 * v;
      const Vec3f p(detail::LoadScalar<float>(q, false), detail::LoadScalar<float>(q + 4, false), detail::LoadScalar<float>(q + 8, false));
      CheckFinite(p, f, src);
      idx[v] = weld.Add(p);
    }
    mesh.faces.emplace_back(idx[0], idx[1], idx[2]);
  }
  return mesh;
}

TriangleMesh ParseAscii(std::string_view bytes, const std::string& src) {
  detail::Tokenizer tok{bytes};
  TriangleMesh mesh;
  Welder weld(mesh);
  std::vector<int> loop;
  std::size_t facet = 0;
  const auto fail = [&](const std::string& what) {
    return InputError(src, "ascii STL, near byte " + std::to_string(tok.pos) + ": " + what);
  };
  const auto expect = [&](std::string_view word) {
    const std::string_view t = tok.Next();
    if (t != word) throw fail("expected '" + std::string(word) + "', found '" + std::string(t.substr(0, 40)) + "'");
  };
  const auto read_vec = [&]() {
    Vec3f p;
    for (int k = 0; k < 3; ++k) {
      const std::string_view t = tok.Next();
      if (!detail::ParseFloat(t, p[k])) throw fail("bad number '" + std::string(t.substr(0, 40)) + "'");
    }
    return p;
  };
  // The solid's name is the rest of the "solid" line.
  const auto skip_line = [&]() {
    while (tok.pos < bytes.size() && bytes[tok.pos] != '\n') ++tok.pos;
  };
  expect("solid");
  skip_line();
  for (;;) {
    const std::string_view t = tok.Next();
    if (t.empty()) throw fail("file ends without 'endsolid'");
    if (t == "endsolid") {
      skip_line();
      if (tok.AtEnd()) break;
      expect("solid");  // several solids in one file
      skip_line();
      continue;
    }
    if (t != "facet") throw fail("expected 'facet' or 'endsolid', found '" + std::string(t.substr(0, 40)) + "'");
    expect("normal");
    read_vec();  // recomputed from the winding; ignored
    expect("outer");
    expect("loop");
    loop.clear();
    for (;;) {
      const std::string_view w = tok.Next();
      if (w == "endloop") break;
      if (w != "vertex") throw fail("expected 'vertex' or 'endloop', found '" + std::string(w.substr(0, 40)) + "'");
      const Vec3f p = read_vec();
      CheckFinite(p, facet, src);
      loop.push_back(weld.Add(p));
    }
    if (loop.size() < 3) throw InputError(src, "facet " + std::to_string(facet) + " has " + std::to_string(loop.size()) + " vertices (needs 3)");
    for (std::size_t k = 1; k + 1 < loop.size(); ++k) mesh.faces.emplace_back(loop[0], loop[k], loop[k + 1]);
    expect("endfacet");
    ++facet;
  }
  return mesh;
}

Vec3f UnitNormal(const TriangleMesh& mesh, const Vec3i& f) {
  const Vec3f n = (mesh.vertices[static_cast<std::size_t>(f[1])] - mesh.vertices[static_cast<std::size_t>(f[0])])
                      .cross(mesh.vertices[static_cast<std::size_t>(f[2])] - mesh.vertices[static_cast<std::size_t>(f[0])]);
  const float len = n.norm();
  return len > 0 ? Vec3f(n / len) : Vec3f::Zero();
}

}  // namespace

TriangleMesh ParseStl(std::string_view bytes, const std::string& source) {
  if (bytes.size() >= 84) {
    const std::uint32_t n = detail::LoadScalar<std::uint32_t>(bytes.data() + 80, false);
    if (84 + 50 * static_cast<std::uint64_t>(n) == bytes.size()) return ParseBinary(bytes, n, source);
  }
  std::size_t i = 0;
  while (i < bytes.size() && detail::IsSpace(bytes[i])) ++i;
  if (bytes.substr(i, 5) == "solid") return ParseAscii(bytes, source);
  if (bytes.size() < 84) throw InputError(source, "not an STL file: " + std::to_string(bytes.size()) + " bytes, too small for binary STL and no 'solid' keyword");
  const std::uint32_t n = detail::LoadScalar<std::uint32_t>(bytes.data() + 80, false);
  throw InputError(source, "binary STL header says " + std::to_string(n) + " triangles (" +
                               std::to_string(84 + 50 * static_cast<std::uint64_t>(n)) + " bytes) but the file has " +
                               std::to_string(bytes.size()) + " bytes");
}

TriangleMesh ReadStl(const std::string& path) { return ParseStl(ReadFileBytes(path), path); }

void WriteStl(const std::string& path, const TriangleMesh& mesh, bool binary) {
  for (const Vec3i& f : mesh.faces)
    for (int k = 0; k < 3; ++k)
      if (f[k] < 0 || static_cast<std::size_t>(f[k]) >= mesh.vertices.size())
        throw InputError(path, "cannot write STL: face refers to vertex " + std::to_string(f[k]) + " but there are " +
                                   std::to_string(mesh.vertices.size()) + " vertices");
  std::string out;
  if (binary) {
    out.assign(80, '\0');
    const char tag[] = "binpick binary STL";
    std::memcpy(out.data(), tag, sizeof tag - 1);
    detail::StoreScalar<std::uint32_t>(out, static_cast<std::uint32_t>(mesh.faces.size()), false);
    out.reserve(84 + 50 * mesh.faces.size());
    for (const Vec3i& f : mesh.faces) {
      const Vec3f n = UnitNormal(mesh, f);
      for (int k = 0; k < 3; ++k) detail::StoreScalar<float>(out, n[k], false);
      for (int v = 0; v < 3; ++v)
        for (int k = 0; k < 3; ++k) detail::StoreScalar<float>(out, mesh.vertices[static_cast<std::size_t>(f[v])][k], false);
      out.append(2, '\0');
    }
  } else {
    out = "solid binpick\n";
    for (const Vec3i& f : mesh.faces) {
      const Vec3f n = UnitNormal(mesh, f);
      out += "facet normal";
      for (int k = 0; k < 3; ++k) { out += ' '; detail::AppendFloat(out, n[k]); }
      out += "\n outer loop\n";
      for (int v = 0; v < 3; ++v) {
        out += "  vertex";
        for (int k = 0; k < 3; ++k) { out += ' '; detail::AppendFloat(out, mesh.vertices[static_cast<std::size_t>(f[v])][k]); }
        out += '\n';
      }
      out += " endloop\nendfacet\n";
    }
    out += "endsolid binpick\n";
  }
  WriteFileAtomic(path, out);
}

}  // namespace binpick::io

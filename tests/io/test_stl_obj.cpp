// STL and OBJ: round trips (STL geometry up to welding, OBJ exact), binary
// detection when the header says "solid", welding, every OBJ face-corner form,
// and the malformed corpus with exact messages.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <map>
#include <random>
#include <string>

#include "io/io_test_util.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/mesh_io.hpp"

namespace binpick::io {
namespace {
namespace fs = std::filesystem;
using testutil::InputErrorOf;
using testutil::Malformed;
using testutil::TempDir;

// A closed grid-sphere-like mesh with shared vertices: a subdivided cube surface.
TriangleMesh CubeMesh(int n, float size) {
  TriangleMesh m;
  std::map<std::array<int, 3>, int> index;
  auto vertex = [&](std::array<int, 3> g) {
    auto [it, inserted] = index.try_emplace(g, static_cast<int>(m.vertices.size()));
    if (inserted) m.vertices.emplace_back(g[0] * size / n, g[1] * size / n, g[2] * size / n);
    return it->second;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side <= 1; ++side)
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          auto g = [&](int a, int b) {
            std::array<int, 3> p{};
            p[static_cast<std::size_t>(axis)] = side * n;
            p[static_cast<std::size_t>((axis + 1) % 3)] = a;
            p[static_cast<std::size_t>((axis + 2) % 3)] = b;
            return vertex(p);
          };
          const int a = g(i, j), b = g(i + 1, j), c = g(i + 1, j + 1), d = g(i, j + 1);
          if (side) { m.faces.emplace_back(a, b, c); m.faces.emplace_back(a, c, d); }
          else { m.faces.emplace_back(a, c, b); m.faces.emplace_back(a, d, c); }
        }
  return m;
}

// The triangles as coordinate triples, independent of vertex numbering.
std::vector<std::array<float, 9>> Triangles(const TriangleMesh& m) {
  std::vector<std::array<float, 9>> t;
  for (const Vec3i& f : m.faces) {
    std::array<float, 9> a{};
    for (int v = 0; v < 3; ++v)
      for (int k = 0; k < 3; ++k) a[static_cast<std::size_t>(v * 3 + k)] = m.vertices[static_cast<std::size_t>(f[v])][k];
    t.push_back(a);
  }
  return t;
}

TEST(Stl, BinaryAndAsciiRoundTripAndWeldSharedVertices) {
  TempDir dir;
  TriangleMesh mesh = CubeMesh(4, 37.3f);
  for (Vec3f& v : mesh.vertices) v += Vec3f(-0.1f, 1e-3f, 12345.678f);
  for (bool binary : {true, false}) {
    const std::string path = dir / (binary ? "b.stl" : "a.stl");
    WriteStl(path, mesh, binary);
    const TriangleMesh back = ReadStl(path);
    EXPECT_EQ(back.vertices.size(), mesh.vertices.size()) << "welding restores the shared vertices";
    EXPECT_EQ(Triangles(back), Triangles(mesh));
    EXPECT_TRUE(ComputeMeshStats(back).closed);
    EXPECT_NEAR(ComputeMeshStats(back).signed_volume, std::pow(37.3, 3), 1.0);
  }
  WriteMesh(dir / "c.STL", mesh);
  EXPECT_EQ(Triangles(ReadMesh(dir / "c.STL")), Triangles(mesh));
}

TEST(Stl, BinaryFileWhoseHeaderStartsWithSolidIsReadAsBinary) {
  TempDir dir;
  const TriangleMesh mesh = CubeMesh(1, 10.f);
  WriteStl(dir / "b.stl", mesh, true);
  std::string bytes = ReadFileBytes(dir / "b.stl");
  bytes.replace(0, 12, "solid cube  ");
  const TriangleMesh back = ParseStl(bytes, "solid.stl");
  EXPECT_EQ(Triangles(back), Triangles(mesh));
}

TEST(Stl, WeldsOnlyExactDuplicatesAndTreatsSignedZeroAsOne) {
  const std::string ascii =
      "solid w\n"
      "facet normal 0 0 1\n outer loop\n vertex 0 0 0\n vertex 1 0 0\n vertex 0 1 0\n endloop\nendfacet\n"
      "facet normal 0 0 1\n outer loop\n vertex -0 0 0\n vertex 0 1 0\n vertex 1.0000001 1 0\n endloop\nendfacet\n"
      "endsolid w\n"
      "solid second\nfacet normal 0 0 1\n outer loop\n vertex 1 0 0\n vertex 1.0000001 1 0\n vertex 1 1 0\n endloop\nendfacet\nendsolid\n";
  const TriangleMesh m = ParseStl(ascii, "w.stl");
  ASSERT_EQ(m.faces.size(), 3u);
  EXPECT_EQ(m.vertices.size(), 5u);
  EXPECT_EQ(m.faces[1][0], m.faces[0][0]);  // -0 welded to 0
  EXPECT_EQ(m.faces[1][1], m.faces[0][2]);
  EXPECT_NE(m.faces[1][2], m.faces[0][1]);  // 1.0000001 is not 1
}

TEST(Stl, MalformedCorpusGivesExactMessages) {
  const std::pair<const char*, const char*> cases[] = {
      {"nan_vertex.stl", "facet 1: vertex with NaN coordinate"},
      {"truncated_binary.stl", "binary STL header says 2 triangles (184 bytes) but the file has 164 bytes"},
      {"missing_endsolid.stl", "ascii STL, near byte 102: file ends without 'endsolid'"},
      {"two_vertex_facet.stl", "facet 0 has 2 vertices (needs 3)"},
      {"tiny.stl", "not an STL file: 3 bytes, too small for binary STL and no 'solid' keyword"},
  };
  for (const auto& [name, message] : cases) {
    const std::string path = Malformed(name);
    EXPECT_EQ(InputErrorOf([&] { ReadStl(path); }), path + ": " + message);
  }
}

TEST(Obj, RoundTripIsExactWithNormalsAndColours) {
  TempDir dir;
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> u(-100.f, 100.f);
  TriangleMesh mesh = CubeMesh(3, 20.f);
  for (Vec3f& v : mesh.vertices) v += Vec3f(u(rng), u(rng), u(rng)) * 1e-3f;
  mesh.normals = ComputeVertexNormals(mesh);
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    mesh.colors.push_back({static_cast<std::uint8_t>(i * 7), static_cast<std::uint8_t>(255 - i), static_cast<std::uint8_t>(i * 13)});
  WriteObj(dir / "m.obj", mesh);
  const TriangleMesh back = ReadObj(dir / "m.obj");
  EXPECT_EQ(back.vertices, mesh.vertices);
  EXPECT_EQ(back.faces, mesh.faces);
  EXPECT_EQ(back.normals, mesh.normals);
  EXPECT_EQ(back.colors, mesh.colors);
  TriangleMesh plain = mesh;
  plain.normals.clear();
  plain.colors.clear();
  WriteMesh(dir / "p.obj", plain);
  const TriangleMesh plain_back = ReadMesh(dir / "p.obj");
  EXPECT_EQ(plain_back.vertices, plain.vertices);
  EXPECT_EQ(plain_back.faces, plain.faces);
  EXPECT_FALSE(plain_back.HasNormals());
  EXPECT_FALSE(plain_back.HasColors());
}

TEST(Obj, AllCornerFormsNegativeIndicesAndPolygons) {
  const std::string obj =
      "# comment\nmtllib x.mtl\no thing\n"
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
      "vt 0 0\nvt 1 0\nvn 0 0 1\nvn 0 0 1\n"
      "g group\nusemtl m\ns off\n"
      "f 1 2 3\n"
      "f 1/1 3/2 4/1\n"
      "f 1//1 2//2 3//1\n"
      "f -4/1/1 -3/2/2 -2/1/1 -1/1/1\n"
      "l 1 2\n";
  const TriangleMesh m = ParseObj(obj, "forms.obj");
  ASSERT_EQ(m.vertices.size(), 4u);
  ASSERT_EQ(m.faces.size(), 5u);
  EXPECT_EQ(m.faces[0], Vec3i(0, 1, 2));
  EXPECT_EQ(m.faces[1], Vec3i(0, 2, 3));
  EXPECT_EQ(m.faces[2], Vec3i(0, 1, 2));
  EXPECT_EQ(m.faces[3], Vec3i(0, 1, 2));
  EXPECT_EQ(m.faces[4], Vec3i(0, 2, 3));
  // Corners without a normal (the first two faces) make per-vertex normals inconsistent.
  EXPECT_FALSE(m.HasNormals());
}

TEST(Obj, ConsistentPerVertexNormalsAreKeptInconsistentOnesDropped) {
  const std::string base = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0 0 -1\nvn 0 0 1\n";
  const TriangleMesh same = ParseObj(base + "f 1//1 2//3 3//1\nf 1//3 3//1 2//1\n", "same.obj");
  ASSERT_TRUE(same.HasNormals());  // vn 1 and vn 3 are equal values
  EXPECT_EQ(same.normals[1], Vec3f(0, 0, 1));
  const TriangleMesh differ = ParseObj(base + "f 1//1 2//1 3//1\nf 1//2 3//1 2//1\n", "differ.obj");
  EXPECT_FALSE(differ.HasNormals());
}

TEST(Obj, MalformedCorpusGivesExactMessages) {
  const std::pair<const char*, const char*> cases[] = {
      {"face_out_of_range.obj", "line 5: face refers to vertex 9 but there are 3 vertices"},
      {"bad_vertex.obj", "line 2: bad number 'zero'"},
      {"inf_vertex.obj", "line 2: vertex with non-finite coordinate"},
      {"zero_index.obj", "line 4: bad face vertex '0'"},
      {"negative_index.obj", "line 4: face refers to vertex -4 but only 3 vertices precede it"},
  };
  for (const auto& [name, message] : cases) {
    const std::string path = Malformed(name);
    EXPECT_EQ(InputErrorOf([&] { ReadObj(path); }), path + ": " + message);
  }
}

}  // namespace
}  // namespace binpick::io

// PLY reader/writer: round trips in all three encodings, header variants
// (list types, polygons, unknown elements, float colours), the malformed
// corpus with exact messages, allocation caps, a 10 MB binary, and the shared real files.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <random>
#include <string>

#include "io/io_test_util.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/mesh_io.hpp"
#include "shared_data.hpp"

namespace binpick::io {
namespace {
namespace fs = std::filesystem;
using testutil::InputErrorOf;
using testutil::Malformed;
using testutil::TempDir;

TriangleMesh RandomMesh(std::uint32_t seed, std::size_t nv, std::size_t nf, bool normals, bool colors) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coord(-500.f, 500.f);
  std::uniform_int_distribution<int> idx(0, static_cast<int>(nv) - 1), byte(0, 255);
  TriangleMesh m;
  for (std::size_t i = 0; i < nv; ++i) {
    m.vertices.emplace_back(coord(rng), coord(rng), coord(rng));
    if (normals) m.normals.push_back(Vec3f(coord(rng), coord(rng), coord(rng)).normalized());
    if (colors)
      m.colors.push_back({static_cast<std::uint8_t>(byte(rng)), static_cast<std::uint8_t>(byte(rng)), static_cast<std::uint8_t>(byte(rng))});
  }
  for (std::size_t f = 0; f < nf; ++f) m.faces.emplace_back(idx(rng), idx(rng), idx(rng));
  return m;
}

void ExpectSameMesh(const TriangleMesh& a, const TriangleMesh& b) {
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.faces.size(), b.faces.size());
  ASSERT_EQ(a.normals.size(), b.normals.size());
  ASSERT_EQ(a.colors.size(), b.colors.size());
  for (std::size_t i = 0; i < a.vertices.size(); ++i) {
    EXPECT_EQ(a.vertices[i], b.vertices[i]) << "vertex " << i;
    if (!a.normals.empty()) { EXPECT_EQ(a.normals[i], b.normals[i]) << "normal " << i; }
    if (!a.colors.empty()) { EXPECT_EQ(a.colors[i], b.colors[i]) << "colour " << i; }
  }
  for (std::size_t f = 0; f < a.faces.size(); ++f) EXPECT_EQ(a.faces[f], b.faces[f]) << "face " << f;
}

TEST(Ply, RoundTripsEveryEncodingWithAndWithoutAttributes) {
  TempDir dir;
  for (PlyFormat format : {PlyFormat::kAscii, PlyFormat::kBinaryLittleEndian, PlyFormat::kBinaryBigEndian}) {
    for (int attrs = 0; attrs < 4; ++attrs) {
      const TriangleMesh mesh = RandomMesh(7u + static_cast<std::uint32_t>(attrs), 200, 300, attrs & 1, attrs & 2);
      const std::string path = dir / "m.ply";
      WritePly(path, mesh, format);
      SCOPED_TRACE("format " + std::to_string(static_cast<int>(format)) + " attrs " + std::to_string(attrs));
      ExpectSameMesh(mesh, ReadPly(path));
      ExpectSameMesh(mesh, ReadMesh(path));
    }
  }
}

TEST(Ply, BigEndianBytesAreBigEndian) {
  TriangleMesh m;
  m.vertices.emplace_back(1.0f, 0.0f, 0.0f);
  const std::string be = SerializePly(m, PlyFormat::kBinaryBigEndian);
  const std::string le = SerializePly(m, PlyFormat::kBinaryLittleEndian);
  // 1.0f is 0x3f800000.
  const std::string body_be = be.substr(be.find("end_header\n") + 11, 4);
  const std::string body_le = le.substr(le.find("end_header\n") + 11, 4);
  EXPECT_EQ(body_be, std::string("\x3f\x80\x00\x00", 4));
  EXPECT_EQ(body_le, std::string("\x00\x00\x80\x3f", 4));
}

TEST(Ply, PolygonsAreFanTriangulatedWithAnyListTypes) {
  std::string ply =
      "ply\nformat binary_big_endian 1.0\nelement vertex 5\nproperty double x\nproperty double y\nproperty double z\n"
      "element face 1\nproperty list ushort uint vertex_index\nend_header\n";
  auto put_be = [&](const void* p, std::size_t n) {
    const char* c = static_cast<const char*>(p);
    for (std::size_t i = 0; i < n; ++i) ply += c[n - 1 - i];
  };
  for (int i = 0; i < 5; ++i)
    for (int k = 0; k < 3; ++k) {
      const double v = i * 10 + k;
      put_be(&v, 8);
    }
  const std::uint16_t count = 5;
  put_be(&count, 2);
  for (std::uint32_t i : {4u, 3u, 2u, 1u, 0u}) put_be(&i, 4);
  const TriangleMesh m = ParsePly(ply, "poly.ply");
  ASSERT_EQ(m.vertices.size(), 5u);
  EXPECT_EQ(m.vertices[3], Vec3f(30, 31, 32));
  ASSERT_EQ(m.faces.size(), 3u);
  EXPECT_EQ(m.faces[0], Vec3i(4, 3, 2));
  EXPECT_EQ(m.faces[1], Vec3i(4, 2, 1));
  EXPECT_EQ(m.faces[2], Vec3i(4, 1, 0));
}

TEST(Ply, UnknownElementsAndPropertiesAreSkipped) {
  const std::string ply =
      "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nobj_info x\r\n"
      "element camera 1\r\nproperty float k\r\nproperty list int short junk\r\n"
      "element vertex 3\r\nproperty float intensity\r\nproperty float x\r\nproperty list uchar uchar tags\r\n"
      "property float y\r\nproperty float z\r\nproperty float diffuse_red\r\nproperty float diffuse_green\r\n"
      "property float diffuse_blue\r\n"
      "element face 1\r\nproperty uchar flags\r\nproperty list uchar int vertex_indices\r\nproperty list uchar float uv\r\n"
      "end_header\r\n"
      "1.5 2 7 8\r\n"
      "0.1 1 2 5 6 2 3 1.0 0 0.5\r\n"
      "0.2 4 0 5 6 1.0 0.2 0\r\n"
      "0.3 7 1 9 8 9 0 1 0\r\n"
      "3 3 0 1 2 6 0 0 1 0 0 1\r\n";
  const TriangleMesh m = ParsePly(ply, "extras.ply");
  ASSERT_EQ(m.vertices.size(), 3u);
  EXPECT_EQ(m.vertices[0], Vec3f(1, 2, 3));
  EXPECT_EQ(m.vertices[1], Vec3f(4, 5, 6));
  EXPECT_EQ(m.vertices[2], Vec3f(7, 8, 9));
  ASSERT_TRUE(m.HasColors());
  EXPECT_EQ(m.colors[0], (std::array<std::uint8_t, 3>{255, 0, 128}));
  EXPECT_EQ(m.colors[1], (std::array<std::uint8_t, 3>{255, 51, 0}));
  EXPECT_FALSE(m.HasNormals());
  ASSERT_EQ(m.faces.size(), 1u);
  EXPECT_EQ(m.faces[0], Vec3i(0, 1, 2));
}

TEST(Ply, PointCloudPlyHasNoFacesAndReadsAsCloud) {
  TempDir dir;
  TriangleMesh cloud_mesh = RandomMesh(3, 50, 0, true, true);
  cloud_mesh.faces.clear();
  const std::string ply = SerializePly(cloud_mesh, PlyFormat::kAscii);
  // A writer that omits the face element entirely.
  const std::string no_face_element = [&] {
    std::string s = ply;
    const auto b = s.find("element face");
    const auto e = s.find("end_header");
    return s.erase(b, e - b);
  }();
  const TriangleMesh m = ParsePly(no_face_element, "cloud.ply");
  EXPECT_TRUE(m.faces.empty());
  ExpectSameMesh(cloud_mesh, m);
  WriteFileAtomic(dir / "cloud.ply", no_face_element);
  const PointCloud c = ReadPointCloud(dir / "cloud.ply");
  ASSERT_EQ(c.size(), 50u);
  EXPECT_EQ(c.width, 50);
  EXPECT_EQ(c.height, 1);
  for (std::size_t i = 0; i < c.size(); ++i) {
    EXPECT_EQ(c.positions[i], cloud_mesh.vertices[i]);
    EXPECT_NEAR(c.normals[i].norm(), 1.0f, 1e-5f);
    EXPECT_EQ(c.colors[i], cloud_mesh.colors[i]);
  }
}

TEST(Ply, UnnormalizedNormalsAreNormalizedOnlyInTheCloud) {
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\nend_header\n0 0 0 0 0 2\n1 1 1 0 0 0\n";
  const TriangleMesh m = ParsePly(ply, "n.ply");
  EXPECT_EQ(m.normals[0], Vec3f(0, 0, 2));
  const PointCloud c = MeshVerticesAsCloud(m);
  EXPECT_EQ(c.normals[0], Vec3f(0, 0, 1));
  EXPECT_TRUE(std::isnan(c.normals[1].x()));
}

TEST(Ply, MalformedCorpusGivesExactMessages) {
  const std::pair<const char*, const char*> cases[] = {
      {"truncated_binary.ply", "truncated at byte 261 in face 3 (header promised 4 faces)"},
      {"huge_count.ply", "truncated at byte 229 (header promised 1000000000000 vertices of at least 12 bytes each)"},
      {"face_out_of_range.ply", "face 1 refers to vertex 7 but there are 4 vertices"},
      {"bad_property_type.ply", "header line 5: unknown property type 'blah'"},
      {"no_end_header.ply", "PLY header has no end_header line"},
      {"not_ply.ply", "not a PLY file (does not start with \"ply\")"},
      {"nan_vertex.ply", "vertex 1 has a non-finite coordinate (1.000000, nan, 0.000000)"},
      {"bad_number.ply", "bad number 'x2' at byte 162 in vertex 1"},
      {"two_vertex_face.ply", "face 0 has 2 vertices (needs at least 3)"},
      {"no_z.ply", "vertex element lacks one of the properties x, y, z"},
  };
  for (const auto& [name, message] : cases) {
    const std::string path = Malformed(name);
    EXPECT_EQ(InputErrorOf([&] { ReadPly(path); }), path + ": " + message);
  }
}

TEST(Ply, EveryTruncationOfABinaryFileIsAnErrorNotACrash) {
  const TriangleMesh mesh = RandomMesh(11, 20, 30, true, true);
  for (PlyFormat format : {PlyFormat::kAscii, PlyFormat::kBinaryLittleEndian}) {
    const std::string full = SerializePly(mesh, format);
    for (std::size_t n = 0; n < full.size(); ++n) {
      const std::string cut = full.substr(0, n);
      // Ascii may still parse when only trailing whitespace/digits are cut; binary never.
      try {
        const TriangleMesh m = ParsePly(cut, "cut.ply");
        EXPECT_EQ(format, PlyFormat::kAscii) << n;
        EXPECT_EQ(m.faces.size(), mesh.faces.size());
      } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()).rfind("cut.ply: ", 0), 0u);
      }
    }
  }
}

TEST(Ply, HeaderCountsBeyondTheFileSizeAreRejectedBeforeAllocating) {
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 999999999999\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n";
  EXPECT_EQ(InputErrorOf([&] { ParsePly(ply, "big.ply"); }),
            "big.ply: truncated at byte " + std::to_string(ply.size()) + " (header promised 999999999999 vertices of at least 6 bytes each)");
  const std::string list =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uint int vertex_indices\nend_header\n" + std::string(36, '\0') + std::string("\xff\xff\xff\x7f", 4);
  EXPECT_EQ(InputErrorOf([&] { ParsePly(list, "list.ply"); }), "list.ply: face 0: list length 2147483647 exceeds the remaining file size");
}

TEST(Ply, TenMegabyteBinaryReadsBackWhole) {
  const TriangleMesh mesh = RandomMesh(5, 250000, 500000, true, false);
  const std::string bytes = SerializePly(mesh, PlyFormat::kBinaryLittleEndian);
  ASSERT_GT(bytes.size(), 10u * 1000 * 1000);
  const TriangleMesh m = ParsePly(bytes, "big.ply");
  EXPECT_EQ(m.faces.size(), mesh.faces.size());
  EXPECT_EQ(m.vertices.back(), mesh.vertices.back());
}

TEST(Ply, ReadsTheSharedRealFiles) {
  struct Expect { const char* file; std::size_t vertices, faces; bool normals, colors; };
  const Expect cases[] = {
      {"lmo/models/obj_000001.ply", 5841, 11678, true, true},
      {"uwa/parasaurolophus_6700.ply", 6700, 9140, true, false},
      {"uwa/rs1_normals.ply", 114373, 221803, true, false},
      {"icbin-cups/coffee_cup.ply", 32774, 65217, true, true},
  };
  for (const Expect& e : cases) {
    REQUIRE_SHARED_DATA(e.file);
    const TriangleMesh m = ReadMesh(test::SharedDataPath(e.file).string());
    EXPECT_EQ(m.vertices.size(), e.vertices) << e.file;
    EXPECT_EQ(m.faces.size(), e.faces) << e.file;
    EXPECT_EQ(m.HasNormals(), e.normals) << e.file;
    EXPECT_EQ(m.HasColors(), e.colors) << e.file;
    const MeshStats s = ComputeMeshStats(m);
    EXPECT_GT(s.diameter, 10.0) << e.file;   // parts are centimetres to decimetres, in mm
    EXPECT_LT(s.diameter, 2000.0) << e.file;
  }
}

TEST(Ply, WriterRejectsFaceIndicesOutOfRange) {
  TempDir dir;
  TriangleMesh m;
  m.vertices = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)};
  m.faces = {Vec3i(0, 1, 2), Vec3i(2, 1, 3)};
  const std::string path = dir / "bad.ply";
  EXPECT_EQ(InputErrorOf([&] { WritePly(path, m); }), path + ": cannot write face 1: it refers to vertex 3 but there are 3 vertices");
  EXPECT_FALSE(fs::exists(path));
  EXPECT_EQ(InputErrorOf([&] { SerializePly(m, PlyFormat::kAscii); }), "mesh: cannot write face 1: it refers to vertex 3 but there are 3 vertices");
}

TEST(MeshIo, UnknownExtensionsAreClearErrors) {
  EXPECT_EQ(InputErrorOf([] { ReadMesh("part.xyz"); }), "part.xyz: unknown mesh file extension 'xyz' (expected .ply, .stl or .obj)");
  EXPECT_EQ(InputErrorOf([] { WriteMesh("part", TriangleMesh{}); }), "part: unknown mesh file extension '' (expected .ply, .stl or .obj)");
  EXPECT_EQ(InputErrorOf([] { ReadPointCloud("scan.stl"); }), "scan.stl: unknown point cloud file extension 'stl' (expected .ply or .pcd)");
  EXPECT_EQ(InputErrorOf([] { WritePointCloud("scan.obj", PointCloud{}); }),
            "scan.obj: unknown point cloud file extension 'obj' (expected .ply or .pcd)");
}

}  // namespace
}  // namespace binpick::io

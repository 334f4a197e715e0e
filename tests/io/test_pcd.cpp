// PCD: round trips in all three encodings (unorganized and organized with
// NaNs), mixed SIZE/TYPE/COUNT layouts with skipped fields, the LZF codec
// against hand-built streams, and the malformed corpus with exact messages.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <random>
#include <string>

#include "io/io_test_util.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/detail/lzf.hpp"
#include "io/mesh_io.hpp"

namespace binpick::io {
namespace {
namespace fs = std::filesystem;
using testutil::InputErrorOf;
using testutil::Malformed;
using testutil::TempDir;

PointCloud RandomCloud(std::uint32_t seed, int width, int height, bool normals, bool colors, double nan_fraction) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coord(-800.f, 800.f);
  std::uniform_real_distribution<double> unit(0, 1);
  std::uniform_int_distribution<int> byte(0, 255);
  PointCloud c;
  c.width = width;
  c.height = height;
  for (int i = 0; i < width * height; ++i) {
    const bool invalid = unit(rng) < nan_fraction;
    c.positions.push_back(invalid ? InvalidPoint() : Vec3f(coord(rng), coord(rng), coord(rng)));
    if (normals) c.normals.push_back(invalid ? InvalidPoint() : Vec3f(coord(rng), coord(rng), coord(rng)).normalized());
    if (colors)
      c.colors.push_back({static_cast<std::uint8_t>(byte(rng)), static_cast<std::uint8_t>(byte(rng)), static_cast<std::uint8_t>(byte(rng))});
  }
  return c;
}

// Equality with NaN == NaN.
bool Same(const Vec3f& a, const Vec3f& b) {
  for (int k = 0; k < 3; ++k)
    if (!(a[k] == b[k] || (std::isnan(a[k]) && std::isnan(b[k])))) return false;
  return true;
}

void ExpectSameCloud(const PointCloud& a, const PointCloud& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.normals.size(), b.normals.size());
  ASSERT_EQ(a.colors.size(), b.colors.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(Same(a.positions[i], b.positions[i])) << i;
    if (!a.normals.empty()) { EXPECT_TRUE(Same(a.normals[i], b.normals[i])) << i; }
    if (!a.colors.empty()) { EXPECT_EQ(a.colors[i], b.colors[i]) << i; }
  }
}

const char* Name(PcdFormat f) {
  return f == PcdFormat::kAscii ? "ascii" : f == PcdFormat::kBinary ? "binary" : "binary_compressed";
}

TEST(Pcd, RoundTripsEveryEncodingUnorganizedAndOrganizedWithNaNs) {
  TempDir dir;
  for (PcdFormat format : {PcdFormat::kAscii, PcdFormat::kBinary, PcdFormat::kBinaryCompressed}) {
    for (int attrs = 0; attrs < 4; ++attrs) {
      SCOPED_TRACE(std::string(Name(format)) + " attrs " + std::to_string(attrs));
      const PointCloud flat = RandomCloud(1u + static_cast<std::uint32_t>(attrs), 300, 1, attrs & 1, attrs & 2, 0.0);
      WritePcd(dir / "flat.pcd", flat, format);
      ExpectSameCloud(flat, ReadPcd(dir / "flat.pcd"));
      const PointCloud organized = RandomCloud(9u + static_cast<std::uint32_t>(attrs), 32, 24, attrs & 1, attrs & 2, 0.3);
      WritePcd(dir / "org.pcd", organized, format);
      const PointCloud back = ReadPointCloud(dir / "org.pcd");
      EXPECT_TRUE(back.IsOrganized());
      EXPECT_LT(CountValid(back), back.size());
      ExpectSameCloud(organized, back);
    }
  }
  // The default is binary.
  const PointCloud c = RandomCloud(5, 10, 1, false, false, 0);
  WritePointCloud(dir / "d.pcd", c);
  EXPECT_NE(ReadFileBytes(dir / "d.pcd").find("\nDATA binary\n"), std::string::npos);
}

TEST(Pcd, CompressedDataIsSmallerForRepetitiveClouds) {
  PointCloud c;
  for (int i = 0; i < 5000; ++i) c.positions.emplace_back(static_cast<float>(i % 10), 0.f, 500.f);
  c.width = 5000;
  c.height = 1;
  const std::string compressed = SerializePcd(c, PcdFormat::kBinaryCompressed);
  const std::string binary = SerializePcd(c, PcdFormat::kBinary);
  EXPECT_LT(compressed.size() * 10, binary.size());
  ExpectSameCloud(c, ParsePcd(compressed, "c.pcd"));
}

TEST(Pcd, UnorganizedNaNPointsAreDropped) {
  PointCloud c = RandomCloud(3, 50, 1, true, true, 0.2);
  const PointCloud back = ParsePcd(SerializePcd(c, PcdFormat::kBinary), "u.pcd");
  const PointCloud valid = RemoveInvalid(c);
  ASSERT_GT(valid.size(), 0u);
  ASSERT_LT(valid.size(), c.size());
  PointCloud expect = valid;
  expect.width = static_cast<int>(valid.size());
  expect.height = 1;
  ExpectSameCloud(expect, back);
}

TEST(Pcd, MixedLayoutsSkipUnknownFieldsAndUnpackColour) {
  // x as double, a 3-count padding field, y as int16, z as float, rgba as U 4,
  // intensity with COUNT 2; binary and ascii of the same data.
  const std::string head =
      "# .PCD v.7\nVERSION .7\nFIELDS x _ y z rgba intensity\nSIZE 8 1 2 4 4 2\nTYPE F U I F U U\nCOUNT 1 3 1 1 1 2\n"
      "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ";
  std::string bin = head + "binary\n";
  auto put = [&](const auto& v) { bin.append(reinterpret_cast<const char*>(&v), sizeof v); };
  for (int i = 0; i < 2; ++i) {
    put(1.5 + i);
    put(std::uint8_t{9}); put(std::uint8_t{9}); put(std::uint8_t{9});
    put(static_cast<std::int16_t>(-3 - i));
    put(7.25f);
    put(std::uint32_t{0xff102030u + static_cast<std::uint32_t>(i)});
    put(std::uint16_t{1}); put(std::uint16_t{2});
  }
  const std::string ascii = head + "ascii\n1.5 9 9 9 -3 7.25 4279246896 1 2\n\n2.5 9 9 9 -4 7.25 4279246897 1 2\n";
  for (const std::string& bytes : {bin, ascii}) {
    const PointCloud c = ParsePcd(bytes, "mixed.pcd");
    ASSERT_EQ(c.size(), 2u);
    EXPECT_EQ(c.positions[0], Vec3f(1.5f, -3.f, 7.25f));
    EXPECT_EQ(c.positions[1], Vec3f(2.5f, -4.f, 7.25f));
    ASSERT_TRUE(c.HasColors());
    EXPECT_EQ(c.colors[0], (std::array<std::uint8_t, 3>{0x10, 0x20, 0x30}));
    EXPECT_EQ(c.colors[1], (std::array<std::uint8_t, 3>{0x10, 0x20, 0x31}));
    EXPECT_FALSE(c.HasNormals());
  }
}

TEST(Pcd, PackedFloatRgbAsWrittenByPcl) {
  // PCL stores rgb as the bits of a float (TYPE F); ascii shows it as that float.
  const std::uint32_t bits = 0x00c08040u;
  float f;
  std::memcpy(&f, &bits, 4);
  char text[64];
  std::snprintf(text, sizeof text, "%.9g", static_cast<double>(f));
  const std::string pcd = std::string("VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 1\nHEIGHT 1\n"
                                      "POINTS 1\nDATA ascii\n1 2 3 ") + text + "\n";
  const PointCloud c = ParsePcd(pcd, "rgb.pcd");
  EXPECT_EQ(c.colors.at(0), (std::array<std::uint8_t, 3>{0xc0, 0x80, 0x40}));
}

TEST(Lzf, DecodesHandBuiltStreamAndRejectsBadOnes) {
  // "abc" literal, then a back reference of length 6 at distance 3 -> "abcabcabc".
  const std::string stream = std::string("\x02" "abc", 4) + std::string("\x80\x02", 2);
  EXPECT_EQ(detail::LzfDecompress(stream, 9, "s"), "abcabcabc");
  // Long back reference (length byte): c >> 5 == 7, + 10 -> 19 bytes from distance 1.
  const std::string run = std::string("\x00" "z", 2) + std::string("\xe0\x0a\x00", 3);
  EXPECT_EQ(detail::LzfDecompress(run, 20, "s"), std::string(20, 'z'));
  EXPECT_EQ(InputErrorOf([&] { detail::LzfDecompress(stream, 8, "s"); }),
            "s: corrupt compressed data at compressed byte 6: output longer than the promised 8 bytes");
  EXPECT_EQ(InputErrorOf([&] { detail::LzfDecompress(stream, 10, "s"); }),
            "s: truncated compressed data: it expands to 9 bytes, expected 10");
  EXPECT_EQ(InputErrorOf([&] { detail::LzfDecompress(std::string("\x05" "ab", 3), 6, "s"); }),
            "s: corrupt compressed data at compressed byte 1: literal run past the end of the input");
  EXPECT_EQ(InputErrorOf([&] { detail::LzfDecompress(std::string("\x00" "a" "\x20\x05", 4), 4, "s"); }),
            "s: corrupt compressed data at compressed byte 4: back reference before the start of the output");
  EXPECT_EQ(InputErrorOf([&] { detail::LzfDecompress(std::string("\x00" "a" "\xe0", 3), 4, "s"); }),
            "s: corrupt compressed data at compressed byte 3: back reference cut off");
}

TEST(Lzf, CompressorRoundTripsRandomAndRepetitiveData) {
  std::mt19937 rng(17);
  for (std::size_t size : {0u, 1u, 2u, 3u, 31u, 32u, 33u, 1000u, 70000u}) {
    for (int kind = 0; kind < 3; ++kind) {
      std::string data(size, '\0');
      for (std::size_t i = 0; i < size; ++i)
        data[i] = static_cast<char>(kind == 0 ? rng() : kind == 1 ? (i % 7) : (rng() % 3 == 0 ? rng() : 'q'));
      const std::string c = detail::LzfCompress(data);
      EXPECT_EQ(detail::LzfDecompress(c, data.size(), "r"), data) << size << " " << kind;
    }
  }
}

TEST(Pcd, MalformedCorpusGivesExactMessages) {
  const std::pair<const char*, const char*> cases[] = {
      {"wrong_size_count.pcd", "SIZE has 4 entries but FIELDS has 3"},
      {"points_mismatch.pcd", "POINTS is 3 but WIDTH x HEIGHT is 2 x 2 = 4"},
      {"truncated_binary.pcd", "truncated: header promised 3 points (12 bytes each) but only 20 bytes follow the header"},
      {"truncated_compressed.pcd", "truncated: compressed size is 25 bytes but only 10 bytes follow"},
      {"bad_backref_compressed.pcd", "corrupt compressed data at compressed byte 2: back reference before the start of the output"},
      {"impossible_ratio_compressed.pcd", "corrupt compressed data: 20 compressed bytes cannot expand to 4294967292"},
      {"huge_points.pcd", "too many points (10000000000)"},
      {"ascii_short_line.pcd", "point 1: expected 3 values on the line"},
      {"no_xyz.pcd", "PCD has no x, y, z fields"},
      {"bad_type.pcd", "field 'y': unsupported SIZE 4 / TYPE Q (TYPE is I, U or F; SIZE 1, 2, 4 or 8)"},
  };
  for (const auto& [name, message] : cases) {
    const std::string path = Malformed(name);
    EXPECT_EQ(InputErrorOf([&] { ReadPcd(path); }), path + ": " + message);
  }
}

TEST(Pcd, EveryTruncationIsAnErrorNotACrash) {
  const PointCloud c = RandomCloud(8, 6, 4, true, true, 0.25);
  for (PcdFormat format : {PcdFormat::kAscii, PcdFormat::kBinary, PcdFormat::kBinaryCompressed}) {
    const std::string full = SerializePcd(c, format);
    for (std::size_t n = 0; n < full.size(); ++n) {
      try {
        const PointCloud back = ParsePcd(full.substr(0, n), "cut.pcd");
        EXPECT_EQ(format, PcdFormat::kAscii) << n;  // only trailing text can go unnoticed
      } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()).rfind("cut.pcd: ", 0), 0u);
      }
    }
  }
}

TEST(Pcd, EmptyCloudRoundTrips) {
  for (PcdFormat format : {PcdFormat::kAscii, PcdFormat::kBinary, PcdFormat::kBinaryCompressed}) {
    const PointCloud back = ParsePcd(SerializePcd(PointCloud{}, format), "empty.pcd");
    EXPECT_TRUE(back.empty());
    EXPECT_EQ(back.width, 0);
    EXPECT_EQ(back.height, 0);
  }
}

TEST(Pcd, PlyCloudsWriteOnlyValidPoints) {
  TempDir dir;
  const PointCloud organized = RandomCloud(4, 8, 8, true, false, 0.5);
  WritePointCloud(dir / "o.ply", organized);
  const PointCloud back = ReadPointCloud(dir / "o.ply");
  EXPECT_EQ(back.size(), CountValid(organized));
  const PointCloud valid = RemoveInvalid(organized);
  for (std::size_t i = 0; i < back.size(); ++i) EXPECT_EQ(back.positions[i], valid.positions[i]);
}

}  // namespace
}  // namespace binpick::io

// Depth, gray, mask and RGB image files: round trips through every format,
// hand-encoded fixtures (tests/data/images/make_fixtures.py, independent of
// OpenCV) as the oracle for reading, and malformed files with exact messages.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <string>

#include "io/io_test_util.hpp"
#include "core/error.hpp"
#include "io/bop.hpp"
#include "io/image_io.hpp"

namespace binpick::io {
namespace {
namespace fs = std::filesystem;
using testutil::InputErrorOf;
using testutil::TempDir;

const std::string kImages = std::string(BINPICK_TEST_DATA_DIR) + "/images/";

DepthImage RandomDepth(int w, int h, float max_mm, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> z(1.0f, max_mm);
  DepthImage d(w, h);
  for (float& v : d.data) v = z(rng);
  d.at(0, 0) = 0.0f;
  return d;
}

TEST(DepthPng, ReadsHandEncodedSixteenBitFixture) {
  const DepthImage d = ReadDepthImage(kImages + "depth16_4x3.png");
  ASSERT_EQ(d.width, 4);
  ASSERT_EQ(d.height, 3);
  for (int v = 0; v < 3; ++v)
    for (int u = 0; u < 4; ++u) {
      const float expected = (u == 0 && v == 0) ? 0.0f : (u == 3 && v == 2) ? 65535.0f : float(1000 * v + 100 * u);
      EXPECT_EQ(d.at(u, v), expected) << u << "," << v;
    }
  // depth_mm = value * depth_scale.
  const DepthImage scaled = ReadDepthImage(kImages + "depth16_4x3.png", 0.1);
  EXPECT_FLOAT_EQ(scaled.at(1, 2), 210.0f);
  EXPECT_FLOAT_EQ(scaled.at(3, 2), 6553.5f);
}

TEST(DepthPng, RoundTripScaleOneIsExactForWholeMillimetres) {
  TempDir tmp;
  DepthImage d(7, 5);
  for (int v = 0; v < 5; ++v)
    for (int u = 0; u < 7; ++u) d.at(u, v) = float((u * 9173 + v * 131) % 65536);
  WriteDepthPng(tmp / "d.png", d);
  const DepthImage r = ReadDepthImage(tmp / "d.png");
  ASSERT_EQ(r.width, 7);
  ASSERT_EQ(r.height, 5);
  EXPECT_EQ(r.data, d.data);
}

TEST(DepthPng, RoundTripScaleTenthOfMillimetre) {
  TempDir tmp;
  const DepthImage d = RandomDepth(32, 24, 6000.0f, 7);
  WriteDepthPng(tmp / "d.png", d, 0.1);
  // The file holds round(z / 0.1): 16-bit values, readable without a scale.
  const DepthImage raw = ReadDepthImage(tmp / "d.png", 1.0);
  const DepthImage r = ReadDepthImage(tmp / "d.png", 0.1);
  ASSERT_EQ(r.data.size(), d.data.size());
  for (std::size_t i = 0; i < d.data.size(); ++i) {
    EXPECT_EQ(raw.data[i], std::round(d.data[i] / 0.1)) << i;
    EXPECT_NEAR(r.data[i], d.data[i], 0.05 + 1e-3) << i;  // quantisation step 0.1 mm
  }
  EXPECT_EQ(r.data[0], 0.0f);
}

TEST(DepthPng, InvalidValuesBecomeZero) {
  TempDir tmp;
  DepthImage d(4, 1, 100.0f);
  d.at(0, 0) = std::numeric_limits<float>::quiet_NaN();
  d.at(1, 0) = -5.0f;
  d.at(2, 0) = -std::numeric_limits<float>::infinity();
  WriteDepthPng(tmp / "d.png", d);
  const DepthImage r = ReadDepthImage(tmp / "d.png");
  EXPECT_EQ(r.data, (std::vector<float>{0.0f, 0.0f, 0.0f, 100.0f}));
}

TEST(DepthPng, OverflowThrowsAndLeavesNoFile) {
  TempDir tmp;
  DepthImage d(2, 1, 100.0f);
  d.at(1, 0) = 7000.0f;
  const std::string path = tmp / "d.png";
  EXPECT_EQ(InputErrorOf([&] { WriteDepthPng(path, d, 0.1); }),
            path + ": depth 7000 mm at pixel (1, 0) is 70000 after dividing by depth scale 0.1, above the 16-bit PNG "
                   "limit 65535; use a larger depth scale or a float TIFF/EXR");
  EXPECT_FALSE(fs::exists(path));
  // +inf overflows too; 65535.4 rounds to the largest value and is accepted.
  d.at(1, 0) = std::numeric_limits<float>::infinity();
  EXPECT_NE(InputErrorOf([&] { WriteDepthPng(path, d); }), "");
  d.at(1, 0) = 65535.4f;
  WriteDepthPng(path, d);
  EXPECT_EQ(ReadDepthImage(path).at(1, 0), 65535.0f);
}

TEST(DepthPng, RejectsBadArguments) {
  TempDir tmp;
  const DepthImage d(2, 2, 1.0f);
  EXPECT_EQ(InputErrorOf([&] { WriteDepthPng(tmp / "d.tif", d); }),
            tmp / "d.tif" + ": a 16-bit depth PNG must be written to a .png file");
  EXPECT_EQ(InputErrorOf([&] { WriteDepthPng(tmp / "d.png", d, 0.0); }),
            tmp / "d.png" + ": depth scale must be a positive number, got 0");
  DepthImage broken(2, 2);
  broken.data.pop_back();
  EXPECT_EQ(InputErrorOf([&] { WriteDepthPng(tmp / "d.png", broken); }),
            tmp / "d.png" + ": cannot write depth PNG: image is 2x2 with 3 values");
  EXPECT_EQ(InputErrorOf([&] { ReadDepthImage(kImages + "depth16_4x3.png", -1.0); }),
            kImages + "depth16_4x3.png: depth scale must be a positive number, got -1");
}

TEST(DepthFloat, TiffAndExrRoundTripsAreExact) {
  TempDir tmp;
  DepthImage d = RandomDepth(33, 17, 3000.0f, 11);
  d.at(5, 5) = 1234.5678f;
  for (const std::string name : {"d.tif", "d.tiff", "d.exr"}) {
    WriteDepthFloat(tmp / name, d);
    const DepthImage r = ReadDepthImage(tmp / name);
    ASSERT_EQ(r.width, d.width) << name;
    ASSERT_EQ(r.height, d.height) << name;
    EXPECT_EQ(r.data, d.data) << name;
    // The depth scale applies to float files too.
    EXPECT_FLOAT_EQ(ReadDepthImage(tmp / name, 2.0).at(5, 5), 2469.1356f) << name;
  }
}

TEST(DepthFloat, InvalidValuesBecomeZeroAndPngIsRefused) {
  TempDir tmp;
  DepthImage d(3, 1, 50.0f);
  d.at(0, 0) = std::numeric_limits<float>::quiet_NaN();
  d.at(1, 0) = -1.0f;
  WriteDepthFloat(tmp / "d.exr", d);
  EXPECT_EQ(ReadDepthImage(tmp / "d.exr").data, (std::vector<float>{0.0f, 0.0f, 50.0f}));
  EXPECT_EQ(InputErrorOf([&] { WriteDepthFloat(tmp / "d.png", d); }),
            tmp / "d.png" + ": a float depth image must be written to a .tif or .tiff or .exr file");
}

TEST(DepthRead, RejectsWrongKindsOfImage) {
  EXPECT_EQ(InputErrorOf([&] { ReadDepthImage(kImages + "rgb8_2x2.png"); }),
            kImages + "rgb8_2x2.png: expected a 16-bit single-channel depth image, got 8-bit RGB");
  EXPECT_EQ(InputErrorOf([&] { ReadDepthImage(kImages + "gray8_3x2.png"); }),
            kImages + "gray8_3x2.png: expected a 16-bit single-channel depth image, got 8-bit gray");
  TempDir tmp;
  GrayImage g(2, 2, 9);
  WriteGrayPng(tmp / "g.png", g);
  fs::copy_file(tmp / "g.png", tmp / "g.tif");  // a PNG under a .tif name: the content decides
  EXPECT_EQ(InputErrorOf([&] { ReadDepthImage(tmp / "g.tif"); }),
            tmp / "g.tif" + ": expected a 16-bit or 32-bit float single-channel depth image, got 8-bit gray");
}

TEST(ImageRead, MalformedFilesNameTheFile) {
  EXPECT_EQ(InputErrorOf([&] { ReadDepthImage(kImages + "missing.png"); }), kImages + "missing.png: cannot open: no such file");
  EXPECT_EQ(InputErrorOf([&] { ReadDepthImage(kImages + "empty.png"); }), kImages + "empty.png: file is empty, expected an image");
  const std::string corrupt = ": not a readable PNG, TIFF or EXR image (corrupt or unsupported format)";
  EXPECT_EQ(InputErrorOf([&] { ReadDepthImage(kImages + "not_an_image.png"); }), kImages + "not_an_image.png" + corrupt);
  EXPECT_EQ(InputErrorOf([&] { ReadDepthImage(kImages + "truncated.png"); }), kImages + "truncated.png" + corrupt);
  EXPECT_EQ(InputErrorOf([&] { ReadGrayImage(kImages + "truncated.png"); }), kImages + "truncated.png" + corrupt);
  EXPECT_EQ(InputErrorOf([&] { ReadMask(kImages + "not_an_image.png"); }), kImages + "not_an_image.png" + corrupt);
  EXPECT_EQ(InputErrorOf([&] { ReadRgbImage(kImages); }), kImages + ": is a folder, expected a file");
}

TEST(GrayImage, ReadsFixtureConvertsColourAndRoundTrips) {
  const GrayImage g = ReadGrayImage(kImages + "gray8_3x2.png");
  ASSERT_EQ(g.width, 3);
  ASSERT_EQ(g.height, 2);
  for (int v = 0; v < 2; ++v)
    for (int u = 0; u < 3; ++u) EXPECT_EQ(g.at(u, v), 10 * u + 100 * v);
  // ITU-R BT.601 luma: 0.299 R + 0.587 G + 0.114 B.
  const GrayImage c = ReadGrayImage(kImages + "rgb8_2x2.png");
  EXPECT_EQ(c.at(0, 0), 76);
  EXPECT_EQ(c.at(1, 0), 150);
  EXPECT_EQ(c.at(0, 1), 29);
  EXPECT_EQ(c.at(1, 1), 255);
  EXPECT_EQ(InputErrorOf([&] { ReadGrayImage(kImages + "depth16_4x3.png"); }),
            kImages + "depth16_4x3.png: expected an 8-bit gray or colour image, got 16-bit gray");

  TempDir tmp;
  GrayImage big(19, 7);
  for (std::size_t i = 0; i < big.data.size(); ++i) big.data[i] = std::uint8_t(i * 37);
  WriteGrayPng(tmp / "g.png", big);
  const GrayImage r = ReadGrayImage(tmp / "g.png");
  EXPECT_EQ(r.width, 19);
  EXPECT_EQ(r.data, big.data);
}

TEST(Mask, NonzeroIsInsideAndRoundTrips) {
  const Mask m = ReadMask(kImages + "mask_3x2.png");
  EXPECT_EQ(m.data, (std::vector<std::uint8_t>{0, 255, 0, 255, 0, 255}));
  // A 16-bit image is a valid mask source too (BOP masks are 8-bit, some tools write 16).
  const Mask d = ReadMask(kImages + "depth16_4x3.png");
  EXPECT_EQ(d.at(0, 0), 0);
  EXPECT_EQ(d.at(1, 0), 255);

  TempDir tmp;
  Mask w(3, 3);
  w.at(1, 1) = 1;
  w.at(2, 0) = 200;
  WriteMaskPng(tmp / "m.png", w);
  const Mask r = ReadMask(tmp / "m.png");
  // Stored as 0/255: read it as gray to see the stored bytes.
  const GrayImage stored = ReadGrayImage(tmp / "m.png");
  EXPECT_EQ(stored.at(1, 1), 255);
  EXPECT_EQ(stored.at(2, 0), 255);
  EXPECT_EQ(stored.at(0, 0), 0);
  EXPECT_EQ(r.data, stored.data);
}

TEST(RgbImage, ReadsFixtureInRgbOrderAndRoundTrips) {
  const RgbImage c = ReadRgbImage(kImages + "rgb8_2x2.png");
  ASSERT_EQ(c.width, 2);
  ASSERT_EQ(c.height, 2);
  EXPECT_EQ(c.data, (std::vector<unsigned char>{255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255}));
  const RgbImage g = ReadRgbImage(kImages + "gray8_3x2.png");
  EXPECT_EQ(g.data[3 * 4 + 0], 110);
  EXPECT_EQ(g.data[3 * 4 + 2], 110);

  TempDir tmp;
  RgbImage img;
  img.width = 5;
  img.height = 3;
  for (int i = 0; i < 45; ++i) img.data.push_back((unsigned char)(i * 11));
  WriteRgbPng(tmp / "c.png", img);
  const RgbImage r = ReadRgbImage(tmp / "c.png");
  EXPECT_EQ(r.width, 5);
  EXPECT_EQ(r.data, img.data);
  img.data.pop_back();
  EXPECT_EQ(InputErrorOf([&] { WriteRgbPng(tmp / "c.png", img); }),
            tmp / "c.png" + ": cannot write RGB PNG: image is 5x3 with 44 bytes (expected width*height*3)");
}

TEST(DescribeImageFile, ReportsHeaderAndDepthStatistics) {
  const ImageFileInfo d = DescribeImageFile(kImages + "depth16_4x3.png", 0.5);
  EXPECT_EQ(d.width, 4);
  EXPECT_EQ(d.height, 3);
  EXPECT_EQ(d.channels, 1);
  EXPECT_EQ(d.bits, 16);
  EXPECT_FALSE(d.is_float);
  EXPECT_EQ(d.description, "16-bit gray");
  ASSERT_TRUE(d.is_depth);
  EXPECT_EQ(d.valid_depth_pixels, 11u);
  EXPECT_DOUBLE_EQ(d.min_depth_mm, 50.0);      // value 100 at (1, 0)
  EXPECT_DOUBLE_EQ(d.max_depth_mm, 32767.5);   // 65535 * 0.5

  const ImageFileInfo c = DescribeImageFile(kImages + "rgb8_2x2.png");
  EXPECT_EQ(c.channels, 3);
  EXPECT_EQ(c.bits, 8);
  EXPECT_EQ(c.description, "8-bit RGB");
  EXPECT_FALSE(c.is_depth);
  EXPECT_EQ(c.valid_depth_pixels, 0u);

  TempDir tmp;
  DepthImage f(3, 2, 0.0f);
  f.at(2, 1) = 812.25f;
  WriteDepthFloat(tmp / "f.exr", f);
  const ImageFileInfo e = DescribeImageFile(tmp / "f.exr");
  EXPECT_TRUE(e.is_float);
  EXPECT_EQ(e.bits, 32);
  EXPECT_EQ(e.description, "32-bit float gray");
  EXPECT_EQ(e.valid_depth_pixels, 1u);
  EXPECT_DOUBLE_EQ(e.min_depth_mm, 812.25);
  EXPECT_DOUBLE_EQ(e.max_depth_mm, 812.25);
}

}  // namespace
}  // namespace binpick::io

#pragma once
// Depth, gray and mask images. Depth files: 16-bit single-channel PNG where
// depth_mm = value * depth_scale (BOP convention),
// or 32-bit float single-channel TIFF/EXR holding depth in mm (scale applied too).
// Errors name the file, e.g. "scene.png: expected a 16-bit single-channel depth
// image, got 8-bit RGB".
#include <string>
#include <vector>

#include "core/image.hpp"

namespace binpick::io {

DepthImage ReadDepthImage(const std::string& path, double depth_scale = 1.0);
// 16-bit PNG, value = round(depth_mm / depth_scale); throws when values overflow 65535.
void WriteDepthPng(const std::string& path, const DepthImage& depth, double depth_scale = 1.0);
// 32-bit float TIFF (.tif/.tiff) or EXR (.exr), depth in mm.
void WriteDepthFloat(const std::string& path, const DepthImage& depth);

// 8-bit gray; colour inputs are converted to gray.
GrayImage ReadGrayImage(const std::string& path);
void WriteGrayPng(const std::string& path, const GrayImage& image);
// Masks: any nonzero pixel is inside (stored 0/255).
Mask ReadMask(const std::string& path);
void WriteMaskPng(const std::string& path, const Mask& mask);

RgbImage ReadRgbImage(const std::string& path);
void WriteRgbPng(const std::string& path, const RgbImage& image);


// What an image file holds, without converting it (used by `binpick info`).
// For 16-bit and 32-bit float single-channel images (depth), the valid-pixel
// count and the depth range in mm (value * depth_scale) are filled too.
struct ImageFileInfo {
  int width = 0, height = 0;
  int channels = 0;
  int bits = 0;            // bits per channel
  bool is_float = false;
  std::string description; // e.g. "16-bit gray", "8-bit RGB"
  bool is_depth = false;   // 16-bit or 32-bit float, single channel
  std::size_t valid_depth_pixels = 0;  // > 0 and finite after scaling
  double min_depth_mm = 0, max_depth_mm = 0;  // over valid pixels; 0 when none
};
ImageFileInfo DescribeImageFile(const std::string& path, double depth_scale = 1.0);

}  // namespace binpick::io

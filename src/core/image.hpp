#pragma once
// Plain row-major images, owned by value. No I/O here (see io/image_io.hpp).
#include <cstdint>
#include <vector>

namespace binpick {

template <typename T>
struct Image {
  int width = 0;
  int height = 0;
  std::vector<T> data;  // row-major, data[v * width + u]

  Image() = default;
  Image(int w, int h, T fill = T{}) : width(w), height(h), data(std::size_t(w) * h, fill) {}
  T& at(int u, int v) { return data[std::size_t(v) * width + u]; }
  const T& at(int u, int v) const { return data[std::size_t(v) * width + u]; }
  bool Contains(int u, int v) const { return u >= 0 && v >= 0 && u < width && v < height; }
  bool empty() const { return data.empty(); }
};

// Depth along the optical axis (z) in mm; 0 means "no measurement".
using DepthImage = Image<float>;
// 8-bit intensity image.
using GrayImage = Image<std::uint8_t>;
// Binary mask: 0 = outside, 255 = inside (BOP convention for mask PNGs).
using Mask = Image<std::uint8_t>;

// 8-bit RGB image (overlays, reports): data holds r,g,b interleaved, width*height*3.
struct RgbImage {
  int width = 0, height = 0;
  std::vector<unsigned char> data;
};

// An axis-aligned rectangle of pixels [x, x + w) x [y, y + h).
struct PixelRect {
  int x = 0, y = 0, w = 0, h = 0;
  bool Contains(int u, int v) const { return u >= x && v >= y && u < x + w && v < y + h; }
};

}  // namespace binpick

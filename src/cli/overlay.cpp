#include "cli/overlay.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/error.hpp"
#include "pick/pick.hpp"

namespace binpick::cli {

void Canvas::Put(int u, int v, const Colour& c) {
  if (u < 0 || v < 0 || u >= img.width || v >= img.height) return;
  std::copy(c.begin(), c.end(), img.data.begin() + (std::size_t(v) * img.width + u) * 3);
}

void Canvas::Line(double u0, double v0, double u1, double v1, const Colour& c) {
  const int n = int(std::ceil(std::max(std::abs(u1 - u0), std::abs(v1 - v0)))) + 1;
  for (int i = 0; i <= n; ++i) {
    const double t = double(i) / n;
    Put(int(std::lround(u0 + t * (u1 - u0))), int(std::lround(v0 + t * (v1 - v0))), c);
  }
}

void Canvas::Number(int u, int v, int n, const Colour& c) {
  static const char* const kDigits[10] = {"111101101101111", "010110010010111", "111001111100111", "111001111001111",
                                          "101101111001001", "111100111001111", "111100111101111", "111001001001001",
                                          "111101111101111", "111101111001111"};
  const std::string s = std::to_string(std::max(0, n));
  for (std::size_t k = 0; k < s.size(); ++k)
    for (int y = 0; y < 5; ++y)
      for (int x = 0; x < 3; ++x)
        if (kDigits[s[k] - '0'][y * 3 + x] == '1')
          for (int dy = 0; dy < 2; ++dy)
            for (int dx = 0; dx < 2; ++dx) Put(u + int(k) * 8 + 2 * x + dx, v + 2 * y + dy, c);
}

void Canvas::Contour(const PartModel& model, const Pose3d& T, const CameraIntrinsics& K, const Colour& c) {
  const InstanceRender r = RenderDetection(model, T, K);
  const float step = float(std::max(2.0, 2 * model.sampling_step));
  for (int y = 0; y < r.depth.height; ++y)
    for (int x = 0; x < r.depth.width; ++x) {
      const float d = r.depth.at(x, y);
      if (!(d > 0)) continue;
      bool edge = false;
      for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
        const int xx = x + dx, yy = y + dy;
        const float dn = xx >= 0 && yy >= 0 && xx < r.depth.width && yy < r.depth.height ? r.depth.at(xx, yy) : 0.0f;
        edge |= !(dn > 0) || dn - d > step;
      }
      if (edge) Put(x + r.u0, y + r.v0, c);
    }
}

Canvas CanvasOver(const DepthImage& depth, const std::optional<RgbImage>& background) {
  Canvas cv;
  cv.img.width = depth.width, cv.img.height = depth.height;
  cv.img.data.assign(std::size_t(depth.width) * depth.height * 3, 0);
  if (background && background->width == depth.width && background->height == depth.height) {
    for (std::size_t i = 0; i < cv.img.data.size(); ++i) cv.img.data[i] = (unsigned char)(0.7 * background->data[i]);
    return cv;
  }
  float lo = 1e30f, hi = 0;
  for (float z : depth.data)
    if (z > 0) lo = std::min(lo, z), hi = std::max(hi, z);
  for (int v = 0; v < depth.height; ++v)
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      const unsigned char g = z > 0 && hi > lo ? (unsigned char)(230 - 200 * (z - lo) / (hi - lo)) : 0;
      cv.Put(u, v, {g, g, g});
    }
  return cv;
}

RgbImage ReadOverlayBackground(const std::string& path, const DepthImage& depth) {
  RgbImage img = io::ReadRgbImage(path);
  if (img.width != depth.width || img.height != depth.height)
    throw InputError(path, "image is " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                               " but the depth image is " + std::to_string(depth.width) + "x" + std::to_string(depth.height) +
                               " (the overlay needs them registered, pixel for pixel)");
  return img;
}

}  // namespace binpick::cli

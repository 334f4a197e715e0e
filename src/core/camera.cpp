#include "core/camera.hpp"

#include <cmath>
#include <sstream>

#include "core/error.hpp"

namespace binpick {

void CameraIntrinsics::Validate(const std::string& source) const {
  auto bad = [&](const std::string& what) { throw InputError(source, what); };
  if (!std::isfinite(fx) || !std::isfinite(fy) || !std::isfinite(cx) || !std::isfinite(cy))
    bad("intrinsics contain a non-finite value");
  if (fx <= 0 || fy <= 0) bad("focal lengths must be positive (got fx=" + std::to_string(fx) + ", fy=" + std::to_string(fy) + ")");
  if (width <= 0 || height <= 0)
    bad("image size must be positive (got " + std::to_string(width) + "x" + std::to_string(height) + ")");
  if (cx < -width || cx > 2.0 * width || cy < -height || cy > 2.0 * height) {
    std::ostringstream os;
    os << "principal point (" << cx << ", " << cy << ") is far outside the " << width << "x" << height << " image";
    bad(os.str());
  }
}

CameraIntrinsics CameraIntrinsics::Scaled(int new_width, int new_height) const {
  CameraIntrinsics k = *this;
  const double sx = double(new_width) / width, sy = double(new_height) / height;
  k.fx = fx * sx;
  k.fy = fy * sy;
  k.cx = (cx + 0.5) * sx - 0.5;
  k.cy = (cy + 0.5) * sy - 0.5;
  k.width = new_width;
  k.height = new_height;
  return k;
}

PointCloud BackProject(const DepthImage& depth, const CameraIntrinsics& K) {
  if (depth.width != K.width || depth.height != K.height) {
    std::ostringstream os;
    os << "depth image is " << depth.width << "x" << depth.height << " but the intrinsics are for "
       << K.width << "x" << K.height;
    throw InputError("depth", os.str());
  }
  PointCloud cloud;
  cloud.width = depth.width;
  cloud.height = depth.height;
  cloud.positions.resize(std::size_t(depth.width) * depth.height);
  const double ifx = 1.0 / K.fx, ify = 1.0 / K.fy;
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      Vec3f& p = cloud.positions[std::size_t(v) * depth.width + u];
      if (z > 0 && std::isfinite(z))
        p = Vec3f(float((u - K.cx) * z * ifx), float((v - K.cy) * z * ify), z);
      else
        p = InvalidPoint();
    }
  }
  return cloud;
}

}  // namespace binpick

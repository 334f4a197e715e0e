#include "core/point_cloud.hpp"

namespace binpick {

std::size_t CountValid(const PointCloud& cloud) {
  std::size_t n = 0;
  for (const auto& p : cloud.positions) n += PointCloud::IsValid(p) ? 1 : 0;
  return n;
}

PointCloud RemoveInvalid(const PointCloud& cloud) {
  PointCloud out;
  const bool has_n = cloud.HasNormals();
  const bool has_c = cloud.HasColors();
  out.positions.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!PointCloud::IsValid(cloud.positions[i])) continue;
    out.positions.push_back(cloud.positions[i]);
    if (has_n) out.normals.push_back(cloud.normals[i]);
    if (has_c) out.colors.push_back(cloud.colors[i]);
  }
  out.width = static_cast<int>(out.positions.size());
  out.height = out.positions.empty() ? 0 : 1;
  return out;
}

void TransformInPlace(PointCloud& cloud, const Pose3f& T) {
  const Mat3f R = T.linear();
  for (auto& p : cloud.positions) p = T * p;
  for (auto& n : cloud.normals) n = R * n;
}

PointCloud Transformed(const PointCloud& cloud, const Pose3f& T) {
  PointCloud out = cloud;
  TransformInPlace(out, T);
  return out;
}

bool Bounds(const PointCloud& cloud, Vec3f& min_corner, Vec3f& max_corner) {
  bool any = false;
  for (const auto& p : cloud.positions) {
    if (!PointCloud::IsValid(p)) continue;
    if (!any) {
      min_corner = max_corner = p;
      any = true;
    } else {
      min_corner = min_corner.cwiseMin(p);
      max_corner = max_corner.cwiseMax(p);
    }
  }
  return any;
}

}  // namespace binpick

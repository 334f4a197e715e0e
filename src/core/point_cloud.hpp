#pragma once
// The one concrete point cloud type: structure of arrays.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/types.hpp"

namespace binpick {

// Positions in mm in the frame stated by whoever owns the cloud (a scene cloud
// is in the camera frame, a model cloud in the object frame).
//
// Invariants:
//  - normals is empty or normals.size() == positions.size(); normals are unit
//    length, or NaN where unknown.
//  - colors is empty or the same size as positions (RGB, 0..255).
//  - Organized clouds have width * height == size(); point (u, v) is at index
//    v * width + u. Invalid points (no depth) hold NaN positions. Unorganized
//    clouds have width == size(), height == 1, or both 0, and no invalid points.
struct PointCloud {
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;
  std::vector<std::array<std::uint8_t, 3>> colors;
  int width = 0;
  int height = 0;

  std::size_t size() const { return positions.size(); }
  bool empty() const { return positions.empty(); }
  bool HasNormals() const { return !normals.empty() && normals.size() == positions.size(); }
  bool HasColors() const { return !colors.empty() && colors.size() == positions.size(); }
  bool IsOrganized() const {
    return width > 0 && height > 1 && static_cast<std::size_t>(width) * height == positions.size();
  }
  static bool IsValid(const Vec3f& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }
};

inline Vec3f InvalidPoint() { return Vec3f::Constant(std::numeric_limits<float>::quiet_NaN()); }

// Number of points with finite positions.
std::size_t CountValid(const PointCloud& cloud);

// Copy of the valid points only (unorganized); keeps normals/colors aligned.
PointCloud RemoveInvalid(const PointCloud& cloud);

// Applies T (positions and normals) in place: p' = T p, n' = R n.
void TransformInPlace(PointCloud& cloud, const Pose3f& T);
PointCloud Transformed(const PointCloud& cloud, const Pose3f& T);

// Axis-aligned bounds of the valid points. Returns false for a cloud without valid points.
bool Bounds(const PointCloud& cloud, Vec3f& min_corner, Vec3f& max_corner);

}  // namespace binpick

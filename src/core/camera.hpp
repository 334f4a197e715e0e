#pragma once
// Pinhole camera in the BOP/OpenCV convention: x right, y down, z forward
// (optical axis); pixel (u, v) has its centre at integer coordinates, so the
// camera-frame point (x, y, z) projects to u = fx * x / z + cx, v = fy * y / z + cy.
#include <optional>
#include <string>

#include "core/image.hpp"
#include "core/point_cloud.hpp"
#include "core/types.hpp"

namespace binpick {

struct CameraIntrinsics {
  double fx = 0, fy = 0;  // focal lengths, pixels
  double cx = 0, cy = 0;  // principal point, pixels
  int width = 0, height = 0;

  // Throws InputError(source, ...) for non-finite or non-positive focal lengths,
  // non-positive size, or a principal point far outside the image.
  void Validate(const std::string& source = "intrinsics") const;

  Eigen::Matrix3d K() const {
    Eigen::Matrix3d k;
    k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
    return k;
  }
  // Projection of a camera-frame point (mm). Returns nullopt for z <= 0.
  std::optional<Eigen::Vector2d> Project(const Vec3d& p_camera) const {
    if (!(p_camera.z() > 0)) return std::nullopt;
    return Eigen::Vector2d(fx * p_camera.x() / p_camera.z() + cx, fy * p_camera.y() / p_camera.z() + cy);
  }
  // Camera-frame point at pixel (u, v) with depth z (mm).
  Vec3f Unproject(double u, double v, double z) const {
    return Vec3f(float((u - cx) * z / fx), float((v - cy) * z / fy), float(z));
  }
  // Returns a copy scaled to another resolution (pixel-centre aware).
  CameraIntrinsics Scaled(int new_width, int new_height) const;
};

// Back-projects every pixel of a depth image (mm, 0 = invalid) into an
// organized cloud in the camera frame; invalid pixels become NaN points.
// Throws InputError when the image size does not match the intrinsics.
PointCloud BackProject(const DepthImage& depth, const CameraIntrinsics& K);

}  // namespace binpick

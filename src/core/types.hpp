#pragma once
// Basic geometric aliases. Units: millimetres for lengths, radians inside the
// library (degrees only at the edges: CLI, files). Rigid transforms are named
// T_<to>_<from>: T_camera_object maps object-frame points into the camera frame.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace binpick {

using Vec2f = Eigen::Vector2f;
using Vec3f = Eigen::Vector3f;
using Vec3d = Eigen::Vector3d;
using Vec3i = Eigen::Vector3i;
using Mat3f = Eigen::Matrix3f;
using Mat3d = Eigen::Matrix3d;

// A rigid transform (rotation + translation in mm). Always Isometry: the linear
// part is a rotation. Use MakePose/OrthonormalizePose to repair drift.
using Pose3f = Eigen::Isometry3f;
using Pose3d = Eigen::Isometry3d;

// Projects the linear part of `T` back onto SO(3) (SVD), keeping translation.
inline Pose3d OrthonormalizePose(const Pose3d& T) {
  Eigen::JacobiSVD<Mat3d> svd(T.linear(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3d R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0) {
    Mat3d U = svd.matrixU();
    U.col(2) *= -1;
    R = U * svd.matrixV().transpose();
  }
  Pose3d out = Pose3d::Identity();
  out.linear() = R;
  out.translation() = T.translation();
  return out;
}

// True when R is a rotation within `tol` (R^T R = I, det = +1).
inline bool IsRotation(const Mat3d& R, double tol = 1e-4) {
  return (R.transpose() * R - Mat3d::Identity()).norm() < tol && std::abs(R.determinant() - 1.0) < tol;
}

// Angle of the relative rotation between two rotations, radians in [0, pi].
inline double RotationAngle(const Mat3d& Ra, const Mat3d& Rb) {
  const double c = std::clamp(((Ra.transpose() * Rb).trace() - 1.0) * 0.5, -1.0, 1.0);
  return std::acos(c);
}

}  // namespace binpick

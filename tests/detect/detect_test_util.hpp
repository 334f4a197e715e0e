#pragma once
// Scene builders and pose-error oracles shared by the detection tests.
#include <random>
#include <vector>

#include "core/render.hpp"
#include "detect/detect.hpp"
#include "eval/pose_error.hpp"

namespace binpick::test {

inline CameraIntrinsics TestCamera(int w = 320, int h = 240, double f = 300) {
  CameraIntrinsics K;
  K.fx = K.fy = f;
  K.cx = (w - 1) / 2.0;
  K.cy = (h - 1) / 2.0;
  K.width = w;
  K.height = h;
  return K;
}

// Renders meshes at known poses; adds Gaussian depth noise (sigma mm, fixed seed).
inline DepthImage RenderTestDepth(const std::vector<RenderInstance>& instances, const CameraIntrinsics& K,
                                  double sigma_mm = 0, unsigned seed = 7) {
  RenderOutput r = RenderDepth(instances, K, {}, 1);
  if (sigma_mm > 0) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> n(0.0f, float(sigma_mm));
    for (float& z : r.depth.data)
      if (z > 0) z += n(rng);
  }
  return r.depth;
}

inline Pose3d MakePose(double rx, double ry, double rz, const Vec3d& t) {
  Pose3d T = Pose3d::Identity();
  T.linear() = (Eigen::AngleAxisd(rz, Vec3d::UnitZ()) * Eigen::AngleAxisd(ry, Vec3d::UnitY()) *
                Eigen::AngleAxisd(rx, Vec3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = t;
  return T;
}

struct PoseError {
  double translation_mm = 0;  // of the model centre
  double rotation_deg = 0;    // minimised over symmetries (continuous: axis angle)
};

// Pose error symmetric-aware, with the model's own symmetries.
inline PoseError ComputePoseError(const PartModel& model, const Pose3d& T_est, const Pose3d& T_gt) {
  Vec3d c = Vec3d::Zero();
  for (const Vec3f& p : model.samples.positions) c += p.cast<double>();
  if (!model.samples.empty()) c /= double(model.samples.size());
  PoseError e;
  e.translation_mm = (T_est * c - T_gt * c).norm();
  if (!model.symmetries.continuous.empty()) {
    const Vec3d a = model.symmetries.continuous[0].axis.normalized();
    e.rotation_deg = std::acos(std::clamp((T_est.linear() * a).dot(T_gt.linear() * a), -1.0, 1.0)) * 180 / M_PI;
    return e;
  }
  e.rotation_deg = RotationAngle(T_est.linear(), T_gt.linear()) * 180 / M_PI;
  for (const Pose3d& S : model.symmetries.discrete)
    e.rotation_deg = std::min(e.rotation_deg, RotationAngle(T_est.linear() * S.linear(), T_gt.linear()) * 180 / M_PI);
  return e;
}

// ADI (average distance to the closest model point) in mm over the model samples.
inline double Adi(const PartModel& model, const Pose3d& T_est, const Pose3d& T_gt) {
  return eval::Adi(T_est, T_gt, model.samples.positions);
}

}  // namespace binpick::test

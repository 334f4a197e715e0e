#pragma once
// Point pair features, shared by training (model side) and detection (scene
// side) so that both quantise identically.
//
// Drost, Ulrich, Navab, Ilic, "Model Globally, Match Locally: Efficient and
// Robust 3D Object Recognition", CVPR 2010, Eq. (1):
//   F(m1, m2) = (||d||, angle(n1, d), angle(n2, d), angle(n1, n2)),  d = m2 - m1.
// and §3.3: the local coordinates (m_r, alpha) where T_align moves the reference
// point m_r to the origin and rotates its normal onto +x; alpha is the rotation
// about x that brings T_align * m_i into the half-plane {y > 0, z = 0}.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/types.hpp"

namespace binpick {

// Angle between two unit vectors in [0, pi]; robust near 0 and pi.
inline float AngleBetween(const Vec3f& a, const Vec3f& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// Eq. (1). n1, n2 unit normals. Returns (distance mm, a1, a2, a3 radians).
inline Eigen::Vector4f ComputePpf(const Vec3f& p1, const Vec3f& n1, const Vec3f& p2, const Vec3f& n2) {
  const Vec3f d = p2 - p1;
  const float dist = d.norm();
  if (dist <= 0) return Eigen::Vector4f(0, 0, 0, AngleBetween(n1, n2));
  const Vec3f dn = d / dist;
  return Eigen::Vector4f(dist, AngleBetween(n1, dn), AngleBetween(n2, dn), AngleBetween(n1, n2));
}

// T_align: rigid transform with T_align * p = 0 and R * n = +x (n unit).
inline Pose3f AlignToXAxis(const Vec3f& p, const Vec3f& n) {
  Mat3f R;
  const Vec3f x = Vec3f::UnitX();
  const float c = n.dot(x);
  const Vec3f axis = n.cross(x);
  const float s = axis.norm();
  if (s < 1e-7f) {
    R = c > 0 ? Mat3f::Identity() : Mat3f(Eigen::AngleAxisf(float(M_PI), Vec3f::UnitY()));
  } else {
    R = Eigen::AngleAxisf(std::atan2(s, c), axis / s).toRotationMatrix();
  }
  Pose3f T = Pose3f::Identity();
  T.linear() = R;
  T.translation() = -(R * p);
  return T;
}

// Angle (radians, (-pi, pi]) of the point T_align * p2 about +x, measured so that
// rotating by -angle about x puts it in the half-plane y > 0, z = 0.
// alpha = alpha_model - alpha_scene is then the rotation about x from the
// model's aligned frame to the scene's (Drost §3.3).
inline float PlaneAngle(const Pose3f& T_align, const Vec3f& p2) {
  const Vec3f q = T_align * p2;
  return std::atan2(q.z(), q.y());
}

// Quantisation of a feature (Drost §3.2). distance_step in mm (default: the
// sampling step), angle_step in radians (default 12 deg, so 15 bins over [0, pi]).
struct PpfQuantizer {
  float distance_step = 1.0f;
  float angle_step = float(12.0 * M_PI / 180.0);
  int distance_bins = 1;  // ceil(max_distance / distance_step) + 1
  int angle_bins = 15;    // ceil(pi / angle_step)

  static PpfQuantizer Make(float max_distance, float distance_step, float angle_step) {
    PpfQuantizer q;
    q.distance_step = distance_step;
    q.angle_step = angle_step;
    q.distance_bins = int(std::ceil(max_distance / distance_step)) + 1;
    q.angle_bins = int(std::ceil(float(M_PI) / angle_step));
    return q;
  }
  std::uint32_t KeyCount() const { return std::uint32_t(distance_bins) * angle_bins * angle_bins * angle_bins; }
  int DistanceBin(float d) const { return std::min(int(d / distance_step), distance_bins - 1); }
  int AngleBin(float a) const { return std::clamp(int(a / angle_step), 0, angle_bins - 1); }
  // Dense key in [0, KeyCount()); returns UINT32_MAX when the distance is out of range.
  std::uint32_t Key(int d, int a1, int a2, int a3) const {
    if (d < 0 || d >= distance_bins || a1 < 0 || a1 >= angle_bins || a2 < 0 || a2 >= angle_bins || a3 < 0 ||
        a3 >= angle_bins)
      return UINT32_MAX;
    return ((std::uint32_t(d) * angle_bins + a1) * angle_bins + a2) * angle_bins + a3;
  }
  std::uint32_t Key(const Eigen::Vector4f& f) const {
    if (!(f[0] >= 0) || f[0] >= float(distance_bins) * distance_step) return UINT32_MAX;
    return Key(DistanceBin(f[0]), AngleBin(f[1]), AngleBin(f[2]), AngleBin(f[3]));
  }
};

}  // namespace binpick

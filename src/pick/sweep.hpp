#pragma once
// Internal to binpick::pick: exact swept-volume tests of gripper primitives.
// A primitive swept along the grasp frame's -z (from the pre-grasp pose at
// offset D back to the grasp pose) hits a point q iff q_grasp + s * e_z lies
// inside the primitive for some s in [0, D]; for a box (slab test) and a
// capped cylinder (a quadratic in s) that is a segment-vs-convex test.
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "core/camera.hpp"
#include "core/point_cloud.hpp"
#include "core/types.hpp"
#include "pick/bin.hpp"
#include "pick/gripper.hpp"

namespace binpick::detail {

// One primitive prepared for point tests: its pose at the opening, inflated by a margin.
struct SweptPrimitive {
  const GripperPrimitive* primitive = nullptr;
  Pose3d T_primitive_grasp = Pose3d::Identity();
  Vec3d dir_primitive = Vec3d::UnitZ();  // grasp +z in the primitive frame
  Vec3d half = Vec3d::Zero();            // box half extents (inflated); cylinder: (r, r, h/2) inflated
  double sweep_mm = 0;
};
SweptPrimitive PrepareSwept(const GripperPrimitive& p, double opening_mm, double margin_mm, double sweep_mm);

// q_grasp: the point in the grasp frame (gripper at the grasp pose).
bool SweptHits(const SweptPrimitive& sp, const Vec3d& q_grasp);
// Whether any point of the segment [a_grasp, b_grasp] is hit: the parallelogram
// {a + t (b - a) + s e_z} against the primitive, exactly (separating axes for a
// box; for a cylinder the least radial distance over the axially admissible
// polygon of (t, s)). Equals SweptHits(sp, a) when a == b.
bool SweptHitsSegment(const SweptPrimitive& sp, const Vec3d& a_grasp, const Vec3d& b_grasp);

// Pixel rectangle [u0, u1] x [v0, v1] (inclusive) that holds every scene point the
// swept primitives can hit; the whole image when part of the sweep is behind the camera.
struct PixelRect {
  int u0 = 0, v0 = 0, u1 = -1, v1 = -1;
  bool empty() const { return u1 < u0 || v1 < v0; }
};
PixelRect SweptPixelRect(const std::vector<SweptPrimitive>& prims, const Pose3d& T_camera_grasp, const CameraIntrinsics& K);

// Scene points (organized cloud) hit by any of the swept primitives; `skip(index)`
// excludes points. Returns the hit pixel indices in raster order.
std::vector<std::size_t> SweptSceneHits(const PointCloud& cloud, const CameraIntrinsics& K, const Pose3d& T_camera_grasp,
                                        const std::vector<SweptPrimitive>& prims,
                                        const std::function<bool(std::size_t)>& skip);

// How one pixel is tested against the sweep: skipped; its measured point
// against `prims`; or every point of its viewing ray between camera depths z0
// and z1 (mm, z0 <= z1) against `prims_wide` (the measurement's uncertainty).
struct PixelTest {
  enum Kind { kSkip, kPoint, kRay } kind = kSkip;
  double z0 = 0, z1 = 0;
};
// Pixels hit, in raster order; `test(index)` is called for every pixel of the
// swept pixel rectangle, valid or not (a kPoint on an invalid pixel is skipped).
// `prims_wide` must contain `prims` (the same primitives, margins at least as large).
std::vector<std::size_t> SweptSceneHits(const PointCloud& cloud, const CameraIntrinsics& K, const Pose3d& T_camera_grasp,
                                        const std::vector<SweptPrimitive>& prims,
                                        const std::vector<SweptPrimitive>& prims_wide,
                                        const std::function<PixelTest(std::size_t)>& test);

// Whether the swept primitive enters the bin's walls (below the rim, outside the
// inner footprint) or goes below the floor. Exact for the convex swept hull
// (cylinders: a circumscribed 16-gon).
enum class BinContact { kNone, kWall, kFloor };
BinContact SweptBinContact(const SweptPrimitive& sp, const Pose3d& T_camera_grasp, const BinModel& bin);

// The lowest point of the swept primitive's convex hull, as height above the
// bin's floor (bin frame z, mm; negative = below the floor).
double SweptLowestBinZ(const SweptPrimitive& sp, const Pose3d& T_camera_grasp, const BinModel& bin);

// True when a camera-frame point belongs to the bin's structure (outside the inner
// volume shrunk by `margin`, below the rim), so the analytic bin test covers it.
bool IsBinPoint(const Vec3d& p_camera, const Pose3d& T_bin_camera, const BinModel& bin, double margin_mm);

// The fingers of a parallel gripper in the grasp frame at zero opening:
// along the approach from z_min (their base) to z_max (their tips), and
// across the closing axis within |y| <= half_width. None without fingers.
struct FingerExtent {
  double z_min = 0, z_max = 0, half_width = 0;
};
std::optional<FingerExtent> FingerExtentOf(const GripperModel& gripper);

// How much of a part the jaws hold: the extent along the approach of the
// points (part frame, posed by T_grasp_object) lying between the fingers
// open to opening_mm (|x| <= opening / 2, |y| <= half_width) within the
// fingers' length. 0 when none (the jaws close above or beside the part).
double JawHoldMm(const GripperModel& gripper, double opening_mm, const Pose3d& T_grasp_object,
                 const std::vector<Vec3d>& points);

}  // namespace binpick::detail

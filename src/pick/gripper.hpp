#pragma once
// Gripper geometry for collision checking: a few convex primitives (cylinders
// and boxes) in the grasp frame. No I/O (JSON lives in io/pick_json.hpp).
//
// Grasp frame convention (shared by every pick-planning step):
//   origin  = the contact point (suction: centre of the cup's lip on the
//             surface; parallel: the point midway between the jaw pads),
//   +z      = the approach direction, pointing INTO the part (the gripper moves
//             along +z from the pre-grasp pose to the grasp pose),
//   +x      = the closing axis of a parallel gripper (jaws move along +/- x);
//             for a suction cup, the tool's reference axis chosen by the yaw rule.
// The gripper body therefore lies mostly at z < 0 (above the part).
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "core/types.hpp"

namespace binpick {

enum class GripperType { kSuction, kParallel };
enum class PrimitiveShape { kCylinder, kBox };
// What a primitive is for; fingers get the jaw-clearance check, the cup the
// suction-support check (the cup itself is still collision-checked).
enum class PrimitiveRole { kBody, kCup, kFinger };

struct GripperPrimitive {
  std::string name;
  PrimitiveShape shape = PrimitiveShape::kCylinder;
  PrimitiveRole role = PrimitiveRole::kBody;
  double radius_mm = 0;               // cylinder radius
  double height_mm = 0;               // cylinder length along its local z, centred on its origin
  Vec3d size_mm = Vec3d::Zero();      // box full extents along its local axes, centred on its origin
  Pose3d T_grasp_primitive = Pose3d::Identity();  // pose at zero jaw opening
  // Jaw side of a parallel gripper: -1 or +1 moves the primitive by
  // jaw * opening / 2 along grasp x; 0 = fixed to the hand.
  int jaw = 0;
};

struct GripperModel {
  std::string name;
  GripperType type = GripperType::kSuction;
  std::vector<GripperPrimitive> primitives;
  double cup_radius_mm = 10;          // suction: radius of the cup's lip (support disc)
  double max_opening_mm = 0;          // parallel: largest jaw opening (inner faces), mm
  double finger_width_mm = 0;         // parallel: finger extent along grasp y (informational)
  double opening_clearance_mm = 4;    // parallel: jaws open to grasp width + 2 * this before closing
  double approach_distance_mm = 80;   // pre-grasp pose: this far back along -z from the grasp pose

  // Throws InputError(source, ...) naming the field: no primitives, non-positive
  // or non-finite sizes, non-rotation poses, jaw not in {-1, 0, 1}, a parallel
  // gripper without fingers or max opening, a suction gripper without a cup radius.
  void Validate(const std::string& source = "gripper") const;
};

// Pose of a primitive in the grasp frame at jaw opening `opening_mm`.
Pose3d PrimitivePoseAt(const GripperPrimitive& p, double opening_mm);

// Built-in presets: "suction" (cup r = 10 mm on a shaft and a wrist flange) and
// "two-finger" (80 mm stroke, 8 x 20 x 30 mm fingers, palm, wrist).
GripperModel SuctionGripperPreset();
GripperModel TwoFingerGripperPreset();
std::vector<std::string> GripperPresetNames();
bool IsGripperPreset(const std::string& name);
// Throws UsageError naming the unknown preset and listing the known ones.
GripperModel GripperPreset(const std::string& name);
// The preset the parts can be gripped with: "suction" when every one of
// `models` has suction grasps (a flat patch for the cup) that reach it from
// above, within max_tilt_rad, in at least kMinSuctionCoverage of its resting
// poses (RestingGraspCoverage; the bare "has a flat patch" for a model without
// a mesh), else "two-finger". A part whose only flat patch is the face it
// rests on (LM-O's ape: 0 % of its resting poses) is taken with the jaws.
struct PartModel;
inline constexpr double kMinSuctionCoverage = 0.5;
std::string DefaultGripperPresetFor(const std::vector<const PartModel*>& models, double max_tilt_rad = 40.0 * M_PI / 180.0);

// Triangle-free description helpers for overlays: the 8 corners of the
// primitive's bounding box in the grasp frame at `opening_mm`.
std::vector<Vec3d> PrimitiveCorners(const GripperPrimitive& p, double opening_mm);

// Parallel: the space each finger closes through at the grasp pose, from the
// opening to the contacts at width_mm: one box per jaw finger (grasp frame,
// role kFinger, jaw 0), around the finger at both openings, its inner face at
// least inner_margin_mm outside the contacts. Anything there is squeezed with
// the part.
std::vector<GripperPrimitive> ClosingPathPrimitives(const GripperModel& gripper, double opening_mm, double width_mm,
                                                    double inner_margin_mm);
// What the gripper covers seen along its approach (grasp x-y): the cup's disc,
// or the rectangle between the open jaws' inner faces, as deep along grasp y
// as the fingers reach. A part above the contact inside it lies on the target.
struct GripperFootprint {
  bool disc = true;
  double radius_mm = 0;                // disc
  double half_x_mm = 0, half_y_mm = 0;  // jaws
  bool Contains(const Vec3d& q_grasp) const {
    return disc ? q_grasp.head<2>().norm() <= radius_mm
                : std::abs(q_grasp.x()) <= half_x_mm && std::abs(q_grasp.y()) <= half_y_mm;
  }
};
GripperFootprint FootprintOf(const GripperModel& gripper, double opening_mm);

// Parallel: the space between the open jaws above the contacts, from the
// fingers' top down to margin_mm above the grasp centre, as wide as the
// opening and as deep (grasp y) as the fingers reach: a part lying there rests
// on the target inside the gripper's footprint. nullopt without jaw fingers.
std::optional<GripperPrimitive> AboveContactsPrimitive(const GripperModel& gripper, double opening_mm, double margin_mm);

}  // namespace binpick

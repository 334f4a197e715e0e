#include "pick/gripper.hpp"

#include <cmath>

#include "core/error.hpp"
#include "model/part_model.hpp"
#include "model/resting.hpp"

namespace binpick {
namespace {

GripperPrimitive Cylinder(std::string name, PrimitiveRole role, double radius, double z_top, double z_bottom) {
  GripperPrimitive p;
  p.name = std::move(name);
  p.shape = PrimitiveShape::kCylinder;
  p.role = role;
  p.radius_mm = radius;
  p.height_mm = z_bottom - z_top;
  p.T_grasp_primitive.translation() = Vec3d(0, 0, 0.5 * (z_top + z_bottom));
  return p;
}

GripperPrimitive Box(std::string name, PrimitiveRole role, const Vec3d& size, const Vec3d& centre, int jaw) {
  GripperPrimitive p;
  p.name = std::move(name);
  p.shape = PrimitiveShape::kBox;
  p.role = role;
  p.size_mm = size;
  p.T_grasp_primitive.translation() = centre;
  p.jaw = jaw;
  return p;
}

bool Positive(double v) { return std::isfinite(v) && v > 0; }

}  // namespace

Pose3d PrimitivePoseAt(const GripperPrimitive& p, double opening_mm) {
  Pose3d T = p.T_grasp_primitive;
  if (p.jaw != 0) T.translation().x() += p.jaw * 0.5 * opening_mm;
  return T;
}

void GripperModel::Validate(const std::string& source) const {
  if (primitives.empty()) throw InputError(source, "primitives: the gripper has no primitives");
  bool has_finger = false, has_cup = false;
  for (std::size_t i = 0; i < primitives.size(); ++i) {
    const GripperPrimitive& p = primitives[i];
    const std::string field = "primitives[" + std::to_string(i) + "]" + (p.name.empty() ? "" : " (" + p.name + ")");
    if (p.shape == PrimitiveShape::kCylinder) {
      if (!Positive(p.radius_mm)) throw InputError(source, field + ".radius_mm must be a positive number of mm");
      if (!Positive(p.height_mm)) throw InputError(source, field + ".height_mm must be a positive number of mm");
    } else {
      if (!(Positive(p.size_mm.x()) && Positive(p.size_mm.y()) && Positive(p.size_mm.z())))
        throw InputError(source, field + ".size must hold three positive numbers of mm");
    }
    if (!IsRotation(p.T_grasp_primitive.linear(), 1e-3) || !p.T_grasp_primitive.translation().allFinite())
      throw InputError(source, field + ".T_grasp_primitive must be a rigid transform (R a rotation, t finite)");
    if (p.jaw < -1 || p.jaw > 1) throw InputError(source, field + ".jaw must be -1, 0 or 1");
    has_finger |= p.role == PrimitiveRole::kFinger;
    has_cup |= p.role == PrimitiveRole::kCup;
  }
  if (!(std::isfinite(approach_distance_mm) && approach_distance_mm >= 0))
    throw InputError(source, "approach_distance_mm must be a non-negative number of mm");
  if (type == GripperType::kSuction) {
    if (!Positive(cup_radius_mm)) throw InputError(source, "cup_radius_mm must be a positive number of mm for a suction gripper");
    if (!has_cup) throw InputError(source, "primitives: a suction gripper needs a primitive with role \"cup\"");
  } else {
    if (!Positive(max_opening_mm)) throw InputError(source, "max_opening_mm must be a positive number of mm for a parallel gripper");
    if (!has_finger) throw InputError(source, "primitives: a parallel gripper needs primitives with role \"finger\"");
    if (!(std::isfinite(opening_clearance_mm) && opening_clearance_mm >= 0))
      throw InputError(source, "opening_clearance_mm must be a non-negative number of mm");
  }
}

GripperModel SuctionGripperPreset() {
  GripperModel g;
  g.name = "suction";
  g.type = GripperType::kSuction;
  g.cup_radius_mm = 10;
  g.approach_distance_mm = 80;
  // Cup lip at z = 0, bellows up to 15 mm, a 6 mm shaft to 100 mm, a wrist flange above.
  g.primitives.push_back(Cylinder("cup", PrimitiveRole::kCup, 10, -15, 0));
  g.primitives.push_back(Cylinder("shaft", PrimitiveRole::kBody, 6, -100, -15));
  g.primitives.push_back(Cylinder("flange", PrimitiveRole::kBody, 30, -140, -100));
  return g;
}

GripperModel TwoFingerGripperPreset() {
  GripperModel g;
  g.name = "two-finger";
  g.type = GripperType::kParallel;
  g.cup_radius_mm = 0;
  g.max_opening_mm = 80;
  g.finger_width_mm = 20;
  // 6 mm beyond the part on each side: the estimated pose is 1.5-3 mm off
  // (ADI), and at 4 mm a finger still landed on a rod read 4 mm along its
  // axis (bench_pick, 100 bins each of tee, ring and rod: 7 -> 4 wrong picks).
  g.opening_clearance_mm = 6;
  g.approach_distance_mm = 80;
  const double t = 8, w = 20, len = 30, tip = 5;  // finger thickness (x), width (y), length (z), reach below the centre
  // Fingers: inner face at x = 0 at zero opening, spanning z in [tip - len, tip].
  g.primitives.push_back(Box("finger_left", PrimitiveRole::kFinger, Vec3d(t, w, len), Vec3d(-0.5 * t, 0, tip - 0.5 * len), -1));
  g.primitives.push_back(Box("finger_right", PrimitiveRole::kFinger, Vec3d(t, w, len), Vec3d(0.5 * t, 0, tip - 0.5 * len), 1));
  const double palm_z0 = tip - len;  // palm bottom
  g.primitives.push_back(Box("palm", PrimitiveRole::kBody, Vec3d(g.max_opening_mm + 2 * t, 30, 25), Vec3d(0, 0, palm_z0 - 12.5), 0));
  GripperPrimitive wrist = Cylinder("wrist", PrimitiveRole::kBody, 35, palm_z0 - 25 - 60, palm_z0 - 25);
  g.primitives.push_back(wrist);
  return g;
}

std::vector<std::string> GripperPresetNames() { return {"suction", "two-finger"}; }

bool IsGripperPreset(const std::string& name) {
  for (const auto& n : GripperPresetNames())
    if (n == name) return true;
  return false;
}

GripperModel GripperPreset(const std::string& name) {
  if (name == "suction") return SuctionGripperPreset();
  if (name == "two-finger") return TwoFingerGripperPreset();
  throw UsageError("unknown gripper preset \"" + name + "\"; known presets: suction, two-finger (or a gripper JSON file)");
}

std::string DefaultGripperPresetFor(const std::vector<const PartModel*>& models, double max_tilt_rad) {
  for (const PartModel* m : models) {
    if (!m) continue;
    if (m->grasps.suction.empty()) return "two-finger";
    if (m->mesh.faces.empty()) continue;
    const GraspCoverage c = RestingGraspCoverage(*m, RestingPoses(m->mesh), max_tilt_rad);
    if (c.suction < kMinSuctionCoverage && c.parallel > c.suction) return "two-finger";
  }
  return "suction";
}

std::vector<Vec3d> PrimitiveCorners(const GripperPrimitive& p, double opening_mm) {
  const Vec3d half = p.shape == PrimitiveShape::kBox ? Vec3d(0.5 * p.size_mm)
                                                     : Vec3d(p.radius_mm, p.radius_mm, 0.5 * p.height_mm);
  const Pose3d T = PrimitivePoseAt(p, opening_mm);
  std::vector<Vec3d> out;
  out.reserve(8);
  for (int i = 0; i < 8; ++i)
    out.push_back(T * Vec3d((i & 1) ? half.x() : -half.x(), (i & 2) ? half.y() : -half.y(), (i & 4) ? half.z() : -half.z()));
  return out;
}

namespace {

// A box primitive spanning [lo, hi] in the grasp frame, fixed to the hand.
GripperPrimitive GraspFrameBox(const std::string& name, const Vec3d& lo, const Vec3d& hi) {
  GripperPrimitive box;
  box.name = name;
  box.shape = PrimitiveShape::kBox;
  box.role = PrimitiveRole::kFinger;
  box.size_mm = hi - lo;
  box.T_grasp_primitive = Pose3d(Eigen::Translation3d(0.5 * (lo + hi)));
  return box;
}

}  // namespace

std::vector<GripperPrimitive> ClosingPathPrimitives(const GripperModel& g, double opening_mm, double width_mm, double inner_margin_mm) {
  std::vector<GripperPrimitive> out;
  for (const GripperPrimitive& p : g.primitives) {
    if (p.role != PrimitiveRole::kFinger || p.jaw == 0) continue;
    std::vector<Vec3d> corners = PrimitiveCorners(p, opening_mm);
    const std::vector<Vec3d> closed = PrimitiveCorners(p, width_mm);
    corners.insert(corners.end(), closed.begin(), closed.end());
    Vec3d lo = corners[0], hi = corners[0];
    for (const Vec3d& c : corners) lo = lo.cwiseMin(c), hi = hi.cwiseMax(c);
    // Never inside the contacts, whatever the finger's shape.
    if (p.jaw > 0) lo.x() = std::max(lo.x(), 0.5 * width_mm + inner_margin_mm);
    else hi.x() = std::min(hi.x(), -0.5 * width_mm - inner_margin_mm);
    if (hi.x() > lo.x()) out.push_back(GraspFrameBox(p.name + " closing", lo, hi));
  }
  return out;
}

GripperFootprint FootprintOf(const GripperModel& g, double opening_mm) {
  GripperFootprint f;
  if (g.type == GripperType::kSuction) {
    f.radius_mm = g.cup_radius_mm;
    return f;
  }
  f.disc = false;
  f.half_x_mm = 0.5 * opening_mm;
  for (const GripperPrimitive& p : g.primitives)
    if (p.role == PrimitiveRole::kFinger && p.jaw != 0)
      for (const Vec3d& c : PrimitiveCorners(p, opening_mm)) f.half_y_mm = std::max(f.half_y_mm, std::abs(c.y()));
  return f;
}

std::optional<GripperPrimitive> AboveContactsPrimitive(const GripperModel& g, double opening_mm, double margin_mm) {
  double top = 0;  // the fingers' highest z (grasp z points into the part)
  for (const GripperPrimitive& p : g.primitives)
    if (p.role == PrimitiveRole::kFinger && p.jaw != 0)
      for (const Vec3d& c : PrimitiveCorners(p, opening_mm)) top = std::min(top, c.z());
  const GripperFootprint f = FootprintOf(g, opening_mm);
  const double bottom = -margin_mm;
  if (f.disc || !(bottom > top) || !(f.half_y_mm > 0) || !(opening_mm > 0)) return std::nullopt;
  return GraspFrameBox("between the jaws", Vec3d(-f.half_x_mm, -f.half_y_mm, top), Vec3d(f.half_x_mm, f.half_y_mm, bottom));
}

}  // namespace binpick

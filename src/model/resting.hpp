#pragma once
// How a part comes to rest on a flat floor, and which grasps reach it there.
// No I/O.
//
// Quasi-static resting poses (Wiegley, Goldberg, Peshkin & Brokowski 1996,
// "A complete algorithm for designing passive fences to orient parts"; Moll &
// Erdmann 2002): a part dropped in a uniformly random orientation lands on the
// face of its convex hull that the downward direction from its centre of mass
// points through, so each hull face gets the solid angle it subtends there; a
// face over which the centre of mass does not project rolls the part over the
// edge it projects beyond, onto the neighbouring face, until a stable face
// takes it. A pile is not a floor, but the parts at its top rest on their own
// faces much as on one.
#include <vector>

#include "core/mesh.hpp"
#include "core/types.hpp"
#include "model/part_model.hpp"

namespace binpick {

struct RestingPose {
  Vec3d down_object = -Vec3d::UnitZ();  // unit outward normal of the face it rests on (the floor's downward direction)
  double probability = 0;               // share of random drops that end on it
};

// The stable resting poses of the mesh's convex hull about its centre of mass
// (the solid's when the mesh encloses a positive volume, else the surface's), most likely
// first; probabilities sum to 1. Empty for a mesh with fewer than four
// non-coplanar vertices.
std::vector<RestingPose> RestingPoses(const TriangleMesh& mesh);

// The share of resting poses (by probability) in which some grasp of the
// model is reachable from above within max_tilt_rad of the vertical: a
// suction grasp whose approach is that close to the floor's downward
// direction; a parallel grasp whose approach is, or whose closing axis is
// level enough that the jaws can be turned about it to such an approach
// (PickConfig::reaim_parallel_grasps). 0 without grasps of the kind or
// without resting poses.
struct GraspCoverage {
  double suction = 0, parallel = 0;
};
GraspCoverage RestingGraspCoverage(const PartModel& model, const std::vector<RestingPose>& poses, double max_tilt_rad);

}  // namespace binpick

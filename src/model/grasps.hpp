#pragma once
// Grasp definitions per part (object frame, mm): suction points on flat
// patches that fit the cup, and antipodal parallel-jaw grasps. Generated from
// the surface at training time; a user file overrides them.
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/point_cloud.hpp"
#include "model/part_model.hpp"

namespace binpick {

// The surface the grasps are planned on: `dense` (mean spacing `dense_spacing`,
// well below the cup radius) checks flatness and coverage; `samples` are the
// candidates. `centre` is the centre of mass (surface centroid), `diameter` mm.
struct GraspSurface {
  const std::vector<Vec3f>* dense_positions = nullptr;
  const std::vector<Vec3f>* dense_normals = nullptr;
  double dense_spacing = 0;
  const PointCloud* samples = nullptr;
  Vec3d centre = Vec3d::Zero();
  double diameter = 0;
  double sampling_step = 0;
};

// Suction: a sample is a candidate when every dense point on its side of the
// surface within the cup radius lies within flat_tolerance of its tangent
// plane with a similar normal, and the disc is covered (no holes, no overhang:
// 4 inner and 8 outer polar cells each hold a point). flat_radius_mm is the
// largest of r, 1.5 r, 2 r that passes. Quality favours large flat patches
// near the centre of mass. Non-maximum suppression keeps grasps at least a cup
// radius apart. Parallel: antipodal sample pairs whose outward normals are
// within antipodal_angle of -/+ the closing axis, with room for a finger
// outside each contact, ranked by alignment, narrowness and closeness to the
// centre of mass, at most max_parallel_per_region of them around any one
// place. Both lists best first; deterministic for any thread count.
Grasps GenerateGrasps(const GraspSurface& surface, const GraspConfig& config, int threads);

// User grasp file (JSON; YAML is not supported):
//   {"suction":  [{"position": [x,y,z], "approach": [x,y,z], "flat_radius_mm": r, "quality": q}],
//    "parallel": [{"center": [x,y,z], "closing_axis": [x,y,z], "approach": [x,y,z],
//                  "width_mm": w, "quality": q}]}
// mm, object frame. Directions are normalised; "quality" defaults to 1 and
// "flat_radius_mm" to 0. Throws InputError(source, ...) naming the entry and field.
Grasps ParseGraspsJson(std::string_view text, const std::string& source);
nlohmann::json GraspsToJson(const Grasps& grasps);

}  // namespace binpick

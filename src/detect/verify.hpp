#pragma once
// Stage 6, Verify: a pose scored against the scene (organized depth or cloud).

#include <cstdint>
#include <optional>
#include <vector>

#include "detect/scene.hpp"

namespace binpick {

// Hypothesis verification against the scene.
struct VerifyResult {
  double score = 0;
  double visible_fraction = 0;
  double free_space_violation = 0;
  double occluded_fraction = 0;  // expected points with the scene nearer than the surface (organized path)
  bool outline_flush = false;  // rejected: the scene continues flush past the outline (organized path)
  int expected = 0;   // model points expected visible (self-occlusion, inside the image, with depth)
  int explained = 0;  // of those, explained by the scene
  std::vector<std::uint32_t> claimed;  // organized: pixel indices explained; cloud: scene sample indices
};
// Organized path: projects the model points visible from the nearest trained
// view into the depth image. Explained: |z_scene - z_model| <= tol and normals
// agree; free-space violation: scene farther than z_model + tol; nearer:
// occluded (neutral); no depth: ignored.
VerifyResult VerifyOrganized(const OrganizedScene& scene, const PartModel& model, const Pose3d& T_camera_object,
                             const DetectConfig& config);

// The depth contrast along a pose's outline in the image: the model's
// silhouette is rasterised in cells of about 1.5 sampling steps; at each
// outline cell where a face is seen (not edge-on) and the scene shows it, the
// measured depth two cells outside is compared with that face's plane
// continued there: flush (within verify.outline_flush_tolerance_rel steps), a step
// down to something farther, or nearer (an occluder or a taller neighbour).
struct OutlineContrast {
  int outline = 0;  // outline probes (cell, outward direction) in the image
  int flush = 0, step = 0, nearer = 0;
};
OutlineContrast MeasureOutlineContrast(const OrganizedScene& scene, const PartModel& model,
                                       const Pose3d& T_camera_object, const DetectConfig& config);

// Cloud path: explained when the nearest scene sample is within tol and the
// normals agree; no free-space test (no sensor model for a bare cloud).
// Visibility uses scene.towards_sensor as the direction to the camera.
VerifyResult VerifyCloud(const ScenePoints& scene, const SceneKdTree& tree, const PartModel& model,
                         const Pose3d& T_camera_object, const DetectConfig& config);

}  // namespace binpick

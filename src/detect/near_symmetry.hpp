#pragma once
// Stage 8: near-symmetric readings decided by the rendered depth.

#include <cstdint>
#include <optional>
#include <vector>

#include "detect/scene.hpp"
#include "detect/support_height.hpp"
#include "detect/conflicts.hpp"

namespace binpick {

// How a pose's rendered depth (the model mesh) agrees with the measured depth
// inside its silhouette (pixels whose four neighbours are rendered at about
// the same depth: not the outline, not the pose's own depth steps): pixels
// with a measurement within the tolerance (explained), each weighted by how
// close (fit: 1 - (residual / tolerance)^2, summed), and farther than it
// (violated: the scene seen through the part). The weights make a step
// smaller than the tolerance count: a rod's 4 mm collar at a 4.5 mm tolerance.
struct DepthAgreement {
  int silhouette = 0, explained = 0, violated = 0;  // silhouette: the pixels counted (inside the outline)
  double fit = 0;
  double noise_mm = 0;  // first pose only: robust per-pixel spread of its residuals (1.4826 MAD)
  double Net(double free_space_weight) const;  // fit - verify.free_space_weight * violated
};
// For each pose; all zero for a model without a mesh.
// A pixel counts as violated when the scene lies farther than
// max(tolerance_mm, violation_sigmas x the first pose's noise_mm) behind the
// surface (violation_sigmas <= 0: tolerance_mm), so that sensor noise alone
// does not put a pose's pixels "behind" it.
std::vector<DepthAgreement> MeasureDepthAgreement(const OrganizedScene& scene, const PartModel& model,
                                                  const std::vector<Pose3d>& poses, double tolerance_mm,
                                                  double violation_sigmas = 0);

// Replaces d's pose by the reading that agrees best with the measured depth
// (DetectConfig::near_symmetry.enabled) among d's pose and d's pose turned
// by each of model.near_symmetries, refined. With a support (the floor or
// table the parts lie on), readings whose surface reaches more than
// config.refine.max_floor_penetration_diam x the diameter below it are impossible:
// they are not taken, and d's pose, when it is one, gives way to the best
// possible reading without the margin. The pose replaced becomes d's first
// alternative (none when config.conflicts.max_alternatives is 0 or less; at most that
// many in all). Returns whether it changed.
bool ResolveNearSymmetries(const OrganizedScene& scene, const PartModel& model, Detection& d, const DetectConfig& config,
                           const std::optional<Floor3d>& support = std::nullopt);

// Stage 8: ResolveNearSymmetries for every instance (its model's symmetric
// alternatives pruned again where the pose changed), then sorted by score.
void ResolveAllNearSymmetries(const OrganizedScene& scene, const std::vector<const PartModel*>& models,
                              const std::optional<Floor3d>& support, const DetectConfig& config,
                              std::vector<Detection>& instances);

}  // namespace binpick

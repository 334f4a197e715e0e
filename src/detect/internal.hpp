#pragma once
// Helpers shared by the detection stages (not part of the public contract).
#include <algorithm>
#include <cstdint>
#include <vector>

#include "detect/cluster.hpp"
#include "detect/conflicts.hpp"
#include "detect/near_symmetry.hpp"
#include "detect/planes.hpp"
#include "detect/plate.hpp"
#include "detect/refine.hpp"
#include "detect/support_height.hpp"
#include "detect/verify.hpp"

namespace binpick::detect_internal {

// Mean of the model samples (object frame); the point clustering and the
// view lookup use as the part's centre.
Vec3f ModelCentre(const PartModel& model);

// Indices of the model samples expected visible with rotation R_camera_object
// when the camera lies in direction `to_camera` (unit, camera frame) from the
// part: those of the trained view nearest to it (all samples when the model
// has no views). Back-facing points are removed by the callers.
const std::vector<std::uint32_t>& VisibleSamples(const PartModel& model, const Mat3f& R_camera_object,
                                                 const Vec3f& to_camera, std::vector<std::uint32_t>& all_storage);

// Expected-visible points a hypothesis needs to be scored at all:
// config.verify.min_expected_points, and config.verify.min_expected_view_fraction of the
// median count of samples visible from the trained views.
int MinExpected(const PartModel& model, const DetectConfig& config);

// The tolerance within which the scene continues flush past an outline: the
// larger of the step-relative setting and the noise-relative one
// (DetectConfig::depth_noise_mm, resolved).
inline double FlushTolerance(const DetectConfig& c, double step_mm) {
  return std::max(c.verify.outline_flush_tolerance_rel * step_mm, c.verify.outline_flush_noise_sigmas * std::max(0.0, c.depth_noise_mm));
}

// Side of the square pixel cell in which verification claims scene pixels
// (about one sampling step at the median scene depth).
int ClaimCellPixels(const OrganizedScene& scene, double step_mm);

// Score factor in (0, 1] against flat-patch matches (see verify.cpp).
double PlanarOnlyFactor(const std::vector<Vec3f>& expected_normals, const std::vector<Vec3f>& explained_normals);

// True when the scene continues the part's faces flush past almost its whole
// judged outline (DetectConfig::verify.max_flush_outline_fraction; see verify.cpp).
bool OutlineContinuesFlush(const OrganizedScene& scene, const PartModel& model, const Pose3d& T_camera_object,
                           const DetectConfig& config);

// How far (mm) the model's surface reaches below the floor at this pose.
double FloorPenetration(const PartModel& model, const Pose3d& T_camera_object, const Floor3d& floor);

}  // namespace binpick::detect_internal

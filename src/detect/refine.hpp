#pragma once
// Stage 5, Refine: point-to-plane ICP (organized depth or cloud).

#include <cstdint>
#include <optional>
#include <vector>

#include "detect/scene.hpp"

namespace binpick {

struct IcpResult {
  Pose3d T_camera_object = Pose3d::Identity();
  double rms_mm = -1;   // point-to-plane RMS over the final inliers
  int inliers = 0;
  int iterations = 0;
};
// Point-to-plane ICP with a Tukey kernel. Organized: projective association.
IcpResult RefineIcpOrganized(const OrganizedScene& scene, const PartModel& model, const Pose3d& T_camera_object,
                             const DetectConfig& config);
// Cloud: kd-tree association against the scene samples.
IcpResult RefineIcpCloud(const ScenePoints& scene, const SceneKdTree& tree, const PartModel& model,
                         const Pose3d& T_camera_object, const DetectConfig& config);

// The fit error of a pose as it stands (no iteration): the RMS and inliers
// at the final association distance, as RefineIcp* reports them.
IcpResult MeasureFitOrganized(const OrganizedScene& scene, const PartModel& model, const Pose3d& T_camera_object,
                              const DetectConfig& config);
IcpResult MeasureFitCloud(const ScenePoints& scene, const SceneKdTree& tree, const PartModel& model,
                          const Pose3d& T_camera_object, const DetectConfig& config);

}  // namespace binpick

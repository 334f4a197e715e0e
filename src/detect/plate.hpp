#pragma once
// Stage 9: plate-like parts lying flat on the support, found by their footprints.

#include <cstdint>
#include <optional>
#include <vector>

#include "detect/detect.hpp"
#include "detect/scene.hpp"

namespace binpick {

// A plane parts lie on: the support frame's z is its normal towards the
// camera, its origin on it; parts are searched within half_extent_mm of
// the origin along x and y (0: wherever the plane is measured).
struct PlateSupport {
  Pose3d T_camera_support = Pose3d::Identity();
  Eigen::Vector2d half_extent_mm = Eigen::Vector2d::Zero();
};
// Plate-like parts lying flat on the support (DetectConfig::plates.enabled):
// the footprint of the model lying on its largest face (face up, and face
// down unless the footprint is the same) is matched over the measured
// heights above the support, in the ROI's depth band: coarsely over cells of
// an eighth of the plate's width and every yaw, then by a pattern search over
// (x, y, yaw) with the footprint's points projected into the depth image.
// score = min(1, fit) x coverage: fit is the mean height inside the eroded
// outline less the mean on a ring just outside it, in thicknesses (1 for a
// plate alone on the support, 0 for the bare support or a larger flat
// surface at the plate's level), and coverage the fraction of the inside
// points measured and not under something taller (occluded_fraction, those
// under it). A fifth of the ring must be seen. Instances reach
// config.min_score and overlap an accepted footprint by at most
// config.conflicts.max_overlap; best first. visible_fraction is the coverage,
// icp_rms_mm the RMS of the inside heights about the thickness, vote_score 0.
// Seeds within a quarter of the diameter of a `known` position (camera
// frame: instances found already, well verified) are not refined.
std::vector<Detection> SearchPlatesOnSupport(const OrganizedScene& scene, const PartModel& model, int model_index,
                                             const PlateSupport& support, const DetectRoi& roi,
                                             const DetectConfig& config, const std::vector<Vec3d>& known = {});

// The support plate-like parts lie on: the ROI box's floor, lowered by
// DetectRoi::support_below_box_mm, with the box's extents; else the support
// plane found without a box (its samples among `samples`), unbounded.
std::optional<PlateSupport> PlateSupportOf(const DetectRoi& roi, const std::optional<SupportPlane>& plane,
                                           const ScenePoints& samples);

// Stage 9: the plate-like models searched on `support` (SearchPlatesOnSupport)
// and merged into `instances`: the voting's instances of the part scoring at
// least config.plates.known_score are not searched again, and a plate the
// voting found too (a corner of it above the box's floor) is one instance,
// the reading with the better score. Sorted by score, at most
// config.conflicts.max_instances.
void AddPlatesOnSupport(const OrganizedScene& scene, const std::vector<const PartModel*>& models,
                        const PlateSupport& support, const DetectRoi& roi, const DetectConfig& config,
                        std::vector<Detection>& instances);

}  // namespace binpick

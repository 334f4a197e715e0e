#pragma once
// The support the parts rest on (the ROI box floor), and the height refit
// of parts lying on it under the box.

#include <cstdint>
#include <optional>
#include <vector>

#include "detect/scene.hpp"

namespace binpick {

// The ROI box's floor, the box face farthest from the camera: the unit
// normal `up` towards the camera (into the box), up . x = offset on it, and
// the box axis it is normal to.
struct Floor3d {
  Vec3d up = Vec3d::Zero();
  double offset = 0;
  int axis = 2;
};
std::optional<Floor3d> RoiSupport(const DetectRoi& roi);

// The ROI with its box reaching down to the support
// (DetectRoi::support_below_box_mm); the ROI itself when that is 0.
DetectRoi SupportBandRoi(const DetectRoi& roi);

// A part resting on the support under the ROI box (DetectConfig::
// support_height.enabled): its top faces are fitted again, as one translation
// along the support's normal (`support`: the support itself, not the box's
// floor, which lies box_above_support_mm above it), to every measured pixel
// they cover, box or not. Pixels count when all four neighbours about 3 mm
// (1-3 pixels) away lie above half the sample's height (not the floor beside the part),
// with a Tukey kernel of min(refine.tukey_rel steps, 0.6 x the sample's height).
// It runs when at least support_height.min_under_fraction of the visible
// samples fall on measured pixels outside the box (in_box), which ICP could
// not use. The move is kept when the verification score (the pixels under
// the box counted in full, for both poses) stays at min_score and within
// support_height.score_tolerance of before, and the part's lowest
// point ends within half the kernel of the support (resting on it, not on
// another part); d's pose and scores are updated then. Plate-like parts are left to SearchPlatesOnSupport. Returns the shift
// along support.up (mm), 0 when nothing moved.
double RefineHeightOnSupport(const OrganizedScene& scene, const PartModel& model, const Floor3d& support,
                             double box_above_support_mm, Detection& d, const DetectConfig& config);

// RefineHeightOnSupport for every instance, on the ROI box's support
// (RoiSupport lowered by roi.support_below_box_mm), then sorted by score.
// Nothing happens without a box lifted off its support.
void RefineHeightsOnSupport(const OrganizedScene& scene, const std::vector<const PartModel*>& models,
                            const DetectRoi& roi, const DetectConfig& config, std::vector<Detection>& instances);

}  // namespace binpick

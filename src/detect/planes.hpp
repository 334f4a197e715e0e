#pragma once
// Stage 1b: the support plane and the other large planes kept out of the voting.

#include <cstdint>
#include <utility>
#include <optional>
#include <vector>

#include "detect/scene.hpp"

namespace binpick {

// How parallel to a plane a sample's normal must be to count as the plane's:
// within planes.normal_deg, or within the scatter that the sensor's
// noise (DetectConfig::depth_noise_mm) gives a normal estimated over the
// normal radius (r = scene.normal_radius_rel steps) when wider: atan(1.5 sigma /
// r), degrees. On a simulated Kinect bin floor (sigma 2 mm, r 2.6 mm) the
// floor's normals lie 28 deg off its plane's at the median and 45 deg at the
// 90th percentile, and the fixed 25 deg held 14 % of the samples where the
// floor covers 56 %: the floor was not found, it voted, and tees sunk into it
// outnumbered the real ones two to one.
double SupportPlaneNormalDeg(double step_mm, const DetectConfig& config);
// The distance band of a support or kept-out plane: planes.margin_rel
// sampling steps, or 1.5 sigma of the sensor's noise where that is wider.
double SupportPlaneMargin(double step_mm, const DetectConfig& config);

// The dominant plane of the samples by RANSAC (planes along a sample's normal,
// and through three samples, whose normal does not scatter with the noise)
// and a least-squares refit: samples within SupportPlaneMargin of it with
// normals within SupportPlaneNormalDeg. nullopt when disabled, or when it
// holds fewer than config.planes.support_min_fraction of the samples or covers
// less than min_area_mm2. Deterministic.
std::optional<SupportPlane> FindSupportPlane(const ScenePoints& samples, double step_mm, double min_area_mm2,
                                             const DetectConfig& config);
// The samples not on the plane (the voting scene).
ScenePoints WithoutPlane(const ScenePoints& samples, const SupportPlane& plane);
// Marks the pixels within margin_mm of the plane as outside the ROI box: like
// a bin floor under the box's floor margin, they explain a model point with
// DetectConfig::verify.outside_box_weight only and claim nothing.
void ExcludePlaneFromBox(OrganizedScene& scene, const SupportPlane& plane, double margin_mm);

// The samples flagged in `on` that form the largest piece connected at
// `link_mm` (grid cells of that size, 26 neighbours), ascending.
std::vector<std::uint32_t> LargestConnectedPiece(const ScenePoints& samples, const std::vector<std::uint8_t>& on,
                                                 double link_mm);

// The planes kept out of the voting when no ROI box bounds the scene.
struct PlanesKeptOut {
  std::optional<SupportPlane> support;  // the plane the parts lie on (FindSupportPlane)
  int other_planes = 0;                 // further planes kept out (walls), noise tails not counted
  SupportPlane excluded;                // on_plane: every sample kept out, the support's included
  std::vector<std::pair<Vec3f, float>> planes;  // (normal, offset) of each plane kept out, the support's last
  ScenePoints off_plane;                // the samples left to vote (empty when no plane is kept out)
  bool any() const { return support || other_planes > 0; }
};
// The support plane (config.planes.support_min_fraction; its area at least
// planes.min_area_diam2 x the largest part's diameter squared), then up
// to config.planes.max_others further planes too large to be a part's face (a
// bin's inner walls seen by a tilted camera, a wall behind a table), each its
// largest connected piece at 1.5 steps: the top faces of parts lying level
// side by side are one plane too, but apart. A plane parallel to one kept out
// and within the sensor's noise of it is that plane's noise tail (a Kinect
// floor's samples beyond the margin): kept out, but not counted. The pixels
// of each plane kept out leave the ROI box (ExcludePlaneFromBox).
PlanesKeptOut KeepPlanesOut(PreparedScene& prepared, double largest_diameter_mm, double step_mm,
                            const DetectConfig& config);

}  // namespace binpick

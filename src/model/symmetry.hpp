#pragma once
// Rotational symmetries of a part's surface: the rotations T_object_object'
// that map the surface onto itself within a tolerance (BOP's
// symmetries_discrete / symmetries_continuous). Candidate axes pass through the
// surface centroid, which every proper rotational symmetry fixes.
#include <vector>

#include "core/point_cloud.hpp"
#include "core/bop_types.hpp"
#include "model/part_model.hpp"

namespace binpick {

struct SymmetryConfig {
  double tolerance_mm = 1.0;          // mean surface distance allowed after the rotation
  double max_outlier_fraction = 0.02; // samples allowed farther than 2 * tolerance (or with a flipped normal)
  int max_order = 12;                 // discrete rotations 2 pi / k for k = 2 .. max_order
  int threads = 0;
};

// The surface: `dense` positions/normals (a dense sampling, mean spacing
// `dense_spacing` mm) is the reference; `probe` (the training samples) is
// rotated and compared against it. `centre` is the surface centroid (mm).
struct SymmetrySurface {
  const std::vector<Vec3f>* dense_positions = nullptr;
  const std::vector<Vec3f>* dense_normals = nullptr;
  double dense_spacing = 0;
  const PointCloud* probe = nullptr;
  Vec3d centre = Vec3d::Zero();
};

// Mean distance (mm) between the rotated probe and the surface, and the fraction
// of outliers; the probe is visited in full (no early exit).
struct SymmetryError {
  double mean_mm = 0;
  double outlier_fraction = 0;
};
SymmetryError MeasureSymmetryError(const SymmetrySurface& surface, const Pose3d& T, const SymmetryConfig& config);

// Continuous axes (axis + a point on it, BOP style) and the discrete group,
// closed under composition, identity excluded. Discrete rotations about a
// continuous axis, and those equal to another up to such a rotation, are left
// out. Deterministic for any thread count.
Symmetries DetectSymmetries(const SymmetrySurface& surface, const SymmetryConfig& config);

// Symmetries declared in BOP's convention (models_info.json's
// symmetries_discrete and symmetries_continuous, or a built-in part's analytic
// list, sim::BuiltinSymmetries) for TrainFromMesh / TrainFromCloud's
// `declared`; both lists empty declares the part asymmetric. Axes are
// normalised.
Symmetries DeclaredSymmetries(const std::vector<Pose3d>& discrete,
                              const std::vector<BopContinuousSymmetry>& continuous);

// Is the rotation R_rel (object frame) one of the symmetries, up to
// `min_angle` radians? A turn about a continuous axis up to min_angle counts.
bool IsSymmetricRotation(const Symmetries& symmetries, const Mat3d& R_rel, double min_angle);

// The model's near-symmetries: the half and quarter turns about the
// principal axes of its samples that map at least `min_overlap` of them
// within a sampling step of another sample (normals within 45 deg) and are
// not symmetries (nor within 30 deg of one, nor the same reading as one found
// already, up to the symmetries). Each turn is about the line through the
// surface centroid when that line passes; else about the best of a grid of
// parallel lines (a tee's run, off its centroid), refined by aligning the
// samples to themselves. Longest axis and half turns first. Deterministic.
// The default overlap keeps the rod's flips and rolls, the disc's flip and
// the tee's rolls about its run; the bracket's half turns of the whole part
// (0.54) stay out. Then the half turns of the largest planar face (with the
// face opposite it when the part is a plate there: a bracket's base plate)
// about its normal and its in-plane principal axes, through the face's
// middle, when the face holds 30 % of the samples and a turn maps 80 % of
// the face onto itself: a view of mostly that face cannot tell them apart by
// the face, however much of the rest they move.
std::vector<Pose3d> FindNearSymmetries(const PartModel& model, double min_overlap = 0.55);

// The samples PPF voting needs as reference points, 1 to keep (Drost 2010
// §3.2 makes every sample one). Under a symmetry T the pairs of the sample
// T m_r are those of m_r turned by T: they vote for the same poses up to T, so
// one sample per orbit is enough, and a symmetric part's table shrinks by the
// orbit's size (a disc's or a ring's to its profile). A sample is left out
// when some symmetry maps a sample kept before it within `radius` mm of it,
// normals within 30 deg: a discrete one, or any turn about a continuous axis
// (after one of the discrete ones or none). Every sample is kept for an
// asymmetric part. With `candidates`, only the flagged samples are
// considered (the others are 0). Deterministic (index order).
std::vector<std::uint8_t> SymmetryReferenceMask(const PointCloud& samples, const Symmetries& symmetries,
                                                double radius, const std::vector<std::uint8_t>* candidates = nullptr);

// Rotation by `angle` radians about the line through `point` along unit `axis`.
Pose3d RotationAboutLine(const Vec3d& axis, const Vec3d& point, double angle);

}  // namespace binpick

#pragma once
// Pose error functions of the BOP benchmark, with the definitions of the
// official toolkit (github.com/thodan/bop_toolkit, bop_toolkit_lib/pose_error.py,
// visibility.py and misc.py):
//   Hodan, Michel et al., "BOP: Benchmark for 6D Object Pose Estimation", ECCV 2018;
//   Hodan et al., "On Evaluation of 6D Object Pose Estimation", ECCVW 2016;
//   Hinterstoisser et al., ACCV 2012 (ADD, ADI).
// Every function is pure: points, meshes, poses and images in, numbers out.
// Units: mm for lengths and depths, pixels for projections. Poses are
// T_camera_object (object model points into the camera frame).
#include <memory>
#include <vector>

#include "core/camera.hpp"
#include "core/image.hpp"
#include "core/mesh.hpp"
#include "core/types.hpp"
#include "core/bop_types.hpp"

namespace binpick::eval {

// ADD: mean distance between the model points in the two poses (pose_error.add).
double Add(const Pose3d& T_camera_est, const Pose3d& T_camera_gt, const std::vector<Vec3f>& points);

// ADI (ADD-S): mean, over the points in the GT pose, of the distance to the
// nearest point in the estimated pose (pose_error.adi; exact nearest neighbour).
double Adi(const Pose3d& T_camera_est, const Pose3d& T_camera_gt, const std::vector<Vec3f>& points);

// Exact nearest-neighbour index over a model's points in the object frame, to
// evaluate ADI for many poses without rebuilding a tree: distances are
// invariant under the rigid motion T_est^-1, so the GT points are moved into
// the estimate's object frame instead (poses whose rotations are not exact to
// 1e-9 fall back to the direct computation). Owns a copy of the points; Adi()
// is thread-safe.
class ModelPointIndex {
 public:
  explicit ModelPointIndex(const std::vector<Vec3f>& points);
  ~ModelPointIndex();
  ModelPointIndex(const ModelPointIndex&) = delete;
  ModelPointIndex& operator=(const ModelPointIndex&) = delete;
  double Adi(const Pose3d& T_camera_est, const Pose3d& T_camera_gt) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Symmetry transformations T_object_object' of misc.get_symmetry_transformations:
// the identity, the discrete symmetries, each combined with the continuous
// ones discretised into ceil(pi / max_sym_disc_step) rotations (so that the
// point farthest from the axis moves at most max_sym_disc_step * diameter per
// step). The rotations of `symmetries_discrete` are used as given (BOP files
// hold them with ~1e-3 of non-orthogonality, and so does the toolkit).
std::vector<Pose3d> SymmetryTransformations(const BopModelInfo& info, double max_sym_disc_step = 0.01);

// MSSD: min over symmetries S of max_i || T_est p_i - T_gt S p_i || (mm).
// `symmetries` must hold at least the identity (see SymmetryTransformations).
double Mssd(const Pose3d& T_camera_est, const Pose3d& T_camera_gt, const std::vector<Vec3f>& points,
            const std::vector<Pose3d>& symmetries);

// MSPD: min over symmetries S of max_i || proj(T_est p_i) - proj(T_gt S p_i) || (pixels),
// with proj(x) = (K x) / (K x)_z as misc.project_pts (no check of z > 0).
double Mspd(const Pose3d& T_camera_est, const Pose3d& T_camera_gt, const CameraIntrinsics& K,
            const std::vector<Vec3f>& points, const std::vector<Pose3d>& symmetries);

// Distance from the camera centre to the point seen at each pixel
// (misc.depth_im_to_dist_im_fast); 0 where depth is 0.
Image<double> DepthToDistance(const DepthImage& depth, const CameraIntrinsics& K);

// Visibility masks of visibility.py, "bop19" mode: a model pixel is visible
// when it is not behind the scene by more than delta, or when the scene has no
// depth there. `Est` also keeps pixels visible in the GT mask that the
// estimate covers (Hodan et al. 2016, eq. 14). Inputs are distance images.
Mask EstimateVisibMaskGt(const Image<double>& dist_test, const Image<double>& dist_gt, double delta_mm);
Mask EstimateVisibMaskEst(const Image<double>& dist_test, const Image<double>& dist_est, const Mask& visib_gt,
                          double delta_mm);

// misc.overlapping_sphere_projections: whether the projections of two spheres
// of `radius_mm` centred at two camera-frame points (approximately) overlap.
bool SphereProjectionsOverlap(double radius_mm, const Vec3d& center_a, const Vec3d& center_b);

// VSD with the "step" cost, given the rendered depth of the model in the
// estimated and the GT pose (mm, 0 = background, same size as depth_test):
// e_tau = (#{visible-in-both pixels with |dist_gt - dist_est| >= tau} +
//          #{visible in exactly one}) / #{visible in either}; 1 when nothing is visible.
// With normalized_by_diameter the distance difference is divided by `diameter`
// before the comparison (tau then is a fraction of the diameter).
// Returns one error per tau, each in [0, 1].
struct VsdParams {
  double delta_mm = 15.0;            // visibility tolerance
  std::vector<double> taus;          // misalignment tolerances (mm, or fractions of the diameter)
  bool normalized_by_diameter = true;
  double diameter_mm = 0.0;          // model diameter (used when normalized_by_diameter)
  // Near clipping plane of the renders; the toolkit's renderers clip at 100 mm.
  double render_z_near_mm = 100.0;
};
std::vector<double> VsdFromRenders(const DepthImage& depth_test, const DepthImage& depth_est,
                                   const DepthImage& depth_gt, const CameraIntrinsics& K, const VsdParams& params);

// Renders the model's depth image in pose T_camera_object (core/render.hpp).
DepthImage RenderModelDepth(const TriangleMesh& mesh, const Pose3d& T_camera_object, const CameraIntrinsics& K,
                            double z_near_mm = 100.0);

// VSD of pose_error.vsd: renders both poses and calls VsdFromRenders.
std::vector<double> Vsd(const Pose3d& T_camera_est, const Pose3d& T_camera_gt, const DepthImage& depth_test,
                        const CameraIntrinsics& K, const TriangleMesh& mesh, const VsdParams& params);

}  // namespace binpick::eval

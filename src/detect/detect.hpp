#pragma once
// Detection: every visible part in a depth image or cloud, with verified and
// refined 6-DoF poses. Online phase of seeds 000, 001, 003 (Drost et al. 2010
// voting with the improvements of Hinterstoisser et al. 2016 and Vidal et al. 2018).
//
//   Detect(scene, models, config):
//     SelectRoi -> SampleScene -> EstimateNormals -> VotePairs -> ClusterPoses
//     -> Verify -> RefineIcp -> SuppressOverlaps
#include <optional>
#include <string>
#include <vector>

#include "core/camera.hpp"
#include "core/image.hpp"
#include "core/point_cloud.hpp"
#include "core/types.hpp"
#include "model/part_model.hpp"

namespace binpick {

// The scene to search, in the camera frame (mm).
struct DetectScene {
  // Either a depth image with intrinsics (organized path) ...
  std::optional<DepthImage> depth;
  std::optional<CameraIntrinsics> K;
  std::optional<GrayImage> gray;
  // ... or an unorganized cloud (normals optional; estimated when missing).
  std::optional<PointCloud> cloud;
};

// Region of interest: an oriented box (the bin's inside) and/or a depth band.
struct DetectRoi {
  std::optional<Pose3d> T_camera_box;  // box centre and axes in the camera frame
  Vec3d box_size = Vec3d::Zero();      // mm, full extents along the box axes
  double min_depth_mm = 0;             // z band, camera frame; 0 = no limit
  double max_depth_mm = 0;
};

// One verified instance.
struct Detection {
  int model_index = 0;        // index into the models passed to Detect
  std::string part;           // PartModel::name
  Pose3d T_camera_object = Pose3d::Identity();
  double score = 0;           // final score in [0, 1] used for ranking and thresholds
  double visible_fraction = 0;  // of the model surface expected visible at this pose, the fraction the scene shows
  double free_space_violation = 0;  // fraction of expected-visible points where the scene is seen behind the surface
  double vote_score = 0;      // clustered vote count (before verification)
  double icp_rms_mm = -1;     // point-to-plane RMS after refinement; -1 when not refined
  bool icp_improved = false;  // false when ICP would have worsened the fit and its result was discarded
  int inlier_count = 0;       // scene points explained by this instance
};

struct DetectTimings {
  double preprocess_ms = 0, voting_ms = 0, clustering_ms = 0, verification_ms = 0, icp_ms = 0, total_ms = 0;
};

struct DetectResult {
  std::vector<Detection> instances;  // sorted by score, best first; empty = nothing found
  DetectTimings timings;
  std::size_t scene_points = 0;     // after ROI and subsampling
  std::vector<std::string> warnings;  // data, not log lines (e.g. "ROI holds only 12 valid points")
};

}  // namespace binpick

#pragma once
// Detection: every visible part in a depth image or cloud, with verified and
// refined 6-DoF poses. Online phase of seeds 000, 001, 003 (Drost et al. 2010
// voting with the improvements of Hinterstoisser et al. 2016 and Vidal et al. 2018).
//
//   Detect(scene, models, config), one header per stage:
//     PrepareScene        scene.hpp     ROI, normals, voxel subsampling
//     KeepPlanesOut       planes.hpp    the support plane and walls vote no more
//     Vote                vote.hpp      point pair voting, per model
//     Cluster, Screen     cluster.hpp   pose clustering; the clusters refined
//     Refine              refine.hpp    point-to-plane ICP
//     Verify              verify.hpp    scored against the depth or the cloud
//     [second pass: the same on the samples no instance explains]
//     ResolveConflicts    conflicts.hpp one instance per scene points, across models
//     near symmetries     near_symmetry.hpp, heights on the support
//     plates on support   plate.hpp, support_height.hpp
//     Rank                confidence, best first
//   The configuration is config.hpp (DetectConfig).
//
// Frames: the scene is in the camera frame (x right, y down, z forward, mm);
// models in their object frame (mm). Results are T_camera_object.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.hpp"
#include "core/image.hpp"
#include "core/point_cloud.hpp"
#include "core/types.hpp"
#include "model/part_model.hpp"
#include "detect/config.hpp"

namespace binpick {

// The scene to search, in the camera frame (mm).
struct DetectScene {
  // Either a depth image with intrinsics (organized path) ...
  std::optional<DepthImage> depth;
  std::optional<CameraIntrinsics> K;
  std::optional<GrayImage> gray;
  // ... or an unorganized cloud (normals optional; estimated when missing).
  // Missing normals are oriented towards the camera at the origin.
  std::optional<PointCloud> cloud;
};

// Region of interest: an oriented box (the bin's inside) and/or a depth band.
struct DetectRoi {
  std::optional<Pose3d> T_camera_box;  // box centre and axes in the camera frame
  Vec3d box_size = Vec3d::Zero();      // mm, full extents along the box axes
  double min_depth_mm = 0;             // z band, camera frame; 0 = no limit
  double max_depth_mm = 0;
  // The support the parts lie on (the bin floor) is this far below the
  // box's face farthest from the camera: a box lifted off the floor by a
  // margin keeps the floor's pixels out of voting, while plate-like parts
  // lying on the floor inside that margin are searched on it
  // (DetectConfig::plates.enabled). 0 = the box's face is the support.
  double support_below_box_mm = 0;
  // Only these pixels are searched (organized input; a user who knows where
  // the bin is in the image). Verification still sees the whole image.
  std::optional<PixelRect> pixels;
};


// One verified instance.
struct Detection {
  int model_index = 0;        // index into the models passed to Detect
  std::string part;           // PartModel::name
  Pose3d T_camera_object = Pose3d::Identity();
  double score = 0;           // final score in [0, 1] used for ranking and thresholds
  double visible_fraction = 0;  // of the model surface expected visible at this pose, the fraction the scene shows
  double occluded_fraction = 0;  // of that surface, the fraction hidden behind nearer scene points
  double free_space_violation = 0;  // fraction of expected-visible points where the scene is seen behind the surface
  double vote_score = 0;      // clustered vote count (before verification)
  double icp_rms_mm = -1;     // point-to-plane RMS after refinement; -1 when not refined
  bool icp_improved = false;  // false when ICP would have worsened the fit and its result was discarded
  int inlier_count = 0;       // scene points explained by this instance
  // How much of the part the scene shows here: the model samples explained at
  // the final pose over the most samples any trained view sees, in [0, 1].
  // Unlike the score (a fraction of what is expected visible at the pose,
  // near 1 for a small patch fitted into clutter as for a whole part) it
  // grows with the surface that supports the instance; it ranks the
  // instances of one part by how certain they are (the BOP results' score).
  double confidence = 0;
  // Other readings of the same scene points that also passed verification and
  // came close in the conflict (DetectConfig::conflicts.max_alternatives): a rod with its
  // collar at the other end, a disc flipped over. Poses turned by more than
  // cluster.rotation_deg from this one and from each other, best first. Pick
  // planning wants a jaw grasp to clear the part under each of them.
  std::vector<Pose3d> alternatives;
};

// Wall time of each stage (ms); the per-model stages summed over the models
// and the passes.
struct DetectTimings {
  double preprocess_ms = 0;     // PrepareScene, the noise estimate and KeepPlanesOut
  double voting_ms = 0;         // Vote
  double clustering_ms = 0;     // Cluster
  double verification_ms = 0;   // Verify (clustered and refined poses), Screen and the conflict rank
  double icp_ms = 0;            // Refine, and the fit error of clustered poses kept
  double conflicts_ms = 0;      // ResolveConflicts (SuppressOverlaps)
  double near_symmetry_ms = 0;  // ResolveAllNearSymmetries
  double support_height_ms = 0; // RefineHeightsOnSupport
  double plates_ms = 0;         // AddPlatesOnSupport over the plate-like models
  double total_ms = 0;          // the whole call
};

// The scene's dominant plane (camera frame): normal . x = offset, the
// normal towards the camera.
struct SupportPlane {
  Vec3d normal = Vec3d::Zero();
  double offset = 0;
  std::size_t points = 0;                // scene samples on it
  std::vector<std::uint8_t> on_plane;    // per scene sample
};

struct DetectResult {
  std::vector<Detection> instances;  // sorted by score, best first (see Detection::confidence); empty = nothing found
  DetectTimings timings;
  std::size_t scene_points = 0;     // after ROI and subsampling
  double depth_noise_mm = 0;        // the sensor noise the tolerances followed (DetectConfig::depth_noise_mm)
  std::optional<SupportPlane> support_plane;  // found without an ROI box (DetectConfig::planes.support_min_fraction)
  int other_planes = 0;  // further planes kept out of the voting (DetectConfig::planes.max_others)
  std::vector<std::string> warnings;  // data, not log lines (e.g. "ROI holds only 12 valid points")
  // The fast search ran (DetectConfig::fast_search asked for it and the
  // reference budget left it something to save).
  bool fast_search = false;
};

// The fast search (DetectConfig::fast_search): `base` with a coarse first
// pass and a dense second one. The first pass votes with every 24th scene
// sample and refines only its 200 best clusters by their unrefined score and
// the 150 with the most votes of at most 500; the second pass searches the
// samples that leaves unexplained with every 4th, 500 clusters. A pass with
// fewer than 300 references votes at the stride that gives that many (a
// single part, a nearly empty bin). On a scene the reference budget would
// thin at stride 24 anyway (a whole frame), `base`'s own search runs. On the
// simulated 30-part bins (72 bins, one reference per orbit of a continuous
// symmetry) it takes about 0.53x the default's time (median over the six
// parts 94-97 against 180-186 ms) for about the same recall (0.953 against
// 0.956) and precision (0.982 against 0.985), but reads more rods end for end
// and discs face down (symmetric ADD > 0.2 d: 50 against 27 instances, cards
// aside; BENCHMARKS.md). CLI: --fast.
DetectConfig WithFastSearch(DetectConfig base);

// The full pipeline. Throws InputError for bad input (see PrepareScene) and
// for a model whose size does not fit the scene (wrong units).
DetectResult Detect(const DetectScene& scene, const std::vector<const PartModel*>& models,
                    const DetectConfig& config, const DetectRoi& roi = {});

}  // namespace binpick

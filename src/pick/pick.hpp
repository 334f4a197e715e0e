#pragma once
// Pick planning: which detected part to take now, and how (seeds 000, 001, 003, 004).
//
//   PlanPicks(scene, models, detections, config):
//     ResolveBin -> for each instance: score gate -> EstimateOcclusion (+ MeasurePoseConflict)
//     -> TransformGrasps (tilt limit, yaw 001 §4.1; jaw grasps beyond it turned towards the vertical)
//     -> CheckSuctionSupport | LiftGraspOffFloor + CentreJawsOnPart + CheckJawClearance + CheckGripperClearsPart
//        + CheckGripperClearsNeighbours
//     -> CheckCollisions (scene cloud minus the target, bin walls and floor) -> RankPicks
//
//   LayeredSearch(scene, models, detector, config): seed 000 Algorithm 1, detect
//   only in the top depth band of the pile, widen by Delta when nothing scores
//   above S_min, step down layer by layer.
//
// Frames: everything is in the camera frame (mm) unless named otherwise; the
// grasp frame is documented in pick/gripper.hpp; T_base_camera is the
// hand-eye extrinsic (robot base <- camera).
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.hpp"
#include "core/image.hpp"
#include "core/point_cloud.hpp"
#include "core/types.hpp"
#include "detect/detect.hpp"
#include "model/part_model.hpp"
#include "pick/bin.hpp"
#include "pick/gripper.hpp"

namespace binpick {

// Ranking terms; combinable with weights (RankPicks).
enum class RankStrategy {
  kHighest,        // highest object centre along the bin's up axis first (001 §4.1)
  kOcclusionFree,  // least occluded first (003 / 004)
  kScore,          // detection score first
  kCentre,         // closest to the bin centre (in the floor plane) first
};
// One ranking term: RankPicks adds weight x the term scaled to [0, 1] over the picks (best 1). Higher weight: the
// term decides more of the order; 0 = ignored.
struct RankTerm {
  RankStrategy strategy = RankStrategy::kHighest;
  double weight = 1.0;
};
std::string ToString(RankStrategy s);  // "highest", "occlusion_free", "score", "centre"
// Parses "highest", "occlusion-free"/"occlusion_free", "score", "centre"/"center"; throws UsageError.
RankStrategy ParseRankStrategy(const std::string& name);
// "highest*1+occlusion_free*0.5"
std::string DescribeStrategy(const std::vector<RankTerm>& terms);

// LayeredSearch (seed 000, Algorithm 1): depth bands searched top down. C and H come from the bin when known (C = depth
// of the floor centre, H = inner height); L = the largest model diameter.
struct LayerSearchConfig {
  double s_min = 0.3;            // S_min: a layer counts once a detection scores above this
  double delta_mm = 10;          // Delta: band widening (each side) when nothing scores above S_min
  int max_widenings = 3;         // widenings per layer before stepping down
  double layer_height_mm = 0;    // L; 0 = largest diameter of the models
  // Start the first band at the top of the pile (robust nearest depth inside the bin) instead of at the rim (C - H)
  // when that is lower. Same result, fewer empty bands.
  bool start_at_pile_top = true;
  double pile_top_percentile = 0.002;  // fraction of in-bin points allowed above the pile top (noise)
  // Band 1's near edge moves to the depth of this many-th nearest in-bin surface pixel when that is nearer than the
  // band's start, so a part standing out of the pile is not cut; the far edges stay. Lower: more noise pixels count.
  int top_layer_pixels = 5;
  // ... less this many sigmas of depth noise (PickConfig::depth_noise_mm): a top surface's pixels scatter by it.
  // Lower: a band edge cuts a top face's pixels and the part is misread.
  double top_edge_noise_sigmas = 3;
  bool stop_at_first_pick = true;  // stop after the first layer that yields a feasible pick with clear clearance
  // The detection ROI starts this many sampling steps of the finest model (+ 2 sigma of noise) above the floor
  // (BinRoi). Higher: fewer floor samples vote, less of a part lying on the floor stays inside.
  double floor_margin_steps = 1.5;
  // When no layer gave a clear pick, the bottom layer is searched once more with the ROI starting only this many steps
  // (+ 2 sigma) above the floor, for parts lying flat and thinner than floor_margin_steps. Used for that pass only.
  double floor_pass_margin_steps = 0.5;
};

// PlanPicks, LayeredSearch, FullSearch and DetectInBin: which instances are pickable, how, and in which order.
struct PickConfig {
  std::vector<RankTerm> strategy = {{RankStrategy::kHighest, 1.0}, {RankStrategy::kOcclusionFree, 1.0}, {RankStrategy::kScore, 1.0}};
  double min_score = 0.3;                 // instances scoring below are rejected
  double max_tilt_deg = 40;               // approach vs the bin's vertical (camera axis without a bin)
  double max_occlusion = 0.05;            // occluded fraction of the instance's silhouette above which it is rejected
  // Sensor depth noise, 1 sigma, mm at the working distance; every depth tolerance below is widened by 2 sigma
  // (flatness and support by 2.5 sigma plus sigma). < 0: measured on the depth image (EstimateDepthNoise over the bin's
  // pixels, else the whole image; PickResult::depth_noise_mm); 0 = an ideal sensor.
  double depth_noise_mm = -1;
  double occlusion_tolerance_mm = 3;      // observed nearer than the model surface by more = occluded
  int occlusion_edge_erosion_px = 1;      // silhouette rim: counted only where not seen behind the target (pose error, mixed pixels)
  // Occluded pixels count in connected regions. An unexplained region (no other detection's) confined to a band of
  // occlusion_rim_mm, mm, along the outline is CAD or pose error, not an occluder; one off the outline counts only
  // beyond max_interior_occlusion of the silhouette (fraction). Higher: fewer occlusions counted, occluders missed.
  double occlusion_rim_mm = 4;
  double max_interior_occlusion = 0.1;
  // Fraction of the silhouette (less the eroded rim) where the scene lies farther than occlusion_tolerance_mm behind
  // the rendered surface, above which the pose is wrong and the instance rejected (a part cannot be seen through).
  // Lower: more wrong readings rejected, and correct ones whose CAD is wider than the part.
  double max_seen_through = 0.05;
  // The scene seen behind the part is not counted within this far inside the outline, mm, beyond the eroded pixel
  // (part, CAD and pose agree laterally to about this; as DetectConfig::verify.pixel_radius_min_mm). Higher: more
  // rim error tolerated, and wrong readings, seen through mostly near their outline, pass.
  double seen_through_rim_mm = 1.0;
  // A detected part level with the target's surface covers it where its rendered surface lies in front of the target's
  // by more than this many sigmas of depth noise (at least 1 mm) and explains the measurement better. Higher: fewer
  // occluders seen, thin parts lying on the target missed.
  double occluder_in_front_sigmas = 1.0;
  // Two detections whose rendered surfaces coincide (within that margin) over more than this fraction of the target's
  // silhouette interpenetrate; the target then ranks after every pick without a conflict (Pick::conflicting_instance).
  // 1 = off. Higher: fewer picks demoted, more wrong poses offered first.
  double max_pose_conflict = 0.05;
  double own_point_tolerance_mm = 4;      // scene points within this of the target's surface are the target's own
  // ... in depth, on its rendered silhouette or up to this far beside it, mm (whole pixels at the part's depth, at
  // least one). Higher: more pose error tolerated, neighbours flush against the target taken for the target.
  double own_point_halo_mm = 3;
  // Suction support (the disc of radius cup_radius under the cup).
  double min_support_fraction = 0.9;      // of the cup disc covered by flat, valid data
  double max_flatness_mm = 1.5;           // 95th-percentile deviation from the fitted plane
  double max_support_normal_deg = 20;     // fitted plane normal vs the approach axis
  double support_cell_mm = 1.5;           // disc sampling step
  // Parallel jaws.
  double jaw_margin_mm = 1;               // grasp width must be <= max_opening - 2 * margin
  // A jaw grasp whose fingers would reach into the bin floor is backed off along its approach (LiftGraspOffFloor) by at
  // most max_grasp_lift_mm, mm, keeping jaw_min_contact_mm, mm, of finger overlap with the part (JawLiftLimit).
  double max_grasp_lift_mm = 10;
  double jaw_min_contact_mm = 4;
  // The open jaws may move up to this along the closing axis off the contacts' midpoint, mm, where that clears the
  // part's own surface by more (CentreJawsOnPart). Higher: more grasps clear; the part is pushed that far on closing.
  double max_jaw_shift_mm = 2;
  // Collisions.
  double sweep_margin_mm = 1;             // primitives inflated by this
  // Parallel: the gripper must clear the target's own model surface by this, mm (CheckGripperClearsPart); the pose is
  // known only to a few mm. Higher: fingers kept off the part under larger pose errors, fewer grasps in holes.
  double self_clearance_mm = 2;
  int min_collision_points = 3;           // fewer colliding points are treated as noise
  // Model samples of a detected neighbour in the gripper's way (CheckGripperClearsNeighbours) that reject the grasp;
  // the samples are a sampling step apart, 1 is a graze.
  int min_neighbour_samples = 2;
  // A pose whose model reaches further than this into the bin's floor or walls, mm, is rejected as impossible
  // (typically a part matched into the floor plane).
  double max_bin_penetration_mm = 5;
  double bin_point_margin_mm = 3;         // scene points this close to a wall or the floor belong to the bin (checked analytically)
  // Clearance under measurement uncertainty (MeasurementUncertainty): each grasp is checked nominally, then with other
  // parts' points (and detections' model surfaces) widened as below. Passing only the nominal check is "tight": such
  // picks rank after every clear one. Higher: fewer clear picks, fewer grazed neighbours.
  double clearance_depth_sigmas = 2;          // x depth_noise_mm, along the viewing ray (either way)
  double clearance_footprint_fraction = 0.5;  // x pixel footprint (mm per pixel at the grasp depth), across the ray
  // A pixel without depth within this many pixels of another part's measured points stands for that part over their
  // depth range (shadows hide the flank a finger goes down beside); 0 = holes are free space.
  int clearance_hole_window_px = 1;
  GripperModel gripper = SuctionGripperPreset();
  std::optional<BinModel> bin;            // none: detected from the depth image when detect_bin is set
  // Only these pixels are searched for the bin and the parts (CLI --roi); collisions are still checked against the
  // whole image. None: the whole image.
  std::optional<PixelRect> roi_px;
  bool detect_bin = true;
  BinDetectConfig bin_detect;
  Pose3d T_base_camera = Pose3d::Identity();
  // Yaw reference (001 §4.1), in the robot base frame; the yaw is reported about the approach axis relative to it,
  // folded to the smaller of the two jaw-symmetric choices.
  Vec3d yaw_reference_base = Vec3d::UnitX();
  std::size_t max_picks = 0;              // 0 = every feasible instance
  int max_grasps_per_instance = 64;       // grasps checked per instance (best quality first, within the tilt limit)
  // A parallel grasp (not from a user's grasp file) whose approach is beyond max_tilt_deg is turned about its closing
  // axis to the approach nearest the vertical, on the same contacts. Off: such grasps are rejected for tilt, and no
  // grasp is turned away from a bin wall.
  bool reaim_parallel_grasps = true;
  LayerSearchConfig layers;
  int threads = 0;  // 0 = all cores; results do not depend on it
};

// Why an instance (or one of its grasps) was rejected.
enum class RejectCode {
  kLowScore, kOccluded, kNoGrasps, kTilt, kSuctionSupport, kSuctionFlatness, kJawWidth, kJawBlocked,
  kHitsBinWall, kHitsBinFloor, kHitsInstance, kHitsScene, kOutsideImage, kOutsideBin, kSeenThrough,
};
std::string ToString(RejectCode c);  // "low_score", "occluded", ...

// A connected region of the silhouette where the scene lies in front of the part.
struct OccludedRegion {
  int pixels = 0;
  double u = 0, v = 0;        // centroid, image pixels
  int occluder = -1;          // the detection explaining most of it; -1 = none
  // Whether it counts as occlusion, and why not: unexplained and "rim"
  // (within occlusion_rim_mm of the outline) or "interior" (off the outline,
  // under max_interior_occlusion).
  bool counted = true;
  std::string ignored_as;
};

struct OcclusionEstimate {
  int silhouette_pixels = 0;  // rendered pixels of the instance (after erosion) with valid observed depth
  int visible_pixels = 0;     // observed within tolerance of the model surface
  int occluded_pixels = 0;    // observed nearer than the model surface, in regions that count (OccludedRegion::counted)
  int behind_pixels = 0;      // observed farther (free-space violation)
  int missing_pixels = 0;     // rendered, no observed depth
  double occluded_fraction = 0;  // occluded / silhouette (0 when silhouette is empty)
  double seen_through_fraction = 0;  // behind / silhouette
  int main_occluder = -1;     // detection index covering most occluded pixels; -1 = none or unexplained
  int main_occluder_pixels = 0;
  int unexplained_pixels = 0;  // occluded pixels no other detection explains
  int ignored_pixels = 0;      // nearer than the model surface in regions that do not count
  std::vector<OccludedRegion> regions;  // largest first
};

// A candidate grasp in the scene.
struct SceneGrasp {
  int grasp_index = 0;                       // index into the model's suction or parallel list
  GripperType kind = GripperType::kSuction;
  Pose3d T_camera_grasp = Pose3d::Identity();
  double tilt_rad = 0;                       // approach vs the downward vertical
  double yaw_rad = 0;                        // about the approach axis, vs the yaw reference
  double width_mm = 0;                       // parallel: opening needed
  double quality = 0;                        // the model's grasp quality
  // Parallel: the model's approach was beyond the tilt limit and is turned
  // about the closing axis to the direction nearest the vertical (same contacts and width).
  bool reaimed = false;
  // Parallel: the approach turned about the closing axis by this from the one
  // nearest the vertical (TurnJawGrasps, within the tilt limit), tried after
  // every grasp's own approach and only when one of those met a bin wall: the
  // hand leans away from it over the same contacts. 0 = not turned.
  double approach_turn_rad = 0;
  // Parallel: how far the grasp was backed off along its approach so that the
  // fingers clear the bin floor (LiftGraspOffFloor); 0 = at the model's contacts.
  double lift_mm = 0;
  // Parallel: how far the open jaws were moved along the closing axis (grasp
  // x) off the contacts' midpoint to clear the part (CentreJawsOnPart).
  double jaw_shift_mm = 0;
};

struct CheckOutcome {
  bool ok = true;
  RejectCode code = RejectCode::kHitsScene;
  std::string reason;   // words, e.g. "gripper hits bin wall"
  double value = 0;     // the measured quantity (support fraction, flatness, point count...)
};

struct Pick {
  int instance = -1;                  // index into the DetectResult's instances
  int model_index = 0;
  std::string part;
  double score = 0;
  double occluded_fraction = 0;
  double seen_through_fraction = 0;   // of the silhouette, the scene seen behind the part (EstimateOcclusion)
  std::vector<OccludedRegion> occlusion_regions;  // where the scene lies in front of it (EstimateOcclusion), largest first
  int layer = 0;                      // 1 = top layer of a layered search; 0 = whole-bin search
  SceneGrasp grasp;
  Pose3d T_camera_object = Pose3d::Identity();
  Pose3d T_camera_grasp = Pose3d::Identity();
  Pose3d T_camera_pregrasp = Pose3d::Identity();  // approach_distance back along -z
  Pose3d T_base_grasp = Pose3d::Identity();
  double height_mm = 0;               // object centre above the bin floor (camera: towards the camera)
  double centre_distance_mm = 0;      // object centre to the bin axis, in the floor plane
  double support_fraction = -1;       // suction only
  double flatness_mm = -1;            // suction only
  // The sweep clears the measured scene, but not with the measurement's
  // uncertainty (PickConfig::clearance_*): contact with a neighbour cannot be ruled out.
  bool tight_clearance = false;
  // Another detection's rendered surface coincides with this one's over more
  // than PickConfig::max_pose_conflict of its silhouette: one of the two poses
  // is wrong and which lies on top cannot be told. -1 = none.
  int conflicting_instance = -1;
  double pose_conflict = 0;           // that fraction of the silhouette
  double rank_value = 0;              // the combined ranking value, higher first
};

struct Rejection {
  int instance = -1;
  int model_index = 0;
  std::string part;
  double score = 0;
  double occluded_fraction = 0;
  double seen_through_fraction = 0;   // of the silhouette, the scene seen behind the part (EstimateOcclusion)
  std::vector<OccludedRegion> occlusion_regions;  // where the scene lies in front of it (EstimateOcclusion), largest first
  int layer = 0;
  RejectCode code = RejectCode::kLowScore;
  std::string reason;                 // "occluded 35 % by instance 7", "approach tilt 52° > 40°"
  Pose3d T_camera_object = Pose3d::Identity();
  int grasps_tried = 0;
};

struct LayerStats {
  int layer = 1;
  double min_depth_mm = 0, max_depth_mm = 0;  // the band finally searched
  int widenings = 0;
  std::size_t detections = 0;
  double best_score = 0;
  std::size_t feasible_picks = 0;
  double detect_ms = 0, plan_ms = 0;
};

// What the cell should do next (seed 004's recovery states).
enum class CellAction {
  kPick,    // a feasible pick exists: take the first
  kEmpty,   // nothing was detected: the bin is empty, or its parts are not the model's
  kRescan,  // parts were seen but not well enough (low scores, tight clearances, conflicting poses): look again, from another view
  kStir,    // parts were found but none can be taken (covered, against the walls, no reachable grasp): stir the bin
};
std::string ToString(CellAction a);  // "pick", "empty", "rescan", "stir"
struct CellAdvice {
  CellAction action = CellAction::kEmpty;
  std::string reason;  // words, e.g. "7 of 9 parts occluded, 2 against the wall"
};

struct PickTimings {
  double bin_ms = 0, occlusion_ms = 0, grasps_ms = 0, collision_ms = 0, rank_ms = 0, detect_ms = 0, total_ms = 0;
};

struct PickResult {
  std::vector<Pick> picks;            // ranked, best first; empty = nothing pickable
  std::vector<Rejection> rejected;    // one per rejected instance, in instance order
  std::string strategy;               // DescribeStrategy of the terms applied
  std::optional<BinModel> bin;        // the bin used (given or detected)
  bool bin_detected = false;
  // Several bins detected in view (LayeredSearch): each of them, and the
  // share of what stands above its floor that the parts' fits explain
  // there; `bin` is the one explaining most. Empty otherwise.
  std::vector<BinModel> bins_in_view;
  std::vector<double> bins_explained;
  std::vector<Detection> detections;  // the instances the picks and rejections index into
  std::vector<int> detection_layer;   // per detection: its layer (0 = whole-bin search)
  std::vector<LayerStats> layers;     // layered search only
  PickTimings timings;
  std::vector<std::string> warnings;
  CellAdvice advice;                  // AdviseCell: what to do with this result
  double depth_noise_mm = 0;          // the sensor noise the tolerances used (1 sigma, mm)
  bool depth_noise_estimated = false; // measured on the depth image (PickConfig::depth_noise_mm < 0)
};

// ---- The scene as pick planning sees it ----------------------------------
// An organized depth image with intrinsics; every step works on it.
struct PickScene {
  DepthImage depth;
  CameraIntrinsics K;
  PointCloud cloud;  // BackProject(depth, K), organized
};
// Throws InputError when the scene has no depth image + intrinsics or their sizes differ.
PickScene MakePickScene(const DetectScene& scene);

// The instance rendered alone: depth crop [u0, u0 + w) x [v0, v0 + h).
struct InstanceRender {
  int u0 = 0, v0 = 0;
  DepthImage depth;  // mm, 0 where the instance is not
  bool empty() const { return depth.width == 0 || depth.height == 0; }
  float At(int u, int v) const {
    const int x = u - u0, y = v - v0;
    return (x >= 0 && y >= 0 && x < depth.width && y < depth.height) ? depth.at(x, y) : 0.0f;
  }
};
InstanceRender RenderDetection(const PartModel& model, const Pose3d& T_camera_object, const CameraIntrinsics& K);

// ---- Steps ---------------------------------------------------------------
// Occlusion of `target` from depth: its rendered surface vs the observed depth;
// occluded pixels are attributed to the other detection whose rendered surface
// is nearest the observed depth there. The silhouette's rim
// (occlusion_edge_erosion_px) counts only where the measurement is not behind
// the target's surface (seen behind, a rim pixel has the background mixed in).
// Occluded pixels are then grouped into 8-connected regions; a region counts
// unless no other detection explains it and it lies within occlusion_rim_mm
// of the outline, or off the outline and under max_interior_occlusion of the
// silhouette (OccludedRegion).
OcclusionEstimate EstimateOcclusion(const PickScene& scene, const std::vector<InstanceRender>& renders, int target,
                                    const PickConfig& config);
// "occluded 35 % by instance 7" / "... by unexplained scene points".
std::string DescribeOcclusion(const OcclusionEstimate& occ);

// The other detection whose rendered surface coincides with `target`'s over
// the most of its (eroded) silhouette: within the occluder's in-front margin
// either way, so neither lies on the other there.
struct PoseConflict {
  int instance = -1;           // -1 = none overlaps at the same depth
  int pixels = 0;              // silhouette pixels where the two surfaces coincide
  double fraction = 0;         // of the target's silhouette
};
PoseConflict MeasurePoseConflict(const std::vector<InstanceRender>& renders, int target, const PickConfig& config);
// Whether two renders of one part are the same part read twice: their
// silhouettes overlap on more than half of the smaller one with their front
// surfaces nearer than half the part's thinnest extent there. Two parts cannot
// share that space (one would be inside the other), while a part lying on
// another, a plate on a plate, shows its front a whole thickness nearer. The
// layer search merges its bands' detections by it: on the WRS pin bin, a pin
// read again in the next band, turned and 4 mm higher, had been kept as a
// second pin (44 instances for 33).
bool RendersShareSpace(const InstanceRender& a, const InstanceRender& b, const PartModel& model);

// The model's grasps of the gripper's type in the camera frame, with tilt and
// yaw (001 §4.1) filled in. `down_camera` = the unit direction the gripper
// should move along (minus the bin's up axis).
// A parallel grasp (not from a user's grasp file) whose approach is more than
// `reaim_tilt_rad` from `down_camera` is turned about its closing axis to the
// approach nearest `down_camera` (SceneGrasp::reaimed); infinity = never.
// A parallel grasp of a symmetric part is taken in the symmetric reading of
// the pose (model.symmetries: discrete, and continuous in 10 deg steps) that
// brings its approach nearest `down_camera`: the same contacts on the part
// (its first continuous axis only).
// The jaw grasps of `grasps` (as TransformGrasps gave them) from approaches
// turned about their closing axes by 15 and then 30 deg, either way, from the
// one nearest `down_camera`, within max_tilt_rad (SceneGrasp::approach_turn_rad):
// least turned first, then in the order given.
std::vector<SceneGrasp> TurnJawGrasps(const std::vector<SceneGrasp>& grasps, const Vec3d& down_camera,
                                      const Vec3d& yaw_reference_camera, double max_tilt_rad);
std::vector<SceneGrasp> TransformGrasps(const PartModel& model, const Pose3d& T_camera_object, GripperType type,
                                        const Vec3d& down_camera, const Vec3d& yaw_reference_camera,
                                        double reaim_tilt_rad = std::numeric_limits<double>::infinity());

// Suction: the cup disc in the scene must be covered by valid, flat data.
CheckOutcome CheckSuctionSupport(const PickScene& scene, const Pose3d& T_camera_grasp, const PickConfig& config,
                                 double* support_fraction = nullptr, double* flatness_mm = nullptr);
// How much a clearance test trusts the measured scene: nominal (every point
// exactly where it was measured: the default) or with its uncertainty.
struct ClearanceUncertainty {
  double depth_mm = 0;     // other parts' points stand for z +/- this along their viewing ray
  double lateral_mm = 0;   // and the primitives are inflated by this for them
  int hole_window_px = 0;  // holes within this many pixels of other parts' points stand for those points' depth range
  bool nominal() const { return depth_mm <= 0 && lateral_mm <= 0 && hole_window_px <= 0; }
};
// The uncertainty of PickConfig::clearance_* for a grasp at T_camera_grasp.
ClearanceUncertainty MeasurementUncertainty(const PickConfig& config, const CameraIntrinsics& K, const Pose3d& T_camera_grasp);

// Parallel: width within the stroke, the finger paths free of scene points
// (the target's own included: a finger must not land on the part), and no
// other part's measured points where the fingers close onto the contacts (the
// box around each finger at the opening and at the width, from self_clearance_mm
// outside the contacts): a neighbour there would be squeezed with the target.
// `owner` from AssignPixels (names the blocker); `bin` points are left to CheckCollisions.
// `uncertainty` applies to the points of other parts, never to the target's own.
CheckOutcome CheckJawClearance(const PickScene& scene, const SceneGrasp& grasp, const Image<std::int32_t>& owner,
                               int target, const std::optional<BinModel>& bin, const PickConfig& config,
                               const ClearanceUncertainty& uncertainty = {});
// The opening the jaws approach with: width + 2 * clearance, capped at the stroke.
double JawOpening(const GripperModel& gripper, double width_mm);

// Which scene pixels are whose: -1 = nobody's, else the detection index whose
// rendered surface, on the pixel or within own_point_halo_mm of it, is within
// own_point_tolerance of the observed depth (nearest wins).
Image<std::int32_t> AssignPixels(const PickScene& scene, const std::vector<InstanceRender>& renders,
                                 const PickConfig& config);

// The gripper swept from the pre-grasp pose to the grasp pose against the
// bin's walls and floor, analytically (the first test of CheckCollisions, and
// a cheap one: PlanPicks runs it before the contact checks).
CheckOutcome CheckBinClearance(const Pose3d& T_camera_grasp, double opening_mm, const BinModel& bin, const PickConfig& config);
// The gripper swept from the pre-grasp pose to the grasp pose against the
// scene cloud (the target's own pixels excluded) and the bin's walls and floor.
CheckOutcome CheckCollisions(const PickScene& scene, const Image<std::int32_t>& owner, int target,
                             const Pose3d& T_camera_grasp, double opening_mm, const std::optional<BinModel>& bin,
                             const PickConfig& config, const ClearanceUncertainty& uncertainty = {});

// Parallel: the grasp backed off along its approach (at most
// max_grasp_lift_mm) until the swept gripper at `opening_mm` clears the bin
// floor by 0.5 mm; unchanged when it clears it already or would need more.
// max_lift_mm < 0: config.max_grasp_lift_mm.
SceneGrasp LiftGraspOffFloor(const SceneGrasp& grasp, double opening_mm, const BinModel& bin, const PickConfig& config,
                             double max_lift_mm = -1);
// Parallel: how far the grasp may be backed off along its approach with the
// fingers still overlapping the part between the jaws by
// config.jaw_min_contact_mm: the part's highest model sample between the
// closed jaws (within the grasp width and the fingers' extent across the
// closing axis) above the grasp centre, plus the fingers' reach past the
// centre, less that overlap; in [0, config.max_grasp_lift_mm].
double JawLiftLimit(const PartModel& model, const Pose3d& T_camera_object, const SceneGrasp& grasp,
                    const PickConfig& config);

// Parallel: the open jaws moved along the closing axis, by up to
// max_jaw_shift_mm in 0.5 mm steps, to where the swept fingers clear the
// target's model surface most (up to 3 mm; unchanged when they clear it by that
// at the midpoint or no shift does better).
SceneGrasp CentreJawsOnPart(const PartModel& model, const Pose3d& T_camera_object, const SceneGrasp& grasp,
                            double opening_mm, const PickConfig& config);

// Parallel: no other detection (score >= min_score) with min_neighbour_samples
// or more of its model samples at its estimated pose or any of its alternative
// readings, hidden sides included: in the open
// gripper's descent (inflated by sweep_margin_mm; hits_instance), where the
// fingers close (ClosingPathPrimitives) or between the jaws above the contacts
// (AboveContactsPrimitive; both jaw_blocked). A neighbour lying against the
// target's flank shows a pixel or two there, too few for CheckJawClearance,
// and one whose measured points lie within bin_point_margin_mm of the floor or
// a wall counts as the bin's for CheckCollisions. `extra_margin_mm` widens the
// descent's inflation (PlanPicks passes the measurement's lateral uncertainty,
// as for the scene points: a neighbour's pose is known no better than them).
CheckOutcome CheckGripperClearsNeighbours(const std::vector<const PartModel*>& models, const std::vector<Detection>& detections,
                                          int target, const SceneGrasp& grasp, double opening_mm, const PickConfig& config,
                                          double extra_margin_mm = 0);

// Parallel: the gripper swept from the pre-grasp pose to the grasp pose at
// `opening_mm`, inflated by self_clearance_mm, must not enter the target's own
// model surface (hidden sides included), which the scene checks cannot see.
// Rejects as jaw_blocked.
CheckOutcome CheckGripperClearsPart(const PartModel& model, const Pose3d& T_camera_object, const Pose3d& T_camera_grasp,
                                    double opening_mm, const PickConfig& config);

// How far the model at T_camera_object reaches into the bin's floor (below z = 0)
// and walls (outside the inner footprint, below the rim), mm; 0 when inside.
struct BinPenetration {
  double floor_mm = 0, wall_mm = 0;
};
BinPenetration MeasureBinPenetration(const PartModel& model, const Pose3d& T_camera_object, const BinModel& bin);

// What the cell should do with a result: pick when there is a pick; else,
// from the rejections, rescan when most parts were rejected for how well they
// were seen (a low score, an image border) or every pick is tight or in a
// pose conflict, stir when they were rejected for where they lie (occluded,
// against a wall or the floor, no reachable grasp), empty when nothing was
// detected.
CellAdvice AdviseCell(const PickResult& result);

// Orders picks by the weighted, normalised terms (higher rank_value first;
// ties by instance index) and fills rank_value; picks with tight_clearance go
// after every clear one, and picks in a pose conflict after those (in the same
// order among themselves).
void RankPicks(std::vector<Pick>& picks, const std::vector<RankTerm>& terms);

// The sensor noise to plan with: config.depth_noise_mm when >= 0, else
// EstimateDepthNoise on the scene's depth, over the pixels inside `bin`'s
// walls when given (the pile, not the world around it) and the whole image
// when that measures nothing. Sets *estimated. Never negative.
double ResolveDepthNoise(const PickScene& scene, const std::optional<BinModel>& bin, const PickConfig& config,
                         bool* estimated = nullptr);

// ---- Orchestrators -------------------------------------------------------
// `detections.instances[i].model_index` indexes `models`. `layers` (optional,
// one per instance) is copied into the picks and rejections.
PickResult PlanPicks(const DetectScene& scene, const std::vector<const PartModel*>& models, const DetectResult& detections,
                     const PickConfig& config, const std::vector<int>& layers = {});

// Detection in a region, with the sensor noise the search resolved (1 sigma,
// mm; DetectConfig::depth_noise_mm); LayeredSearch calls it once per band.
using DetectFn = std::function<DetectResult(const DetectRoi& roi, double depth_noise_mm)>;
// Seed 000 Algorithm 1 (top-down). Returns the picks of the first layer that
// yields a clear one (Pick::tight_clearance false and no pose conflict; or of all layers when none
// does, or stop_at_first_pick = false), with per-layer stats.
PickResult LayeredSearch(const DetectScene& scene, const std::vector<const PartModel*>& models, const DetectFn& detect,
                         const PickConfig& config);
// Whole-bin search for comparison: one detection over the bin's inner volume
// (the ROI box LayeredSearch's bands cut from), then PlanPicks.
PickResult FullSearch(const DetectScene& scene, const std::vector<const PartModel*>& models, const DetectFn& detect,
                      const PickConfig& config);

// Detection in the bin that holds the parts, as `binpick detect` runs it on a
// depth image: the bin (config.bin, else DetectBin when config.detect_bin); of
// several in view, the one ChooseBinHoldingTheParts takes. Its image
// rectangle is searched as a scene of its own (the floor and the walls found
// as planes and kept out of the voting, a part lying flat on the floor seen
// whole), with the noise ResolveDepthNoise measures inside it, and every
// instance the bin makes impossible is dropped: one reaching further into its
// floor or walls than PlanPicks allows (PickConfig::max_bin_penetration_mm +
// 2 sigma; a ring fitted into the rim, a part sunk into a wall). Without a
// bin, one detection over the whole scene (within config.roi_px). A detected
// bin in which nothing is found gives way to the whole scene (the parts lie
// beside it), with a warning.
struct BinSearchResult {
  DetectResult found;
  std::optional<BinModel> bin;  // the bin searched (given or detected); none: the whole scene
  bool bin_detected = false;
  std::vector<BinModel> bins_in_view;  // several bins in view: each of them (as PickResult)
  std::vector<double> bins_explained;
  double depth_noise_mm = 0;  // 1 sigma, what the detection was given
  bool depth_noise_estimated = false;
  std::optional<PixelRect> pixels;  // the pixels searched: the bin's image rectangle within config.roi_px; config.roi_px without a bin
  std::vector<std::string> warnings;  // about the bin; found.warnings has the detector's
  double bin_ms = 0;  // finding the bin, and with several the detections that chose one
};
BinSearchResult DetectInBin(const DetectScene& scene, const std::vector<const PartModel*>& models, const DetectFn& detect,
                            const PickConfig& config);
BinSearchResult DetectInBin(const DetectScene& scene, const std::vector<const PartModel*>& models,
                            const DetectConfig& detect_config, const PickConfig& pick_config);

// Of several bins in view, the index of the one holding the parts, as
// LayeredSearch chooses it: the parts are detected once over each bin's
// volume, and the bin whose instances explain the largest share of what
// stands above its floor is taken. `explained` gets each bin's share.
int ChooseBinHoldingTheParts(const DetectScene& scene, const std::vector<const PartModel*>& models, const DetectFn& detect,
                             const PickConfig& config, const std::vector<BinModel>& bins, std::vector<double>* explained);
int ChooseBinHoldingTheParts(const DetectScene& scene, const std::vector<const PartModel*>& models,
                             const DetectConfig& detect_config, const PickConfig& pick_config,
                             const std::vector<BinModel>& bins, std::vector<double>* explained);

// The same with the detector of detect/detect.hpp (Detect with a DetectRoi per band).
PickResult LayeredSearch(const DetectScene& scene, const std::vector<const PartModel*>& models,
                         const DetectConfig& detect_config, const PickConfig& pick_config);
PickResult FullSearch(const DetectScene& scene, const std::vector<const PartModel*>& models,
                      const DetectConfig& detect_config, const PickConfig& pick_config);

// The bin to use: config.bin, else DetectBin when config.detect_bin, else none.
// `bins_in_view` gets every bin detected when several stand in view
// (BinDetectResult::bins_in_view; the returned one first).
std::optional<BinModel> ResolveBin(const PickScene& scene, const PickConfig& config, bool* detected = nullptr,
                                   std::vector<std::string>* warnings = nullptr,
                                   std::vector<BinModel>* bins_in_view = nullptr);
// The ROI box of the bin's inner volume (for Detect), from `above_floor_mm` over
// the floor (the floor plane itself only feeds false matches of flat faces) to
// `above_rim_mm` over the rim. The floor is its support
// (DetectRoi::support_below_box_mm): plates lying on it are searched there.
DetectRoi BinRoi(const BinModel& bin, double above_rim_mm = 0, double above_floor_mm = 5);

}  // namespace binpick

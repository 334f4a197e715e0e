#pragma once
// Detection: every visible part in a depth image or cloud, with verified and
// refined 6-DoF poses. Online phase of seeds 000, 001, 003 (Drost et al. 2010
// voting with the improvements of Hinterstoisser et al. 2016 and Vidal et al. 2018).
//
//   Detect(scene, models, config):
//     SelectRoi -> SampleScene (normals, voxel subsampling) -> per model:
//     VotePairs -> ClusterPoses -> Verify -> RefineIcp -> Verify
//     -> [second pass: the same on the samples no instance explains]
//     -> SuppressOverlaps (across models) -> ResolveNearSymmetries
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
  // (DetectConfig::plates_on_support). 0 = the box's face is the support.
  double support_below_box_mm = 0;
  // Only these pixels are searched (organized input; a user who knows where
  // the bin is in the image). Verification still sees the whole image.
  std::optional<PixelRect> pixels;
};

// All detection parameters. Defaults live here and nowhere else. Lengths
// "_rel" are relative to the model's sampling step unless stated otherwise.
struct DetectConfig {
  // The depth sensor's noise, 1 sigma in mm, that the noise-aware tolerances
  // follow (outline_flush_noise_sigmas): < 0 measured on the depth image
  // (EstimateDepthNoise over the ROI; 0 for a cloud), 0 an ideal sensor.
  // DetectResult::depth_noise_mm reports the value used.
  double depth_noise_mm = -1;
  // --- Preprocessing (000/001 voxel filter; Vidal 2018 normal clustering) ---
  // Scene voxel size relative to the model sampling step (1 = the step the
  // model was trained with). With several models, the smallest step is used.
  double scene_sampling_rel = 1.0;
  // Normal radius relative to the sampling step (physical radius of the
  // organized neighbourhood used for the cross-product normal).
  double normal_radius_rel = 1.0;
  // A neighbour whose depth differs by more than this (relative to the normal
  // radius) is across a depth discontinuity (3 admits slopes up to ~70 deg).
  double depth_jump_rel = 3.0;
  // Points inside one voxel whose normals differ by more than this (degrees)
  // are kept as separate samples (Vidal 2018: keeps edges and corners).
  double voxel_normal_split_deg = 30.0;

  // Without an ROI box (a whole camera frame: a table, a bin floor seen
  // with everything around it) the dominant plane of the scene is found, and
  // its samples (within support_plane_margin_rel steps of it, or 1.5 sigma of
  // the sensor's noise where that is wider: SupportPlaneMargin; normals within
  // support_plane_normal_deg, or wider as the noise scatters them:
  // SupportPlaneNormalDeg) neither vote nor pair: a flat face matches any
  // patch of a floor, and such fits outvote the parts lying on it. They stay
  // in verification and ICP. Only a plane holding at least this fraction of
  // the samples and an area of support_plane_min_area_rel x the largest
  // model diameter squared counts (a large flat part filling the view is not
  // a support). Its pixels then explain as the floor under a bin ROI's
  // floor margin does (outside_box_weight, no claims). 0 disables. With an
  // ROI box, the box floor margin does all this.
  double support_plane_min_fraction = 0.15;
  double support_plane_margin_rel = 1.0;
  double support_plane_normal_deg = 25.0;
  double support_plane_min_area_rel = 4.0;
  // After it, up to this many more planes of that area (any share of the
  // samples, the largest piece connected at 1.5 steps: level tops of parts
  // side by side are one plane but apart) are kept out of the voting and
  // explain as it does. A tilted camera sees a bin's inner walls obliquely:
  // on fresh disc bins seen 2-13 deg off the vertical, discs fitted into a
  // wall took AR from 0.836 (untilted) to 0.483, and 0.565 with this; on the
  // IC-BIN frame 20 cups are found where there were 33, 15 of them plausible
  // against 17 (docs/experiments/user-defaults.md). A plane whose largest
  // piece is too small (the level tops of rings lying side by side) is passed
  // over and the search goes on: it had hidden the walls behind it.
  int max_other_planes = 3;

  // --- Voting (Drost 2010 §3.3; Hinterstoisser 2016; Vidal 2018) ---
  // Every k-th sample of the voting scene (the scene resampled at the
  // model's voting step, VotingStep) is a reference point (Drost 2010 uses
  // 5). On the simulated 30-part bins (24 bins, 590 instances; BENCHMARKS.md)
  // 10 finds as many instances as 5 with spreading on, at half the voting
  // time (coarse tables: coarse_reference_stride).
  int reference_stride = 10;
  // The stride for models that vote at a coarser step than they are sampled
  // (TrainConfig::voting_step_factor > 1): the voting scene is resampled that
  // much coarser, so fewer of its samples need to be skipped. 0:
  // reference_stride. At a factor of 1.5, 7 found as many instances as the
  // fine table at stride 10 on the simulated bins (BENCHMARKS.md).
  int coarse_reference_stride = 7;
  // At most this many reference points per model and pass (0: no limit).
  // Beyond it only every k-th of the strided references votes (k the
  // smallest that fits), so the voting time stops growing with the scene's
  // area. The simulated 30-part bins have at most ~1900 (untouched); a whole
  // 640 x 480 LM-O frame without an ROI has 11800 at the smallest model's
  // step, and at 3000 its 8 models take 5.4 instead of 12.3 s with the same
  // AR (at 2000 one of its five found objects is lost; BENCHMARKS.md).
  int max_references = 3000;
  // At least this many reference points per model and pass (0: no minimum):
  // a scene with fewer than reference_stride x min_references samples (a
  // single part, a bin nearly emptied) votes at the stride that gives this
  // many, which costs little there.
  int min_references = 0;
  // Alpha (rotation about the normal) bins over 2 pi (Drost: 30).
  int alpha_bins = 30;
  // Also vote with the neighbouring quantisation bin of each feature
  // dimension whose value lies within this fraction of a bin from the
  // boundary (only the nearer neighbour; Vidal 2018). 0 disables spreading.
  // Each spread dimension doubles a pair's lookups: 0 casts ~1/3 of the votes
  // of 0.25. On the simulated bins 0 with reference_stride 5 finds as many
  // instances or more for ~0.6x the voting time and gives the same AR on the
  // LM-O frame (BENCHMARKS.md, "fast profile"), but it misses more of the
  // hardest part (bracket) in small bins, so the default keeps spreading.
  double spread_fraction = 0.25;
  // Suppress repeated votes of the same (feature key, scene alpha bin) for one
  // reference point (Hinterstoisser 2016 §3.3).
  bool suppress_duplicate_votes = true;
  // Peaks kept per reference point, and the minimum fraction of that
  // reference point's best peak a further peak needs.
  int peaks_per_reference = 3;
  double peak_ratio = 0.8;
  // Reference points on a depth discontinuity are skipped (unreliable normals).
  bool skip_edge_references = true;
  // A key holding more model entries than this (pairs on flat patches) votes
  // through every s-th entry with weight s, s = ceil(entries / cap): bounded
  // cost per pair, the same expected votes.
  int max_key_entries = 256;
  // A reference point is skipped when at least this fraction of its
  // neighbours lie in its tangent plane with a parallel normal (both within
  // planar_angle_deg): a flat floor or wall cannot localise a part. 1 disables.
  // Not applied to plate-like parts (thinner than two sampling steps).
  double planar_reference_fraction = 0.9;
  double planar_angle_deg = 25.0;

  // --- Clustering (Drost 2010 §3.4; 000 §III-B; 001 §3.2) ---
  // Translation threshold relative to the model diameter (of the object centre).
  double cluster_translation_rel = 0.1;
  // Rotation threshold, degrees (minimised over the model's symmetries).
  double cluster_rotation_deg = 30.0;
  // Clusters refined and verified, per model, best summed votes first. Every
  // one is refined before it is judged: a pose one quantisation step off
  // explains much less of a thin part than it will after ICP (refining only
  // those beyond the 300th whose unrefined pose scores 0.25 saved 6 % of the
  // time and cost 1.7 % recall). In a 30-part bin a well-visible part's
  // cluster often ranks beyond the 300th of about 1500: on the simulated bins
  // 300 -> 1000 took recall from 0.85 to 0.91 (BENCHMARKS.md).
  int max_hypotheses = 1000;
  // Screening before refinement: when more clusters than this remain, every
  // clustered pose is verified as it stands (one verification, a fraction of
  // an ICP run) and only the best refined_clusters by that score are refined,
  // together with the best refined_by_votes by votes. 0 refines them all.
  int refined_clusters = 0;
  int refined_by_votes = 100;

  // --- Verification (free-space aware; Hinterstoisser 2016 §3.5 spirit) ---
  // Depth tolerance relative to the sampling step for a model point to count
  // as explained by the scene.
  double verify_tolerance_rel = 1.5;
  // Maximum angle (degrees) between the model and scene normal for a point to
  // count as explained (organized path; ignored where the scene has no normal).
  double verify_normal_deg = 45.0;
  // score = (explained - free_space_weight * violations) /
  //         (expected - occlusion_credit * occluded)
  // over the model points expected visible: explained (the scene shows the
  // surface there), violations (the scene is seen behind it: free space) and
  // occluded (the scene is nearer: something lies on top). An occluded point
  // counts only (1 - occlusion_credit) against the score: in a bin most parts
  // are partly covered, yet a pose hidden almost entirely behind other
  // surfaces explains too little to pass. 0 = occluded points count fully.
  // A scene seen through the part cannot happen at the true pose (up to
  // mixed pixels at its rim), so a violation costs three explained points: a
  // pose with a sixth of its surface in free space cannot pass. The score is
  // then scaled by the planar-match and coverage factors (below).
  double free_space_weight = 2.0;
  double occlusion_credit = 0.5;
  // Hypotheses with a score under this (after refinement) are rejected; in
  // the overlap suppression a hypothesis must also reach it on the scene
  // points no accepted instance explains (score x fresh fraction). Measured
  // on 3 x 24 simulated bins of 30 parts (bench/detect_stages, 2026-12-21):
  // 0.5 left 14 / 16 / 23 false detections, 0.6 leaves 6 / 11 / 18 for 2 / 0
  // / 5 fewer instances found; most false ones are wrong readings (a bracket
  // turned in its plane) that score 0.6-0.86 where the true pose scores 0.95+.
  double min_score = 0.6;
  // A model point is compared with the measured depth of its pixel and of the
  // pixels within this radius (explained when any agrees; free space only when
  // all are farther): tolerance for a projection off by a pixel.
  int verify_pixel_radius = 1;
  // ... and within at least this many millimetres at the part's depth (up to
  // 8 pixels): the real part, its CAD model and the pose agree laterally to
  // about a millimetre, whatever the pixel size. At 640 x 480 and 1 m a pixel
  // is 1.7 mm and nothing changes; at 2 MP and 0.5 m (0.27 mm pixels) the CAD
  // rims of steel pins 6 mm across, a pixel off, fell on the floor beside
  // them for 10-20 % of their points, and the ROI on the WRS pin bin found 2
  // instances (27 with the millimetre).
  double verify_pixel_radius_min_mm = 1.0;
  // Weight of a model point explained only by scene pixels outside the ROI box
  // (typically the bin floor under the box's floor margin): a flat floor
  // explains any part-shaped hypothesis lying on it, yet a thin part lying on
  // the floor is seen only there. 0 = such pixels explain nothing.
  double outside_box_weight = 0.1;
  // Expected-visible model points needed for a hypothesis to be scored at all.
  int min_expected_points = 20;
  // ... and at least this fraction of the median count of model points
  // visible from the trained views (a pose showing the camera only a sliver
  // of the part, e.g. a plate edge-on, is too little evidence).
  double min_expected_view_fraction = 0.25;
  // ... and at least this fraction of the model points facing the camera at
  // that pose must fall on measured pixels (organized path).
  double min_measured_fraction = 0.5;
  // The score is scaled by min(1, measured / (full_coverage_fraction *
  // facing)): a pose whose facing surface falls partly outside the image or
  // on unmeasured pixels has less evidence than one seen whole and ranks
  // below it (on the LM-O frame, blob-shaped parts fitted at the image border
  // outranked the true pose). A value at or below min_measured_fraction
  // disables it.
  double full_coverage_fraction = 0.75;
  // Model points seen at more than this angle between their normal and the
  // viewing ray (silhouette rims) are not scored: their pixel may show the
  // background even at the true pose.
  double verify_max_incidence_deg = 75.0;

  // A pose whose faces the scene continues flush (within
  // outline_flush_tolerance_rel steps, the face's plane extended) past more
  // than this fraction of its judged outline is rejected: a face laid into a
  // larger surface, e.g. a flat ring fitted into the floor it lies on, its
  // body hidden below. A real part ends in a depth step to what lies behind
  // it, or under a nearer neighbour (not judged). Needs min_outline_probes
  // judged probes and a quarter of the outline; parts thinner than twice the
  // tolerance (a card) are exempt. 1 disables.
  // The tolerance is the larger of outline_flush_tolerance_rel steps and
  // outline_flush_noise_sigmas x depth_noise_mm: a probe's depth and the
  // face's plane each carry the sensor's noise and its quantisation.
  double max_flush_outline_fraction = 0.8;
  double outline_flush_tolerance_rel = 0.75;
  double outline_flush_noise_sigmas = 1.5;
  int min_outline_probes = 8;

  // --- Refinement (point-to-plane ICP, robust kernel) ---
  int icp_iterations = 12;
  // Initial association distance relative to the sampling step; shrinks to
  // icp_final_distance_rel over the iterations.
  double icp_max_distance_rel = 3.0;
  double icp_final_distance_rel = 1.0;
  // Tukey biweight scale relative to the sampling step.
  double icp_tukey_rel = 1.5;
  // ICP "worsened" the pose when the verification score drops by more than
  // this; the pre-ICP pose is kept then (small drops are count noise).
  double icp_score_tolerance = 0.02;

  // With an ROI box, the box face farthest from the camera is a floor that no
  // part can reach through, without one the support plane (a table, a bin
  // floor seen whole): a refined pose whose model surface lies more than this
  // fraction of the diameter below it is rejected (a plate-like part flipped
  // over, its hidden side pushed into the bin floor; a tee fitted sunk into a
  // noisy Kinect floor, its top level with it). 0 disables.
  double max_floor_penetration_rel = 0.15;

  // --- Multiple instances (NMS by claimed scene points) ---
  // An instance is dropped when more than this fraction of the scene points
  // it explains are already claimed by one better instance (any model); see
  // SuppressOverlaps for the other rules.
  double max_overlap = 0.3;
  // Instances returned at most (all models together); 0 = no limit.
  int max_instances = 0;
  // A candidate of the same part dropped in favour of an instance is kept as
  // one of its Detection::alternatives when its conflict rank is at least this
  // fraction of the instance's; at most max_alternatives (0 = none).
  double alternative_rank_fraction = 0.8;
  int max_alternatives = 3;

  // --- Second pass (detect, remove what is explained, detect again) ---
  // After the overlap suppression, the scene samples the instances found
  // explain (their claimed cells, grown by second_pass_grow_cells cells) are
  // removed and the rest is voted, clustered and refined again, the best
  // second_pass_max_hypotheses clusters per model; then all candidates of
  // both passes go through the overlap suppression together, the first
  // pass's first (Candidate::pass). In a full bin a partly covered part's
  // clusters rank behind those of its well-visible neighbours and fall past
  // max_hypotheses; without their pairs its own votes stand out. On the
  // simulated 30-part bins recall goes from 0.925 to 0.954 (seeds 1-4) and
  // from 0.927 to 0.959 (held-out seeds 5-8), with 1 and 2 false detections
  // more and about 3 % more time (BENCHMARKS.md). It runs when the samples
  // left are at most second_pass_max_rest_fraction of those voted (samples
  // within 2.5 sigma of the sensor's noise of a plane kept out not counted):
  // the simulated bins leave 5-14 %, the LM-O frame 18 %. One parasaurolophus
  // found in the UWA scan leaves 94 %, and searching that again doubled the
  // time for the same result. It also runs, in a depth image, when the first
  // pass found two instances of one part or more: a bin seen whole leaves its
  // walls and rim unexplained (fresh 15-part bins without --bin, 2 cameras x 6 conditions,
  // seed 7001: recall 0.514 -> 0.525 Kinect, 0.721 -> 0.729 D415;
  // docs/experiments/user-defaults.md). Plate-like parts (thinner than two sampling steps, a
  // card) are not searched again: a plate fits any flat patch the first pass
  // left, and the card bins got 7 false detections more and no instance.
  bool second_pass = true;
  int second_pass_max_hypotheses = 300;
  // The second pass's reference stride (0: reference_stride). On the
  // simulated 30-part bins 5 found 10 more of 1768 instances with 3 more false
  // ones in 1.02x the time (72 bins, BENCHMARKS.md): within the noise of
  // what it costs, so not the default.
  int second_pass_reference_stride = 0;
  int second_pass_grow_cells = 1;
  double second_pass_max_rest_fraction = 0.5;

  // --- Near-symmetric readings (organized path, models with a mesh) ---
  // Each instance is compared pixel by pixel with its readings under the
  // model's near-symmetries (PartModel::near_symmetries: a rod end for end, a
  // disc face down, a tee rolled about its run), each refined by ICP
  // (ResolveNearSymmetries). The reading whose rendered depth agrees better
  // with the measured depth (DepthAgreement: pixels explained within
  // depth_agreement_rms_factor x the instance's ICP RMS, at most
  // depth_agreement_max_tolerance_rel steps, each weighted by its residual,
  // less depth_agreement_free_space_weight x those seen behind it; the
  // outline and the pose's own depth steps, where sensors mix depths, not
  // counted) replaces it when it leads by depth_agreement_margin of the
  // instance's counted pixels (at least 3). Only readings whose verification
  // score reaches min_score and near_symmetry_min_score_fraction of the
  // instance's are rendered (a tee rolled with its branch in empty space is
  // not: its mesh is the most expensive to render). On the simulated
  // 30-part bins (SEEDS=4) this takes the rod's symmetric-ADD p90 from 64 to
  // 14 mm (end-for-end flips) and the disc's from 31 to 8 mm (face down);
  // the tolerance matters: at 2.5 x RMS, capped at 0.75 steps, quantised
  // depth puts a sixth of a disc's pixels "behind" even at the true pose and
  // the flips stay. Pixels seen behind weigh like the explained ones here
  // (2 kept more flips: the rims of holes and hubs).
  bool resolve_near_symmetries = true;
  double near_symmetry_min_score_fraction = 0.7;
  double depth_agreement_rms_factor = 3.5;
  double depth_agreement_max_tolerance_rel = 1.0;
  double depth_agreement_free_space_weight = 1.0;
  double depth_agreement_margin = 0.02;
  // Pixels count as seen behind a reading only beyond this many times the
  // per-pixel noise (DepthAgreement::noise_mm) when that exceeds the
  // tolerance: the tolerance comes from the fit of voxel-averaged samples,
  // while single pixels of a Kinect-like sensor at 1 m scatter by about 2 mm
  // around a 1 mm bias, which put a quarter of a true tee's pixels "behind"
  // it and let readings with their branch hidden win.
  double depth_agreement_violation_sigmas = 3.0;

  // --- Parts resting on the support under the ROI box ---
  // The box starts DetectRoi::support_below_box_mm above the support, so the
  // floor's pixels neither vote nor get normals. A part whose top lies inside
  // that margin (a ring 8 mm thick under a box starting 8.6 mm up) is fitted
  // by ICP to the pixels that noise lifted into the box and reads high by
  // about a noise sigma. RefineHeightOnSupport fits its top faces again, as
  // one translation along the support's normal, to every pixel under them.
  // It runs for instances with at least support_height_min_under_fraction of
  // their visible samples on pixels outside the box; top faces are those within
  // support_height_max_tilt_deg of the support's normal; it needs
  // support_height_min_pixels pixels inside the part's image.
  bool support_height_refine = true;
  double support_height_min_under_fraction = 0.3;
  double support_height_max_tilt_deg = 30;
  int support_height_min_pixels = 12;
  // The move is kept unless the verification score drops by more than this,
  // both poses judged with the pixels under the box counted in full (the fit
  // took the part's own top face there; outside_box_weight would discount
  // it as floor once the part sits at its true height); the moved instance's
  // score is that judgement.
  double support_height_score_tolerance = 0.05;

  // --- Plates lying on the support (a card on the bin floor) ---
  // A plate-like part (thinner than two sampling steps) lying flat on the
  // support is within the sensor's noise of it pixel by pixel: its samples
  // vote like the floor's and verification cannot tell it from the floor.
  // Its footprint can: over a few hundred pixels the mean height above the
  // support steps up by the plate's thickness inside the outline and back
  // down just outside it. With a support known (the ROI box's floor, see
  // DetectRoi::support_below_box_mm, or the support plane found without a
  // box), SearchPlatesOnSupport matches the footprint of each flat reading
  // over the heights above it. Organized (depth image) input only.
  bool plates_on_support = true;
  // Heights more than the plate's thickness plus this many sampling steps
  // above the support are something else lying on it (an occluder).
  double plate_tall_rel = 1.5;
  // Pixels more than this many steps below the support are not its surface
  // (a hole, a gap at a wall) and are not used.
  double plate_below_support_rel = 1.0;
  // Points within this many pixels (at the support's depth) of the outline
  // are not judged, inside or on the ring: the outline's own pixels. The
  // pixels next to it are where the pose is told: at 1 px on the bench's half
  // resolution bins, cards were placed 3-10 deg off in yaw.
  double plate_outline_margin_px = 0.5;
  // Coarse peaks refined: those reaching this fraction of min_score, at most
  // plate_max_seeds of them, best first, in batches; a peak inside a plate
  // found in an earlier batch is not refined. 200 seeds cost a 30-card bin
  // at 640x480 about 110 ms, 64 about 33 ms, for the same bench_pick picks.

  double plate_seed_fraction = 0.5;
  int plate_max_seeds = 64;
  // The voting's instances of the part scoring at least this are not
  // searched again on the support (a card in a pile, found by its faces);
  // one scoring less may be replaced by a better plate reading.
  double plate_known_score = 0.9;

  // --- Fast search (WithFastSearch; CLI --fast) ---
  // A coarse first pass and a dense second one over what it leaves
  // unexplained, with these settings in place of the ones above, on a scene
  // whose references max_references does not thin at the coarse stride
  // (a bin). On one that it does (a whole frame without a bin ROI: the LM-O
  // frame has about 4900 references at stride 24 against a budget of 3000)
  // the coarse pass votes with as many references as the default search and
  // saves no voting, while its screening loses parts (LM-O AR 0.353 against
  // 0.571), so the search configured above runs there. It also runs, after
  // the coarse pass, where no second pass follows (nothing found, or more
  // than second_pass_max_rest_fraction of the scene left unexplained: one
  // part in a cluttered scan; the coarse pass alone missed the UWA
  // parasaurolophus), at the cost of both passes.
  struct FastSearch {
    int reference_stride = 24;
    int max_hypotheses = 500;
    int refined_clusters = 200;
    int refined_by_votes = 150;
    int second_pass_reference_stride = 4;
    int second_pass_max_hypotheses = 500;
    int min_references = 300;
  };
  std::optional<FastSearch> fast_search;

  int threads = 0;  // 0 = all cores; results do not depend on it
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
  // came close in the conflict (DetectConfig::max_alternatives): a rod with its
  // collar at the other end, a disc flipped over. Poses turned by more than
  // cluster_rotation_deg from this one and from each other, best first. Pick
  // planning wants a jaw grasp to clear the part under each of them.
  std::vector<Pose3d> alternatives;
};

struct DetectTimings {
  double preprocess_ms = 0, voting_ms = 0, clustering_ms = 0, verification_ms = 0, icp_ms = 0, total_ms = 0;
  double near_symmetry_ms = 0;  // ResolveNearSymmetries over all instances (part of total_ms)
  double plates_ms = 0;         // SearchPlatesOnSupport over the plate-like models (part of total_ms)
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
  std::optional<SupportPlane> support_plane;  // found without an ROI box (DetectConfig::support_plane_min_fraction)
  int other_planes = 0;  // further planes kept out of the voting (DetectConfig::max_other_planes)
  std::vector<std::string> warnings;  // data, not log lines (e.g. "ROI holds only 12 valid points")
  // The fast search ran (DetectConfig::fast_search asked for it and the
  // reference budget left it something to save).
  bool fast_search = false;
};

// ---------------------------------------------------------------------------
// Step functions. Each is usable on its own; Detect() chains them.

// Scene after preprocessing: the subsampled points used for voting, and for
// the organized path the per-pixel data used by verification and ICP.
struct ScenePoints {
  std::vector<Vec3f> positions;    // camera frame, mm
  std::vector<Vec3f> normals;      // unit, towards the camera
  std::vector<std::uint8_t> edge;  // 1 where the sample lies on a depth discontinuity
  // Unit direction towards the sensor (camera frame). Organized input: -z at
  // the optical axis; clouds: the mean normal (scan normals face the sensor).
  Vec3f towards_sensor = -Vec3f::UnitZ();
  std::size_t size() const { return positions.size(); }
};
struct OrganizedScene {
  CameraIntrinsics K;
  DepthImage depth;            // the full input depth (mm, 0 = none); verification sees all of it
  Image<Vec3f> points;         // back-projected depth, NaN where invalid
  Image<Vec3f> normals;        // per-pixel normals towards the camera, NaN where unknown
  Mask roi;                    // 255 inside the ROI with valid depth
  // 255 inside the ROI box (depth band ignored) with valid depth. Scene
  // pixels outside it (the floor under the box, the walls) explain a model
  // point in verification with DetectConfig::outside_box_weight only (ICP
  // still aligns with them: a part lying on the floor touches it); normals are
  // estimated inside it.
  Mask in_box;
  double median_depth_mm = 0;  // over the ROI
  // Pixel size of the cells verification claims (VerifyResult::claimed). One
  // size for all the models of a Detect call (their smallest sampling step),
  // so that the claims of different parts index the same cells in the
  // overlap suppression; 0 = from the verified model's own sampling step.
  int claim_cell_px = 0;
};
struct PreparedScene {
  ScenePoints samples;
  std::optional<OrganizedScene> organized;  // set for depth-image input
  std::vector<std::string> warnings;
};

// ROI mask over a depth image: valid depth inside the depth band and the box.
// Rows on up to `threads` threads (0 = all cores); the mask does not depend on it.
Mask SelectRoi(const DepthImage& depth, const CameraIntrinsics& K, const DetectRoi& roi, int threads = 1);
// ROI filter over an unorganized cloud (keeps normals aligned).
PointCloud SelectRoi(const PointCloud& cloud, const DetectRoi& roi);

// Per-pixel normals from the organized depth (4 cross products of differences
// at `radius_mm` physical radius, neighbours across depth jumps skipped),
// oriented towards the camera. `edge` is set to 255 where a neighbour within
// the radius is missing or across a jump. Rows on up to `threads` threads.
void EstimateOrganizedNormals(const Image<Vec3f>& points, const Mask& roi, const CameraIntrinsics& K,
                              double radius_mm, double jump_mm, Image<Vec3f>& normals, Mask& edge, int threads = 1);

// Normals for an unorganized cloud by PCA over the k nearest neighbours,
// oriented towards `viewpoint`.
std::vector<Vec3f> EstimateCloudNormals(const std::vector<Vec3f>& points, int k, const Vec3f& viewpoint,
                                        int threads);

// Voxel subsampling keeping one sample per (voxel, normal cluster): the mean
// position and mean normal of the points of the cluster (Vidal 2018). Points
// with a NaN normal are skipped. `edge` (may be empty) marks input points on
// discontinuities; a sample is an edge sample when most of its points are.
// Output order depends only on the input order.
ScenePoints VoxelSubsample(const std::vector<Vec3f>& points, const std::vector<Vec3f>& normals,
                           const std::vector<std::uint8_t>& edge, double voxel_mm, double normal_split_deg);

// The whole preprocessing: ROI, normals, subsampling at `step_mm`. Throws
// InputError for a scene without input, intrinsics that do not match the image
// size, or no valid depth in the ROI.
PreparedScene PrepareScene(const DetectScene& scene, const DetectRoi& roi, double step_mm, const DetectConfig& config);

// How parallel to a plane a sample's normal must be to count as the plane's:
// within support_plane_normal_deg, or within the scatter that the sensor's
// noise (DetectConfig::depth_noise_mm) gives a normal estimated over the
// normal radius (r = normal_radius_rel steps) when wider: atan(1.5 sigma /
// r), degrees. On a simulated Kinect bin floor (sigma 2 mm, r 2.6 mm) the
// floor's normals lie 28 deg off its plane's at the median and 45 deg at the
// 90th percentile, and the fixed 25 deg held 14 % of the samples where the
// floor covers 56 %: the floor was not found, it voted, and tees sunk into it
// outnumbered the real ones two to one.
double SupportPlaneNormalDeg(double step_mm, const DetectConfig& config);
// The distance band of a support or kept-out plane: support_plane_margin_rel
// sampling steps, or 1.5 sigma of the sensor's noise where that is wider.
double SupportPlaneMargin(double step_mm, const DetectConfig& config);

// The dominant plane of the samples by RANSAC (planes along a sample's normal,
// and through three samples, whose normal does not scatter with the noise)
// and a least-squares refit: samples within SupportPlaneMargin of it with
// normals within SupportPlaneNormalDeg. nullopt when disabled, or when it
// holds fewer than config.support_plane_min_fraction of the samples or covers
// less than min_area_mm2. Deterministic.
std::optional<SupportPlane> FindSupportPlane(const ScenePoints& samples, double step_mm, double min_area_mm2,
                                             const DetectConfig& config);
// The samples not on the plane (the voting scene).
ScenePoints WithoutPlane(const ScenePoints& samples, const SupportPlane& plane);
// Marks the pixels within margin_mm of the plane as outside the ROI box: like
// a bin floor under the box's floor margin, they explain a model point with
// DetectConfig::outside_box_weight only and claim nothing.
void ExcludePlaneFromBox(OrganizedScene& scene, const SupportPlane& plane, double margin_mm);

// A pose candidate from one vote peak.
struct PoseHypothesis {
  Pose3f T_camera_object = Pose3f::Identity();
  float votes = 0;
  std::uint32_t reference = 0;  // scene sample index of the reference point
};

// Drost voting with Hinterstoisser/Vidal improvements. Pairs only within the
// model's maximum feature distance (through a uniform grid); every
// config.reference_stride-th sample is a reference point. The hypothesis list
// is ordered by reference point, then peak rank: independent of the threads.
// Work counters of one VotePairs call (for benchmarks and tuning).
struct VoteStats {
  std::uint64_t references = 0;  // reference points that voted (after edge / planar skips)
  std::uint64_t pairs = 0;       // scene pairs within the model's feature distance
  std::uint64_t lookups = 0;     // non-empty, non-duplicate table keys visited
  std::uint64_t votes = 0;       // accumulator increments
};
std::vector<PoseHypothesis> VotePairs(const ScenePoints& scene, const PartModel& model, const DetectConfig& config,
                                      VoteStats* stats = nullptr);
// The step (mm) the model's PPF table was built at, and the scene is voted
// at: its sampling step, or a coarser one (TrainConfig::voting_step_factor).
double VotingStep(const PartModel& model);

struct PoseCluster {
  Pose3d T_camera_object = Pose3d::Identity();  // vote-weighted mean of the members (symmetry-aligned)
  double votes = 0;                             // summed member votes
  int members = 0;
};

// Greedy clustering (Drost 2010 §3.4): hypotheses in decreasing vote order
// join the first cluster whose seed is within the translation threshold (of
// the model centre) and rotation threshold (minimised over the symmetries).
// Clusters are returned by decreasing summed votes.
std::vector<PoseCluster> ClusterPoses(const std::vector<PoseHypothesis>& hypotheses, const PartModel& model,
                                      const DetectConfig& config);

// Hypothesis verification against the scene.
struct VerifyResult {
  double score = 0;
  double visible_fraction = 0;
  double free_space_violation = 0;
  double occluded_fraction = 0;  // expected points with the scene nearer than the surface (organized path)
  bool outline_flush = false;  // rejected: the scene continues flush past the outline (organized path)
  int expected = 0;   // model points expected visible (self-occlusion, inside the image, with depth)
  int explained = 0;  // of those, explained by the scene
  std::vector<std::uint32_t> claimed;  // organized: pixel indices explained; cloud: scene sample indices
};
// Organized path: projects the model points visible from the nearest trained
// view into the depth image. Explained: |z_scene - z_model| <= tol and normals
// agree; free-space violation: scene farther than z_model + tol; nearer:
// occluded (neutral); no depth: ignored.
VerifyResult VerifyOrganized(const OrganizedScene& scene, const PartModel& model, const Pose3d& T_camera_object,
                             const DetectConfig& config);

// The depth contrast along a pose's outline in the image: the model's
// silhouette is rasterised in cells of about 1.5 sampling steps; at each
// outline cell where a face is seen (not edge-on) and the scene shows it, the
// measured depth two cells outside is compared with that face's plane
// continued there: flush (within outline_flush_tolerance_rel steps), a step
// down to something farther, or nearer (an occluder or a taller neighbour).
struct OutlineContrast {
  int outline = 0;  // outline probes (cell, outward direction) in the image
  int flush = 0, step = 0, nearer = 0;
};
OutlineContrast MeasureOutlineContrast(const OrganizedScene& scene, const PartModel& model,
                                       const Pose3d& T_camera_object, const DetectConfig& config);

// A nearest-neighbour index over scene samples (for the cloud path). Borrows
// `points`, which must outlive it; const queries are thread-safe.
class SceneKdTree {
 public:
  explicit SceneKdTree(const std::vector<Vec3f>& points);
  ~SceneKdTree();
  SceneKdTree(const SceneKdTree&) = delete;
  SceneKdTree& operator=(const SceneKdTree&) = delete;
  // Index of the nearest point and its squared distance; false when empty.
  bool Nearest(const Vec3f& q, std::uint32_t& index, float& dist2) const;

 private:
  struct Impl;
  Impl* impl_;
};
// Cloud path: explained when the nearest scene sample is within tol and the
// normals agree; no free-space test (no sensor model for a bare cloud).
// Visibility uses scene.towards_sensor as the direction to the camera.
VerifyResult VerifyCloud(const ScenePoints& scene, const SceneKdTree& tree, const PartModel& model,
                         const Pose3d& T_camera_object, const DetectConfig& config);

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

// A verified instance and the scene points it explains (for NMS).
struct Candidate {
  Detection detection;
  std::vector<std::uint32_t> claimed;
  // Order of conflict resolution, higher first; negative = detection.score.
  // Detect() uses NetExplained at a finer tolerance, which separates a pose
  // from a near-miss (e.g. a plate-like part flipped over) that the coarse
  // score ties.
  double rank = -1;
  // Search pass that produced it (DetectConfig::second_pass). The conflicts
  // go to the earlier pass first: the second pass adds instances where the
  // first found none and does not trade one of its instances for another
  // reading of the same points (a rod end for end ranks about equal).
  int pass = 0;
};
// The clusters refined (indices, ascending) given their clustered poses'
// verification, clusters ordered by votes: all of them, or with
// DetectConfig::refined_clusters the first refined_by_votes and the
// refined_clusters best scores.
std::vector<std::uint32_t> ScreenClusters(const std::vector<VerifyResult>& at_coarse, const DetectConfig& config);
// The conflict rank of a verified pose: the model points it explains less
// config.free_space_weight times those behind which the scene is seen. Unlike
// the score, a fraction of the points expected visible, it does not favour a
// pose that hides part of the model: a disc flipped over, hub down into the
// pile, expects only its plate and explains all of it, but leaves the real
// hub's points unexplained.
double NetExplained(const VerifyResult& v, const DetectConfig& config);
// Non-maximum suppression by claimed scene points across all models: in
// decreasing rank order (Candidate::rank, else score), an instance is dropped
// when one accepted instance already claims more than config.max_overlap of
// its points, or when its unclaimed points are under half of them or would
// score under config.min_score alone; survivors claim theirs. inlier_count
// becomes the number of points it claims first. A candidate dropped for one
// instance of its part, verified and within config.alternative_rank_fraction
// of its rank, becomes one of its alternatives when turned more than
// cluster_rotation_deg from it and from those already kept (every such one:
// Detect() then drops the symmetric equivalents and keeps max_alternatives;
// none when that is 0). Sorted by score, best first.
std::vector<Detection> SuppressOverlaps(std::vector<Candidate> candidates, const DetectConfig& config);

// How a pose's rendered depth (the model mesh) agrees with the measured depth
// inside its silhouette (pixels whose four neighbours are rendered at about
// the same depth: not the outline, not the pose's own depth steps): pixels
// with a measurement within the tolerance (explained), each weighted by how
// close (fit: 1 - (residual / tolerance)^2, summed), and farther than it
// (violated: the scene seen through the part). The weights make a step
// smaller than the tolerance count: a rod's 4 mm collar at a 4.5 mm tolerance.
struct DepthAgreement {
  int silhouette = 0, explained = 0, violated = 0;  // silhouette: the pixels counted (inside the outline)
  double fit = 0;
  double noise_mm = 0;  // first pose only: robust per-pixel spread of its residuals (1.4826 MAD)
  double Net(double free_space_weight) const;  // fit - free_space_weight * violated
};
// For each pose; all zero for a model without a mesh.
// A pixel counts as violated when the scene lies farther than
// max(tolerance_mm, violation_sigmas x the first pose's noise_mm) behind the
// surface (violation_sigmas <= 0: tolerance_mm), so that sensor noise alone
// does not put a pose's pixels "behind" it.
std::vector<DepthAgreement> MeasureDepthAgreement(const OrganizedScene& scene, const PartModel& model,
                                                  const std::vector<Pose3d>& poses, double tolerance_mm,
                                                  double violation_sigmas = 0);


// The ROI box's floor, the box face farthest from the camera: the unit
// normal `up` towards the camera (into the box), up . x = offset on it, and
// the box axis it is normal to.
struct Floor3d {
  Vec3d up = Vec3d::Zero();
  double offset = 0;
  int axis = 2;
};
std::optional<Floor3d> RoiSupport(const DetectRoi& roi);

// Replaces d's pose by the reading that agrees best with the measured depth
// (DetectConfig::resolve_near_symmetries) among d's pose and d's pose turned
// by each of model.near_symmetries, refined. With a support (the floor or
// table the parts lie on), readings whose surface reaches more than
// config.max_floor_penetration_rel x the diameter below it are impossible:
// they are not taken, and d's pose, when it is one, gives way to the best
// possible reading without the margin. The pose replaced becomes d's first
// alternative (none when config.max_alternatives is 0 or less; at most that
// many in all). Returns whether it changed.
bool ResolveNearSymmetries(const OrganizedScene& scene, const PartModel& model, Detection& d, const DetectConfig& config,
                           const std::optional<Floor3d>& support = std::nullopt);

// The ROI with its box reaching down to the support
// (DetectRoi::support_below_box_mm); the ROI itself when that is 0.
DetectRoi SupportBandRoi(const DetectRoi& roi);

// A part resting on the support under the ROI box (DetectConfig::
// support_height_refine): its top faces are fitted again, as one translation
// along the support's normal (`support`: the support itself, not the box's
// floor, which lies box_above_support_mm above it), to every measured pixel
// they cover, box or not. Pixels count when all four neighbours about 3 mm
// (1-3 pixels) away lie above half the sample's height (not the floor beside the part),
// with a Tukey kernel of min(icp_tukey_rel steps, 0.6 x the sample's height).
// It runs when at least support_height_min_under_fraction of the visible
// samples fall on measured pixels outside the box (in_box), which ICP could
// not use. The move is kept when the verification score (the pixels under
// the box counted in full, for both poses) stays at min_score and within
// support_height_score_tolerance of before, and the part's lowest
// point ends within half the kernel of the support (resting on it, not on
// another part); d's pose and scores are updated then. Plate-like parts are left to SearchPlatesOnSupport. Returns the shift
// along support.up (mm), 0 when nothing moved.
double RefineHeightOnSupport(const OrganizedScene& scene, const PartModel& model, const Floor3d& support,
                             double box_above_support_mm, Detection& d, const DetectConfig& config);

// A plane parts lie on: the support frame's z is its normal towards the
// camera, its origin on it; parts are searched within half_extent_mm of
// the origin along x and y (0: wherever the plane is measured).
struct PlateSupport {
  Pose3d T_camera_support = Pose3d::Identity();
  Eigen::Vector2d half_extent_mm = Eigen::Vector2d::Zero();
};
// Plate-like parts lying flat on the support (DetectConfig::plates_on_support):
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
// config.max_overlap; best first. visible_fraction is the coverage,
// icp_rms_mm the RMS of the inside heights about the thickness, vote_score 0.
// Seeds within a quarter of the diameter of a `known` position (camera
// frame: instances found already, well verified) are not refined.
std::vector<Detection> SearchPlatesOnSupport(const OrganizedScene& scene, const PartModel& model, int model_index,
                                             const PlateSupport& support, const DetectRoi& roi,
                                             const DetectConfig& config, const std::vector<Vec3d>& known = {});

// The fast search (DetectConfig::fast_search): `base` with a coarse first
// pass and a dense second one. The first pass votes with every 24th scene
// sample and refines only its 200 best clusters by their unrefined score and
// the 150 with the most votes of at most 500; the second pass searches the
// samples that leaves unexplained with every 4th, 500 clusters. A pass with
// fewer than 300 references votes at the stride that gives that many (a
// single part, a nearly empty bin). On a scene the reference budget would
// thin at stride 24 anyway (a whole frame), and where the second pass does
// not run (DetectConfig::fast_search), `base`'s own search runs. On the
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

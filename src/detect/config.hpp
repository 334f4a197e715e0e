#pragma once
// The one configuration of detection (DetectConfig); see detect.hpp for the stages.

#include <optional>

#include "core/types.hpp"

namespace binpick {

// All detection parameters, one sub-struct per stage. Defaults live here and nowhere else; the measurements behind
// them are in docs/experiments/config-history.md. Suffixes: "_rel" is a multiple of the model's sampling step (the
// finest step of the models searched together), "_diam" of the model's diameter ("_diam2" of its square), "_mm"
// millimetres, "_deg" degrees, "_px" pixels, "_fraction" a share in [0, 1].
struct DetectConfig {
  // The depth sensor's noise, 1 sigma, mm; the noise-aware tolerances scale with it. < 0: measured on the depth image
  // (EstimateDepthNoise over the ROI; 0 for a cloud); 0: an ideal sensor. DetectResult::depth_noise_mm reports it.
  double depth_noise_mm = -1;
  // Verification score in [0, 1] an instance needs after refinement, and in the overlap suppression also on the scene
  // points no accepted instance explains (score x fresh fraction). Higher: fewer false detections, fewer found.
  double min_score = 0.6;

  // --- Preprocessing (000/001 voxel filter; Vidal 2018 normal clustering) ---
  // PrepareScene: the ROI, normals and the voxel subsampling of the scene.
  struct Scene {
    // Scene voxel size, _rel (1 = the step the model was trained with). Higher: fewer samples, faster, less detail.
    double sampling_rel = 1.0;
    // Radius of the organized neighbourhood the cross-product normal is taken over, _rel. Higher: smoother normals,
    // rounder edges.
    double normal_radius_rel = 1.0;
    // A neighbour more than this x the normal radius away in depth is across a discontinuity (3 admits slopes up to
    // ~70 deg). Lower: more edge points, no normals on steep faces.
    double depth_jump_rel = 3.0;
    // Points in one voxel whose normals differ by more than this, degrees, stay separate samples (keeps edges and
    // corners). Lower: more samples along edges.
    double voxel_normal_split_deg = 30.0;
  } scene;

  // --- Planes kept out of the voting ---
  // KeepPlanesOut, without an ROI box only (with one, its floor margin does this): the support plane and other large
  // planes neither vote nor pair (a flat face matches any patch of a floor); they stay in verification and ICP, where
  // they explain as the floor under a box does (verify.outside_box_weight, no claims).
  struct Planes {
    // Share of the samples a plane needs to be the support; 0 = no plane kept out (nor the others). Higher: a floor
    // seen only in part votes again.
    double support_min_fraction = 0.15;
    // Distance band of a plane, _rel, or 1.5 sigma of depth noise where wider (SupportPlaneMargin). Higher: more of a
    // noisy floor kept out, and the lowest samples of the parts on it.
    double margin_rel = 1.0;
    // Normals within this of the plane's, degrees, or the noise's scatter where wider (SupportPlaneNormalDeg). Higher:
    // more of a noisy plane kept out, and part faces parallel to it.
    double normal_deg = 25.0;
    // Area a kept-out plane needs, _diam2 of the largest model (a large flat part filling the view is not a support).
    double min_area_diam2 = 4.0;
    // Further planes of that area kept out after the support (bin walls seen by a tilted camera), each its largest
    // piece connected at 1.5 steps; a plane whose piece is too small is passed over. 0 = the support only.
    int max_others = 3;
  } planes;

  // --- Voting (Drost 2010 §3.3; Hinterstoisser 2016; Vidal 2018) ---
  // VotePairs: reference points of the voting scene (the scene at the model's VotingStep) vote for poses.
  struct Vote {
    // Every k-th voting sample is a reference point (Drost 2010: 5). Lower: more instances found, slower voting.
    int reference_stride = 10;
    // At most this many reference points per model and pass (0 = no limit); beyond it the strided references are
    // thinned further, so the voting time stops growing with the scene's area. Lower: faster on whole frames, misses
    // parts.
    int max_references = 3000;
    // At least this many reference points per model and pass (0 = no minimum): a scene with fewer than reference_stride
    // x min_references samples (one part, a nearly empty bin) votes at the stride that gives this many.
    int min_references = 0;
    // Alpha (rotation about the normal) bins over 2 pi (Drost: 30).
    int alpha_bins = 30;
    // A feature within this fraction of a bin of a quantisation boundary also votes with the nearer neighbouring bin,
    // in [0, 0.5]; 0 = no spreading. Each spread dimension doubles a pair's lookups: higher finds more, votes slower.
    double spread_fraction = 0.25;
    // Repeated votes of one (feature key, scene alpha bin) for one reference point count once (Hinterstoisser 2016).
    bool suppress_duplicate_votes = true;
    // Peaks kept per reference point, and the fraction of its best peak a further one needs. More / lower: more
    // hypotheses to cluster, slower.
    int peaks_per_reference = 3;
    double peak_ratio = 0.8;
    // Reference points on a depth discontinuity are skipped (unreliable normals).
    bool skip_edge_references = true;
    // A key with more model entries than this (pairs on flat patches) votes through every s-th with weight s, s =
    // ceil(entries / cap): bounded cost per pair, the same expected votes. Lower: faster, noisier votes.
    int max_key_entries = 256;
    // A reference point is skipped when at least this fraction of its neighbours lie in its tangent plane with a
    // parallel normal (both within planar_angle_deg): a flat floor or wall cannot localise a part. 1 = off; plate-like
    // parts are exempt. Lower: fewer floor fits, fewer references on flat-faced parts.
    double planar_reference_fraction = 0.9;
    double planar_angle_deg = 25.0;
  } vote;

  // --- Clustering (Drost 2010 §3.4; 000 §III-B; 001 §3.2) ---
  // ClusterPoses joins the voted poses; ScreenClusters picks those refined.
  struct Cluster {
    // Translation threshold of the object centre, _diam. Higher: fewer, coarser clusters.
    double translation_diam = 0.1;
    // Rotation threshold, degrees (minimised over the model's symmetries).
    double rotation_deg = 30.0;
    // Clusters refined (ICP) and verified per model, most votes first; each is refined before it is judged. Higher:
    // more of a full bin's partly covered parts found, slower.
    int max_hypotheses = 1000;
    // Screening: with more clusters than refined_clusters, every clustered pose is verified unrefined and only the best
    // refined_clusters by that score, plus the best refined_by_votes by votes, are refined. 0 = refine them all.
    int refined_clusters = 0;
    int refined_by_votes = 100;
  } cluster;

  // --- Verification (free-space aware; Hinterstoisser 2016 §3.5 spirit) ---
  // VerifyOrganized / VerifyCloud: the score of a pose from the model points expected visible.
  struct Verify {
    // Depth tolerance for a model point to count as explained, _rel. Higher: more explained, looser poses pass.
    double tolerance_rel = 1.5;
    // Maximum angle between model and scene normal for an explained point, degrees (organized path; ignored where the
    // scene has no normal).
    double normal_deg = 45.0;
    // score = (explained - free_space_weight x violations) / (expected - occlusion_credit x occluded), then scaled by
    // the coverage factor below. A violation (the scene seen behind the surface) cannot happen at the true pose.
    // free_space_weight: higher rejects poses laid across other surfaces, and true ones with mixed pixels at the rim.
    double free_space_weight = 2.0;
    // Share of an occluded point (something lies on top) not counted against the score, in [0, 1]; 0 = occluded points
    // count fully. Higher: covered parts pass, and poses hidden behind other surfaces too.
    double occlusion_credit = 0.5;
    // A model point is compared with its pixel and those within this radius, px (explained when any agrees; free space
    // only when all are farther): tolerance for a projection a pixel off.
    int pixel_radius = 1;
    // ... and within at least this radius, mm at the part's depth (at most 8 px): part, CAD and pose agree laterally to
    // about a millimetre whatever the pixel size. Matters for high-resolution sensors.
    double pixel_radius_min_mm = 1.0;
    // Weight of a model point explained only by pixels outside the ROI box (the bin floor under its floor margin), in
    // [0, 1]; 0 = they explain nothing. Higher: thin parts lying on the floor pass, and floor fits too.
    double outside_box_weight = 0.1;
    // Expected-visible model points a hypothesis needs to be scored at all.
    int min_expected_points = 20;
    // ... and this fraction of the median count visible from the trained views (a plate seen edge-on is too little).
    double min_expected_view_fraction = 0.25;
    // ... and this fraction of the model points facing the camera on measured pixels (organized path).
    double min_measured_fraction = 0.5;
    // The score is scaled by min(1, measured / (full_coverage_fraction x facing)): a pose partly off the image or on
    // unmeasured pixels ranks below one seen whole. At or below min_measured_fraction = off.
    double full_coverage_fraction = 0.75;
    // Model points seen at more than this angle between normal and viewing ray, degrees, are not scored (silhouette
    // rims may show the background even at the true pose).
    double max_incidence_deg = 75.0;

    // A pose whose faces the scene continues flush (the face's plane extended) past more than this fraction of its
    // judged outline is rejected: a face laid into a larger surface (a ring fitted into the floor). Needs
    // min_outline_probes judged probes and a quarter of the outline; parts thinner than twice the tolerance are
    // exempt. 1 = off. Lower: more faces laid into the floor rejected, and real parts lying level with a neighbour.
    double max_flush_outline_fraction = 0.8;
    // The flush tolerance: the larger of outline_flush_tolerance_rel steps and outline_flush_noise_sigmas x
    // depth_noise_mm. Higher: more poses judged flush.
    double outline_flush_tolerance_rel = 0.75;
    double outline_flush_noise_sigmas = 1.5;
    int min_outline_probes = 8;
  } verify;

  // --- Refinement (point-to-plane ICP, robust kernel) ---
  // RefineIcpOrganized / RefineIcpCloud, run on every cluster refined.
  struct Refine {
    // ICP iterations. Higher: closer convergence, slower.
    int iterations = 12;
    // Association distance, _rel: max_distance_rel at the first iteration, shrinking to final_distance_rel.
    double max_distance_rel = 3.0;
    double final_distance_rel = 1.0;
    // Tukey biweight scale, _rel. Lower: more robust to clutter, pulls in less from far off.
    double tukey_rel = 1.5;
    // The pre-ICP pose is kept when ICP lowers the verification score by more than this (small drops are count noise).
    double score_tolerance = 0.02;

    // A refined pose whose model surface lies more than this _diam below the floor (the ROI box's far face, or the
    // support plane without a box) is rejected (a plate flipped into the floor, a part sunk into it). 0 = off.
    double max_floor_penetration_diam = 0.15;
  } refine;

  // --- Multiple instances (NMS by claimed scene points) ---
  // SuppressOverlaps: one instance per claimed piece of scene.
  struct Conflicts {
    // An instance is dropped when more than this fraction of the scene points it explains are claimed by one better
    // instance (any model); see SuppressOverlaps for the other rules. Higher: touching parts kept, and duplicates.
    double max_overlap = 0.3;
    // Instances returned at most (all models together); 0 = no limit.
    int max_instances = 0;
    // A dropped candidate of the same part is kept as a Detection::alternatives entry when its conflict rank is at
    // least this fraction of the instance's; at most max_alternatives of them (0 = none).
    double alternative_rank_fraction = 0.8;
    int max_alternatives = 3;
  } conflicts;

  // --- Second pass (detect, remove what is explained, detect again) ---
  // The scene samples the instances found explain are removed and the rest searched again; both passes' candidates
  // then go through SuppressOverlaps together, the first pass's first. Not run for plate-like parts.
  struct SecondPass {
    // Off: one pass. On: more of a full bin's partly covered parts found, a few more false detections and time.
    bool enabled = true;
    // Clusters refined per model in the second pass (its cluster.max_hypotheses).
    int max_hypotheses = 300;
    // The claimed cells removed are grown by this many cells, in [0, 8]. Higher: less of the found parts' rims voted.
    int grow_cells = 1;
    // Runs when the samples left (those within 2.5 sigma of depth noise of a kept-out plane not counted) are at most
    // this fraction of those voted, or in a depth image when the first pass found two instances of one part or more.
    double max_rest_fraction = 0.5;
  } second_pass;

  // --- Near-symmetric readings (organized path, models with a mesh) ---
  // ResolveNearSymmetries: each instance against its readings under PartModel::near_symmetries (a rod end for end, a
  // disc face down), each refined by ICP; the reading whose rendered depth agrees better (DepthAgreement) replaces it.
  struct NearSymmetry {
    bool enabled = true;
    // Only readings scoring at least min_score and this fraction of the instance's score are rendered. Lower: more
    // flips caught, more rendering.
    double min_score_fraction = 0.7;
    // A pixel agrees within rms_factor x the instance's ICP RMS, at most max_tolerance_rel steps. Lower: quantised
    // depth puts true pixels "behind" and flips stay.
    double rms_factor = 3.5;
    double max_tolerance_rel = 1.0;
    // Weight of a pixel seen behind a reading against the explained ones (outline and own depth steps not counted).
    double free_space_weight = 1.0;
    // A reading replaces the instance when it leads by this fraction of the instance's counted pixels (at least 3).
    double margin = 0.02;
    // A pixel counts as seen behind only beyond this many sigmas of the per-pixel noise (DepthAgreement::noise_mm)
    // when that exceeds the tolerance. Lower: noisy sensors let readings with parts hidden win.
    double violation_sigmas = 3.0;
  } near_symmetry;

  // --- Parts resting on the support under the ROI box ---
  // RefineHeightOnSupport: a part whose top lies inside the box's floor margin (DetectRoi::support_below_box_mm) reads
  // high by about a noise sigma; its top faces are fitted again, as one move along the support's normal.
  struct SupportHeight {
    bool enabled = true;
    // Runs for instances with at least this fraction of their visible samples on pixels outside the box.
    double min_under_fraction = 0.3;
    // Top faces: those within this of the support's normal, degrees.
    double max_tilt_deg = 30;
    // Pixels needed under the top faces inside the part's image.
    int min_pixels = 12;
    // The move is kept unless the verification score (pixels under the box counted in full, for both poses) drops by
    // more than this; the moved instance's score is that judgement.
    double score_tolerance = 0.05;
  } support_height;

  // --- Plates lying on the support (a card on the bin floor) ---
  // SearchPlatesOnSupport: a plate-like part lying flat is within the noise of the support; its footprint in the
  // heights above the support is matched instead. Needs a support (the box floor or a support plane), depth images.
  struct Plates {
    bool enabled = true;
    // Heights more than the plate's thickness plus this many steps above the support are an occluder, not the plate.
    double tall_rel = 1.5;
    // Pixels more than this many steps below the support (a hole, a gap at a wall) are not used.
    double below_support_rel = 1.0;
    // Pixels within this of the outline, px at the support's depth, are not judged. Higher: the pixels next to the
    // outline, where the pose is told, are lost and yaw errors grow.
    double outline_margin_px = 0.5;
    // Coarse peaks refined: those reaching seed_fraction x min_score, at most max_seeds, best first, in batches (a peak
    // inside a plate already found is skipped). More seeds: more time.

    double seed_fraction = 0.5;
    int max_seeds = 64;
    // Voted instances of the part scoring at least this are not searched again on the support; one scoring less may be
    // replaced by a better plate reading.
    double known_score = 0.9;
  } plates;

  // --- Fast search (WithFastSearch; CLI --fast) ---
  // PlanSearch: a coarse first pass with these settings in place of the ones above, then always a dense second pass
  // over what it leaves unexplained. Where vote.max_references thins the coarse references (a whole frame without a
  // bin ROI) it saves nothing, and the default search runs instead. Unset = the default search.
  struct FastSearch {
    // The coarse pass's vote.reference_stride, cluster.max_hypotheses, refined_clusters and refined_by_votes.
    int reference_stride = 24;
    int max_hypotheses = 500;
    int refined_clusters = 200;
    int refined_by_votes = 150;
    // The dense pass's vote.reference_stride and cluster.max_hypotheses.
    int second_pass_reference_stride = 4;
    int second_pass_max_hypotheses = 500;
    // Both passes' vote.min_references.
    int min_references = 300;
  };
  std::optional<FastSearch> fast_search;

  int threads = 0;  // 0 = all cores; results do not depend on it
};

}  // namespace binpick

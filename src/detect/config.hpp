#pragma once
// The one configuration of detection (DetectConfig); see detect.hpp for the stages.

#include <optional>

#include "core/types.hpp"

namespace binpick {

// All detection parameters, one sub-struct per stage. Defaults live here and
// nowhere else. Suffixes: "_rel" is a multiple of the model's sampling step
// (the finest step of the models searched together), "_diam" of the model's
// diameter ("_diam2" of its square), "_mm" millimetres, "_deg" degrees,
// "_px" pixels, "_fraction" a share in [0, 1].
struct DetectConfig {
  // The depth sensor's noise, 1 sigma in mm, that the noise-aware tolerances
  // follow (verify.outline_flush_noise_sigmas): < 0 measured on the depth image
  // (EstimateDepthNoise over the ROI; 0 for a cloud), 0 an ideal sensor.
  // DetectResult::depth_noise_mm reports the value used.
  double depth_noise_mm = -1;
  // Hypotheses with a score under this (after refinement) are rejected; in
  // the overlap suppression a hypothesis must also reach it on the scene
  // points no accepted instance explains (score x fresh fraction). Measured
  // on 3 x 24 simulated bins of 30 parts (bench/detect_stages, 2026-12-21):
  // 0.5 left 14 / 16 / 23 false detections, 0.6 leaves 6 / 11 / 18 for 2 / 0
  // / 5 fewer instances found; most false ones are wrong readings (a bracket
  // turned in its plane) that score 0.6-0.86 where the true pose scores 0.95+.
  double min_score = 0.6;

  // --- Preprocessing (000/001 voxel filter; Vidal 2018 normal clustering) ---
  struct Scene {
    // Scene voxel size relative to the model sampling step (1 = the step the
    // model was trained with). With several models, the smallest step is used.
    double sampling_rel = 1.0;
    // Normal radius relative to the sampling step (physical radius of the
    // organized neighbourhood used for the cross-product normal).
    double normal_radius_rel = 1.0;
    // A neighbour whose depth differs by more than this (relative to the normal
    // radius) is across a depth discontinuity (3 admits slopes up to ~70 deg).
    double depth_jump_rel = 3.0;
    // Points inside one voxel whose normals differ by more than this (degrees)
    // are kept as separate samples (Vidal 2018: keeps edges and corners).
    double voxel_normal_split_deg = 30.0;
  } scene;

  struct Planes {
    // Without an ROI box (a whole camera frame: a table, a bin floor seen
    // with everything around it) the dominant plane of the scene is found, and
    // its samples (within planes.margin_rel steps of it, or 1.5 sigma of
    // the sensor's noise where that is wider: SupportPlaneMargin; normals within
    // planes.normal_deg, or wider as the noise scatters them:
    // SupportPlaneNormalDeg) neither vote nor pair: a flat face matches any
    // patch of a floor, and such fits outvote the parts lying on it. They stay
    // in verification and ICP. Only a plane holding at least this fraction of
    // the samples and an area of planes.min_area_diam2 x the largest
    // model diameter squared counts (a large flat part filling the view is not
    // a support). Its pixels then explain as the floor under a bin ROI's
    // floor margin does (verify.outside_box_weight, no claims). 0 disables. With an
    // ROI box, the box floor margin does all this.
    double support_min_fraction = 0.15;
    double margin_rel = 1.0;
    double normal_deg = 25.0;
    double min_area_diam2 = 4.0;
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
    int max_others = 3;
  } planes;

  // --- Voting (Drost 2010 §3.3; Hinterstoisser 2016; Vidal 2018) ---
  struct Vote {
    // Every k-th sample of the voting scene (the scene resampled at the
    // model's voting step, VotingStep) is a reference point (Drost 2010 uses
    // 5). On the simulated 30-part bins (24 bins, 590 instances; BENCHMARKS.md)
    // 10 finds as many instances as 5 with spreading on, at half the voting
    // time.
    int reference_stride = 10;
    // At most this many reference points per model and pass (0: no limit).
    // Beyond it only every k-th of the strided references votes (k the
    // smallest that fits), so the voting time stops growing with the scene's
    // area. The simulated 30-part bins have at most ~1900 (untouched); a whole
    // 640 x 480 LM-O frame without an ROI has 11800 at the smallest model's
    // step, and at 3000 its 8 models take 5.4 instead of 12.3 s with the same
    // AR (at 2000 one of its five found objects is lost; BENCHMARKS.md).
    int max_references = 3000;
    // At least this many reference points per model and pass (0: no minimum):
    // a scene with fewer than vote.reference_stride x vote.min_references samples (a
    // single part, a bin nearly emptied) votes at the stride that gives this
    // many, which costs little there.
    int min_references = 0;
    // Alpha (rotation about the normal) bins over 2 pi (Drost: 30).
    int alpha_bins = 30;
    // Also vote with the neighbouring quantisation bin of each feature
    // dimension whose value lies within this fraction of a bin from the
    // boundary (only the nearer neighbour; Vidal 2018). 0 disables spreading.
    // Each spread dimension doubles a pair's lookups: 0 casts ~1/3 of the votes
    // of 0.25. On the simulated bins 0 with vote.reference_stride 5 finds as many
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
    // vote.planar_angle_deg): a flat floor or wall cannot localise a part. 1 disables.
    // Not applied to plate-like parts (thinner than two sampling steps).
    double planar_reference_fraction = 0.9;
    double planar_angle_deg = 25.0;
  } vote;

  // --- Clustering (Drost 2010 §3.4; 000 §III-B; 001 §3.2) ---
  struct Cluster {
    // Translation threshold relative to the model diameter (of the object centre).
    double translation_diam = 0.1;
    // Rotation threshold, degrees (minimised over the model's symmetries).
    double rotation_deg = 30.0;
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
    // an ICP run) and only the best cluster.refined_clusters by that score are refined,
    // together with the best cluster.refined_by_votes by votes. 0 refines them all.
    int refined_clusters = 0;
    int refined_by_votes = 100;
  } cluster;

  // --- Verification (free-space aware; Hinterstoisser 2016 §3.5 spirit) ---
  struct Verify {
    // Depth tolerance relative to the sampling step for a model point to count
    // as explained by the scene.
    double tolerance_rel = 1.5;
    // Maximum angle (degrees) between the model and scene normal for a point to
    // count as explained (organized path; ignored where the scene has no normal).
    double normal_deg = 45.0;
    // score = (explained - verify.free_space_weight * violations) /
    //         (expected - verify.occlusion_credit * occluded)
    // over the model points expected visible: explained (the scene shows the
    // surface there), violations (the scene is seen behind it: free space) and
    // occluded (the scene is nearer: something lies on top). An occluded point
    // counts only (1 - verify.occlusion_credit) against the score: in a bin most parts
    // are partly covered, yet a pose hidden almost entirely behind other
    // surfaces explains too little to pass. 0 = occluded points count fully.
    // A scene seen through the part cannot happen at the true pose (up to
    // mixed pixels at its rim), so a violation costs three explained points: a
    // pose with a sixth of its surface in free space cannot pass. The score is
    // then scaled by the planar-match and coverage factors (below).
    double free_space_weight = 2.0;
    double occlusion_credit = 0.5;
    // A model point is compared with the measured depth of its pixel and of the
    // pixels within this radius (explained when any agrees; free space only when
    // all are farther): tolerance for a projection off by a pixel.
    int pixel_radius = 1;
    // ... and within at least this many millimetres at the part's depth (up to
    // 8 pixels): the real part, its CAD model and the pose agree laterally to
    // about a millimetre, whatever the pixel size. At 640 x 480 and 1 m a pixel
    // is 1.7 mm and nothing changes; at 2 MP and 0.5 m (0.27 mm pixels) the CAD
    // rims of steel pins 6 mm across, a pixel off, fell on the floor beside
    // them for 10-20 % of their points, and the ROI on the WRS pin bin found 2
    // instances (27 with the millimetre).
    double pixel_radius_min_mm = 1.0;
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
    // The score is scaled by min(1, measured / (verify.full_coverage_fraction *
    // facing)): a pose whose facing surface falls partly outside the image or
    // on unmeasured pixels has less evidence than one seen whole and ranks
    // below it (on the LM-O frame, blob-shaped parts fitted at the image border
    // outranked the true pose). A value at or below verify.min_measured_fraction
    // disables it.
    double full_coverage_fraction = 0.75;
    // Model points seen at more than this angle between their normal and the
    // viewing ray (silhouette rims) are not scored: their pixel may show the
    // background even at the true pose.
    double max_incidence_deg = 75.0;

    // A pose whose faces the scene continues flush (within
    // verify.outline_flush_tolerance_rel steps, the face's plane extended) past more
    // than this fraction of its judged outline is rejected: a face laid into a
    // larger surface, e.g. a flat ring fitted into the floor it lies on, its
    // body hidden below. A real part ends in a depth step to what lies behind
    // it, or under a nearer neighbour (not judged). Needs verify.min_outline_probes
    // judged probes and a quarter of the outline; parts thinner than twice the
    // tolerance (a card) are exempt. 1 disables.
    // The tolerance is the larger of verify.outline_flush_tolerance_rel steps and
    // verify.outline_flush_noise_sigmas x depth_noise_mm: a probe's depth and the
    // face's plane each carry the sensor's noise and its quantisation.
    double max_flush_outline_fraction = 0.8;
    double outline_flush_tolerance_rel = 0.75;
    double outline_flush_noise_sigmas = 1.5;
    int min_outline_probes = 8;
  } verify;

  // --- Refinement (point-to-plane ICP, robust kernel) ---
  struct Refine {
    int iterations = 12;
    // Initial association distance relative to the sampling step; shrinks to
    // refine.final_distance_rel over the iterations.
    double max_distance_rel = 3.0;
    double final_distance_rel = 1.0;
    // Tukey biweight scale relative to the sampling step.
    double tukey_rel = 1.5;
    // ICP "worsened" the pose when the verification score drops by more than
    // this; the pre-ICP pose is kept then (small drops are count noise).
    double score_tolerance = 0.02;

    // With an ROI box, the box face farthest from the camera is a floor that no
    // part can reach through, without one the support plane (a table, a bin
    // floor seen whole): a refined pose whose model surface lies more than this
    // fraction of the diameter below it is rejected (a plate-like part flipped
    // over, its hidden side pushed into the bin floor; a tee fitted sunk into a
    // noisy Kinect floor, its top level with it). 0 disables.
    double max_floor_penetration_diam = 0.15;
  } refine;

  // --- Multiple instances (NMS by claimed scene points) ---
  struct Conflicts {
    // An instance is dropped when more than this fraction of the scene points
    // it explains are already claimed by one better instance (any model); see
    // SuppressOverlaps for the other rules.
    double max_overlap = 0.3;
    // Instances returned at most (all models together); 0 = no limit.
    int max_instances = 0;
    // A candidate of the same part dropped in favour of an instance is kept as
    // one of its Detection::alternatives when its conflict rank is at least this
    // fraction of the instance's; at most conflicts.max_alternatives (0 = none).
    double alternative_rank_fraction = 0.8;
    int max_alternatives = 3;
  } conflicts;

  // --- Second pass (detect, remove what is explained, detect again) ---
  struct SecondPass {
    // After the overlap suppression, the scene samples the instances found
    // explain (their claimed cells, grown by second_pass.grow_cells cells) are
    // removed and the rest is voted, clustered and refined again, the best
    // second_pass.max_hypotheses clusters per model; then all candidates of
    // both passes go through the overlap suppression together, the first
    // pass's first (Candidate::pass). In a full bin a partly covered part's
    // clusters rank behind those of its well-visible neighbours and fall past
    // cluster.max_hypotheses; without their pairs its own votes stand out. On the
    // simulated 30-part bins recall goes from 0.925 to 0.954 (seeds 1-4) and
    // from 0.927 to 0.959 (held-out seeds 5-8), with 1 and 2 false detections
    // more and about 3 % more time (BENCHMARKS.md). It runs when the samples
    // left are at most second_pass.max_rest_fraction of those voted (samples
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
    bool enabled = true;
    int max_hypotheses = 300;
    int grow_cells = 1;
    double max_rest_fraction = 0.5;
  } second_pass;

  // --- Near-symmetric readings (organized path, models with a mesh) ---
  struct NearSymmetry {
    // Each instance is compared pixel by pixel with its readings under the
    // model's near-symmetries (PartModel::near_symmetries: a rod end for end, a
    // disc face down, a tee rolled about its run), each refined by ICP
    // (ResolveNearSymmetries). The reading whose rendered depth agrees better
    // with the measured depth (DepthAgreement: pixels explained within
    // near_symmetry.rms_factor x the instance's ICP RMS, at most
    // near_symmetry.max_tolerance_rel steps, each weighted by its residual,
    // less near_symmetry.free_space_weight x those seen behind it; the
    // outline and the pose's own depth steps, where sensors mix depths, not
    // counted) replaces it when it leads by near_symmetry.margin of the
    // instance's counted pixels (at least 3). Only readings whose verification
    // score reaches min_score and near_symmetry.min_score_fraction of the
    // instance's are rendered (a tee rolled with its branch in empty space is
    // not: its mesh is the most expensive to render). On the simulated
    // 30-part bins (SEEDS=4) this takes the rod's symmetric-ADD p90 from 64 to
    // 14 mm (end-for-end flips) and the disc's from 31 to 8 mm (face down);
    // the tolerance matters: at 2.5 x RMS, capped at 0.75 steps, quantised
    // depth puts a sixth of a disc's pixels "behind" even at the true pose and
    // the flips stay. Pixels seen behind weigh like the explained ones here
    // (2 kept more flips: the rims of holes and hubs).
    bool enabled = true;
    double min_score_fraction = 0.7;
    double rms_factor = 3.5;
    double max_tolerance_rel = 1.0;
    double free_space_weight = 1.0;
    double margin = 0.02;
    // Pixels count as seen behind a reading only beyond this many times the
    // per-pixel noise (DepthAgreement::noise_mm) when that exceeds the
    // tolerance: the tolerance comes from the fit of voxel-averaged samples,
    // while single pixels of a Kinect-like sensor at 1 m scatter by about 2 mm
    // around a 1 mm bias, which put a quarter of a true tee's pixels "behind"
    // it and let readings with their branch hidden win.
    double violation_sigmas = 3.0;
  } near_symmetry;

  // --- Parts resting on the support under the ROI box ---
  struct SupportHeight {
    // The box starts DetectRoi::support_below_box_mm above the support, so the
    // floor's pixels neither vote nor get normals. A part whose top lies inside
    // that margin (a ring 8 mm thick under a box starting 8.6 mm up) is fitted
    // by ICP to the pixels that noise lifted into the box and reads high by
    // about a noise sigma. RefineHeightOnSupport fits its top faces again, as
    // one translation along the support's normal, to every pixel under them.
    // It runs for instances with at least support_height.min_under_fraction of
    // their visible samples on pixels outside the box; top faces are those within
    // support_height.max_tilt_deg of the support's normal; it needs
    // support_height.min_pixels pixels inside the part's image.
    bool enabled = true;
    double min_under_fraction = 0.3;
    double max_tilt_deg = 30;
    int min_pixels = 12;
    // The move is kept unless the verification score drops by more than this,
    // both poses judged with the pixels under the box counted in full (the fit
    // took the part's own top face there; verify.outside_box_weight would discount
    // it as floor once the part sits at its true height); the moved instance's
    // score is that judgement.
    double score_tolerance = 0.05;
  } support_height;

  // --- Plates lying on the support (a card on the bin floor) ---
  struct Plates {
    // A plate-like part (thinner than two sampling steps) lying flat on the
    // support is within the sensor's noise of it pixel by pixel: its samples
    // vote like the floor's and verification cannot tell it from the floor.
    // Its footprint can: over a few hundred pixels the mean height above the
    // support steps up by the plate's thickness inside the outline and back
    // down just outside it. With a support known (the ROI box's floor, see
    // DetectRoi::support_below_box_mm, or the support plane found without a
    // box), SearchPlatesOnSupport matches the footprint of each flat reading
    // over the heights above it. Organized (depth image) input only.
    bool enabled = true;
    // Heights more than the plate's thickness plus this many sampling steps
    // above the support are something else lying on it (an occluder).
    double tall_rel = 1.5;
    // Pixels more than this many steps below the support are not its surface
    // (a hole, a gap at a wall) and are not used.
    double below_support_rel = 1.0;
    // Points within this many pixels (at the support's depth) of the outline
    // are not judged, inside or on the ring: the outline's own pixels. The
    // pixels next to it are where the pose is told: at 1 px on the bench's half
    // resolution bins, cards were placed 3-10 deg off in yaw.
    double outline_margin_px = 0.5;
    // Coarse peaks refined: those reaching this fraction of min_score, at most
    // plates.max_seeds of them, best first, in batches; a peak inside a plate
    // found in an earlier batch is not refined. 200 seeds cost a 30-card bin
    // at 640x480 about 110 ms, 64 about 33 ms, for the same bench_pick picks.

    double seed_fraction = 0.5;
    int max_seeds = 64;
    // The voting's instances of the part scoring at least this are not
    // searched again on the support (a card in a pile, found by its faces);
    // one scoring less may be replaced by a better plate reading.
    double known_score = 0.9;
  } plates;

  // --- Fast search (WithFastSearch; CLI --fast) ---
  // A coarse first pass and a dense second one over what it leaves
  // unexplained, with these settings in place of the ones above, on a scene
  // whose references vote.max_references does not thin at the coarse stride
  // (a bin). On one that it does (a whole frame without a bin ROI: the LM-O
  // frame has about 4900 references at stride 24 against a budget of 3000)
  // the coarse pass votes with as many references as the default search and
  // saves no voting, while its screening loses parts (LM-O AR 0.353 against
  // 0.571), so the search configured above runs there. The plan is decided
  // before the search: the dense pass always follows the coarse one, over
  // all the coarse pass leaves unexplained (the whole scene where it found
  // nothing; the UWA parasaurolophus, which the coarse pass alone misses).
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

}  // namespace binpick

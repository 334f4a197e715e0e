#pragma once
// BOP19 evaluation of 6D localisation results (bop_toolkit's
// scripts/eval_bop19_pose.py with eval_calc_errors.py, eval_calc_scores.py,
// pose_matching.py and score.py):
//   1. per target (image, object): the inst_count top-scoring estimates;
//   2. per estimate: the error w.r.t. every GT instance of its object
//      (VSD, MSSD, MSPD; also ADD, ADI and the single-threshold VSD of
//      seed 002 for comparison with papers that report them);
//   3. per threshold setting: greedy matching of estimates (by decreasing
//      score) to valid GT whose error is below the threshold; recall = matched
//      valid GT / valid GT;
//   4. AR_VSD, AR_MSSD, AR_MSPD = mean recall over their grids,
//      AR = (AR_VSD + AR_MSSD + AR_MSPD) / 3.
// Errors are stored raw (mm, px, VSD fractions) per estimate so that reports
// can show them; normalisation happens at scoring time as in the toolkit.
#include <array>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "core/camera.hpp"
#include "core/image.hpp"
#include "core/mesh.hpp"
#include "core/progress.hpp"
#include "core/types.hpp"
#include "core/bop_types.hpp"

namespace binpick::eval {

// Start, start + step, ... up to `last` inclusive (numpy's arange(start, last + eps, step)).
std::vector<double> ThresholdRange(double start, double last, double step);

enum class Metric { kVsd, kMssd, kMspd, kAdd, kAdi, kVsdFixed };
inline constexpr int kMetricCount = 6;
const char* MetricName(Metric m);  // "vsd", "mssd", "mspd", "add", "adi", "vsd_fixed"

struct EvalConfig {
  // Which errors to compute. AR needs VSD, MSSD and MSPD.
  bool vsd = true, mssd = true, mspd = true;
  bool add = true, adi = true;
  bool vsd_fixed = true;  // the single-threshold VSD of seed 002

  // VSD of BOP19: delta (mm), taus as fractions of the diameter, thresholds of correctness.
  double vsd_delta_mm = 15.0;
  std::vector<double> vsd_taus = ThresholdRange(0.05, 0.5, 0.05);
  bool vsd_normalized_by_diameter = true;
  std::vector<double> vsd_correct_th = ThresholdRange(0.05, 0.5, 0.05);
  // Near clipping plane of the VSD renders (the toolkit's renderers use 100 mm).
  double render_z_near_mm = 100.0;

  // Single-threshold VSD (seed 002, after Hodan 2016): tau = delta = 30 mm (not normalised), theta = 0.5.
  double vsd_fixed_delta_mm = 30.0;
  double vsd_fixed_tau_mm = 30.0;
  double vsd_fixed_correct_th = 0.5;

  // MSSD thresholds: fractions of the diameter. MSPD thresholds: pixels at an
  // image width of 640 (errors are scaled by 640 / width before comparison).
  std::vector<double> mssd_correct_th = ThresholdRange(0.05, 0.5, 0.05);
  std::vector<double> mspd_correct_th_px = ThresholdRange(5.0, 50.0, 5.0);
  double max_sym_disc_step = 0.01;  // see SymmetryTransformations

  // ADD / ADI: correct when the error is below add_k * diameter.
  double add_k = 0.1;

  // Estimates evaluated per target: -1 = the target's inst_count (BOP19), 0 = all, N > 0 = top N.
  int n_top = -1;
  // A GT instance is a valid target when its object is a target of the image
  // and visib_fract >= visib_gt_min. A negative value selects instead the
  // inst_count most visible instances per target (the toolkit's default since 2023).
  double visib_gt_min = 0.1;

  int threads = 0;  // 0 = all cores; results do not depend on it
};

// ---- Inputs of the pure evaluation (the dataset reader fills them) ----

struct EvalObject {
  TriangleMesh mesh;         // the models_eval mesh (mm, object frame); vertices are the metric points
  BopModelInfo info;     // diameter and symmetries from models_info.json
};

struct EvalImage {
  CameraIntrinsics K;                      // with the image size
  DepthImage depth;                        // mm; needed for VSD only (empty otherwise)
  std::vector<BopGtInstance> gt;       // scene_gt order; gt_id = index
  std::vector<BopGtInfo> gt_info;      // same order as gt
};

struct EvalDataset {
  std::map<int, EvalObject> objects;                  // by obj_id
  std::map<std::pair<int, int>, EvalImage> images;    // by (scene_id, im_id); at least every target image
};

// ---- Result ----

// Errors of one estimate w.r.t. one GT instance of the same object (raw units).
struct GtErrors {
  int gt_id = -1;            // index into the image's scene_gt list
  double visib_fract = 0;
  std::vector<double> vsd;   // one per config.vsd_taus, in [0, 1]
  double vsd_fixed = 1;      // [0, 1]
  double mssd = 0;           // mm (inf when the bounding spheres do not overlap)
  double mspd = 0;           // px at the image's own width
  double add = 0, adi = 0;   // mm (inf when the bounding spheres do not overlap)
};

struct EstimateEval {
  int scene_id = 0, im_id = 0, obj_id = 0;
  std::size_t result_index = 0;   // row in the results vector
  double score = 0;
  double time_s = -1;
  std::vector<GtErrors> errors;   // one per GT of obj_id in the image, by gt_id
  // Per metric: the fraction of its threshold settings at which this estimate
  // was matched to a valid GT (1 = correct at every threshold); index by Metric.
  std::array<double, kMetricCount> matched_fraction{};
};

struct MetricScore {
  bool computed = false;
  double average_recall = 0;       // mean of `recalls`
  double average_precision = 0;    // mean over settings of matched estimates / judged estimates (see EvaluateBop)
  double judged_estimates = 0;     // mean over settings of the estimates judged for the precision
  std::vector<double> recalls;     // one per threshold setting (VSD: tau-major, then theta)
};

struct ObjectScore {
  int obj_id = 0;
  int targets = 0;                 // valid GT instances
  int estimates = 0;               // evaluated estimates (after the n_top selection)
  std::array<MetricScore, kMetricCount> metrics;  // per-object recall / precision, index by Metric
  double ar = 0;                   // (AR_VSD + AR_MSSD + AR_MSPD) / 3 for this object
  double mean_time_s = -1;         // mean time of the images with estimates of this object; -1 unknown
};

struct EvalResult {
  std::vector<EstimateEval> estimates;            // the evaluated estimates, in (scene, image, object, score) order
  std::array<MetricScore, kMetricCount> metrics;  // overall, index by Metric
  std::vector<ObjectScore> objects;               // every object with targets, by obj_id
  double ar = 0;                                  // BOP19 average recall
  int targets = 0;                                // valid GT instances
  int gt_count = 0;                               // GT instances in the target images
  double average_time_per_image_s = -1;           // -1 when the results have no times
  const MetricScore& Score(Metric m) const { return metrics[int(m)]; }
};

// Throws InputError when estimates of one image carry different times (BOP
// requires one time per image; inout.check_consistent_timings).
void CheckConsistentTimings(const std::vector<BopResult>& results);

// The pure evaluation: no I/O. Throws InputError when a target names an image
// or object that `dataset` lacks, or VSD is requested and an image has no depth.
// Precision judges the estimates that match a valid GT instance or none at
// all: one that matches only an instance of its object that is not a valid
// target (less visible than visib_gt_min, or past the inst_count most
// visible) found a real part recall does not ask for, and is left out.
// Recall and AR are as in the BOP toolkit.
EvalResult EvaluateBop(const EvalDataset& dataset, const std::vector<BopResult>& results,
                       const std::vector<BopTarget>& targets, const EvalConfig& config = {},
                       const ProgressFn& progress = {});

// ---- Dataset layer (reads files) ----

// Reads what EvaluateBop needs from a BOP dataset root: models_eval/ (else
// models/) with models_info.json, camera.json, and for every target image its
// scene_camera, scene_gt, scene_gt_info and (when config.vsd or vsd_fixed) the
// depth image. Only objects named by targets are loaded.
EvalDataset LoadEvalDataset(const std::string& dataset_root, const std::string& split,
                            const std::vector<BopTarget>& targets, const EvalConfig& config);

// eval_bop19_pose.py on a dataset root: LoadEvalDataset + EvaluateBop.
EvalResult EvaluateBop(const std::string& dataset_root, const std::string& split,
                       const std::vector<BopResult>& results, const std::vector<BopTarget>& targets,
                       const EvalConfig& config = {}, const ProgressFn& progress = {});

}  // namespace binpick::eval

#pragma once
// Pick metrics on BOP data with ground truth, for the picks written by
// `binpick pick --bop DIR --out picks.json` (cli/cmd_pick.cpp):
//   - top-1 pick correctness: the top-ranked pick of an image is within
//     ADI <= k * diameter (Hinterstoisser et al. 2012; symmetry-aware by
//     construction) of some GT instance of its object;
//   - occlusion-free precision, the "occlusion-free rate" of seed 003
//     (Table 7: true positives of unoccluded parts over all true positives):
//     of the picks the planner declared occlusion-free (occluded_fraction <=
//     declared_max_occlusion) whose pose is correct, the fraction whose
//     matched GT instance has visib_fract >= min_visib_fract. Picks with a
//     wrong pose have no GT to judge and count in `declared_wrong_pose` only.
// EvaluatePicks is pure; LoadPickMetricsDataset and ReadPickImages read files.
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>


#include "core/types.hpp"
#include "core/bop_types.hpp"

namespace binpick::eval {

struct PickMetricsConfig {
  double adi_k = 0.1;                    // correct when ADI <= adi_k * diameter
  double min_visib_fract = 0.95;         // a GT instance this visible is unoccluded
  double declared_max_occlusion = 0.05;  // a pick with occluded_fraction <= this was declared occlusion-free (PickConfig::max_occlusion)
};

// ---- Inputs -------------------------------------------------------------------

struct PickRecord {
  int obj_id = 0;
  double score = 0;
  double occluded_fraction = 0;
  int layer = 0;
  Pose3d T_camera_object = Pose3d::Identity();  // mm
};
struct PickImage {
  int scene_id = 0, im_id = 0;
  std::vector<PickRecord> picks;  // rank order, best first; empty = nothing pickable
  double time_ms = -1;            // -1 when unknown
};

struct PickMetricsObject {
  std::vector<Vec3f> points;  // model points (object frame, mm): the mesh vertices
  double diameter = 0;        // mm, models_info.json
};
struct PickMetricsImage {
  std::vector<BopGtInstance> gt;
  std::vector<BopGtInfo> gt_info;  // same order as gt
};
struct PickMetricsDataset {
  std::map<int, PickMetricsObject> objects;                 // by obj_id
  std::map<std::pair<int, int>, PickMetricsImage> images;   // by (scene_id, im_id)
};

// ---- Result -------------------------------------------------------------------

struct PickJudged {
  int scene_id = 0, im_id = 0, rank = 0;  // rank 0 = the top pick
  int obj_id = 0;
  int gt_id = -1;            // GT of obj_id with the smallest ADI; -1 when the image has none
  double adi_mm = -1;        // to it
  bool correct = false;      // adi_mm <= adi_k * diameter
  double visib_fract = -1;   // of gt_id
  bool declared_occlusion_free = false;
};

struct PickMetricsResult {
  int images = 0;               // images in the picks file
  int images_with_pick = 0;
  int top1_correct = 0;
  double top1_correctness = 0;  // top1_correct / images_with_pick (0 when none)
  int picks = 0;                // all ranked picks
  int correct_picks = 0;
  int declared_occlusion_free = 0;       // all ranks
  int declared_true_positive = 0;        // of those, correct pose
  int declared_unoccluded = 0;           // of those, GT visib_fract >= min_visib_fract
  int declared_wrong_pose = 0;           // declared occlusion-free with a wrong pose
  double occlusion_free_precision = 0;   // declared_unoccluded / declared_true_positive (0 when none)
  // The same over top picks only.
  int top1_declared_true_positive = 0, top1_declared_unoccluded = 0;
  double top1_occlusion_free_precision = 0;
  double mean_time_ms = -1;     // over images with a known time
  std::vector<PickJudged> judged;  // every pick, in file order
};

// The pure computation. Throws InputError when an image of `images` is missing
// from the dataset or a pick names an object the dataset lacks.
PickMetricsResult EvaluatePicks(const PickMetricsDataset& dataset, const std::vector<PickImage>& images,
                                const PickMetricsConfig& config = {});

// ---- File layer ---------------------------------------------------------------

// The picks file of `binpick pick --bop`: {"images": [{"scene_id", "im_id", "picks":
// [{"obj_id", "score", "occluded_fraction", "layer", "T_camera_object": {"R", "t"}}, ...],
// "time_ms"}, ...]}. Throws InputError naming `source` and the field.
std::vector<PickImage> ParsePickImages(std::string_view bytes, const std::string& source);
std::vector<PickImage> ReadPickImages(const std::string& path);

// Reads models_eval/ (else models/) with models_info.json for the objects the
// picks name, and scene_gt / scene_gt_info of every image of `images`.
PickMetricsDataset LoadPickMetricsDataset(const std::string& dataset_root, const std::string& split,
                                          const std::vector<PickImage>& images);

// LoadPickMetricsDataset + EvaluatePicks.
PickMetricsResult EvaluatePicks(const std::string& dataset_root, const std::string& split,
                                const std::vector<PickImage>& images, const PickMetricsConfig& config = {});

}  // namespace binpick::eval

#pragma once
// The visual report of a BOP evaluation (issue 7, "The report"): tables of
// AR, AR_VSD / AR_MSSD / AR_MSPD, ADD / ADI recall, precision and time,
// overall and per object; cumulative error distributions (the empirical CDFs
// of seed 002, Figs. 6 and 8); recall against threshold for every metric;
// time per image; and overlays of correct (green), wrong (red) and missed
// (orange) detections, drawn as the contour of the model's silhouette
// rendered with core/render.hpp at the estimated / ground-truth pose.
//
//   const auto photos = LoadBopPhotos(root, "test", keys);   // I/O
//   Report r = BuildBopReport(result, dataset, results, targets, photos, {});  // pure
//   r.Write("out/report");                                   // I/O
#include <array>
#include <cstddef>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "core/image.hpp"
#include "core/mesh.hpp"
#include "core/types.hpp"
#include "eval/bop_eval.hpp"
#include "eval/report.hpp"
#include "core/bop_types.hpp"

namespace binpick::eval {

// Photos (rgb/ or gray/ images of the dataset) by (scene_id, im_id), RGB.
using PhotoMap = std::map<std::pair<int, int>, RgbImage>;

struct BopReportConfig {
  std::string title = "binpick eval";
  std::string dataset_label;  // e.g. the dataset folder and split, shown in the summary
  // The configuration `result` was computed with: thresholds, visib_gt_min,
  // add_k. ADD / ADI recall against threshold re-scores with add_k_grid.
  EvalConfig eval;
  // ADD / ADI recall-against-threshold grid, fractions of the diameter. Each
  // k re-runs EvaluateBop with only ADD and ADI (bop_eval.hpp scores one k per
  // run), so this costs len(grid) ADD/ADI passes; empty = no such curves.
  std::vector<double> add_k_grid = ThresholdRange(0.02, 0.5, 0.02);
  // An estimate is drawn as correct when it is matched at no less than this
  // fraction of the BOP19 threshold settings (mean of matched_fraction over
  // VSD, MSSD and MSPD; over ADD, ADI and the fixed VSD when none of those
  // was computed). 0.5 = correct at half of the settings.
  double correct_min_matched_fraction = 0.5;
  int examples_per_kind = 3;   // overlay crops of correct, wrong and missed detections
  int overview_images = 4;     // full-image overlays, the first images in (scene, image) order
  int crop_margin_px = 24;     // around the silhouette in example crops
  int threads = 0;             // renders; the report does not depend on it
};

// ---- Classification of what the overlays show ----

enum class DetectionKind { kCorrect, kWrong, kMissed };
const char* DetectionKindName(DetectionKind k);  // "correct", "wrong", "missed"

struct Detection {
  DetectionKind kind = DetectionKind::kWrong;
  int scene_id = 0, im_id = 0, obj_id = 0;
  // kCorrect / kWrong: the estimate (index into EvalResult::estimates) and the
  // GT instance it lies nearest to (lowest MSSD, else ADD, ADI, MSPD, fixed
  // VSD; -1 when the image has no GT of its object). kMissed: estimate = -1
  // and gt_id the missed instance.
  long estimate = -1;
  int gt_id = -1;
  double score = 0;        // estimate score (0 for kMissed)
  double visib_fract = 0;  // of gt_id (0 when gt_id = -1)
  Pose3d T_camera_object = Pose3d::Identity();  // estimated pose, or the GT pose for kMissed
};

// Every evaluated estimate as correct or wrong (criterion above), and every
// missed GT: an instance of a target object of its image with visib_fract >=
// max(0, visib_gt_min) that no correct estimate lies nearest to. Order: by
// image, estimates in EvalResult order, then missed GT by gt_id. Pure.
std::vector<Detection> ClassifyDetections(const EvalResult& result, const EvalDataset& dataset,
                                          const std::vector<BopResult>& results,
                                          const std::vector<BopTarget>& targets, const BopReportConfig& config);

// At most `per_kind` of each kind: correct and wrong by decreasing score,
// missed by decreasing visibility (ties: image, then list order). Pure.
std::vector<Detection> SelectExamples(const std::vector<Detection>& detections, int per_kind);

// ---- Drawing (pure) ----

inline constexpr std::array<unsigned char, 3> kCorrectColor{40, 210, 40};
inline constexpr std::array<unsigned char, 3> kWrongColor{235, 30, 30};
inline constexpr std::array<unsigned char, 3> kMissedColor{255, 150, 0};
std::array<unsigned char, 3> DetectionColor(DetectionKind k);

// Depth (mm, 0 = no measurement) as a colour-mapped image: near is bright,
// the 2nd to 98th percentile of valid depths spans the colour map ("bone"),
// invalid pixels are black.
RgbImage ColorizeDepth(const DepthImage& depth);

// The full silhouette (ignoring occluders) of `mesh` at T_camera_object: 255
// where the mesh covers the pixel centre.
Mask RenderSilhouette(const TriangleMesh& mesh, const Pose3d& T_camera_object, const CameraIntrinsics& K,
                      int threads = 1);

// Draws the outer contour of `mask` on `image` (same size) in `color`,
// `thickness` px wide over a dark outline so it reads on any background.
// Pixels on the mask's boundary take exactly `color`.
void DrawMaskContour(RgbImage& image, const Mask& mask, const std::array<unsigned char, 3>& color,
                     int thickness = 2);

// The background of an image's overlays: its photo when `photo` is non-null
// (must match the intrinsics' size), else its colour-mapped depth, else gray.
RgbImage OverlayBackground(const EvalImage& image, const RgbImage* photo);

// ---- The report ----

Report BuildBopReport(const EvalResult& result, const EvalDataset& dataset,
                      const std::vector<BopResult>& results, const std::vector<BopTarget>& targets,
                      const PhotoMap& photos, const BopReportConfig& config = {});

// ---- Dataset layer (reads files) ----

// The photo of each image: <split>/<scene>/rgb/<im> (png, tif or jpg), else
// gray/<im>; images with neither are left out. Throws InputError naming the
// file when one cannot be read or its size differs from camera.json.
PhotoMap LoadBopPhotos(const std::string& dataset_root, const std::string& split,
                       const std::vector<std::pair<int, int>>& images);

}  // namespace binpick::eval

#pragma once
// BOP dataset files (https://bop.felk.cvut.cz, bop_toolkit's docs/bop_datasets_format.md).
// Units as in BOP: mm, rotations as row-major 3x3, translations in mm.
// Readers validate and throw InputError naming the file and the entry, e.g.
// "scene_camera.json: image 3 has no cam_K". Writers are atomic and produce
// files that bop_toolkit's inout.py reads.
#include <array>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/camera.hpp"
#include "core/types.hpp"

namespace binpick::io {

// camera.json: {"cx","cy","depth_scale","fx","fy","height","width"}.
struct BopCamera {
  CameraIntrinsics K;
  double depth_scale = 1.0;  // depth_mm = png_value * depth_scale
};
BopCamera ReadBopCamera(const std::string& path);
void WriteBopCamera(const std::string& path, const BopCamera& camera);

// scene_camera.json: per image id: cam_K (row-major 3x3), depth_scale, and
// optionally cam_R_w2c / cam_t_w2c (T_camera_world). Width/height are not in
// this file; readers take them from camera.json (`image_size`).
struct BopSceneCamera {
  CameraIntrinsics K;
  double depth_scale = 1.0;
  std::optional<Pose3d> T_camera_world;
};
std::map<int, BopSceneCamera> ReadSceneCamera(const std::string& path, int width, int height);
void WriteSceneCamera(const std::string& path, const std::map<int, BopSceneCamera>& cameras);

// scene_gt.json: per image id, a list of {obj_id, cam_R_m2c, cam_t_m2c}.
struct BopGtInstance {
  int obj_id = 0;
  Pose3d T_camera_object = Pose3d::Identity();
};
std::map<int, std::vector<BopGtInstance>> ReadSceneGt(const std::string& path);
void WriteSceneGt(const std::string& path, const std::map<int, std::vector<BopGtInstance>>& gt);

// scene_gt_info.json: per image id, one entry per scene_gt instance, same order.
struct BopGtInfo {
  std::array<int, 4> bbox_obj{-1, -1, -1, -1};    // x, y, w, h of the full silhouette
  std::array<int, 4> bbox_visib{-1, -1, -1, -1};  // x, y, w, h of the visible part
  int px_count_all = 0;    // pixels of the full silhouette
  int px_count_valid = 0;  // of those, pixels with valid depth
  int px_count_visib = 0;  // visible pixels
  double visib_fract = 0;  // px_count_visib / px_count_all (0 when px_count_all == 0)
};
std::map<int, std::vector<BopGtInfo>> ReadSceneGtInfo(const std::string& path);
void WriteSceneGtInfo(const std::string& path, const std::map<int, std::vector<BopGtInfo>>& info);

// models/models_info.json: per obj_id.
struct BopContinuousSymmetry {
  Vec3d axis = Vec3d::UnitZ();   // unit axis in the object frame
  Vec3d offset = Vec3d::Zero();  // a point on the axis, mm
};
struct BopModelInfo {
  double diameter = 0;  // mm
  double min_x = 0, min_y = 0, min_z = 0;
  double size_x = 0, size_y = 0, size_z = 0;
  std::vector<Pose3d> symmetries_discrete;  // T_object_object' (4x4 row-major in the file)
  std::vector<BopContinuousSymmetry> symmetries_continuous;
};
std::map<int, BopModelInfo> ReadModelsInfo(const std::string& path);
void WriteModelsInfo(const std::string& path, const std::map<int, BopModelInfo>& info);

// test_targets_bop19.json: a list of {scene_id, im_id, obj_id, inst_count}.
struct BopTarget {
  int scene_id = 0, im_id = 0, obj_id = 0, inst_count = 0;
};
std::vector<BopTarget> ReadTargets(const std::string& path);
void WriteTargets(const std::string& path, const std::vector<BopTarget>& targets);

// Results CSV: header "scene_id,im_id,obj_id,score,R,t,time"; R is 9 numbers
// row-major separated by spaces, t 3 numbers in mm, time in seconds (-1 if unknown;
// BOP requires the same time for all estimates of one image).
struct BopResult {
  int scene_id = 0, im_id = 0, obj_id = 0;
  double score = 0;
  Pose3d T_camera_object = Pose3d::Identity();
  double time_s = -1;
};
std::vector<BopResult> ReadResultsCsv(const std::string& path);
void WriteResultsCsv(const std::string& path, const std::vector<BopResult>& results);

// Folder layout helpers for a BOP dataset root:
//   ROOT/camera.json, ROOT/models/models_info.json, ROOT/models/obj_%06d.ply,
//   ROOT/<split>/%06d/{scene_camera.json, scene_gt.json, scene_gt_info.json,
//   depth/%06d.png, gray/%06d.png (or rgb/), mask/%06d_%06d.png, mask_visib/...}
std::string BopSceneDir(const std::string& root, const std::string& split, int scene_id);
std::string BopImagePath(const std::string& scene_dir, const std::string& kind, int im_id);  // kind = depth, gray, rgb
std::string BopMaskPath(const std::string& scene_dir, const std::string& kind, int im_id, int gt_index);  // mask, mask_visib
std::string BopModelPath(const std::string& root, int obj_id);

// What a dataset root holds: splits, scene ids and image ids per scene.
struct BopDatasetIndex {
  std::string root;
  std::string split;                      // "test" by default, else the first split found
  std::map<int, std::vector<int>> images; // scene id -> sorted image ids (from scene_camera.json)
};
BopDatasetIndex IndexBopDataset(const std::string& root, const std::string& split = "test");

// ---------------------------------------------------------------------------
// Additions (I/O engineer): in-memory parsers, whole-scene reading, image headers.

// The Parse* variants parse an in-memory buffer; `source` names it in errors
// (the Read* functions pass the path). They are what fuzz/fuzz_bop_json.cpp calls.
BopCamera ParseBopCamera(std::string_view bytes, const std::string& source);
std::map<int, BopSceneCamera> ParseSceneCamera(std::string_view bytes, const std::string& source, int width, int height);
std::map<int, std::vector<BopGtInstance>> ParseSceneGt(std::string_view bytes, const std::string& source);
std::map<int, std::vector<BopGtInfo>> ParseSceneGtInfo(std::string_view bytes, const std::string& source);
std::map<int, BopModelInfo> ParseModelsInfo(std::string_view bytes, const std::string& source);
std::vector<BopTarget> ParseTargets(std::string_view bytes, const std::string& source);
std::vector<BopResult> ParseResultsCsv(std::string_view bytes, const std::string& source);

// Throws InputError(source, ...) when scene_gt_info does not describe the same
// images as scene_gt with one entry per instance ("image 3 has 8 instances in
// scene_gt.json but 7 entries in scene_gt_info.json").
void CheckGtInfoMatchesGt(const std::map<int, std::vector<BopGtInstance>>& gt,
                          const std::map<int, std::vector<BopGtInfo>>& info, const std::string& source);

// One scene folder read together: scene_camera.json (required), scene_gt.json
// and scene_gt_info.json (each optional: empty when the file is absent, e.g.
// for test splits without public ground truth). Cross-checks that every image
// of scene_gt is in scene_camera, and that scene_gt_info matches scene_gt.
struct BopScene {
  std::string dir;
  std::map<int, BopSceneCamera> cameras;
  std::map<int, std::vector<BopGtInstance>> gt;
  std::map<int, std::vector<BopGtInfo>> gt_info;
  bool has_gt = false, has_gt_info = false;
};
BopScene ReadBopScene(const std::string& scene_dir, int width, int height);

}  // namespace binpick::io

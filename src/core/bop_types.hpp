#pragma once
// The records of a BOP dataset (https://bop.felk.cvut.cz, bop_toolkit's
// docs/bop_datasets_format.md) as plain types: what the simulator writes, the
// evaluation scores and training reads symmetries from. Units as in BOP: mm,
// rotations as row-major 3x3 in the files. No I/O here: io/bop.hpp reads and
// writes them.
#include <array>
#include <optional>
#include <vector>

#include "core/camera.hpp"
#include "core/types.hpp"

namespace binpick {

// camera.json: {"cx","cy","depth_scale","fx","fy","height","width"}.
struct BopCamera {
  CameraIntrinsics K;
  double depth_scale = 1.0;  // depth_mm = png_value * depth_scale
};

// scene_camera.json: per image id: cam_K (row-major 3x3), depth_scale, and
// optionally cam_R_w2c / cam_t_w2c (T_camera_world). Width/height are not in
// this file; readers take them from camera.json (`image_size`).
struct BopSceneCamera {
  CameraIntrinsics K;
  double depth_scale = 1.0;
  std::optional<Pose3d> T_camera_world;
};

// scene_gt.json: per image id, a list of {obj_id, cam_R_m2c, cam_t_m2c}.
struct BopGtInstance {
  int obj_id = 0;
  Pose3d T_camera_object = Pose3d::Identity();
};

// scene_gt_info.json: per image id, one entry per scene_gt instance, same order.
struct BopGtInfo {
  std::array<int, 4> bbox_obj{-1, -1, -1, -1};    // x, y, w, h of the full silhouette
  std::array<int, 4> bbox_visib{-1, -1, -1, -1};  // x, y, w, h of the visible part
  int px_count_all = 0;    // pixels of the full silhouette
  int px_count_valid = 0;  // of those, pixels with valid depth
  int px_count_visib = 0;  // visible pixels
  double visib_fract = 0;  // px_count_visib / px_count_all (0 when px_count_all == 0)
};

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

// test_targets_bop19.json: a list of {scene_id, im_id, obj_id, inst_count}.
struct BopTarget {
  int scene_id = 0, im_id = 0, obj_id = 0, inst_count = 0;
};

// Results CSV: header "scene_id,im_id,obj_id,score,R,t,time"; R is 9 numbers
// row-major separated by spaces, t 3 numbers in mm, time in seconds (-1 if unknown;
// BOP requires the same time for all estimates of one image).
struct BopResult {
  int scene_id = 0, im_id = 0, obj_id = 0;
  double score = 0;
  Pose3d T_camera_object = Pose3d::Identity();
  double time_s = -1;
};

}  // namespace binpick

#pragma once
// JSON adapters for pick planning: gripper and bin descriptions, and the pick
// result (the types of pick/). Readers validate
// and throw InputError naming the file and the field ("suction.json:
// primitives[1].radius_mm must be a positive number of mm"). Writers are atomic.
//
// Gripper file:
//   {"name": "my-cup", "type": "suction" | "parallel",
//    "cup_radius_mm": 10, "max_opening_mm": 80, "finger_width_mm": 20,
//    "opening_clearance_mm": 4, "approach_distance_mm": 80,
//    "primitives": [{"name": "cup", "type": "cylinder" | "box", "role": "body" | "cup" | "finger",
//                    "radius_mm": 10, "height_mm": 15,          (cylinder; "radius"/"height" accepted)
//                    "size_mm": [8, 20, 30],                    (box; "size" accepted)
//                    "T_grasp_primitive": {"R": [9 numbers, row-major], "t": [x, y, z]}
//                       or "offset_mm": [x, y, z],
//                    "jaw": -1 | 0 | 1}]}
// Bin file:
//   {"T_camera_bin": {"R": [9], "t": [3]}, "inner_size_mm": [x, y, z],
//    "wall_thickness_mm": 10, "floor_thickness_mm": 10}
#include <nlohmann/json.hpp>
#include <string>

#include "pick/bin.hpp"
#include "pick/gripper.hpp"
#include "pick/pick.hpp"

namespace binpick::io {

GripperModel GripperFromJson(const nlohmann::json& j, const std::string& source);
nlohmann::json GripperToJson(const GripperModel& gripper);
GripperModel ReadGripperJson(const std::string& path);
void WriteGripperJson(const std::string& path, const GripperModel& gripper);
// A preset name ("suction", "two-finger") or a path to a gripper JSON file.
GripperModel LoadGripper(const std::string& preset_or_path);

BinModel BinFromJson(const nlohmann::json& j, const std::string& source);
nlohmann::json BinToJson(const BinModel& bin);
BinModel ReadBinJson(const std::string& path);
void WriteBinJson(const std::string& path, const BinModel& bin);

// Hand-eye file: {"T_base_camera": {"R": [9], "t": [3]}} (robot base <- camera, mm).
Pose3d HandEyeFromJson(const nlohmann::json& j, const std::string& source);
Pose3d ReadHandEyeJson(const std::string& path);

// {"R": [row-major 9], "t": [3]} (mm). PoseFromJson throws InputError(source, field ...).
nlohmann::json PoseToJson(const Pose3d& T);
Pose3d PoseFromJson(const nlohmann::json& j, const std::string& source, const std::string& field);

// The whole result: strategy, bin, picks (rank order) and rejections with reasons, layers, timings.
nlohmann::json PickResultToJson(const PickResult& result);

}  // namespace binpick::io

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

#include "core/bop_types.hpp"
#include "core/camera.hpp"
#include "core/types.hpp"

namespace binpick::io {

// The records (BopCamera, BopSceneCamera, BopGtInstance, BopGtInfo, BopModelInfo,
// BopTarget, BopResult) are in core/bop_types.hpp.

BopCamera ReadBopCamera(const std::string& path);
void WriteBopCamera(const std::string& path, const BopCamera& camera);

std::map<int, BopSceneCamera> ReadSceneCamera(const std::string& path, int width, int height);
void WriteSceneCamera(const std::string& path, const std::map<int, BopSceneCamera>& cameras);

std::map<int, std::vector<BopGtInstance>> ReadSceneGt(const std::string& path);
void WriteSceneGt(const std::string& path, const std::map<int, std::vector<BopGtInstance>>& gt);

std::map<int, std::vector<BopGtInfo>> ReadSceneGtInfo(const std::string& path);
void WriteSceneGtInfo(const std::string& path, const std::map<int, std::vector<BopGtInfo>>& info);

std::map<int, BopModelInfo> ReadModelsInfo(const std::string& path);
void WriteModelsInfo(const std::string& path, const std::map<int, BopModelInfo>& info);

std::vector<BopTarget> ReadTargets(const std::string& path);
void WriteTargets(const std::string& path, const std::vector<BopTarget>& targets);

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

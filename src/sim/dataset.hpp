#pragma once
// Adapter: simulated bins written as a BOP dataset (bop_toolkit layout):
//   ROOT/camera.json
//   ROOT/models/models_info.json, ROOT/models/obj_%06d.ply (obj_id = part type + 1)
//   ROOT/test/%06d/{scene_camera.json, scene_gt.json, scene_gt_info.json,
//                   depth/%06d.png, gray/%06d.png, mask/%06d_%06d.png, mask_visib/...}
// One image (im_id 0) per scene. Built-in parts get their analytic
// symmetries in models_info.json (BuiltinSymmetries, sim/parts.hpp); meshes
// from files those measured for them (SimPartType::measured_symmetries; the
// CLI measures them as `binpick train` does), or empty lists.
#include <string>
#include <vector>

#include "core/progress.hpp"
#include "core/shard.hpp"
#include "sim/cad_mismatch.hpp"
#include "sim/material.hpp"
#include "sim/simulate.hpp"

namespace binpick::sim {

struct DatasetConfig {
  SimConfig sim;                          // bin, parts and the base seed
  std::string camera = "kinect-640x480";  // a CameraPresets() name
  double camera_distance_mm = 0;          // camera above the floor; 0 = the preset's mounting distance
  // Instead, a distance drawn per scene (its own stream of the scene's seed)
  // uniformly within the preset's mounting range [min_distance_mm,
  // max_distance_mm], raised where needed so that the parts' bin fits the image.
  bool vary_distance = false;
  double max_tilt_deg = 0;                // random tilt of the top-down camera, up to this
  double max_offset_mm = 0;               // random sideways offset of the camera (the bin off the image centre), up to this
  bool noise = true;                      // false: clean depth (--noise none)
  Material material = Material::kMatte;   // the parts' material (sim/material.hpp); applied with the noise
  // CAD mismatch, percent: in each scene every part type is simulated and
  // rendered as DrawCadMismatch makes it at this percent (a scale within
  // +/- p %, waviness and a boss or dent; sim/cad_mismatch.hpp), from its own
  // stream of the scene's seed, while models/ holds the CAD as given: the real
  // parts of a cell never match their CAD exactly. 0 = exact.
  double cad_mismatch_pct = 0;
  // Surroundings (their own stream of each scene's seed; none: the bin alone):
  //   bins > 1: that many bins side by side in a rack, sharing their walls;
  //     the parts lie in one of them, drawn per scene (the camera looks into
  //     it), the others hold distractors: built-in parts other than the
  //     simulated ones, not in the ground truth;
  //   surroundings: a table under the bins, a wall behind them and a few
  //     distractors lying on the table in front of them.
  int bins = 1;
  bool surroundings = false;
  // The gray image lit by a lamp drawn per scene (its own stream of the
  // scene's seed): a direction within 50 deg of the optical axis, intensity
  // x 0.6-1.3 and ambient 0.02-0.15, instead of a light at the camera. The
  // depth is not touched.
  bool vary_lighting = false;
  int scenes = 1;
  // Only the scenes this shard holds (id modulo count) are simulated and
  // written, each exactly as in the whole run; test_targets_bop19.json lists
  // those. `io::MergeBopDatasets` joins the shards' folders.
  Shard shard;
  std::string split = "test";
  double depth_scale = 0.1;               // mm per depth PNG unit (range up to 6553 mm)
  bool overwrite = false;                 // replace an existing dataset in ROOT
  int threads = 0;                        // rendering threads, 0 = all cores; results do not depend on it
};

struct DatasetSceneSummary {
  int scene_id = 0;
  int requested = 0, settled = 0, removed_outside = 0;
  bool at_rest = false;
  double max_penetration_mm = 0;
  std::vector<double> part_scale;  // per part type: the scale it was simulated at (cad_mismatch_pct)
  std::vector<CadMismatch> part_mismatch;  // per part type: how it was made (scale, waves, details)
  double camera_distance_mm = 0;   // the camera above the parts' bin floor (before any tilt or offset)
};

struct DatasetSummary {
  std::string root;
  std::vector<DatasetSceneSummary> scenes;
};

// Per-scene seed: derived from (base seed, scene id) only.
std::uint64_t SceneSeed(std::uint64_t base_seed, int scene_id);

// Simulates and writes `config.scenes` scenes. Throws InputError when ROOT
// already holds a dataset (camera.json or ROOT/<split>) and overwrite is off,
// or for an unknown camera (UsageError). Writes are atomic per file.
DatasetSummary WriteBopDataset(const DatasetConfig& config, const std::string& root, const ProgressFn& progress = {});

}  // namespace binpick::sim

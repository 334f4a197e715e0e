#pragma once
// Inputs of the comparison: BOP-format datasets (simulated bins written by
// sim::WriteBopDataset, or LM-O) and the UWA model/scene pair, loaded the same
// way for every method. Adapter ring: reads files.
#include <string>
#include <vector>

#include "methods.hpp"

namespace binpick::bench {

// A BOP dataset root with test_targets_bop19.json. Objects: those named by
// the targets. Scenes: every (scene_id, im_id) the targets name, in order.
// `bin_inner_mm` (x, y, z), when non-zero, is the bin every scene's camera
// looks into (frame from scene_camera's cam_R_w2c/cam_t_w2c: the simulator's
// world frame is the bin floor centre); it sets the ROI and the known bin.
// oracle_from_targets: the oracle count is the target's inst_count (BOP19
// protocol); else the number of GT instances with visib_fract >= 0.5.
struct BopSuite {
  std::vector<MethodObject> objects;
  std::vector<MethodScene> scenes;
};
BopSuite LoadBopSuite(const std::string& root, const Vec3d& bin_inner_mm, bool oracle_from_targets,
                      int max_scenes);

// UWA: the model cloud (with normals) and the rs1 scene cloud (with normals), one instance.
BopSuite LoadUwaSuite(const std::string& model_path, const std::string& scene_path);

// IC-BIN cups (Doumanoglou et al.): DIR/coffee_cup.ply (mm), DIR/depth/0000.png
// (16-bit, mm), 640x480 with the intrinsics of the data's README (fx 550,
// fy 540, cx 316, cy 244). No ground truth; pick planning runs without a bin
// (the cups are piled above the box's rim); peers that need a count get
// `peer_count` (oracle_count).
BopSuite LoadIcbinSuite(const std::string& dir, int peer_count);

// Millimetres the ROI box reaches above the bin rim (parts piled over it).
inline constexpr double kRoiAboveRimMm = 30.0;

}  // namespace binpick::bench

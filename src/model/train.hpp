#pragma once
// Training: the offline phase (000 §III-A, 001 §2, 003 §II). Turns a part's
// geometry into a PartModel. The training helper owns this file; the two entry
// points below are the contract other components rely on.
#include <optional>
#include <string>

#include "core/mesh.hpp"
#include "core/point_cloud.hpp"
#include "core/progress.hpp"
#include "model/part_model.hpp"

namespace binpick {

// `declared`: symmetries known from the part's definition (a CAD system, BOP's
// models_info.json, a built-in part's analytic group), in BOP's convention
// (Symmetries in model/part_model.hpp). They replace the ones detected from the
// surface, which a tessellation's noisy normals can hide (the meshed tee's half
// turn) and a near-symmetry can fake. Each is still measured against the
// surface; one that does not map it onto itself is kept (the user said so) and
// reported in PartModel::warnings. Throws UsageError for one that is not a
// rotation or has a non-unit axis.

// From a CAD mesh in mm (object frame).
PartModel TrainFromMesh(const TriangleMesh& mesh, const TrainConfig& config, const std::string& name,
                        const ProgressFn& progress = {}, const std::optional<Symmetries>& declared = std::nullopt);

// From a segmented scan (the "segment-based database" of 000): a cloud in mm,
// normals optional (estimated when missing), oriented by `view_dir` when given.
PartModel TrainFromCloud(const PointCloud& cloud, const TrainConfig& config, const std::string& name,
                         const ProgressFn& progress = {}, const std::optional<Symmetries>& declared = std::nullopt);

}  // namespace binpick

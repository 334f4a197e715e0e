#pragma once
// Training: the offline phase (000 §III-A, 001 §2, 003 §II). Turns a part's
// geometry into a PartModel. The training helper owns this file; the two entry
// points below are the contract other components rely on.
#include <string>

#include "core/mesh.hpp"
#include "core/point_cloud.hpp"
#include "core/progress.hpp"
#include "model/part_model.hpp"

namespace binpick {

// From a CAD mesh in mm (object frame).
PartModel TrainFromMesh(const TriangleMesh& mesh, const TrainConfig& config, const std::string& name,
                        const ProgressFn& progress = {});

// From a segmented scan (the "segment-based database" of 000): a cloud in mm,
// normals optional (estimated when missing), oriented by `view_dir` when given.
PartModel TrainFromCloud(const PointCloud& cloud, const TrainConfig& config, const std::string& name,
                         const ProgressFn& progress = {});

}  // namespace binpick

#pragma once
// Pick-planning output shared by `binpick pick` and `binpick demo`.
#include <string>

#include "detect/detect.hpp"
#include "pick/pick.hpp"

namespace binpick::cli {

// The depth image in gray, the chosen grasp in green, other picks in yellow,
// rejected instances crossed in red. Needs scene.depth and scene.K.
// The depth in gray with each planned part's model contour (its silhouette and
// depth edges, rendered at its pose; top pick green, other picks yellow,
// rejected red) and its rank or instance number, and each pick's gripper
// footprint (the cup's circle or the jaws' opening) and approach.
void WritePickOverlay(const std::string& path, const DetectScene& scene, const PickResult& r, const PickConfig& cfg,
                      const std::vector<const PartModel*>& models);

// The ranked table, then every rejected instance with its reason, on stdout.
void PrintPickTable(const PickResult& r);

}  // namespace binpick::cli

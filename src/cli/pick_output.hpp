#pragma once
// Pick-planning output shared by `binpick pick` and `binpick demo`.
#include <optional>
#include <string>

#include "io/image_io.hpp"

#include "detect/detect.hpp"
#include "pick/pick.hpp"

namespace binpick::cli {

// Each planned part's model contour (its silhouette and depth edges, rendered
// at its pose; top pick green, other picks yellow, rejected red) with its rank
// (picks) or instance number (rejected, beside a cross), and each pick's
// gripper footprint (the cup's circle or the jaws' opening) and approach,
// over `background` (the colour or gray image, ReadOverlayBackground) or the
// depth in gray. Needs scene.depth and scene.K.
void WritePickOverlay(const std::string& path, const DetectScene& scene, const PickResult& r, const PickConfig& cfg,
                      const std::vector<const PartModel*>& models,
                      const std::optional<RgbImage>& background = std::nullopt);

// The ranked table, then every rejected instance with its reason, on stdout.
void PrintPickTable(const PickResult& r);

}  // namespace binpick::cli

#pragma once
// The rim plane's openings (bin_openings.cpp), which DetectBin (bin.cpp) fits
// bins to. Not part of the public contract.
#include <optional>
#include <vector>

#include "pick/bin.hpp"

namespace binpick::pick_internal {

// The openings of the rim plane (every s-th pixel, as read): the connected
// regions of pixels off the plane (below it, above it or unmeasured) that the
// plane's band encloses, i.e. that do not reach the image's (or the read
// rectangle's) border. Each one's ring is the rim around it: the plane's
// points within ring_mm of it. Bins side by side in a rack share the walls
// between them, so their rims are one connected band with one opening per
// bin; bins standing apart each have their own. Largest opening first.
std::vector<std::vector<Vec3d>> RimOpenings(const DepthImage& depth, const CameraIntrinsics& K, int s,
                                            const std::optional<PixelRect>& pixels, const Vec3d& n, const Vec3d& c0,
                                            double tol_mm, double ring_mm, double max_opening_mm);

}  // namespace binpick::pick_internal

#pragma once
// Internal to binpick::pick: how each scene pixel enters a sweep test
// (CheckCollisions, CheckJawClearance), nominally or with the measurement's
// uncertainty (PickConfig::clearance_*).
#include <cstdint>
#include <optional>
#include <vector>

#include "pick/pick.hpp"
#include "pick/sweep.hpp"

namespace binpick::detail {

struct PixelPolicy {
  const PickScene& scene;
  const Image<std::int32_t>& owner;
  int target = -1;
  bool test_target = false;          // the target's own points are tested (jaw paths), nominally
  std::optional<Pose3d> T_bin_camera;  // set with `bin`: its walls and floor are checked analytically
  const BinModel* bin = nullptr;
  double bin_margin_mm = 0;
  ClearanceUncertainty uncertainty;
};
PixelPolicy MakePixelPolicy(const PickScene& scene, const Image<std::int32_t>& owner, int target, bool test_target,
                            const std::optional<BinModel>& bin, const PickConfig& config,
                            const ClearanceUncertainty& uncertainty);

// Bin points and (unless test_target) the target's own are skipped; the target's
// points are tested where measured; other points where measured (nominal) or
// over z +/- depth_mm of their ray; a hole next to other parts' points over
// their depth range +/- depth_mm (hole_window_px > 0), else skipped.
PixelTest ClassifyPixel(const PixelPolicy& policy, std::size_t index);

// The owner (AssignPixels; -1 = unexplained) of most of the hit pixels, and
// how many of them it owns; the lowest such owner on a tie.
int MainOwner(const std::vector<std::size_t>& hits, const Image<std::int32_t>& owner, int* count = nullptr);

// The gripper's primitives (or only its fingers) prepared for a sweep test.
std::vector<SweptPrimitive> PrepareAll(const GripperModel& gripper, bool fingers_only, double opening_mm, double margin_mm);

}  // namespace binpick::detail

// The gripper swept along its approach against the scene and the bin.
#include <cstdio>
#include <map>

#include "pick/pick.hpp"
#include "pick/sweep.hpp"

namespace binpick {

CheckOutcome CheckCollisions(const PickScene& scene, const Image<std::int32_t>& owner, int target,
                             const Pose3d& T_camera_grasp, double opening_mm, const std::optional<BinModel>& bin,
                             const PickConfig& config) {
  const GripperModel& g = config.gripper;
  std::vector<detail::SweptPrimitive> prims;
  prims.reserve(g.primitives.size());
  for (const GripperPrimitive& p : g.primitives)
    prims.push_back(detail::PrepareSwept(p, opening_mm, config.sweep_margin_mm, g.approach_distance_mm));
  // 1. Bin walls and floor, analytically.
  if (bin) {
    for (const auto& sp : prims) {
      const detail::BinContact c = detail::SweptBinContact(sp, T_camera_grasp, *bin);
      if (c == detail::BinContact::kWall)
        return {false, RejectCode::kHitsBinWall, "gripper hits bin wall (" + sp.primitive->name + ")", 0};
      if (c == detail::BinContact::kFloor)
        return {false, RejectCode::kHitsBinFloor, "gripper hits bin floor (" + sp.primitive->name + ")", 0};
    }
  }
  // 2. Scene points, the target's own and the bin's excluded.
  std::optional<Pose3d> T_bin_camera;
  if (bin) T_bin_camera = bin->T_camera_bin.inverse();
  const auto hits = detail::SweptSceneHits(scene.cloud, scene.K, T_camera_grasp, prims, [&](std::size_t idx) {
    if (owner.data[idx] == target) return true;
    return T_bin_camera &&
           detail::IsBinPoint(scene.cloud.positions[idx].cast<double>(), *T_bin_camera, *bin, config.bin_point_margin_mm);
  });
  if (int(hits.size()) < config.min_collision_points) return {true, RejectCode::kHitsScene, "", double(hits.size())};
  std::map<int, int> by_owner;
  for (std::size_t idx : hits) ++by_owner[owner.data[idx]];
  int who = -1, most = -1;
  for (const auto& [o, n] : by_owner)
    if (n > most) who = o, most = n;
  char buf[160];
  if (who >= 0) {
    std::snprintf(buf, sizeof buf, "gripper hits instance %d (%d of %zu colliding points)", who, most, hits.size());
    return {false, RejectCode::kHitsInstance, buf, double(hits.size())};
  }
  std::snprintf(buf, sizeof buf, "gripper hits unexplained scene points (%zu points)", hits.size());
  return {false, RejectCode::kHitsScene, buf, double(hits.size())};
}

}  // namespace binpick

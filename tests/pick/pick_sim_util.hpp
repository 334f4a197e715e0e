#pragma once
// Simulated bins with ground truth for the end-to-end pick tests and the bench:
// parts settled by physics (sim/), seen by the Kinect-like preset from 1000 mm,
// detected (detect/), then planned. Ground-truth oracles: ADI, GT visibility,
// GT geometry above the grasp and in the gripper's sweep.
#include <algorithm>
#include <map>
#include <memory>
#include <random>
#include <string>

#include "detect/detect.hpp"
#include "eval/pose_error.hpp"
#include "model/train.hpp"
#include "pick/pick.hpp"
#include "pick/sweep.hpp"
#include "sim/simulate.hpp"
#include "model/symmetry.hpp"
#include "sim/parts.hpp"

namespace binpick::test {

struct SimCase {
  sim::SimBin bin;
  sim::SceneImage image;  // clean render + GT
  Pose3d T_camera_world = Pose3d::Identity();
  CameraIntrinsics K;
  DepthImage depth;       // with sensor noise
  double noise_sigma_mm = 0;
  BinModel bin_model;
  DetectScene Scene() const {
    DetectScene s;
    s.depth = depth;
    s.K = K;
    return s;
  }
};

inline SimCase MakeSimCase(const std::string& part, int count, std::uint64_t seed, int downscale = 2,
                           const std::string& camera = "kinect-640x480") {
  SimCase c;
  sim::SimConfig cfg;
  cfg.parts.push_back({sim::BuiltinSimPart(part), count});
  cfg.seed = seed;
  c.bin = sim::SimulateBin(cfg);
  const sim::CameraPreset preset = sim::FindCameraPreset(camera);
  // Half resolution (downscale 2) keeps detection fast enough for a unit test.
  c.K = preset.K.Scaled(preset.K.width / downscale, preset.K.height / downscale);
  std::mt19937_64 rng(seed);
  c.T_camera_world = sim::TopDownCameraPose(preset.mounting_distance_mm, 0, rng);
  sim::SceneImageConfig ic;
  ic.want_gray = false;
  c.image = sim::RenderSceneImage(c.bin, c.T_camera_world, c.K, ic);
  c.depth = sim::ApplySensorNoise(c.image.depth, c.image.normals, c.K, preset.noise, rng);
  const double z = preset.mounting_distance_mm - 0.5 * c.bin.bin.inner_size_mm.z();
  c.noise_sigma_mm = preset.noise.sigma_a_mm + preset.noise.sigma_b_per_mm * (z - preset.noise.sigma_z0_mm) * (z - preset.noise.sigma_z0_mm);
  // World = bin frame (floor centre, z up).
  c.bin_model.T_camera_bin = c.T_camera_world;
  c.bin_model.inner_size_mm = c.bin.bin.inner_size_mm;
  c.bin_model.wall_thickness_mm = c.bin.bin.wall_thickness_mm;
  return c;
}

// The built-in part trained with the default TrainConfig, once per process.
inline const PartModel& TrainedModel(const std::string& part) {
  static std::map<std::string, std::unique_ptr<PartModel>> cache;
  auto& m = cache[part];
  if (!m) {
    const sim::PartSymmetries known = sim::BuiltinSymmetries(part);
    TrainConfig tc;
    m = std::make_unique<PartModel>(TrainFromMesh(sim::BuiltinSimPart(part).mesh, tc, part, {},
                                                  DeclaredSymmetries(known.discrete, known.continuous)));
  }
  return *m;
}

inline double Adi(const PartModel& model, const Pose3d& T_est, const Pose3d& T_gt) {
  return eval::Adi(T_est, T_gt, model.samples.positions);
}

// The GT instance a pose matches best (ADI), and that ADI.
inline int MatchGt(const SimCase& c, const PartModel& model, const Pose3d& T_camera_object, double* adi) {
  int best = -1;
  double best_adi = 1e30;
  for (std::size_t i = 0; i < c.bin.instances.size(); ++i) {
    const Pose3d T_gt = c.T_camera_world * c.bin.instances[i].T_world_object;
    if ((T_gt.translation() - T_camera_object.translation()).norm() > model.diameter) continue;
    const double a = Adi(model, T_camera_object, T_gt);
    if (a < best_adi) best_adi = a, best = int(i);
  }
  if (adi) *adi = best_adi;
  return best;
}

// Dense surface points of a mesh (vertices and a 2 mm grid on each face), object frame.
inline std::vector<Vec3d> SurfacePoints(const TriangleMesh& m, double step = 2.0) {
  std::vector<Vec3d> out;
  for (const Vec3f& v : m.vertices) out.push_back(v.cast<double>());
  for (const Vec3i& f : m.faces) {
    const Vec3d a = m.vertices[f[0]].cast<double>(), b = m.vertices[f[1]].cast<double>(), c = m.vertices[f[2]].cast<double>();
    const int n = std::max(1, int(std::ceil(std::max((b - a).norm(), (c - a).norm()) / step)));
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) out.push_back(a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n));
  }
  return out;
}

struct GtGraspCheck {
  int points_in_sweep = 0;     // GT surface points of other parts inside the swept gripper
  int target_points_in_sweep = 0;  // parallel: GT points of the picked part itself inside it
  int points_above_cup = 0;    // GT points of other parts above the contact within the gripper's footprint (FootprintOf)
  detail::BinContact bin = detail::BinContact::kNone;
  double jaw_hold_mm = -1;     // parallel: how much of the picked part the jaws hold (detail::JawHoldMm); -1 for suction
  // A jaw grasp holds at least this much of the part along the approach
  // (eval::BinClearingConfig::min_jaw_hold_mm).
  bool Holds() const { return jaw_hold_mm < 0 || jaw_hold_mm >= 2.0; }
};
inline GtGraspCheck CheckGraspAgainstGt(const SimCase& c, int target, const Pose3d& T_camera_grasp, const PickConfig& cfg,
                                        double opening_mm) {
  GtGraspCheck r;
  std::vector<detail::SweptPrimitive> prims;
  for (const GripperPrimitive& p : cfg.gripper.primitives)
    prims.push_back(detail::PrepareSwept(p, opening_mm, 0, cfg.gripper.approach_distance_mm));
  const Pose3d T_grasp_camera = T_camera_grasp.inverse();
  const GripperFootprint footprint = FootprintOf(cfg.gripper, opening_mm);
  for (std::size_t i = 0; i < c.bin.instances.size(); ++i) {
    const auto& inst = c.bin.instances[i];
    const Pose3d T = T_grasp_camera * c.T_camera_world * inst.T_world_object;
    if (int(i) == target) {
      if (cfg.gripper.type == GripperType::kParallel) {
        const std::vector<Vec3d> surface = SurfacePoints(c.bin.types[inst.type].mesh);
        for (const Vec3d& p : surface)
          r.target_points_in_sweep +=
              std::any_of(prims.begin(), prims.end(), [&](const detail::SweptPrimitive& sp) { return detail::SweptHits(sp, T * p); });
        r.jaw_hold_mm = detail::JawHoldMm(cfg.gripper, opening_mm, T, surface);
      }
      continue;
    }
    for (const Vec3d& p : SurfacePoints(c.bin.types[inst.type].mesh)) {
      const Vec3d q = T * p;
      for (const auto& sp : prims)
        if (detail::SweptHits(sp, q)) {
          ++r.points_in_sweep;
          break;
        }
      r.points_above_cup += q.z() < -1.0 && footprint.Contains(q);
    }
  }
  for (const auto& sp : prims) {
    const detail::BinContact b = detail::SweptBinContact(sp, T_camera_grasp, c.bin_model);
    if (b != detail::BinContact::kNone) r.bin = b;
  }
  return r;
}

}  // namespace binpick::test

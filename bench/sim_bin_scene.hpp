#pragma once
// A simulated bin as the detection benchmarks see it: a Bullet-settled pile of
// one built-in part (seed fixed), the Kinect-640x480 preset with its sensor
// noise, camera top-down at its mounting distance, and the ROI = the bin's
// inside from 3 mm above the floor. Ground truth in the camera frame.
#include <random>
#include <string>
#include <vector>

#include "detect/detect.hpp"
#include "sim/camera_presets.hpp"
#include "sim/noise.hpp"
#include "sim/parts.hpp"
#include "sim/simulate.hpp"

namespace binpick::bench {

struct SimBinScene {
  DetectScene scene;
  DetectRoi roi;
  std::vector<Pose3d> T_camera_gt;  // one per instance
  std::vector<double> visib_fract;  // one per instance
};

inline SimBinScene MakeSimBinScene(const std::string& part, int count, std::uint64_t seed,
                                   const std::string& camera = "kinect-640x480") {
  SimBinScene s;
  sim::SimConfig sc;
  sc.parts.push_back({sim::BuiltinSimPart(part), count});
  sc.seed = seed;
  const sim::SimBin bin = sim::SimulateBin(sc);
  const sim::CameraPreset cam = sim::FindCameraPreset(camera);
  std::mt19937_64 rng{seed};
  const Pose3d T_camera_world = sim::TopDownCameraPose(cam.mounting_distance_mm, 0.0, rng);
  sim::SceneImageConfig ic;
  ic.threads = 2;
  const sim::SceneImage img = sim::RenderSceneImage(bin, T_camera_world, cam.K, ic);
  s.scene.depth = sim::ApplySensorNoise(img.depth, img.normals, cam.K, cam.noise, rng);
  s.scene.K = cam.K;
  const Vec3d inner = bin.bin.inner_size_mm;
  Pose3d T_world_box = Pose3d::Identity();
  T_world_box.translation() = Vec3d(0, 0, 3.0 + 0.5 * (inner.z() - 3.0));
  s.roi.T_camera_box = T_camera_world * T_world_box;
  s.roi.box_size = Vec3d(inner.x() - 2, inner.y() - 2, inner.z() - 3.0);
  s.roi.support_below_box_mm = 3.0;  // the floor, where plates lying flat are searched
  for (std::size_t i = 0; i < bin.instances.size(); ++i) {
    s.T_camera_gt.push_back(T_camera_world * bin.instances[i].T_world_object);
    s.visib_fract.push_back(img.gt[i].visib_fract);
  }
  return s;
}

}  // namespace binpick::bench

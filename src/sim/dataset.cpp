#include "sim/dataset.hpp"

#include <cmath>
#include <filesystem>
#include <map>
#include <random>

#include "core/error.hpp"
#include "io/bop.hpp"
#include "io/image_io.hpp"
#include "io/mesh_io.hpp"
#include "sim/parts.hpp"

namespace binpick::sim {
namespace fs = std::filesystem;

std::uint64_t SceneSeed(std::uint64_t base_seed, int scene_id) {
  std::seed_seq seq{std::uint32_t(base_seed), std::uint32_t(base_seed >> 32), std::uint32_t(scene_id)};
  std::array<std::uint32_t, 2> out{};
  seq.generate(out.begin(), out.end());
  return (std::uint64_t(out[0]) << 32) | out[1];
}

namespace {

void PrepareRoot(const std::string& root, const std::string& split, bool overwrite) {
  const fs::path r(root);
  const bool has = fs::exists(r / "camera.json") || fs::exists(r / split) || fs::exists(r / "models" / "models_info.json");
  if (has && !overwrite)
    throw InputError(root, "already holds a BOP dataset (camera.json, models/ or " + split + "/); pass --overwrite to replace it");
  if (has) {
    fs::remove_all(r / split);
    fs::remove_all(r / "models");
    fs::remove(r / "camera.json");
    fs::remove(r / "test_targets_bop19.json");
  }
  std::error_code ec;
  fs::create_directories(r / "models", ec);
  if (ec) throw InputError(root, "cannot create the output folder: " + ec.message());
}

// The analytic symmetries of a built-in part (KnownSymmetries); none for a
// mesh from a file: they are not measured here (training detects its own).
void FillSymmetries(const SimPartType& t, io::BopModelInfo& m) {
  const std::optional<PartSymmetries> sym = KnownSymmetries(t);
  if (!sym) return;
  m.symmetries_discrete = sym->discrete;
  m.symmetries_continuous = sym->continuous;
}

void WriteModels(const std::string& root, const std::vector<SimPartType>& types) {
  std::map<int, io::BopModelInfo> info;
  for (std::size_t i = 0; i < types.size(); ++i) {
    const int obj_id = int(i) + 1;
    io::WritePly(io::BopModelPath(root, obj_id), types[i].mesh);
    const MeshStats s = ComputeMeshStats(types[i].mesh);
    io::BopModelInfo m;
    m.diameter = s.diameter;
    m.min_x = s.min_corner.x(), m.min_y = s.min_corner.y(), m.min_z = s.min_corner.z();
    const Vec3f e = s.max_corner - s.min_corner;
    m.size_x = e.x(), m.size_y = e.y(), m.size_z = e.z();
    FillSymmetries(types[i], m);
    info[obj_id] = m;
  }
  io::WriteModelsInfo((fs::path(root) / "models" / "models_info.json").string(), info);
}

void WriteScene(const std::string& scene_dir, const SimBin& bin, const Pose3d& T_camera_world, const CameraIntrinsics& K,
                const SceneImage& image, const DepthImage& depth, double depth_scale) {
  for (const char* sub : {"depth", "gray", "mask", "mask_visib"}) fs::create_directories(fs::path(scene_dir) / sub);
  io::WriteDepthPng(io::BopImagePath(scene_dir, "depth", 0), depth, depth_scale);
  io::WriteGrayPng(io::BopImagePath(scene_dir, "gray", 0), image.gray);
  std::vector<io::BopGtInstance> gt;
  std::vector<io::BopGtInfo> info;
  for (std::size_t i = 0; i < bin.instances.size(); ++i) {
    io::WriteMaskPng(io::BopMaskPath(scene_dir, "mask", 0, int(i)), image.gt[i].mask);
    io::WriteMaskPng(io::BopMaskPath(scene_dir, "mask_visib", 0, int(i)), image.gt[i].mask_visib);
    gt.push_back({bin.instances[i].type + 1, T_camera_world * bin.instances[i].T_world_object});
    const InstanceGt& g = image.gt[i];
    io::BopGtInfo gi;
    gi.bbox_obj = g.bbox_obj;
    gi.bbox_visib = g.bbox_visib;
    gi.px_count_all = g.px_count_all;
    gi.px_count_valid = g.px_count_valid;
    gi.px_count_visib = g.px_count_visib;
    gi.visib_fract = g.visib_fract;
    info.push_back(gi);
  }
  io::BopSceneCamera cam;
  cam.K = K;
  cam.depth_scale = depth_scale;
  cam.T_camera_world = T_camera_world;
  io::WriteSceneCamera((fs::path(scene_dir) / "scene_camera.json").string(), {{0, cam}});
  io::WriteSceneGt((fs::path(scene_dir) / "scene_gt.json").string(), {{0, gt}});
  io::WriteSceneGtInfo((fs::path(scene_dir) / "scene_gt_info.json").string(), {{0, info}});
}

}  // namespace

DatasetSummary WriteBopDataset(const DatasetConfig& config, const std::string& root, const ProgressFn& progress) {
  const CameraPreset preset = FindCameraPreset(config.camera);
  if (config.scenes < 1) throw InputError("scenes", "need at least one scene");
  if (config.sim.parts.empty()) throw InputError("parts", "no parts to simulate");
  if (!(config.depth_scale > 0)) throw InputError("depth_scale", "must be positive (mm per PNG unit)");
  if (!(config.cad_mismatch_pct >= 0 && config.cad_mismatch_pct < 50))
    throw InputError("cad_mismatch", "the CAD mismatch must be in [0, 50) percent");
  if (config.camera_distance_mm < 0 || config.max_tilt_deg < 0 || config.max_tilt_deg >= 80 || !(config.max_offset_mm >= 0))
    throw InputError("camera", "distance and offset must be >= 0 mm and tilt in [0, 80) degrees");
  const double distance = config.camera_distance_mm > 0 ? config.camera_distance_mm : preset.mounting_distance_mm;
  if (distance <= config.sim.bin.inner_size_mm.z())
    throw InputError("camera", "the camera (" + std::to_string(distance) + " mm above the floor) must be above the bin walls");
  PrepareRoot(root, config.split, config.overwrite);

  DatasetSummary summary;
  summary.root = root;
  io::WriteBopCamera((fs::path(root) / "camera.json").string(), {preset.K, config.depth_scale});
  bool models_written = false;
  std::vector<io::BopTarget> targets;
  for (int scene = 0; scene < config.scenes; ++scene) {
    SimConfig sc = config.sim;
    sc.seed = SceneSeed(config.sim.seed, scene);
    std::vector<double> scales(sc.parts.size(), 1.0);
    if (config.cad_mismatch_pct > 0) {
      std::mt19937_64 mismatch_rng(sc.seed ^ 0x5ca1ab1e0ddba11ULL);
      std::uniform_real_distribution<double> uni(-1.0, 1.0);
      for (std::size_t k = 0; k < sc.parts.size(); ++k) {
        scales[k] = 1.0 + 0.01 * config.cad_mismatch_pct * uni(mismatch_rng);
        sc.parts[k].type = ScaledSimPart(sc.parts[k].type, scales[k]);
      }
    }
    auto scene_progress = [&](double f, std::string_view stage) {
      if (progress) progress((scene + 0.8 * f) / config.scenes, stage);
    };
    const SimBin bin = SimulateBin(sc, scene_progress);
    if (!models_written) {
      // The CAD as given, whatever scale the scene's parts were made at.
      std::vector<SimPartType> cad;
      for (const PartCount& pc : config.sim.parts) cad.push_back(pc.type);
      WriteModels(root, cad);
      models_written = true;
    }
    std::mt19937_64 rng(sc.seed ^ 0x9e3779b97f4a7c15ULL);
    const Pose3d T_world_camera = TopDownCameraPose(distance, config.max_tilt_deg * M_PI / 180, rng, config.max_offset_mm);
    const Pose3d T_camera_world = T_world_camera.inverse();
    SceneImageConfig ic;
    ic.threads = config.threads;
    if (config.material == Material::kMetal) ic.specular_part = 0.9, ic.shininess = 60;
    SceneImage image = RenderSceneImage(bin, T_camera_world, preset.K, ic);
    NoiseModel noise = preset.noise;
    noise.enabled = config.noise;
    DepthImage depth = ApplySensorNoise(image.depth, image.normals, preset.K, noise, rng);
    if (config.noise) depth = ApplyMaterial(depth, image, preset.K, MaterialResponseFor(config.material), rng);
    CountValid(depth, image.gt);
    if (progress) progress((scene + 0.9) / config.scenes, "writing");
    WriteScene(io::BopSceneDir(root, config.split, scene), bin, T_camera_world, preset.K, image, depth, config.depth_scale);
    // BOP19 targets: per object, the instances at least 10 % visible.
    std::map<int, int> visible;
    for (std::size_t i = 0; i < bin.instances.size(); ++i)
      if (image.gt[i].visib_fract >= 0.1) ++visible[bin.instances[i].type + 1];
    for (const auto& [obj_id, n] : visible) targets.push_back({scene, 0, obj_id, n});
    DatasetSceneSummary s;
    s.scene_id = scene;
    s.requested = bin.requested;
    s.settled = int(bin.instances.size());
    s.removed_outside = bin.removed_outside;
    s.at_rest = bin.at_rest;
    s.max_penetration_mm = bin.max_penetration_mm;
    s.part_scale = scales;
    summary.scenes.push_back(s);
  }
  io::WriteTargets((fs::path(root) / "test_targets_bop19.json").string(), targets);
  if (progress) progress(1.0, "done");
  return summary;
}

}  // namespace binpick::sim

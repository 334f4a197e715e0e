#include "sim/dataset.hpp"

#include <cmath>
#include <filesystem>
#include <map>
#include <random>

#include "core/error.hpp"
#include "io/bop.hpp"
#include "io/image_io.hpp"
#include "io/mesh_io.hpp"
#include "sim/mesh_builders.hpp"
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
    fs::remove(r / "shard.json");  // a shard's record (the CLI writes it), stale now
  }
  std::error_code ec;
  fs::create_directories(r / "models", ec);
  if (ec) throw InputError(root, "cannot create the output folder: " + ec.message());
}

// The analytic symmetries of a built-in part (KnownSymmetries), else those
// measured for a mesh from a file (SimPartType::measured_symmetries), else none.
void FillSymmetries(const SimPartType& t, BopModelInfo& m) {
  std::optional<PartSymmetries> sym = KnownSymmetries(t);
  if (!sym) sym = t.measured_symmetries;
  if (!sym) return;
  m.symmetries_discrete = sym->discrete;
  m.symmetries_continuous = sym->continuous;
}

void WriteModels(const std::string& root, const std::vector<SimPartType>& types) {
  std::map<int, BopModelInfo> info;
  for (std::size_t i = 0; i < types.size(); ++i) {
    const int obj_id = int(i) + 1;
    io::WritePly(io::BopModelPath(root, obj_id), types[i].mesh);
    const MeshStats s = ComputeMeshStats(types[i].mesh);
    BopModelInfo m;
    m.diameter = s.diameter;
    m.min_x = s.min_corner.x(), m.min_y = s.min_corner.y(), m.min_z = s.min_corner.z();
    const Vec3f e = s.max_corner - s.min_corner;
    m.size_x = e.x(), m.size_y = e.y(), m.size_z = e.z();
    FillSymmetries(types[i], m);
    info[obj_id] = m;
  }
  io::WriteModelsInfo((fs::path(root) / "models" / "models_info.json").string(), info);
}

// The first `targets` instances of `bin` are the ground truth (the rest are distractors).
void WriteScene(const std::string& scene_dir, const SimBin& bin, std::size_t targets, const Pose3d& T_camera_world,
                const CameraIntrinsics& K, const SceneImage& image, const DepthImage& depth, double depth_scale) {
  for (const char* sub : {"depth", "gray", "mask", "mask_visib"}) fs::create_directories(fs::path(scene_dir) / sub);
  io::WriteDepthPng(io::BopImagePath(scene_dir, "depth", 0), depth, depth_scale);
  io::WriteGrayPng(io::BopImagePath(scene_dir, "gray", 0), image.gray);
  std::vector<BopGtInstance> gt;
  std::vector<BopGtInfo> info;
  for (std::size_t i = 0; i < targets; ++i) {
    io::WriteMaskPng(io::BopMaskPath(scene_dir, "mask", 0, int(i)), image.gt[i].mask);
    io::WriteMaskPng(io::BopMaskPath(scene_dir, "mask_visib", 0, int(i)), image.gt[i].mask_visib);
    gt.push_back({bin.instances[i].type + 1, T_camera_world * bin.instances[i].T_world_object});
    const InstanceGt& g = image.gt[i];
    BopGtInfo gi;
    gi.bbox_obj = g.bbox_obj;
    gi.bbox_visib = g.bbox_visib;
    gi.px_count_all = g.px_count_all;
    gi.px_count_valid = g.px_count_valid;
    gi.px_count_visib = g.px_count_visib;
    gi.visib_fract = g.visib_fract;
    info.push_back(gi);
  }
  BopSceneCamera cam;
  cam.K = K;
  cam.depth_scale = depth_scale;
  cam.T_camera_world = T_camera_world;
  io::WriteSceneCamera((fs::path(scene_dir) / "scene_camera.json").string(), {{0, cam}});
  io::WriteSceneGt((fs::path(scene_dir) / "scene_gt.json").string(), {{0, gt}});
  io::WriteSceneGtInfo((fs::path(scene_dir) / "scene_gt_info.json").string(), {{0, info}});
}

// The built-in parts that are none of the simulated ones: the distractors.
std::vector<SimPartType> DistractorTypes(const SimConfig& sim) {
  std::vector<SimPartType> out;
  for (const BuiltinPartInfo& b : BuiltinParts()) {
    bool simulated = false;
    for (const PartCount& pc : sim.parts) simulated |= pc.type.name == b.name;
    if (!simulated) out.push_back(BuiltinSimPart(b.name));
  }
  return out;
}

// `what` settled in a bin of `geometry` (its own physics), moved by T_world_bin into `scene`.
void AddSettled(SimBin& scene, const BinGeometry& geometry, const std::vector<PartCount>& what, std::uint64_t seed,
                const Pose3d& T_world_bin, bool with_bin_mesh) {
  SimConfig c;
  c.bin = geometry;
  c.parts = what;
  c.seed = seed;
  const SimBin b = SimulateBin(c);
  const int type0 = int(scene.types.size());
  scene.types.insert(scene.types.end(), b.types.begin(), b.types.end());
  for (SimInstance inst : b.instances) {
    inst.type += type0;
    inst.T_world_object = T_world_bin * inst.T_world_object;
    scene.instances.push_back(inst);
  }
  if (!with_bin_mesh) return;
  TriangleMesh m = b.bin_mesh;
  TransformInPlace(m, T_world_bin.cast<float>());
  AppendMesh(scene.bin_mesh, m);
}

void AppendBox(TriangleMesh& mesh, const Vec3d& size, const Vec3d& centre) {
  TriangleMesh b = MakeBox(size.cast<float>());
  Pose3f T = Pose3f::Identity();
  T.translation() = centre.cast<float>();
  TransformInPlace(b, T);
  AppendMesh(mesh, b);
}

// DatasetConfig::bins and ::surroundings around the parts' settled bin (its
// instances stay first: they are the ground truth).
void AddSurroundings(SimBin& scene, const DatasetConfig& config, std::uint64_t scene_seed) {
  if (config.bins <= 1 && !config.surroundings) return;
  std::mt19937_64 rng(scene_seed ^ 0x7ab1e5ace0ffee11ULL);
  const BinGeometry& g = config.sim.bin;
  const double pitch = g.inner_size_mm.x() + g.wall_thickness_mm;  // neighbours share a wall
  const std::vector<SimPartType> distractors = DistractorTypes(config.sim);
  int count = 0;
  for (const PartCount& pc : config.sim.parts) count += pc.count;
  std::size_t next = std::size_t(rng() % std::max<std::size_t>(1, distractors.size()));
  const auto some_distractors = [&](int n) {
    std::vector<PartCount> what;
    if (distractors.empty()) return what;
    for (int k = 0; k < 2; ++k, ++next) what.push_back({distractors[next % distractors.size()], (n + k) / 2});
    return what;
  };
  int lo = 0, hi = 0;
  if (config.bins > 1) {
    const int at = int(rng() % std::uint64_t(config.bins));  // the parts' bin, counted from the left
    lo = -at, hi = config.bins - 1 - at;
    for (int j = lo; j <= hi; ++j) {
      if (j == 0) continue;
      AddSettled(scene, g, some_distractors(std::max(2, count / 2)), rng(), Pose3d(Eigen::Translation3d(j * pitch, 0, 0)), true);
    }
  }
  if (!config.surroundings) return;
  const double t = g.wall_thickness_mm;
  const double x0 = lo * pitch - 0.5 * g.inner_size_mm.x() - t, x1 = hi * pitch + 0.5 * g.inner_size_mm.x() + t;
  const double y_back = 0.5 * g.inner_size_mm.y() + t;
  // The table, its top under the bins' floors, and a wall 60 mm behind them, 300 mm above their rims.
  AppendBox(scene.bin_mesh, Vec3d(x1 - x0 + 2000, 2 * y_back + 2000, 20), Vec3d(0.5 * (x0 + x1), 0, -t - 10));
  const double wall_h = g.inner_size_mm.z() + 300;
  AppendBox(scene.bin_mesh, Vec3d(x1 - x0 + 2000, 20, wall_h), Vec3d(0.5 * (x0 + x1), y_back + 70, -t + 0.5 * wall_h));
  // Clutter on the table in front of the bins: settled in a shallow tray that is not drawn.
  BinGeometry tray;
  tray.inner_size_mm = Vec3d(x1 - x0, 160, 40);
  tray.wall_thickness_mm = 10;
  AddSettled(scene, tray, some_distractors(4), rng(),
             Pose3d(Eigen::Translation3d(0.5 * (x0 + x1), -y_back - 100, -t)), false);
}

// Uniform within the preset's mounting range, raised to where the bin's
// outer footprint at its rim fits the image.
double DrawMountingDistance(const CameraPreset& preset, const BinGeometry& bin, std::mt19937_64& rng) {
  const double t = bin.wall_thickness_mm, rim = bin.inner_size_mm.z();
  const double fit = rim + std::max((0.5 * bin.inner_size_mm.x() + t) * preset.K.fx / (0.5 * preset.K.width),
                                    (0.5 * bin.inner_size_mm.y() + t) * preset.K.fy / (0.5 * preset.K.height));
  const double lo = std::max(preset.min_distance_mm, fit), hi = std::max(lo, preset.max_distance_mm);
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

}  // namespace

DatasetSummary WriteBopDataset(const DatasetConfig& config, const std::string& root, const ProgressFn& progress) {
  const CameraPreset preset = FindCameraPreset(config.camera);
  if (config.scenes < 1) throw InputError("scenes", "need at least one scene");
  if (config.sim.parts.empty()) throw InputError("parts", "no parts to simulate");
  if (!(config.depth_scale > 0)) throw InputError("depth_scale", "must be positive (mm per PNG unit)");
  if (config.shard.count < 1 || config.shard.index < 0 || config.shard.index >= config.shard.count)
    throw InputError("shard", "shard index must be in [0, count)");
  if (config.bins < 1 || config.bins > 9) throw InputError("bins", "between 1 and 9 bins side by side");
  if (!(config.cad_mismatch_pct >= 0 && config.cad_mismatch_pct < 50))
    throw InputError("cad_mismatch", "the CAD mismatch must be in [0, 50) percent");
  if (config.camera_distance_mm < 0 || config.max_tilt_deg < 0 || config.max_tilt_deg >= 80 || !(config.max_offset_mm >= 0))
    throw InputError("camera", "distance and offset must be >= 0 mm and tilt in [0, 80) degrees");
  const double fixed_distance = config.camera_distance_mm > 0 ? config.camera_distance_mm : preset.mounting_distance_mm;
  if (config.vary_distance && config.camera_distance_mm > 0)
    throw InputError("camera", "give either a camera distance or a varied one, not both");
  const double distance = fixed_distance;
  if (!config.vary_distance && distance <= config.sim.bin.inner_size_mm.z())
    throw InputError("camera", "the camera (" + std::to_string(distance) + " mm above the floor) must be above the bin walls");
  PrepareRoot(root, config.split, config.overwrite);

  DatasetSummary summary;
  summary.root = root;
  io::WriteBopCamera((fs::path(root) / "camera.json").string(), {preset.K, config.depth_scale});
  {
    // The CAD as given, whatever scale the scenes' parts are made at.
    std::vector<SimPartType> cad;
    for (const PartCount& pc : config.sim.parts) cad.push_back(pc.type);
    WriteModels(root, cad);
  }
  std::vector<BopTarget> targets;
  int held = 0, done = 0;  // this shard's scenes, and those written
  for (int scene = 0; scene < config.scenes; ++scene) held += config.shard.Holds(scene);
  for (int scene = 0; scene < config.scenes; ++scene) {
    if (!config.shard.Holds(scene)) continue;
    SimConfig sc = config.sim;
    sc.seed = SceneSeed(config.sim.seed, scene);
    std::vector<double> scales(sc.parts.size(), 1.0);
    std::vector<CadMismatch> mismatch(sc.parts.size());
    if (config.cad_mismatch_pct > 0) {
      std::mt19937_64 mismatch_rng(sc.seed ^ 0x5ca1ab1e0ddba11ULL);
      for (std::size_t k = 0; k < sc.parts.size(); ++k) {
        mismatch[k] = DrawCadMismatch(sc.parts[k].type, config.cad_mismatch_pct, mismatch_rng);
        scales[k] = mismatch[k].scale;
        sc.parts[k].type = MismatchedSimPart(sc.parts[k].type, mismatch[k]);
      }
    }
    auto scene_progress = [&](double f, std::string_view stage) {
      if (progress) progress((done + 0.8 * f) / held, stage);
    };
    SimBin bin = SimulateBin(sc, scene_progress);
    const std::size_t n_targets = bin.instances.size();
    const SimBin settled = bin;  // the parts' bin alone, for the summary
    AddSurroundings(bin, config, sc.seed);
    std::mt19937_64 rng(sc.seed ^ 0x9e3779b97f4a7c15ULL);
    double scene_distance = distance;
    if (config.vary_distance) {
      std::mt19937_64 distance_rng(sc.seed ^ 0xd15ea5edcafef00dULL);
      scene_distance = DrawMountingDistance(preset, config.sim.bin, distance_rng);
    }
    const Pose3d T_world_camera = TopDownCameraPose(scene_distance, config.max_tilt_deg * M_PI / 180, rng, config.max_offset_mm);
    const Pose3d T_camera_world = T_world_camera.inverse();
    SceneImageConfig ic;
    ic.threads = config.threads;
    if (config.vary_lighting) {
      std::mt19937_64 light_rng(sc.seed ^ 0x11647a3b5c0ffee1ULL);
      std::uniform_real_distribution<double> uni(0.0, 1.0);
      const double off = 50 * M_PI / 180 * std::sqrt(uni(light_rng)), azimuth = 2 * M_PI * uni(light_rng);
      ic.light_camera = Vec3d(std::sin(off) * std::cos(azimuth), std::sin(off) * std::sin(azimuth), -std::cos(off));
      ic.light_gain = 0.6 + 0.7 * uni(light_rng);
      ic.ambient = 0.02 + 0.13 * uni(light_rng);
    }
    if (config.material == Material::kMetal) ic.specular_part = 0.9, ic.shininess = 60;
    SceneImage image = RenderSceneImage(bin, T_camera_world, preset.K, ic);
    NoiseModel noise = preset.noise;
    noise.enabled = config.noise;
    DepthImage depth = ApplySensorNoise(image.depth, image.normals, preset.K, noise, rng);
    if (config.noise) depth = ApplyMaterial(depth, image, preset.K, MaterialResponseFor(config.material), rng);
    CountValid(depth, image.gt);
    if (progress) progress((done + 0.9) / held, "writing");
    WriteScene(io::BopSceneDir(root, config.split, scene), bin, n_targets, T_camera_world, preset.K, image, depth, config.depth_scale);
    // BOP19 targets: per object, the instances at least 10 % visible.
    std::map<int, int> visible;
    for (std::size_t i = 0; i < n_targets; ++i)
      if (image.gt[i].visib_fract >= 0.1) ++visible[bin.instances[i].type + 1];
    for (const auto& [obj_id, n] : visible) targets.push_back({scene, 0, obj_id, n});
    DatasetSceneSummary s;
    s.scene_id = scene;
    s.requested = settled.requested;
    s.settled = int(settled.instances.size());
    s.removed_outside = settled.removed_outside;
    s.at_rest = settled.at_rest;
    s.max_penetration_mm = settled.max_penetration_mm;
    s.part_scale = scales;
    s.part_mismatch = mismatch;
    s.camera_distance_mm = scene_distance;
    summary.scenes.push_back(s);
    ++done;
  }
  io::WriteTargets((fs::path(root) / "test_targets_bop19.json").string(), targets);
  if (progress) progress(1.0, "done");
  return summary;
}

}  // namespace binpick::sim

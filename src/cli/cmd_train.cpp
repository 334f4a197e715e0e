// `binpick train`: the offline phase. Reads a part (mesh, built-in part, point
// cloud or depth image + mask), trains a PartModel (model/train.hpp) and writes
// the .bpm file. A thin adapter: all the work is in binpick::model.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "cli/command.hpp"
#include "cli/model_summary.hpp"
#include "core/camera.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/bop.hpp"
#include "io/image_io.hpp"
#include "io/mesh_io.hpp"
#include "io/model_file.hpp"
#include "model/grasps.hpp"
#include "model/resting.hpp"
#include "model/symmetry.hpp"
#include "model/train.hpp"
#include "model/units.hpp"
#include "pick/pick.hpp"
#if __has_include("sim/parts.hpp")
#include "sim/parts.hpp"
#define BINPICK_TRAIN_HAS_BUILTIN_PARTS 1
#endif

namespace binpick::cli {
namespace {

struct TrainOptions {
  std::string input;
  std::string unit = "mm";
  std::string out;
  std::string name;
  std::string grasps_file;
  std::string models_info;
  std::string mask;     // with a depth image input
  std::string camera;   // BOP camera.json for a depth image input
  std::string symmetries;  // BOP models_info.json whose entry declares the symmetries
  int obj_id = -1;         // its entry; -1 = the only one
  TrainConfig config;
  bool all_pairs = false;
};

std::string Stem(const std::string& path) { return std::filesystem::path(path).stem().string(); }

void Scale(TriangleMesh& mesh, double s) {
  if (s == 1.0) return;
  for (Vec3f& v : mesh.vertices) v *= float(s);
}

PointCloud DepthSegment(const TrainOptions& o) {
  if (o.camera.empty()) throw UsageError("a depth image input needs --camera camera.json (BOP format) and --mask");
  if (o.mask.empty()) throw UsageError("a depth image input needs --mask (the part's pixels, non-zero)");
  const BopCamera cam = io::ReadBopCamera(o.camera);
  const DepthImage depth = io::ReadDepthImage(o.input, cam.depth_scale);
  const Mask mask = io::ReadMask(o.mask);
  if (mask.width != depth.width || mask.height != depth.height)
    throw InputError(o.mask, "mask is " + std::to_string(mask.width) + "x" + std::to_string(mask.height) +
                                 " but the depth image is " + std::to_string(depth.width) + "x" + std::to_string(depth.height));
  const PointCloud all = BackProject(depth, cam.K);
  PointCloud seg;
  for (std::size_t i = 0; i < all.size(); ++i)
    if (mask.data[i] != 0 && PointCloud::IsValid(all.positions[i])) seg.positions.push_back(all.positions[i]);
  seg.width = int(seg.size());
  seg.height = seg.size() ? 1 : 0;
  return seg;
}

// The symmetries --symmetries declares (the entry --obj-id of a models_info.json,
// or its only entry), or a built-in part's analytic group; nullopt = detect.
std::optional<Symmetries> Declared(const TrainOptions& o, [[maybe_unused]] bool builtin) {
  if (!o.symmetries.empty()) {
    const auto info = io::ReadModelsInfo(o.symmetries);
    if (info.empty()) throw InputError(o.symmetries, "lists no objects");
    int id = o.obj_id;
    if (id < 0) {
      if (info.size() != 1)
        throw UsageError(o.symmetries + " lists " + std::to_string(info.size()) + " objects: choose one with --obj-id");
      id = info.begin()->first;
    }
    const auto it = info.find(id);
    if (it == info.end()) throw InputError(o.symmetries, "has no object " + std::to_string(id));
    // An entry without symmetry lists declares the part asymmetric.
    return DeclaredSymmetries(it->second.symmetries_discrete, it->second.symmetries_continuous);
  }
  if (o.obj_id >= 0) throw UsageError("--obj-id needs --symmetries models_info.json");
#ifdef BINPICK_TRAIN_HAS_BUILTIN_PARTS
  if (builtin) {
    const sim::PartSymmetries s = sim::BuiltinSymmetries(o.input);
    return DeclaredSymmetries(s.discrete, s.continuous);
  }
#endif
  return std::nullopt;
}

PartModel Train(const TrainOptions& o, const GlobalOptions& g) {
  const LengthUnit unit = ParseLengthUnit(o.unit);
  const double scale = MillimetresPer(unit);
  TrainConfig config = o.config;
  config.threads = g.threads;
  config.seed = g.seed;
  if (o.all_pairs) config.visible_pairs_only = false;
  ProgressBar bar("train");
  const ProgressFn progress = bar.AsCallback();
  const std::string name = o.name.empty() ? Stem(o.input) : o.name;
  const std::string ext = io::LowerExtension(o.input);
  // A folder of that name (a dataset called "disc") does not hide the built-in part.
  const bool exists = std::filesystem::exists(o.input) && !std::filesystem::is_directory(o.input);

  std::optional<std::string> unit_warning;
  PartModel model;
  auto check_unit = [&](const std::vector<Vec3f>& points) {
    if (!points.empty()) unit_warning = CheckDiameterPlausible(Diameter(points), unit);
  };
#ifdef BINPICK_TRAIN_HAS_BUILTIN_PARTS
  if (!exists && sim::IsBuiltinPart(o.input)) {
    TriangleMesh mesh = sim::MakeBuiltinPart(o.input);  // already mm
    model = TrainFromMesh(mesh, config, name, progress, Declared(o, true));
    return model;
  }
#endif
  if (!exists) {
    std::string msg = std::filesystem::is_directory(o.input) ? "is a folder, not a mesh, cloud or depth image" : "no such file";
#ifdef BINPICK_TRAIN_HAS_BUILTIN_PARTS
    msg += " and not a built-in part (built-in parts:";
    for (const auto& p : sim::BuiltinParts()) msg += " " + p.name;
    msg += ")";
#endif
    throw InputError(o.input, msg);
  }
  const std::optional<Symmetries> declared = Declared(o, false);
  if (ext == "png" || ext == "tif" || ext == "tiff" || ext == "exr") {
    PointCloud seg = DepthSegment(o);  // mm by the camera's depth_scale
    model = TrainFromCloud(seg, config, name, progress, declared);
  } else if (ext == "pcd") {
    PointCloud cloud = io::ReadPointCloud(o.input);
    for (Vec3f& p : cloud.positions) p *= float(scale);
    check_unit(RemoveInvalid(cloud).positions);
    model = TrainFromCloud(cloud, config, name, progress, declared);
  } else if (ext == "ply" || ext == "stl" || ext == "obj") {
    TriangleMesh mesh = io::ReadMesh(o.input);
    Scale(mesh, scale);
    if (mesh.faces.empty() && ext == "ply") {  // a scanned segment stored as PLY vertices
      PointCloud cloud = io::MeshVerticesAsCloud(mesh);
      check_unit(cloud.positions);
      model = TrainFromCloud(cloud, config, name, progress, declared);
    } else {
      check_unit(mesh.vertices);
      model = TrainFromMesh(mesh, config, name, progress, declared);
    }
  } else {
    throw InputError(o.input, "unknown input type \"." + ext +
                                  "\" (expected a mesh .ply/.stl/.obj, a cloud .pcd/.ply, or a depth image .png/.tif with --mask)");
  }
  // The unit-aware warning replaces the generic size warning of the library.
  if (unit_warning) {
    std::erase_if(model.warnings, [](const std::string& w) { return w.find("implausible") != std::string::npos; });
    model.warnings.push_back(*unit_warning);
  }
  return model;
}

const Registrar kTrain{
    "train", "Build a pose model (.bpm) from a CAD mesh, a built-in part or a scanned segment",
    [](CLI::App& app, const GlobalOptions& g) -> Action {
      auto o = std::make_shared<TrainOptions>();
      app.add_option("input", o->input,
                     "Mesh (.ply .stl .obj), built-in part name, point cloud (.pcd, or .ply without faces), or depth image (.png) with --mask and --camera")
          ->required();
      app.add_option("--unit", o->unit, "Unit of the input geometry: mm, cm, m or in")
          ->check(CLI::IsMember({"mm", "cm", "m", "in", "inch"}))
          ->capture_default_str();
      app.add_option("--out,-o", o->out, "Model file to write (default: <input stem>.bpm)");
      app.add_option("--name", o->name, "Part name stored in the model (default: the input's stem)");
      app.add_option("--grasps", o->grasps_file, "User grasp file (JSON) that replaces the generated grasps");
      app.add_option("--models-info", o->models_info, "Also write a BOP models_info.json entry (with symmetries) here");
      app.add_option("--mask", o->mask, "Mask image (non-zero = part) for a depth image input");
      app.add_option("--camera", o->camera, "BOP camera.json (intrinsics, depth_scale) for a depth image input");
      app.add_option("--sampling-rel", o->config.sampling_rel, "Sampling step relative to the diameter")->capture_default_str();
      const std::map<std::string, TrainConfig::OrbitReferences> orbit_names = {
          {"none", TrainConfig::OrbitReferences::kNone},
          {"continuous", TrainConfig::OrbitReferences::kContinuous}};
      app.add_option("--orbit-references", o->config.orbit_references,
                     "PPF reference points: every sample (none), one per orbit of a continuous symmetry "
                     "(continuous: a ring's or disc's table ~20x smaller)")
          ->transform(CLI::CheckedTransformer(orbit_names, CLI::ignore_case))
          ->default_str("continuous");
      app.add_option("--angle-step", o->config.angle_step_deg, "PPF angle quantisation step, degrees")->capture_default_str();
      app.add_option("--views", o->config.view_count, "Virtual views on the sphere")->capture_default_str();
      app.add_flag("--all-pairs", o->all_pairs, "Keep point pairs never seen together (default: only co-visible pairs)");
      app.add_option("--symmetries", o->symmetries,
                     "BOP models_info.json whose entry declares the part's symmetries (used instead of detecting "
                     "them; a built-in part uses its exact ones)");
      app.add_option("--obj-id", o->obj_id, "The entry of --symmetries (needed when it lists several objects)");
      app.add_option("--symmetry-tol", o->config.symmetry_tolerance_rel, "Symmetry tolerance relative to the diameter")
          ->capture_default_str();
      app.add_option("--cup-radius", o->config.grasps.cup_radius_mm, "Suction cup radius, mm")->capture_default_str();
      app.add_option("--max-jaw", o->config.grasps.max_jaw_width_mm, "Maximum parallel-jaw opening, mm")->capture_default_str();
      return [o, &g]() -> int {
        PartModel model = Train(*o, g);
        if (!o->grasps_file.empty()) model.grasps = io::ReadGraspsFile(o->grasps_file);
        const std::string out = o->out.empty() ? Stem(o->input) + ".bpm" : o->out;
        io::WriteModel(out, model);
        if (!o->models_info.empty()) {
          nlohmann::json info;
          info[model.name] = io::ModelsInfoEntry(model);
          io::WriteFileAtomic(o->models_info, info.dump(2) + "\n");
        }
        for (const auto& w : model.warnings) LogWarn(o->input + ": " + w);
        return PrintModelSummary(model, out, g.json);
      };
    }};

std::string Mib(std::size_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f MiB", double(bytes) / (1024.0 * 1024.0));
  return buf;
}

std::size_t ModelBytes(const PartModel& m) {
  std::size_t views = 0;
  for (const auto& v : m.views.visible) views += v.size() * sizeof(std::uint32_t);
  return m.ppf.MemoryBytes() + m.samples.size() * 2 * sizeof(Vec3f) + views +
         m.mesh.vertices.size() * sizeof(Vec3f) * (m.mesh.HasNormals() ? 2 : 1) + m.mesh.faces.size() * sizeof(Vec3i);
}

// The samples that are PPF reference points (TrainConfig::orbit_references).
std::size_t PpfReferenceCount(const PartModel& m) {
  std::vector<std::uint8_t> is_ref(m.samples.size(), 0);
  for (const PpfEntry& e : m.ppf.entries)
    if (e.model_point < is_ref.size()) is_ref[e.model_point] = 1;
  return std::size_t(std::count(is_ref.begin(), is_ref.end(), std::uint8_t(1)));
}

}  // namespace

nlohmann::json ModelSummaryJson(const PartModel& m, const std::string& path) {
  nlohmann::json j;
  j["path"] = path;
  j["name"] = m.name;
  j["diameter_mm"] = m.diameter;
  j["sampling_step_mm"] = m.sampling_step;
  j["sampling_rel"] = m.config.sampling_rel;
  j["angle_step_deg"] = m.config.angle_step_deg;
  j["points"] = m.samples.size();
  j["views"] = m.views.view_dirs.size();
  j["visible_pairs_only"] = m.config.visible_pairs_only;
  j["pairs"] = m.ppf.entries.size();
  j["voting_step_mm"] = m.ppf.quantizer.distance_step;
  j["ppf_references"] = PpfReferenceCount(m);
  j["ppf_keys"] = m.ppf.quantizer.KeyCount();
  j["ppf_memory_bytes"] = m.ppf.MemoryBytes();
  j["model_memory_bytes"] = ModelBytes(m);
  j["mesh_triangles"] = m.mesh.faces.size();
  j["symmetries"] = {{"discrete", m.symmetries.discrete.size()}, {"continuous", m.symmetries.continuous.size()}};
  j["near_symmetries"] = nlohmann::json::array();
  for (const Pose3d& S : m.near_symmetries) {
    const Eigen::AngleAxisd aa(S.linear());
    j["near_symmetries"].push_back({{"angle_deg", aa.angle() * 180 / M_PI},
                                    {"axis", {aa.axis().x(), aa.axis().y(), aa.axis().z()}},
                                    {"translation_mm", {S.translation().x(), S.translation().y(), S.translation().z()}}});
  }
  j["grasps"] = {{"suction", m.grasps.suction.size()},
                 {"parallel", m.grasps.parallel.size()},
                 {"user_defined", m.grasps.user_defined}};
  j["models_info"] = io::ModelsInfoEntry(m);
  j["warnings"] = m.warnings;
  if (m.train_seconds > 0) j["train_seconds"] = m.train_seconds;
  return j;
}

int PrintModelSummary(const PartModel& m, const std::string& path, bool json) {
  if (json) {
    PrintJson(ModelSummaryJson(m, path));
    return kExitOk;
  }
  std::ostringstream s;
  s.precision(4);
  s << "model       " << m.name << " (" << path << ")\n";
  s << "size        diameter " << m.diameter << " mm, box " << m.bbox_size.x() << " x " << m.bbox_size.y() << " x "
    << m.bbox_size.z() << " mm" << (m.mesh.faces.empty() ? ", from a scanned segment" : "") << "\n";
  s << "sampling    step " << m.sampling_step << " mm (" << m.config.sampling_rel * 100 << "% of the diameter), angle step "
    << m.config.angle_step_deg << " deg\n";
  s << "points      " << m.samples.size() << " samples, " << m.views.view_dirs.size() << " views\n";
  s << "pairs       " << m.ppf.entries.size() << (m.config.visible_pairs_only ? " co-visible" : "") << " in "
    << m.ppf.quantizer.KeyCount() << " keys; PPF table " << Mib(m.ppf.MemoryBytes()) << ", model " << Mib(ModelBytes(m))
    << "\n";
  s << "voting      step " << m.ppf.quantizer.distance_step << " mm, " << PpfReferenceCount(m)
    << " reference points of " << m.samples.size() << " samples\n";
  s << "symmetries  ";
  if (m.symmetries.discrete.empty() && m.symmetries.continuous.empty()) s << "none";
  else s << m.symmetries.discrete.size() << " discrete, " << m.symmetries.continuous.size() << " continuous";
  for (const auto& c : m.symmetries.continuous)
    s << "; axis (" << c.axis.x() << ", " << c.axis.y() << ", " << c.axis.z() << ") through (" << c.offset.x() << ", "
      << c.offset.y() << ", " << c.offset.z() << ")";
  s << "\n";
  // The turns that nearly map the part onto itself, which detection checks
  // against the measured depth.
  s << "near sym.   ";
  if (m.near_symmetries.empty()) s << "none";
  for (std::size_t i = 0; i < m.near_symmetries.size(); ++i) {
    const Eigen::AngleAxisd aa(m.near_symmetries[i].linear());
    char buf[80];
    std::snprintf(buf, sizeof buf, "%s%.0f deg about (%.2f, %.2f, %.2f)", i ? "; " : "", aa.angle() * 180 / M_PI,
                  aa.axis().x(), aa.axis().y(), aa.axis().z());
    s << buf;
  }
  s << "\n";
  s << "grasps      " << m.grasps.suction.size() << " suction, " << m.grasps.parallel.size() << " parallel-jaw"
    << (m.grasps.user_defined ? " (user file)" : " (generated)") << "\n";
  // How it lies on a floor (or the top of a pile), and which grasps reach it
  // there: what --gripper auto chooses by.
  if (!m.mesh.faces.empty()) {
    const std::vector<RestingPose> rest = RestingPoses(m.mesh);
    const double tilt = PickConfig{}.max_tilt_deg;
    const GraspCoverage c = RestingGraspCoverage(m, rest, tilt * M_PI / 180);
    char buf[200];
    std::snprintf(buf, sizeof buf, "resting     %zu stable poses (most likely %.0f %%); reachable from above within %.0f deg: suction %.0f %%, parallel %.0f %%\n",
                  rest.size(), rest.empty() ? 0.0 : 100 * rest[0].probability, tilt, 100 * c.suction, 100 * c.parallel);
    s << buf;
  }
  for (const auto& w : m.warnings) s << "warning     " << w << "\n";
  if (m.train_seconds > 0) s << "time        " << m.train_seconds << " s\n";
  std::cout << s.str();
  return kExitOk;
}

}  // namespace binpick::cli

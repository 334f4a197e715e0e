// `binpick info PATH...`: what a data file or folder holds. Meshes and clouds
// (.ply .stl .obj .pcd), images (.png .tif .tiff .exr), BOP files recognised by
// name, BOP results (.csv), BOP dataset roots and scene folders; any other
// folder is walked and every data file under it described. A human summary on
// stdout, or with --json one JSON object per path (an array for several paths).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "cli/command.hpp"
#include "cli/model_summary.hpp"
#include "core/error.hpp"
#include "core/mesh.hpp"
#include "io/atomic_file.hpp"
#include "io/bop.hpp"
#include "io/image_io.hpp"
#include "io/mesh_io.hpp"
#include "io/model_file.hpp"

namespace binpick::cli {

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

struct InfoOptions {
  std::vector<std::string> paths;
  double depth_scale = 1.0;  // mm per unit of depth images
  bool depth_scale_given = false;  // else BOP depth images use their scene_camera.json's depth_scale
};

// What one path holds: a JSON object and the same in words (one or more lines).
struct Description {
  json j;
  std::string text;
};

const char* const kKnownTypes = "binpick reads .ply .stl .obj .pcd .png .tif .tiff .exr .json .csv .bpm and BOP folders";

std::string Num(double x, int precision = 6) {
  std::ostringstream os;
  os.precision(precision);
  os << x;
  return os.str();
}

std::string Vec3Text(const Vec3f& v) { return "[" + Num(v.x()) + ", " + Num(v.y()) + ", " + Num(v.z()) + "]"; }
json Vec3Json(const Vec3f& v) { return json::array({v.x(), v.y(), v.z()}); }

template <typename Ids>
std::string IdList(const Ids& ids) {
  std::string s;
  for (const int id : ids) s += (s.empty() ? "" : " ") + std::to_string(id);
  return s;
}

// "1 face", "2 faces"; words ending in -y/-x/-ry take their irregular plural.
std::string Plural(std::size_t n, const std::string& word) {
  std::string w = word;
  if (n != 1) {
    if (w == "vertex") w = "vertices";
    else if (w.size() > 1 && w.back() == 'y') w = w.substr(0, w.size() - 1) + "ies";
    else w += "s";
  }
  return std::to_string(n) + " " + w;
}

// ---------------------------------------------------------- meshes and clouds

Description DescribeMesh(const TriangleMesh& mesh) {
  const MeshStats s = ComputeMeshStats(mesh);
  Description d;
  d.j = {{"kind", "mesh"},
         {"vertices", mesh.vertices.size()},
         {"faces", mesh.faces.size()},
         {"normals", mesh.HasNormals()},
         {"colors", mesh.HasColors()},
         {"bbox_min_mm", Vec3Json(s.min_corner)},
         {"bbox_max_mm", Vec3Json(s.max_corner)},
         {"diameter_mm", s.diameter},
         {"surface_area_mm2", s.surface_area},
         {"closed", s.closed},
         {"degenerate_faces", s.degenerate_faces}};
  std::ostringstream os;
  os << "mesh, " << Plural(mesh.vertices.size(), "vertex") << ", " << Plural(mesh.faces.size(), "face")
     << (mesh.HasNormals() ? ", normals" : ", no normals") << (mesh.HasColors() ? ", colours" : ", no colours") << "\n"
     << "  bounding box " << Vec3Text(s.min_corner) << " .. " << Vec3Text(s.max_corner) << " mm (size "
     << Vec3Text(s.max_corner - s.min_corner) << ")\n"
     << "  diameter " << Num(s.diameter) << " mm, " << (s.closed ? "closed" : "not closed");
  if (s.degenerate_faces) os << ", " << Plural(s.degenerate_faces, "degenerate face");
  d.text = os.str();
  return d;
}

Description DescribeCloud(const PointCloud& cloud) {
  const PointCloud valid = RemoveInvalid(cloud);
  Vec3f lo = Vec3f::Zero(), hi = Vec3f::Zero();
  Bounds(valid, lo, hi);
  const double diameter = valid.empty() ? 0.0 : Diameter(valid.positions);
  Description d;
  d.j = {{"kind", "point_cloud"},
         {"points", cloud.size()},
         {"valid_points", valid.size()},
         {"organized", cloud.IsOrganized()},
         {"normals", cloud.HasNormals()},
         {"colors", cloud.HasColors()},
         {"bbox_min_mm", Vec3Json(lo)},
         {"bbox_max_mm", Vec3Json(hi)},
         {"diameter_mm", diameter}};
  if (cloud.IsOrganized()) {
    d.j["width"] = cloud.width;
    d.j["height"] = cloud.height;
  }
  std::ostringstream os;
  os << "point cloud, " << Plural(cloud.size(), "point");
  if (valid.size() != cloud.size()) os << " (" << valid.size() << " valid)";
  if (cloud.IsOrganized()) os << ", organized " << cloud.width << "x" << cloud.height;
  os << (cloud.HasNormals() ? ", normals" : ", no normals") << (cloud.HasColors() ? ", colours" : ", no colours") << "\n"
     << "  bounding box " << Vec3Text(lo) << " .. " << Vec3Text(hi) << " mm, diameter " << Num(diameter) << " mm";
  d.text = os.str();
  return d;
}

Description DescribeGeometryFile(const std::string& path) {
  if (io::LowerExtension(path) == "pcd") return DescribeCloud(io::ReadPointCloud(path));
  TriangleMesh mesh = io::ReadMesh(path);
  if (mesh.faces.empty()) return DescribeCloud(io::MeshVerticesAsCloud(mesh));  // a PLY point cloud
  return DescribeMesh(mesh);
}

// -------------------------------------------------------------------- images

std::optional<BopCamera> FindDatasetCamera(const fs::path& scene_dir);

// Image size of a scene's images: from the dataset's camera.json, else a size
// that accepts any principal point (the size is unknown; the file is checked all the same).
constexpr int kUnknownSize = 1 << 20;
int SceneWidth(const std::optional<BopCamera>& cam) { return cam ? cam->K.width : kUnknownSize; }
int SceneHeight(const std::optional<BopCamera>& cam) { return cam ? cam->K.height : kUnknownSize; }

// For ROOT/<split>/NNNNNN/depth/IIIIII.png: the image's depth_scale from the
// scene's scene_camera.json, if that file lists the image.
std::optional<double> BopSceneDepthScale(const std::string& path) {
  const fs::path p = fs::absolute(path);
  if (p.parent_path().filename() != "depth") return std::nullopt;
  const fs::path scene_dir = p.parent_path().parent_path();
  std::error_code ec;
  if (!fs::is_regular_file(scene_dir / "scene_camera.json", ec)) return std::nullopt;
  int im_id = -1;
  const std::string stem = p.stem().string();
  const auto r = std::from_chars(stem.data(), stem.data() + stem.size(), im_id);
  if (r.ec != std::errc() || r.ptr != stem.data() + stem.size()) return std::nullopt;
  const auto cam = FindDatasetCamera(scene_dir);
  const auto cams = io::ReadSceneCamera((scene_dir / "scene_camera.json").string(), SceneWidth(cam), SceneHeight(cam));
  const auto it = cams.find(im_id);
  if (it == cams.end()) return std::nullopt;
  return it->second.depth_scale;
}

Description DescribeImage(const std::string& path, const InfoOptions& opts) {
  const std::optional<double> scene_scale = opts.depth_scale_given ? std::nullopt : BopSceneDepthScale(path);
  const double depth_scale = scene_scale.value_or(opts.depth_scale);
  const io::ImageFileInfo info = io::DescribeImageFile(path, depth_scale);
  Description d;
  d.j = {{"kind", "image"},     {"width", info.width}, {"height", info.height}, {"channels", info.channels},
         {"bits", info.bits},   {"float", info.is_float}, {"format", info.description}};
  std::ostringstream os;
  os << "image " << info.width << "x" << info.height << ", " << info.description << " (" << Plural(std::size_t(info.channels), "channel")
     << ", " << info.bits << "-bit" << (info.is_float ? " float" : "") << ")";
  if (info.is_depth) {
    const double total = double(info.width) * info.height;
    d.j["depth"] = {{"depth_scale", depth_scale},
                    {"depth_scale_from", scene_scale ? "scene_camera.json" : "--depth-scale"},
                    {"valid_pixels", info.valid_depth_pixels},
                    {"valid_fraction", info.valid_depth_pixels / total},
                    {"min_mm", info.min_depth_mm},
                    {"max_mm", info.max_depth_mm}};
    os << "\n  depth (x " << Num(depth_scale) << " mm" << (scene_scale ? ", from scene_camera.json" : "") << "): " << info.valid_depth_pixels << " valid pixels ("
       << Num(100.0 * info.valid_depth_pixels / total, 3) << "%)";
    if (info.valid_depth_pixels) os << ", " << Num(info.min_depth_mm) << " .. " << Num(info.max_depth_mm) << " mm";
  }
  d.text = os.str();
  return d;
}

// ----------------------------------------------------------------- BOP files

json CameraJson(const BopCamera& c) {
  return {{"width", c.K.width}, {"height", c.K.height}, {"fx", c.K.fx}, {"fy", c.K.fy},
          {"cx", c.K.cx},       {"cy", c.K.cy},         {"depth_scale", c.depth_scale}};
}
std::string CameraText(const BopCamera& c) {
  return std::to_string(c.K.width) + "x" + std::to_string(c.K.height) + ", fx " + Num(c.K.fx, 10) + " fy " + Num(c.K.fy, 10) +
         " cx " + Num(c.K.cx, 10) + " cy " + Num(c.K.cy, 10) + ", depth scale " + Num(c.depth_scale, 10);
}

// camera.json of the dataset a scene file belongs to (ROOT/<split>/NNNNNN/file), if any.
std::optional<BopCamera> FindDatasetCamera(const fs::path& scene_dir) {
  const fs::path camera = fs::absolute(scene_dir).parent_path().parent_path() / "camera.json";
  std::error_code ec;
  if (!fs::is_regular_file(camera, ec)) return std::nullopt;
  return io::ReadBopCamera(camera.string());
}

std::map<int, int> CountObjects(const std::map<int, std::vector<BopGtInstance>>& gt) {
  std::map<int, int> counts;
  for (const auto& [im_id, list] : gt)
    for (const BopGtInstance& g : list) ++counts[g.obj_id];
  return counts;
}

json CountsJson(const std::map<int, int>& counts) {
  json j = json::object();
  for (const auto& [id, n] : counts) j[std::to_string(id)] = n;
  return j;
}

std::string IdRange(const std::vector<int>& ids) {
  if (ids.empty()) return "none";
  return ids.size() == 1 ? std::to_string(ids.front()) : std::to_string(ids.front()) + ".." + std::to_string(ids.back());
}

Description DescribeSceneCamera(const std::string& path) {
  const auto cam = FindDatasetCamera(fs::path(path).parent_path());
  const int w = SceneWidth(cam), h = SceneHeight(cam);
  const auto cams = io::ReadSceneCamera(path, w, h);
  std::vector<int> ids;
  std::set<double> scales;
  std::size_t with_pose = 0;
  for (const auto& [id, c] : cams) {
    ids.push_back(id);
    scales.insert(c.depth_scale);
    with_pose += c.T_camera_world.has_value();
  }
  Description d;
  d.j = {{"kind", "bop_scene_camera"}, {"images", cams.size()}, {"image_ids", ids},
         {"depth_scales", std::vector<double>(scales.begin(), scales.end())}, {"world_poses", with_pose}};
  d.j["image_size"] = cam ? json::array({w, h}) : json(nullptr);
  std::string sc;
  for (double s : scales) sc += (sc.empty() ? "" : ", ") + Num(s);
  d.text = "BOP scene cameras: " + Plural(cams.size(), "image") + " (ids " + IdRange(ids) + "), depth scale " + (sc.empty() ? "-" : sc) +
           ", " + std::to_string(with_pose) + " with a world pose" +
           (cam ? ", image size " + std::to_string(w) + "x" + std::to_string(h) + " from camera.json" : ", image size unknown (no camera.json two folders up)");
  return d;
}

Description DescribeSceneGt(const std::string& path) {
  const auto gt = io::ReadSceneGt(path);
  const auto counts = CountObjects(gt);
  std::size_t instances = 0;
  for (const auto& [id, list] : gt) instances += list.size();
  Description d;
  d.j = {{"kind", "bop_scene_gt"}, {"images", gt.size()}, {"instances", instances}, {"objects", CountsJson(counts)}};
  std::vector<int> objs;
  for (const auto& [id, n] : counts) objs.push_back(id);
  d.text = "BOP ground truth: " + Plural(gt.size(), "image") + ", " + Plural(instances, "instance") + " of " + Plural(counts.size(), "object") +
           (objs.empty() ? "" : " (" + IdList(objs) + ")");
  return d;
}

Description DescribeSceneGtInfo(const std::string& path) {
  const auto info = io::ReadSceneGtInfo(path);
  const fs::path gt_path = fs::path(path).parent_path() / "scene_gt.json";
  std::error_code ec;
  const bool checked = fs::is_regular_file(gt_path, ec);
  if (checked) io::CheckGtInfoMatchesGt(io::ReadSceneGt(gt_path.string()), info, path);
  std::size_t entries = 0, visible = 0;
  double fract = 0;
  for (const auto& [id, list] : info)
    for (const BopGtInfo& g : list) {
      ++entries;
      visible += g.px_count_visib > 0;
      fract += g.visib_fract;
    }
  Description d;
  d.j = {{"kind", "bop_scene_gt_info"}, {"images", info.size()}, {"entries", entries}, {"visible_entries", visible},
         {"mean_visib_fract", entries ? fract / entries : 0.0}, {"matches_scene_gt", checked ? json(true) : json(nullptr)}};
  d.text = "BOP ground-truth visibility: " + Plural(info.size(), "image") + ", " + Plural(entries, "entry") + " (" + std::to_string(visible) +
           " visible, mean visible fraction " + Num(entries ? fract / entries : 0.0, 3) + ")" +
           (checked ? ", consistent with scene_gt.json" : "");
  return d;
}

Description DescribeModelsInfo(const std::string& path) {
  const auto info = io::ReadModelsInfo(path);
  Description d;
  json objects = json::object();
  std::vector<int> ids, symmetric;
  std::ostringstream os;
  os << "BOP models info: " << Plural(info.size(), "object");
  for (const auto& [id, m] : info) {
    ids.push_back(id);
    const bool sym = !m.symmetries_discrete.empty() || !m.symmetries_continuous.empty();
    if (sym) symmetric.push_back(id);
    objects[std::to_string(id)] = {{"diameter_mm", m.diameter},
                                   {"size_mm", {m.size_x, m.size_y, m.size_z}},
                                   {"discrete_symmetries", m.symmetries_discrete.size()},
                                   {"continuous_symmetries", m.symmetries_continuous.size()}};
    os << "\n  obj " << id << ": diameter " << Num(m.diameter) << " mm, size " << Num(m.size_x) << " x " << Num(m.size_y) << " x "
       << Num(m.size_z) << " mm";
    if (!m.symmetries_discrete.empty()) os << ", " << Plural(m.symmetries_discrete.size(), "discrete symmetry");
    if (!m.symmetries_continuous.empty()) os << ", " << Plural(m.symmetries_continuous.size(), "continuous symmetry");
  }
  d.j = {{"kind", "bop_models_info"}, {"objects", objects}, {"object_ids", ids}, {"symmetric_objects", symmetric}};
  d.text = os.str();
  return d;
}

Description DescribeTargets(const std::string& path) {
  const auto targets = io::ReadTargets(path);
  std::set<int> scenes, objects;
  std::set<std::pair<int, int>> images;
  std::size_t instances = 0;
  for (const BopTarget& t : targets) {
    scenes.insert(t.scene_id);
    objects.insert(t.obj_id);
    images.insert({t.scene_id, t.im_id});
    instances += std::size_t(t.inst_count);
  }
  Description d;
  d.j = {{"kind", "bop_targets"}, {"targets", targets.size()}, {"instances", instances}, {"scenes", scenes.size()},
         {"images", images.size()}, {"object_ids", std::vector<int>(objects.begin(), objects.end())}};
  d.text = "BOP test targets: " + Plural(targets.size(), "target") + " (" + Plural(instances, "instance") + ") in " + Plural(images.size(), "image") +
           " of " + Plural(scenes.size(), "scene") + ", objects " + IdList(objects);
  return d;
}

Description DescribeResults(const std::string& path) {
  const auto results = io::ReadResultsCsv(path);
  std::set<int> objects;
  std::set<std::pair<int, int>> images;
  for (const BopResult& r : results) {
    objects.insert(r.obj_id);
    images.insert({r.scene_id, r.im_id});
  }
  Description d;
  d.j = {{"kind", "bop_results"}, {"estimates", results.size()}, {"images", images.size()},
         {"object_ids", std::vector<int>(objects.begin(), objects.end())}};
  d.text = "BOP results: " + Plural(results.size(), "pose estimate") + " in " + Plural(images.size(), "image") + ", objects " + IdList(objects);
  return d;
}

bool IsBopJsonName(const std::string& path) {
  const std::string name = fs::path(path).filename().string();
  return name == "camera.json" || name == "scene_camera.json" || name == "scene_gt.json" || name == "scene_gt_info.json" ||
         name == "models_info.json" || name == "test_targets_bop19.json";
}

Description DescribeBopJson(const std::string& path) {
  const std::string name = fs::path(path).filename().string();
  if (name == "camera.json") {
    const BopCamera c = io::ReadBopCamera(path);
    return {{{"kind", "bop_camera"}, {"camera", CameraJson(c)}}, "BOP camera: " + CameraText(c)};
  }
  if (name == "scene_camera.json") return DescribeSceneCamera(path);
  if (name == "scene_gt.json") return DescribeSceneGt(path);
  if (name == "scene_gt_info.json") return DescribeSceneGtInfo(path);
  if (name == "models_info.json") return DescribeModelsInfo(path);
  if (name == "test_targets_bop19.json") return DescribeTargets(path);
  throw InputError(path, "unknown JSON file (binpick recognises the BOP files camera.json, scene_camera.json, scene_gt.json, "
                         "scene_gt_info.json, models_info.json and test_targets_bop19.json by name)");
}

// --------------------------------------------------------------- BOP folders

std::size_t CountFiles(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return 0;
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir, ec)) n += e.is_regular_file(ec);
  return n;
}

Description DescribeBopScene(const std::string& dir) {
  const auto cam = FindDatasetCamera(dir);
  const int w = SceneWidth(cam), h = SceneHeight(cam);
  const io::BopScene scene = io::ReadBopScene(dir, w, h);
  const auto counts = CountObjects(scene.gt);
  std::size_t instances = 0;
  for (const auto& [id, list] : scene.gt) instances += list.size();
  json files = json::object();
  std::string files_text;
  for (const char* kind : {"depth", "rgb", "gray", "mask", "mask_visib"}) {
    const std::size_t n = CountFiles(fs::path(dir) / kind);
    if (!n) continue;
    files[kind] = n;
    files_text += std::string(files_text.empty() ? "" : ", ") + kind + " " + std::to_string(n);
  }
  std::vector<int> objs;
  for (const auto& [id, n] : counts) objs.push_back(id);
  Description d;
  d.j = {{"kind", "bop_scene"}, {"images", scene.cameras.size()}, {"ground_truth", scene.has_gt}, {"instances", instances},
         {"objects", CountsJson(counts)}, {"image_files", files}};
  d.text = "BOP scene: " + Plural(scene.cameras.size(), "image") +
           (scene.has_gt ? ", " + Plural(instances, "ground-truth instance") + " of objects " + IdList(objs) : ", no ground truth") +
           (scene.has_gt_info ? ", visibility info" : "") + (files_text.empty() ? "" : "\n  files: " + files_text);
  return d;
}

Description DescribeBopDataset(const std::string& root) {
  const BopCamera camera = io::ReadBopCamera((fs::path(root) / "camera.json").string());
  const io::BopDatasetIndex index = io::IndexBopDataset(root, "");
  std::size_t images = 0, instances = 0;
  std::set<int> gt_objects;
  for (const auto& [scene_id, ids] : index.images) {
    images += ids.size();
    const io::BopScene scene = io::ReadBopScene(io::BopSceneDir(root, index.split, scene_id), camera.K.width, camera.K.height);
    for (const auto& [id, list] : scene.gt)
      for (const BopGtInstance& g : list) {
        ++instances;
        gt_objects.insert(g.obj_id);
      }
  }
  Description d;
  d.j = {{"kind", "bop_dataset"}, {"camera", CameraJson(camera)}, {"split", index.split}, {"scenes", index.images.size()},
         {"images", images}, {"ground_truth_instances", instances},
         {"ground_truth_object_ids", std::vector<int>(gt_objects.begin(), gt_objects.end())}};
  std::vector<int> scene_ids;
  for (const auto& [id, ids] : index.images) scene_ids.push_back(id);
  std::ostringstream os;
  os << "BOP dataset, camera " << CameraText(camera) << "\n  split " << index.split << ": " << Plural(index.images.size(), "scene") << " ("
     << IdList(scene_ids) << "), " << Plural(images, "image") << ", " << Plural(instances, "ground-truth instance");
  std::error_code ec;
  const fs::path models_info = fs::path(root) / "models" / "models_info.json";
  if (fs::is_regular_file(models_info, ec)) {
    const auto info = io::ReadModelsInfo(models_info.string());
    std::vector<int> ids, missing;
    for (const auto& [id, m] : info) {
      ids.push_back(id);
      if (!fs::is_regular_file(io::BopModelPath(root, id), ec)) missing.push_back(id);
    }
    d.j["objects"] = ids;
    d.j["missing_models"] = missing;
    os << "\n  models: " << Plural(ids.size(), "object") << " (" << IdList(ids) << ")";
    if (!missing.empty()) os << ", no obj_NNNNNN.ply for " << IdList(missing);
  }
  const fs::path targets = fs::path(root) / "test_targets_bop19.json";
  if (fs::is_regular_file(targets, ec)) {
    const auto t = io::ReadTargets(targets.string());
    d.j["targets"] = t.size();
    os << "\n  test targets: " << t.size();
  }
  d.text = os.str();
  return d;
}

bool IsBopRoot(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / "camera.json", ec);
}
bool IsBopScene(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / "scene_camera.json", ec);
}

// ---------------------------------------------------------------- dispatch

enum class FileKind { kGeometry, kImage, kBopJson, kResults, kModel, kText, kUnknown };

FileKind KindOf(const std::string& path) {
  const std::string ext = io::LowerExtension(path);
  if (ext == "ply" || ext == "stl" || ext == "obj" || ext == "pcd") return FileKind::kGeometry;
  if (ext == "png" || ext == "tif" || ext == "tiff" || ext == "exr") return FileKind::kImage;
  if (ext == "json") return FileKind::kBopJson;
  if (ext == "csv") return FileKind::kResults;
  if (ext == "bpm") return FileKind::kModel;
  if (ext == "md" || ext == "txt") return FileKind::kText;
  return FileKind::kUnknown;
}

Description DescribeFile(const std::string& path, const InfoOptions& opts) {
  switch (KindOf(path)) {
    case FileKind::kGeometry: return DescribeGeometryFile(path);
    case FileKind::kImage: return DescribeImage(path, opts);
    case FileKind::kBopJson: return DescribeBopJson(path);
    case FileKind::kResults: return DescribeResults(path);
    default: throw InputError(path, std::string("unknown file type (") + kKnownTypes + ")");
  }
}

// Every data file under `dir` (sorted), BOP dataset roots summarised as well.
// A file that cannot be read is reported in its entry and counted in `failures`.
Description DescribeTree(const std::string& dir, const InfoOptions& opts, std::size_t& failures) {
  std::vector<fs::path> paths;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec))
    paths.push_back(it->path());
  if (ec) throw InputError(dir, "cannot list folder: " + ec.message());
  std::sort(paths.begin(), paths.end());

  Description d;
  json entries = json::array();
  json skipped = json::array();
  std::ostringstream os;  // one line per item, each starting with "\n"
  std::size_t described = 0;
  for (const fs::path& p : paths) {
    const std::string path = p.string();
    const bool is_dir = fs::is_directory(p, ec);
    if (is_dir && !IsBopRoot(p)) continue;
    if (!is_dir && !fs::is_regular_file(p, ec)) continue;
    const FileKind kind = is_dir ? FileKind::kUnknown : KindOf(path);
    const bool other_json = kind == FileKind::kBopJson && !IsBopJsonName(path);
    if (!is_dir && (kind == FileKind::kText || kind == FileKind::kUnknown || kind == FileKind::kModel || other_json)) {
      const std::string reason = kind == FileKind::kText    ? "not a data file"
                                 : kind == FileKind::kModel ? "binpick model file: run `binpick info` on it directly"
                                 : other_json               ? "JSON file that is not a BOP file"
                                                            : "unknown file type";
      skipped.push_back({{"path", path}, {"reason", reason}});
      os << "\n" << path << ": skipped (" << reason << ")";
      continue;
    }
    try {
      Description e = is_dir ? DescribeBopDataset(path) : DescribeFile(path, opts);
      e.j["path"] = path;
      entries.push_back(std::move(e.j));
      std::string text = e.text;
      for (std::size_t pos = 0; (pos = text.find('\n', pos)) != std::string::npos; pos += 3) text.replace(pos, 1, "\n  ");
      os << "\n" << path << ": " << text;
      ++described;
    } catch (const InputError& err) {
      ++failures;
      entries.push_back({{"path", path}, {"error", err.what()}});
      os << "\n" << path << ": ERROR " << err.what();
    }
  }
  d.j = {{"kind", "folder"}, {"entries", entries}, {"skipped", skipped}, {"errors", failures}};
  d.text = "folder: " + Plural(described, "data item") + ", " + std::to_string(skipped.size()) + " skipped, " +
           Plural(failures, "error") + os.str();
  return d;
}

Description DescribePath(const std::string& path, const InfoOptions& opts, std::size_t& failures) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    if (IsBopRoot(path)) return DescribeBopDataset(path);
    if (IsBopScene(path)) return DescribeBopScene(path);
    return DescribeTree(path, opts, failures);
  }
  const FileKind kind = KindOf(path);
  if (kind == FileKind::kText) return {{{"kind", "text"}, {"note", "not a data file"}}, "not a data file"};
  if (kind == FileKind::kUnknown) throw InputError(path, std::string("unknown file type (") + kKnownTypes + ")");
  if (!fs::exists(path, ec)) throw InputError(path, "no such file or folder");
  return DescribeFile(path, opts);
}

int RunInfo(const InfoOptions& opts, const GlobalOptions& g) {
  if (!(std::isfinite(opts.depth_scale) && opts.depth_scale > 0))
    throw UsageError("--depth-scale must be a positive number, got " + Num(opts.depth_scale));
  json all = json::array();
  std::size_t failures = 0;
  for (const std::string& path : opts.paths) {
    if (KindOf(path) == FileKind::kModel && !fs::is_directory(path)) {
      // Model files: the training component's summary, the same as `binpick train` prints.
      const PartModel model = io::ReadModel(path);
      if (g.json) all.push_back(ModelSummaryJson(model, path));
      else PrintModelSummary(model, path, false);
      continue;
    }
    Description d = DescribePath(path, opts, failures);
    if (g.json) {
      d.j["path"] = path;
      all.push_back(std::move(d.j));
    } else {
      std::cout << path << ": " << d.text << "\n";
    }
  }
  if (g.json) PrintJson(all.size() == 1 ? all[0] : all);
  std::cout.flush();
  if (failures) {
    LogWarn(Plural(failures, "file") + " could not be read (see ERROR above)");
    return kExitBadInput;
  }
  return kExitOk;
}

const Registrar kInfo{"info", "Describe mesh, cloud, image and BOP files and folders",
                      [](CLI::App& app, const GlobalOptions& g) -> Action {
                        auto opts = std::make_shared<InfoOptions>();
                        app.add_option("paths", opts->paths, "Files or folders to describe")->required();
                        CLI::Option* scale = app.add_option("--depth-scale", opts->depth_scale,
                                                            "Millimetres per unit of depth images (BOP depth_scale); default: "
                                                            "the scene's scene_camera.json for BOP depth images, else 1");
                        return [opts, scale, &g]() -> int {
                          opts->depth_scale_given = scale->count() > 0;
                          return RunInfo(*opts, g);
                        };
                      }};

}  // namespace
}  // namespace binpick::cli

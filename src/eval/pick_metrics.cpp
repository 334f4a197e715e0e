// Pick metrics on BOP data (pick_metrics.hpp): the pure computation, then the
// thin file layer (picks JSON, models, scene_gt, scene_gt_info).
#include "eval/pick_metrics.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "eval/pose_error.hpp"
#include "io/atomic_file.hpp"
#include "io/bop.hpp"
#include "io/mesh_io.hpp"
#include "io/pick_json.hpp"

namespace binpick::eval {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string ImageName(int scene_id, int im_id) {
  return "scene " + std::to_string(scene_id) + " image " + std::to_string(im_id);
}

// The GT instance of `obj_id` nearest to the pick by ADI.
void MatchPick(const PickMetricsObject& object, const PickMetricsImage& image, const PickRecord& pick,
               const PickMetricsConfig& config, PickJudged& out) {
  for (std::size_t g = 0; g < image.gt.size(); ++g) {
    if (image.gt[g].obj_id != pick.obj_id) continue;
    const double adi = Adi(pick.T_camera_object, image.gt[g].T_camera_object, object.points);
    if (out.gt_id < 0 || adi < out.adi_mm) out.gt_id = int(g), out.adi_mm = adi;
  }
  if (out.gt_id < 0) return;
  out.correct = out.adi_mm <= config.adi_k * object.diameter;
  out.visib_fract = image.gt_info[std::size_t(out.gt_id)].visib_fract;
}

double Ratio(int num, int den) { return den > 0 ? double(num) / double(den) : 0.0; }

}  // namespace

PickMetricsResult EvaluatePicks(const PickMetricsDataset& dataset, const std::vector<PickImage>& images,
                                const PickMetricsConfig& config) {
  PickMetricsResult r;
  double time_sum = 0;
  int timed = 0;
  for (const PickImage& im : images) {
    const auto it = dataset.images.find({im.scene_id, im.im_id});
    if (it == dataset.images.end())
      throw InputError(ImageName(im.scene_id, im.im_id), "is in the picks file but not in the dataset");
    const PickMetricsImage& gt = it->second;
    if (gt.gt_info.size() != gt.gt.size())
      throw InputError(ImageName(im.scene_id, im.im_id), "has " + std::to_string(gt.gt.size()) + " GT instances but " +
                                                             std::to_string(gt.gt_info.size()) + " scene_gt_info entries");
    ++r.images;
    if (im.time_ms >= 0) time_sum += im.time_ms, ++timed;
    if (!im.picks.empty()) ++r.images_with_pick;
    for (std::size_t k = 0; k < im.picks.size(); ++k) {
      const PickRecord& pick = im.picks[k];
      const auto obj = dataset.objects.find(pick.obj_id);
      if (obj == dataset.objects.end())
        throw InputError(ImageName(im.scene_id, im.im_id), "a pick names object " + std::to_string(pick.obj_id) +
                                                               ", which the dataset's models_info.json lacks");
      PickJudged j;
      j.scene_id = im.scene_id;
      j.im_id = im.im_id;
      j.rank = int(k);
      j.obj_id = pick.obj_id;
      j.declared_occlusion_free = pick.occluded_fraction <= config.declared_max_occlusion;
      MatchPick(obj->second, gt, pick, config, j);
      const bool unoccluded = j.correct && j.visib_fract >= config.min_visib_fract;
      ++r.picks;
      r.correct_picks += j.correct;
      if (k == 0) r.top1_correct += j.correct;
      if (j.declared_occlusion_free) {
        ++r.declared_occlusion_free;
        r.declared_true_positive += j.correct;
        r.declared_unoccluded += unoccluded;
        r.declared_wrong_pose += !j.correct;
        if (k == 0) r.top1_declared_true_positive += j.correct, r.top1_declared_unoccluded += unoccluded;
      }
      r.judged.push_back(j);
    }
  }
  r.top1_correctness = Ratio(r.top1_correct, r.images_with_pick);
  r.occlusion_free_precision = Ratio(r.declared_unoccluded, r.declared_true_positive);
  r.top1_occlusion_free_precision = Ratio(r.top1_declared_unoccluded, r.top1_declared_true_positive);
  r.mean_time_ms = timed > 0 ? time_sum / timed : -1.0;
  return r;
}

// ---- File layer ---------------------------------------------------------------

namespace {

int IntField(const json& j, const char* name, const std::string& source, const std::string& where) {
  const auto it = j.find(name);
  if (it == j.end()) throw InputError(source, where + "." + name + " is missing");
  if (!it->is_number_integer()) throw InputError(source, where + "." + name + " must be an integer");
  return it->get<int>();
}

double NumberField(const json& j, const char* name, double fallback, const std::string& source, const std::string& where) {
  const auto it = j.find(name);
  if (it == j.end()) return fallback;
  if (!it->is_number() || !std::isfinite(it->get<double>()))
    throw InputError(source, where + "." + name + " must be a finite number");
  return it->get<double>();
}

std::string ModelsDir(const std::string& root) {
  const fs::path eval_dir = fs::path(root) / "models_eval";
  if (fs::is_directory(eval_dir)) return eval_dir.string();
  return (fs::path(root) / "models").string();
}

}  // namespace

std::vector<PickImage> ParsePickImages(std::string_view bytes, const std::string& source) {
  json j;
  try {
    j = json::parse(bytes);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number that overflows
    throw InputError(source, std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object() || !j.contains("images") || !j["images"].is_array())
    throw InputError(source, "expected {\"images\": [...]} as written by `binpick pick --bop`");
  std::vector<PickImage> out;
  std::set<std::pair<int, int>> seen;
  for (std::size_t i = 0; i < j["images"].size(); ++i) {
    const json& ij = j["images"][i];
    const std::string where = "images[" + std::to_string(i) + "]";
    if (!ij.is_object()) throw InputError(source, where + " must be an object");
    PickImage im;
    im.scene_id = IntField(ij, "scene_id", source, where);
    im.im_id = IntField(ij, "im_id", source, where);
    if (!seen.insert({im.scene_id, im.im_id}).second)
      throw InputError(source, where + " repeats " + ImageName(im.scene_id, im.im_id));
    im.time_ms = NumberField(ij, "time_ms", -1.0, source, where);
    const auto picks = ij.find("picks");
    if (picks == ij.end() || !picks->is_array()) throw InputError(source, where + ".picks must be an array");
    for (std::size_t k = 0; k < picks->size(); ++k) {
      const json& pj = (*picks)[k];
      const std::string pw = where + ".picks[" + std::to_string(k) + "]";
      if (!pj.is_object()) throw InputError(source, pw + " must be an object");
      PickRecord p;
      p.obj_id = IntField(pj, "obj_id", source, pw);
      p.score = NumberField(pj, "score", 0.0, source, pw);
      p.occluded_fraction = NumberField(pj, "occluded_fraction", 0.0, source, pw);
      if (p.occluded_fraction < 0 || p.occluded_fraction > 1)
        throw InputError(source, pw + ".occluded_fraction must be in [0, 1]");
      if (pj.contains("layer")) p.layer = IntField(pj, "layer", source, pw);
      if (!pj.contains("T_camera_object")) throw InputError(source, pw + ".T_camera_object is missing");
      p.T_camera_object = io::PoseFromJson(pj["T_camera_object"], source, pw + ".T_camera_object");
      im.picks.push_back(p);
    }
    out.push_back(std::move(im));
  }
  return out;
}

std::vector<PickImage> ReadPickImages(const std::string& path) { return ParsePickImages(io::ReadFileBytes(path), path); }

PickMetricsDataset LoadPickMetricsDataset(const std::string& dataset_root, const std::string& split,
                                          const std::vector<PickImage>& images) {
  if (!fs::is_directory(dataset_root)) throw InputError(dataset_root, "is not a folder (expected a BOP dataset root)");
  PickMetricsDataset d;
  const std::string models_dir = ModelsDir(dataset_root);
  const std::string info_path = (fs::path(models_dir) / "models_info.json").string();
  const auto infos = io::ReadModelsInfo(info_path);
  std::set<int> obj_ids;
  std::map<int, std::set<int>> scenes;
  for (const PickImage& im : images) {
    scenes[im.scene_id].insert(im.im_id);
    for (const PickRecord& p : im.picks) obj_ids.insert(p.obj_id);
  }
  for (int obj : obj_ids) {
    const auto it = infos.find(obj);
    if (it == infos.end())
      throw InputError(info_path, "has no entry for object " + std::to_string(obj) + ", which the picks name");
    if (!(it->second.diameter > 0)) throw InputError(info_path, "object " + std::to_string(obj) + " has a non-positive diameter");
    char name[32];
    std::snprintf(name, sizeof name, "obj_%06d.ply", obj);
    const std::string mesh_path = (fs::path(models_dir) / name).string();
    PickMetricsObject o;
    o.points = io::ReadMesh(mesh_path).vertices;
    if (o.points.empty()) throw InputError(mesh_path, "has no vertices");
    o.diameter = it->second.diameter;
    d.objects.emplace(obj, std::move(o));
  }
  for (const auto& [scene_id, im_ids] : scenes) {
    const std::string dir = io::BopSceneDir(dataset_root, split, scene_id);
    const std::string gt_path = (fs::path(dir) / "scene_gt.json").string();
    const std::string info_file = (fs::path(dir) / "scene_gt_info.json").string();
    const auto gt = io::ReadSceneGt(gt_path);
    const auto gt_info = io::ReadSceneGtInfo(info_file);
    io::CheckGtInfoMatchesGt(gt, gt_info, info_file);
    for (int im : im_ids) {
      const auto g = gt.find(im);
      const auto gi = gt_info.find(im);
      if (g == gt.end()) throw InputError(gt_path, "has no entry for image " + std::to_string(im) + ", which the picks name");
      if (gi == gt_info.end())
        throw InputError(info_file, "has no entry for image " + std::to_string(im) + ", which the picks name");
      d.images.emplace(std::make_pair(scene_id, im), PickMetricsImage{g->second, gi->second});
    }
  }
  return d;
}

PickMetricsResult EvaluatePicks(const std::string& dataset_root, const std::string& split,
                                const std::vector<PickImage>& images, const PickMetricsConfig& config) {
  return EvaluatePicks(LoadPickMetricsDataset(dataset_root, split, images), images, config);
}

}  // namespace binpick::eval

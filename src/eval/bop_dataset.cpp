// The thin dataset layer of the BOP evaluation: reads the files of a BOP
// dataset root into an EvalDataset (see bop_eval.hpp). No metric code here.
#include <cstdio>
#include <filesystem>
#include <set>

#include "core/error.hpp"
#include "eval/bop_eval.hpp"
#include "io/bop.hpp"
#include "io/image_io.hpp"
#include "io/mesh_io.hpp"

namespace binpick::eval {
namespace {

namespace fs = std::filesystem;

// models_eval/ when present (the toolkit's model_type = "eval"), else models/.
std::string ModelsDir(const std::string& root) {
  const fs::path eval_dir = fs::path(root) / "models_eval";
  if (fs::is_directory(eval_dir)) return eval_dir.string();
  return (fs::path(root) / "models").string();
}

std::string ModelFile(const std::string& models_dir, int obj_id) {
  char name[32];
  std::snprintf(name, sizeof(name), "obj_%06d.ply", obj_id);
  return (fs::path(models_dir) / name).string();
}

}  // namespace

EvalDataset LoadEvalDataset(const std::string& dataset_root, const std::string& split,
                            const std::vector<BopTarget>& targets, const EvalConfig& config) {
  if (!fs::is_directory(dataset_root)) throw InputError(dataset_root, "is not a folder (expected a BOP dataset root)");
  EvalDataset dataset;

  const std::string models_dir = ModelsDir(dataset_root);
  const std::string info_path = (fs::path(models_dir) / "models_info.json").string();
  const std::map<int, BopModelInfo> infos = io::ReadModelsInfo(info_path);
  std::set<int> obj_ids;
  for (const BopTarget& t : targets) obj_ids.insert(t.obj_id);
  for (int obj_id : obj_ids) {
    const auto it = infos.find(obj_id);
    if (it == infos.end())
      throw InputError(info_path, "has no entry for object " + std::to_string(obj_id) + ", which the targets name");
    if (!(it->second.diameter > 0))
      throw InputError(info_path, "object " + std::to_string(obj_id) + " has a non-positive diameter");
    EvalObject object;
    object.info = it->second;
    object.mesh = io::ReadMesh(ModelFile(models_dir, obj_id));
    if (object.mesh.vertices.empty())
      throw InputError(ModelFile(models_dir, obj_id), "has no vertices");
    dataset.objects.emplace(obj_id, std::move(object));
  }

  const BopCamera camera = io::ReadBopCamera((fs::path(dataset_root) / "camera.json").string());
  const bool need_depth = config.vsd || config.vsd_fixed;
  std::map<int, std::set<int>> images;  // scene -> image ids named by the targets
  for (const BopTarget& t : targets) images[t.scene_id].insert(t.im_id);
  for (const auto& [scene_id, im_ids] : images) {
    const std::string scene_dir = io::BopSceneDir(dataset_root, split, scene_id);
    const auto cameras = io::ReadSceneCamera((fs::path(scene_dir) / "scene_camera.json").string(), camera.K.width,
                                             camera.K.height);
    const auto gt = io::ReadSceneGt((fs::path(scene_dir) / "scene_gt.json").string());
    const auto gt_info = io::ReadSceneGtInfo((fs::path(scene_dir) / "scene_gt_info.json").string());
    for (int im_id : im_ids) {
      const std::string where = scene_dir + " image " + std::to_string(im_id);
      const auto cam = cameras.find(im_id);
      const auto g = gt.find(im_id);
      const auto gi = gt_info.find(im_id);
      if (cam == cameras.end()) throw InputError(where, "is a target but scene_camera.json has no entry for it");
      if (g == gt.end()) throw InputError(where, "is a target but scene_gt.json has no entry for it");
      if (gi == gt_info.end()) throw InputError(where, "is a target but scene_gt_info.json has no entry for it");
      EvalImage image;
      image.K = cam->second.K;
      image.gt = g->second;
      image.gt_info = gi->second;
      if (need_depth) {
        const std::string depth_path = io::BopImagePath(scene_dir, "depth", im_id);
        image.depth = io::ReadDepthImage(depth_path, cam->second.depth_scale);
        if (image.depth.width != image.K.width || image.depth.height != image.K.height)
          throw InputError(depth_path, "is " + std::to_string(image.depth.width) + "x" +
                                           std::to_string(image.depth.height) + " but camera.json says " +
                                           std::to_string(image.K.width) + "x" + std::to_string(image.K.height));
      }
      dataset.images.emplace(std::make_pair(scene_id, im_id), std::move(image));
    }
  }
  return dataset;
}

EvalResult EvaluateBop(const std::string& dataset_root, const std::string& split,
                       const std::vector<BopResult>& results, const std::vector<BopTarget>& targets,
                       const EvalConfig& config, const ProgressFn& progress) {
  const EvalDataset dataset = LoadEvalDataset(dataset_root, split, targets, config);
  return EvaluateBop(dataset, results, targets, config, progress);
}

}  // namespace binpick::eval

// `binpick pick`: what to pick next and how (pick/pick.hpp).
//   binpick pick --model part.bpm [--model other.bpm] --depth d.png --K fx,fy,cx,cy [--depth-scale s]
//                [--gripper suction|two-finger|gripper.json] [--bin bin.json | --no-bin] [--hand-eye he.json]
//                [--strategy highest,occlusion-free[:weight],...] [--full-search]
//                --out picks.json [--overlay picks.png]
//   binpick pick --bop DIR [--split test] [--gripper ...] --out picks.json
// A thin adapter: files in, LayeredSearch()/FullSearch() (seed 000 Algorithm 1 or
// one whole-bin detection, then PlanPicks), files out.
//
// he.json: {"T_base_camera": {"R": [9 numbers, row-major], "t": [x, y, z]}} (mm).
// bin.json: see io/pick_json.hpp. Without --bin the bin is detected from the depth image (--no-bin: none).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "cli/bop_models.hpp"
#include "cli/command.hpp"
#include "cli/overlay.hpp"
#include "cli/pick_output.hpp"
#include "core/error.hpp"
#include "detect/detect.hpp"
#include "io/atomic_file.hpp"
#include "io/bop.hpp"
#include "io/image_io.hpp"
#include "io/merge.hpp"
#include "io/mesh_io.hpp"
#include "io/model_file.hpp"
#include "io/pick_json.hpp"
#include "model/train.hpp"
#include "pick/pick.hpp"

namespace binpick::cli {
namespace {

namespace fs = std::filesystem;

struct PickOptions {
  std::vector<std::string> models;
  std::string depth, K, gripper = "auto", bin, hand_eye, out, overlay, rgb, bop, split = "test", roi, shard;
  std::string strategy = "highest,occlusion-free,score";
  double depth_scale = 1.0;
  bool full_search = false;
  bool fast = false;
  PickConfig config;
  DetectConfig detect;
};


// "highest,occlusion-free:0.5" -> terms.
std::vector<RankTerm> ParseStrategy(const std::string& s) {
  std::vector<RankTerm> terms;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    RankTerm t;
    const auto colon = item.find(':');
    t.strategy = ParseRankStrategy(item.substr(0, colon));
    if (colon != std::string::npos) {
      try {
        t.weight = std::stod(item.substr(colon + 1));
      } catch (const std::exception&) {
        throw UsageError("--strategy: weight '" + item.substr(colon + 1) + "' is not a number");
      }
      if (!(t.weight >= 0 && std::isfinite(t.weight))) throw UsageError("--strategy: weights must be non-negative");
    }
    terms.push_back(t);
  }
  if (terms.empty()) throw UsageError("--strategy needs at least one of highest, occlusion-free, score, centre");
  return terms;
}

// --gripper auto: suction when every part has a flat patch for the cup that faces up in most of its
// resting poses, else two fingers.
PickConfig Finish(const PickOptions& o, const GlobalOptions& g, const std::vector<const PartModel*>& models) {
  PickConfig cfg = o.config;
  const std::string gripper = o.gripper == "auto" ? DefaultGripperPresetFor(models, o.config.max_tilt_deg * M_PI / 180) : o.gripper;
  if (o.gripper == "auto") LogInfo("gripper: " + gripper + " (--gripper auto)");
  cfg.gripper = io::LoadGripper(gripper);
  cfg.strategy = ParseStrategy(o.strategy);
  if (!o.bin.empty()) cfg.bin = io::ReadBinJson(o.bin);
  if (!o.hand_eye.empty()) cfg.T_base_camera = io::ReadHandEyeJson(o.hand_eye);
  cfg.threads = g.threads;
  cfg.bin_detect.seed = g.seed;
  return cfg;
}

PickResult Search(const DetectScene& scene, const std::vector<const PartModel*>& models, const PickOptions& o,
                  const PickConfig& cfg, const GlobalOptions& g) {
  DetectConfig dc = o.fast ? WithFastSearch(o.detect) : o.detect;
  dc.threads = g.threads;
  return o.full_search ? FullSearch(scene, models, dc, cfg) : LayeredSearch(scene, models, dc, cfg);
}

int RunImage(const PickOptions& o, const GlobalOptions& g) {
  if (o.models.empty()) throw UsageError("--model part.bpm is required (or --bop DIR)");
  if (o.depth.empty()) throw UsageError("--depth d.png is required");
  if (o.K.empty()) throw UsageError("--depth needs --K fx,fy,cx,cy");
  if (o.out.empty()) throw UsageError("--out picks.json is required");
  if (!o.rgb.empty() && o.overlay.empty()) throw UsageError("--rgb is the background of --overlay: give --overlay o.png too");
  std::vector<PartModel> models;
  for (const std::string& p : o.models) models.push_back(io::ReadModel(p));
  std::vector<const PartModel*> ptrs;
  for (const PartModel& m : models) ptrs.push_back(&m);
  PickConfig cfg = Finish(o, g, ptrs);
  DetectScene scene;
  scene.depth = io::ReadDepthImage(o.depth, o.depth_scale);
  scene.K = ParseK(o.K, scene.depth->width, scene.depth->height);
  if (!o.roi.empty()) cfg.roi_px = ParseRoiRect(o.roi, scene.depth->width, scene.depth->height);
  std::optional<RgbImage> background;
  if (!o.rgb.empty()) background = ReadOverlayBackground(o.rgb, *scene.depth);  // before planning: a bad file fails fast
  const PickResult r = Search(scene, ptrs, o, cfg, g);
  const nlohmann::json j = io::PickResultToJson(r);
  io::WriteFileAtomic(o.out, j.dump(2) + "\n");
  if (!o.overlay.empty()) WritePickOverlay(o.overlay, scene, r, cfg, ptrs, background);
  for (const std::string& w : r.warnings) LogWarn(w);
  if (g.json)
    PrintJson(j);
  else
    PrintPickTable(r);
  return kExitOk;
}

// BOP mode: models trained from DIR/models (cached next to --out), every image
// of the split searched, the ranked picks and rejections written per image.
int RunBop(const PickOptions& o, const GlobalOptions& g) {
  if (o.out.empty()) throw UsageError("--out picks.json is required");
  const io::BopDatasetIndex index = io::IndexBopDataset(o.bop, o.split);
  const BopCamera cam = io::ReadBopCamera((fs::path(o.bop) / "camera.json").string());
  const auto info = io::ReadModelsInfo((fs::path(o.bop) / "models" / "models_info.json").string());
  if (info.empty()) throw InputError(o.bop + "/models/models_info.json", "lists no objects");
  const fs::path cache = fs::absolute(fs::path(o.out)).parent_path() / (fs::path(o.out).stem().string() + ".models");
  fs::create_directories(cache);
  std::vector<PartModel> models;
  std::vector<int> obj_ids;
  for (const auto& [obj, mi] : info) {
    obj_ids.push_back(obj);
    models.push_back(BopObjectModel(o.bop, obj, info, cache, g.threads));
  }
  std::vector<const PartModel*> ptrs;
  for (const PartModel& m : models) ptrs.push_back(&m);
  PickConfig cfg = Finish(o, g, ptrs);
  if (!o.roi.empty()) cfg.roi_px = ParseRoiRect(o.roi, cam.K.width, cam.K.height);
  const Shard shard = o.shard.empty() ? Shard{} : ParseShard(o.shard);
  nlohmann::json images = nlohmann::json::array();
  for (const auto& [scene_id, ims] : index.images) {
    if (!shard.Holds(scene_id)) continue;
    const std::string dir = io::BopSceneDir(o.bop, index.split, scene_id);
    const auto cameras = io::ReadSceneCamera((fs::path(dir) / "scene_camera.json").string(), cam.K.width, cam.K.height);
    for (int im : ims) {
      const auto cit = cameras.find(im);
      if (cit == cameras.end()) continue;
      DetectScene scene;
      scene.depth = io::ReadDepthImage(io::BopImagePath(dir, "depth", im), cit->second.depth_scale);
      scene.K = cit->second.K;
      const PickResult r = Search(scene, ptrs, o, cfg, g);
      nlohmann::json picks = nlohmann::json::array(), rejected = nlohmann::json::array();
      for (const Pick& p : r.picks)
        picks.push_back({{"scene_id", scene_id}, {"im_id", im}, {"obj_id", obj_ids[std::size_t(p.model_index)]},
                         {"score", p.score}, {"layer", p.layer}, {"occluded_fraction", p.occluded_fraction},
                         {"tight_clearance", p.tight_clearance}, {"conflicting_instance", p.conflicting_instance}, {"T_camera_object", io::PoseToJson(p.T_camera_object)}, {"T_camera_grasp", io::PoseToJson(p.T_camera_grasp)},
                         {"T_base_grasp", io::PoseToJson(p.T_base_grasp)}});
      for (const Rejection& x : r.rejected)
        rejected.push_back({{"scene_id", scene_id}, {"im_id", im}, {"obj_id", obj_ids[std::size_t(x.model_index)]},
                            {"score", x.score}, {"code", ToString(x.code)}, {"reason", x.reason},
                            {"T_camera_object", io::PoseToJson(x.T_camera_object)}});
      images.push_back({{"scene_id", scene_id}, {"im_id", im}, {"strategy", r.strategy}, {"picks", picks},
                        {"rejected", rejected}, {"depth_noise_mm", r.depth_noise_mm},
                        {"advice", {{"action", ToString(r.advice.action)}, {"reason", r.advice.reason}}}, {"time_ms", r.timings.total_ms}});
      LogInfo("scene " + std::to_string(scene_id) + " image " + std::to_string(im) + ": " + std::to_string(r.picks.size()) +
              " pick(s), " + std::to_string(r.rejected.size()) + " rejected");
    }
  }
  nlohmann::json doc{{"images", images}};
  if (!o.shard.empty()) doc["shard"] = io::ShardTagJson({shard, RunSignature(g)});  // what `binpick merge` checks
  io::WriteFileAtomic(o.out, doc.dump(2) + "\n");
  LogInfo("wrote " + std::to_string(images.size()) + " image(s) to " + o.out);
  return kExitOk;
}

const Registrar kPick{
    "pick", "Plan picks: which detected part to take next, with a collision-free grasp",
    [](CLI::App& app, const GlobalOptions& g) -> Action {
      auto o = std::make_shared<PickOptions>();
      AddModelAndDepthOptions(app, o->models, o->depth, o->K, o->depth_scale);
      app.add_option("--gripper", o->gripper, "Gripper preset (auto: suction when every part has a flat patch, else two-finger; suction, two-finger) or gripper JSON file")->capture_default_str();
      auto* bin = app.add_option("--bin", o->bin, "Bin JSON (T_camera_bin, inner_size_mm); detected from the depth image when absent");
      app.add_flag("!--no-bin", o->config.detect_bin,
                   "No bin: parts on a table, a pallet or heaped above a low box's rim; none is detected and no walls are checked")
          ->excludes(bin);
      app.add_option("--hand-eye", o->hand_eye, "JSON with T_base_camera (robot base <- camera, mm) for T_base_grasp");
      app.add_option("--strategy", o->strategy, "Ranking terms, comma-separated, optional :weight (highest, occlusion-free, score, centre)")
          ->capture_default_str();
      app.add_option("--max-tilt-deg", o->config.max_tilt_deg, "Largest approach tilt from the bin's vertical")->capture_default_str();
      app.add_option("--max-occlusion", o->config.max_occlusion, "Largest occluded fraction of a pickable part")->capture_default_str();
      app.add_option("--max-pose-conflict", o->config.max_pose_conflict,
                     "Largest fraction of a part where another detection's surface coincides with it; beyond it the pick ranks last (1 = off)")
          ->capture_default_str();
      app.add_option("--min-score", o->config.min_score, "Reject instances scoring below this")->capture_default_str();
      app.add_option("--self-clearance-mm", o->config.self_clearance_mm,
                     "Parallel jaws: clearance of the gripper from the picked part's own surface")
          ->capture_default_str();
      app.add_option("--max-grasp-lift-mm", o->config.max_grasp_lift_mm,
                     "Parallel jaws: back a grasp off along its approach by up to this to keep the fingers off the bin floor")
          ->capture_default_str();
      app.add_option("--jaw-min-contact-mm", o->config.jaw_min_contact_mm,
                     "Parallel jaws: a lifted grasp keeps at least this much of the part between the fingers along the approach")
          ->capture_default_str();
      app.add_option("--max-jaw-shift-mm", o->config.max_jaw_shift_mm,
                     "Parallel jaws: move the open jaws up to this along the closing axis to clear the part")
          ->capture_default_str();
      app.add_flag("!--keep-grasp-approach", o->config.reaim_parallel_grasps,
                   "Never turn a jaw grasp beyond --max-tilt-deg about its closing axis towards the vertical");
      app.add_option("--depth-noise-mm", o->config.depth_noise_mm, "Sensor depth noise (1 sigma, mm) widening every depth tolerance; default: measured on the depth image");
      app.add_option("--s-min", o->config.layers.s_min, "Layer search: S_min (seed 000 Algorithm 1)")->capture_default_str();
      app.add_option("--delta-mm", o->config.layers.delta_mm, "Layer search: band widening Delta")->capture_default_str();
      app.add_flag("--full-search", o->full_search, "Detect in the whole bin at once instead of layer by layer");
      app.add_flag("--fast", o->fast,
                   "Fast detection search (see binpick detect --fast): about half the time, more parts read end for end");
      app.add_option("--out", o->out, "Ranked picks and rejections (JSON)");
      app.add_option("--overlay", o->overlay, "PNG: chosen grasp green, other picks yellow, rejected parts red");
      app.add_option("--rgb", o->rgb, "Colour or gray image registered with the depth: the background of --overlay (default: the depth in gray)");
      app.add_option("--roi", o->roi, "Search only the pixels x,y,w,h for the bin and the parts (collisions still see the whole image)");
      app.add_option("--bop", o->bop, "BOP dataset root: plan picks for every image of --split");
      app.add_option("--shard", o->shard, "With --bop: only scenes I, I+N, ... (shard I of N; `binpick merge` joins the files)");
      app.add_option("--split", o->split, "BOP split")->capture_default_str();
      return [o, &g]() -> int { return o->bop.empty() ? RunImage(*o, g) : RunBop(*o, g); };
    }};

}  // namespace
}  // namespace binpick::cli

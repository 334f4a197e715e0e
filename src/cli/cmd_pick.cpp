// `binpick pick`: what to pick next and how (pick/pick.hpp).
//   binpick pick --model part.bpm [--model other.bpm] --depth d.png --K fx,fy,cx,cy [--depth-scale s]
//                [--gripper suction|two-finger|gripper.json] [--bin bin.json] [--hand-eye he.json]
//                [--strategy highest,occlusion-free[:weight],...] [--full-search]
//                --out picks.json [--overlay picks.png]
//   binpick pick --bop DIR [--split test] [--gripper ...] --out picks.json
// A thin adapter: files in, LayeredSearch()/FullSearch() (seed 000 Algorithm 1 or
// one whole-bin detection, then PlanPicks), files out.
//
// he.json: {"T_base_camera": {"R": [9 numbers, row-major], "t": [x, y, z]}} (mm).
// bin.json: see pick/pick_json.hpp. Without --bin the bin is detected from the depth image.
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

#include "cli/command.hpp"
#include "core/error.hpp"
#include "detect/detect.hpp"
#include "io/atomic_file.hpp"
#include "io/bop.hpp"
#include "io/image_io.hpp"
#include "io/mesh_io.hpp"
#include "model/model_file.hpp"
#include "model/train.hpp"
#include "pick/pick.hpp"
#include "pick/pick_json.hpp"

namespace binpick::cli {
namespace {

namespace fs = std::filesystem;

struct PickOptions {
  std::vector<std::string> models;
  std::string depth, K, gripper = "suction", bin, hand_eye, out, overlay, bop, split = "test";
  std::string strategy = "highest,occlusion-free";
  double depth_scale = 1.0;
  bool full_search = false;
  PickConfig config;
  DetectConfig detect;
};

CameraIntrinsics ParseK(const std::string& s, int width, int height) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw UsageError("--K '" + s + "': '" + item + "' is not a number");
    }
  }
  if (v.size() != 4 && v.size() != 6) throw UsageError("--K '" + s + "': expected fx,fy,cx,cy (pixels), optionally ,width,height");
  CameraIntrinsics K;
  K.fx = v[0], K.fy = v[1], K.cx = v[2], K.cy = v[3], K.width = width, K.height = height;
  if (v.size() == 6 && (int(v[4]) != width || int(v[5]) != height))
    throw InputError("--K", "the intrinsics are for a " + std::to_string(int(v[4])) + "x" + std::to_string(int(v[5])) +
                                " image but the depth image is " + std::to_string(width) + "x" + std::to_string(height));
  K.Validate("--K");
  return K;
}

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

Pose3d ReadHandEye(const std::string& path) {
  const std::string bytes = io::ReadFileBytes(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(bytes);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path, std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object() || !j.contains("T_base_camera")) throw InputError(path, "T_base_camera is missing");
  return PoseFromJson(j["T_base_camera"], path, "T_base_camera");
}

// ---- Overlay: the depth image in gray, the chosen grasp in green, other picks
// in yellow, rejected instances crossed in red.
struct Canvas {
  io::RgbImage img;
  void Put(int u, int v, const std::array<unsigned char, 3>& c) {
    if (u < 0 || v < 0 || u >= img.width || v >= img.height) return;
    std::copy(c.begin(), c.end(), img.data.begin() + (std::size_t(v) * img.width + u) * 3);
  }
  void Line(double u0, double v0, double u1, double v1, const std::array<unsigned char, 3>& c) {
    const int n = int(std::ceil(std::max(std::abs(u1 - u0), std::abs(v1 - v0)))) + 1;
    for (int i = 0; i <= n; ++i) {
      const double t = double(i) / n;
      Put(int(std::lround(u0 + t * (u1 - u0))), int(std::lround(v0 + t * (v1 - v0))), c);
    }
  }
};

void WriteOverlay(const std::string& path, const DetectScene& scene, const PickResult& r, const PickConfig& cfg) {
  const DepthImage& d = *scene.depth;
  const CameraIntrinsics& K = *scene.K;
  Canvas cv;
  cv.img.width = d.width, cv.img.height = d.height;
  cv.img.data.assign(std::size_t(d.width) * d.height * 3, 0);
  float lo = 1e30f, hi = 0;
  for (float z : d.data)
    if (z > 0) lo = std::min(lo, z), hi = std::max(hi, z);
  for (int v = 0; v < d.height; ++v)
    for (int u = 0; u < d.width; ++u) {
      const float z = d.at(u, v);
      const unsigned char g = z > 0 && hi > lo ? (unsigned char)(230 - 200 * (z - lo) / (hi - lo)) : 0;
      cv.Put(u, v, {g, g, g});
    }
  auto project = [&](const Vec3d& p, double& u, double& v) {
    const auto uv = K.Project(p);
    if (!uv) return false;
    u = uv->x(), v = uv->y();
    return true;
  };
  const double radius = cfg.gripper.type == GripperType::kSuction ? cfg.gripper.cup_radius_mm : 0.5 * cfg.gripper.max_opening_mm;
  for (std::size_t k = r.picks.size(); k-- > 0;) {
    const Pick& p = r.picks[k];
    const std::array<unsigned char, 3> col = k == 0 ? std::array<unsigned char, 3>{40, 230, 40} : std::array<unsigned char, 3>{230, 210, 40};
    const Pose3d& T = p.T_camera_grasp;
    double u0, v0, u1, v1;
    for (int i = 0; i < 48; ++i) {
      const double a0 = 2 * M_PI * i / 48, a1 = 2 * M_PI * (i + 1) / 48;
      if (project(T * Vec3d(radius * std::cos(a0), radius * std::sin(a0), 0), u0, v0) &&
          project(T * Vec3d(radius * std::cos(a1), radius * std::sin(a1), 0), u1, v1))
        cv.Line(u0, v0, u1, v1, col);
    }
    if (project(T * Vec3d(-radius, 0, 0), u0, v0) && project(T * Vec3d(radius, 0, 0), u1, v1)) cv.Line(u0, v0, u1, v1, col);
    if (project(T * Vec3d::Zero(), u0, v0) && project(T * Vec3d(0, 0, -cfg.gripper.approach_distance_mm), u1, v1))
      cv.Line(u0, v0, u1, v1, col);
  }
  for (const Rejection& x : r.rejected) {
    double u, v;
    if (!project(x.T_camera_object.translation(), u, v)) continue;
    cv.Line(u - 6, v - 6, u + 6, v + 6, {230, 40, 40});
    cv.Line(u - 6, v + 6, u + 6, v - 6, {230, 40, 40});
  }
  io::WriteRgbPng(path, cv.img);
}

void PrintTable(const PickResult& r) {
  std::printf("strategy %s; %zu pick(s), %zu rejected; %.0f ms (detect %.0f ms)\n", r.strategy.c_str(), r.picks.size(),
              r.rejected.size(), r.timings.total_ms, r.timings.detect_ms);
  std::printf("%4s %8s %-14s %6s %6s %5s %7s %6s  %s\n", "rank", "instance", "part", "score", "occl%", "layer", "tilt", "yaw",
              "T_camera_grasp t (mm)");
  for (std::size_t k = 0; k < r.picks.size(); ++k) {
    const Pick& p = r.picks[k];
    const Vec3d t = p.T_camera_grasp.translation();
    std::printf("%4zu %8d %-14s %6.3f %6.1f %5d %6.1f° %5.0f°  (%.1f, %.1f, %.1f)\n", k + 1, p.instance, p.part.c_str(), p.score,
                100 * p.occluded_fraction, p.layer, p.grasp.tilt_rad * 180 / M_PI, p.grasp.yaw_rad * 180 / M_PI, t.x(), t.y(), t.z());
  }
  for (const Rejection& x : r.rejected)
    std::printf("   - %8d %-14s %6.3f %6.1f %5d  rejected: %s\n", x.instance, x.part.c_str(), x.score, 100 * x.occluded_fraction,
                x.layer, x.reason.c_str());
}

PickConfig Finish(const PickOptions& o, const GlobalOptions& g) {
  PickConfig cfg = o.config;
  cfg.gripper = LoadGripper(o.gripper);
  cfg.strategy = ParseStrategy(o.strategy);
  if (!o.bin.empty()) cfg.bin = ReadBinJson(o.bin);
  if (!o.hand_eye.empty()) cfg.T_base_camera = ReadHandEye(o.hand_eye);
  cfg.threads = g.threads;
  cfg.bin_detect.seed = g.seed;
  return cfg;
}

PickResult Search(const DetectScene& scene, const std::vector<const PartModel*>& models, const PickOptions& o,
                  const PickConfig& cfg, const GlobalOptions& g) {
  DetectConfig dc = o.detect;
  dc.threads = g.threads;
  return o.full_search ? FullSearch(scene, models, dc, cfg) : LayeredSearch(scene, models, dc, cfg);
}

int RunImage(const PickOptions& o, const GlobalOptions& g) {
  if (o.models.empty()) throw UsageError("--model part.bpm is required (or --bop DIR)");
  if (o.depth.empty()) throw UsageError("--depth d.png is required");
  if (o.K.empty()) throw UsageError("--depth needs --K fx,fy,cx,cy");
  if (o.out.empty()) throw UsageError("--out picks.json is required");
  const PickConfig cfg = Finish(o, g);
  std::vector<PartModel> models;
  for (const std::string& p : o.models) models.push_back(ReadModel(p));
  std::vector<const PartModel*> ptrs;
  for (const PartModel& m : models) ptrs.push_back(&m);
  DetectScene scene;
  scene.depth = io::ReadDepthImage(o.depth, o.depth_scale);
  scene.K = ParseK(o.K, scene.depth->width, scene.depth->height);
  const PickResult r = Search(scene, ptrs, o, cfg, g);
  const nlohmann::json j = PickResultToJson(r);
  io::WriteFileAtomic(o.out, j.dump(2) + "\n");
  if (!o.overlay.empty()) WriteOverlay(o.overlay, scene, r, cfg);
  for (const std::string& w : r.warnings) LogWarn(w);
  if (g.json)
    PrintJson(j);
  else
    PrintTable(r);
  return kExitOk;
}

// BOP mode: models trained from DIR/models (cached next to --out), every image
// of the split searched, the ranked picks and rejections written per image.
int RunBop(const PickOptions& o, const GlobalOptions& g) {
  if (o.out.empty()) throw UsageError("--out picks.json is required");
  const PickConfig cfg = Finish(o, g);
  const io::BopDatasetIndex index = io::IndexBopDataset(o.bop, o.split);
  const io::BopCamera cam = io::ReadBopCamera((fs::path(o.bop) / "camera.json").string());
  const auto info = io::ReadModelsInfo((fs::path(o.bop) / "models" / "models_info.json").string());
  if (info.empty()) throw InputError(o.bop + "/models/models_info.json", "lists no objects");
  const fs::path cache = fs::absolute(fs::path(o.out)).parent_path() / (fs::path(o.out).stem().string() + ".models");
  fs::create_directories(cache);
  std::vector<PartModel> models;
  std::vector<int> obj_ids;
  for (const auto& [obj, mi] : info) {
    char name[32];
    std::snprintf(name, sizeof(name), "obj_%06d", obj);
    const fs::path bpm = cache / (std::string(name) + ".bpm");
    obj_ids.push_back(obj);
    if (fs::exists(bpm)) {
      try {
        models.push_back(ReadModel(bpm.string()));
        continue;
      } catch (const InputError& e) {
        LogWarn(std::string("retraining: ") + e.what());
      }
    }
    TrainConfig tc;
    tc.threads = g.threads;
    ProgressBar bar(std::string("train ") + name);
    models.push_back(TrainFromMesh(io::ReadMesh(io::BopModelPath(o.bop, obj)), tc, name, bar.AsCallback()));
    WriteModel(bpm.string(), models.back());
  }
  std::vector<const PartModel*> ptrs;
  for (const PartModel& m : models) ptrs.push_back(&m);
  nlohmann::json images = nlohmann::json::array();
  for (const auto& [scene_id, ims] : index.images) {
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
                         {"T_camera_object", PoseToJson(p.T_camera_object)}, {"T_camera_grasp", PoseToJson(p.T_camera_grasp)},
                         {"T_base_grasp", PoseToJson(p.T_base_grasp)}});
      for (const Rejection& x : r.rejected)
        rejected.push_back({{"scene_id", scene_id}, {"im_id", im}, {"obj_id", obj_ids[std::size_t(x.model_index)]},
                            {"score", x.score}, {"code", ToString(x.code)}, {"reason", x.reason},
                            {"T_camera_object", PoseToJson(x.T_camera_object)}});
      images.push_back({{"scene_id", scene_id}, {"im_id", im}, {"strategy", r.strategy}, {"picks", picks},
                        {"rejected", rejected}, {"time_ms", r.timings.total_ms}});
      LogInfo("scene " + std::to_string(scene_id) + " image " + std::to_string(im) + ": " + std::to_string(r.picks.size()) +
              " pick(s), " + std::to_string(r.rejected.size()) + " rejected");
    }
  }
  io::WriteFileAtomic(o.out, nlohmann::json{{"images", images}}.dump(2) + "\n");
  LogInfo("wrote " + std::to_string(images.size()) + " image(s) to " + o.out);
  return kExitOk;
}

const Registrar kPick{
    "pick", "Plan picks: which detected part to take next, with a collision-free grasp",
    [](CLI::App& app, const GlobalOptions& g) -> Action {
      auto o = std::make_shared<PickOptions>();
      app.add_option("--model", o->models, "Trained model (.bpm from `binpick train`); repeat for several part types");
      app.add_option("--depth", o->depth, "Depth image (16-bit PNG, or float TIFF/EXR in mm)");
      app.add_option("--K", o->K, "Intrinsics fx,fy,cx,cy in pixels (optionally ,width,height)");
      app.add_option("--depth-scale", o->depth_scale, "depth_mm = png value * scale")->capture_default_str();
      app.add_option("--gripper", o->gripper, "Gripper preset (suction, two-finger) or gripper JSON file")->capture_default_str();
      app.add_option("--bin", o->bin, "Bin JSON (T_camera_bin, inner_size_mm); detected from the depth image when absent");
      app.add_option("--hand-eye", o->hand_eye, "JSON with T_base_camera (robot base <- camera, mm) for T_base_grasp");
      app.add_option("--strategy", o->strategy, "Ranking terms, comma-separated, optional :weight (highest, occlusion-free, score, centre)")
          ->capture_default_str();
      app.add_option("--max-tilt-deg", o->config.max_tilt_deg, "Largest approach tilt from the bin's vertical")->capture_default_str();
      app.add_option("--max-occlusion", o->config.max_occlusion, "Largest occluded fraction of a pickable part")->capture_default_str();
      app.add_option("--min-score", o->config.min_score, "Reject instances scoring below this")->capture_default_str();
      app.add_option("--depth-noise-mm", o->config.depth_noise_mm, "Sensor depth noise (1 sigma) widening every depth tolerance")
          ->capture_default_str();
      app.add_option("--s-min", o->config.layers.s_min, "Layer search: S_min (seed 000 Algorithm 1)")->capture_default_str();
      app.add_option("--delta-mm", o->config.layers.delta_mm, "Layer search: band widening Delta")->capture_default_str();
      app.add_flag("--full-search", o->full_search, "Detect in the whole bin at once instead of layer by layer");
      app.add_option("--out", o->out, "Ranked picks and rejections (JSON)");
      app.add_option("--overlay", o->overlay, "PNG: chosen grasp green, other picks yellow, rejected parts red");
      app.add_option("--bop", o->bop, "BOP dataset root: plan picks for every image of --split");
      app.add_option("--split", o->split, "BOP split")->capture_default_str();
      return [o, &g]() -> int { return o->bop.empty() ? RunImage(*o, g) : RunBop(*o, g); };
    }};

}  // namespace
}  // namespace binpick::cli

// `binpick detect`: every visible part in a depth image or cloud.
//   binpick detect --model part.bpm [--model other.bpm] --depth d.png --K fx,fy,cx,cy [--depth-scale s]
//                  [--bin bin.json] [--overlay o.png [--rgb c.png]] --out result.json
//   binpick detect --model part.bpm --cloud scene.ply|pcd --out result.json
//   binpick detect --bop DIR [--targets test_targets_bop19.json] [--split test] [--bin bin.json]
//                  [--min-depth-mm a] [--max-depth-mm b] --out results.csv   (one ROI for every image)
// A thin adapter: files in, Detect() (detect/detect.hpp), files out. A depth
// image is searched inside its bin: the --bin one, else the one detected
// (DetectInBin, pick/pick.hpp; --no-bin: the whole image).
//
// bin.json: the bin JSON of `binpick bin detect` (io/pick_json.hpp), or a
// search box (all fields optional, mm):
//   {"T_camera_box": {"R": [9 numbers, row-major], "t": [x, y, z]}, "size_mm": [x, y, z],
//    "min_depth_mm": 400, "max_depth_mm": 900}
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "cli/bop_models.hpp"
#include "cli/command.hpp"
#include "cli/overlay.hpp"
#include "core/error.hpp"
#include "detect/detect.hpp"
#include "io/atomic_file.hpp"
#include "io/bop.hpp"
#include "io/image_io.hpp"
#include "io/mesh_io.hpp"
#include "io/model_file.hpp"
#include "io/pick_json.hpp"
#include "model/train.hpp"
#include "pick/pick.hpp"

namespace binpick::cli {
namespace {

namespace fs = std::filesystem;

struct DetectOptions {
  std::vector<std::string> models;
  std::string depth, cloud, gray, K, bin, out, overlay, bop, targets, split = "test", roi, shard;
  double depth_scale = 1.0;
  double min_depth_mm = 0, max_depth_mm = 0;
  bool fast = false;
  bool detect_bin = true;
  DetectConfig config;
};


// --bin: a bin (searched as DetectInBin does), or a search box; either with
// a depth band.
struct BinOption {
  std::optional<BinModel> bin;
  DetectRoi roi;  // the box and the depth band
};

BinOption ReadBinOption(const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(io::ReadFileBytes(path));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, std::string("not valid JSON: ") + e.what());
  }
  BinOption option;
  DetectRoi& roi = option.roi;
  auto number = [&](const nlohmann::json& v, const std::string& field) {
    if (!v.is_number()) throw InputError(path, "field '" + field + "' must be a number (mm)");
    return v.get<double>();
  };
  auto numbers = [&](const std::string& field, const nlohmann::json& v, std::size_t n) {
    if (!v.is_array() || v.size() != n)
      throw InputError(path, "field '" + field + "' must be an array of " + std::to_string(n) + " numbers");
    std::vector<double> out;
    for (const auto& x : v) out.push_back(number(x, field));
    return out;
  };
  if (!j.is_object()) throw InputError(path, "expected a JSON object");
  if (j.contains("T_camera_bin")) {
    // The bin JSON of `binpick bin detect` and `binpick pick --bin`.
    if (j.contains("T_camera_box")) throw InputError(path, "give either a bin (T_camera_bin) or a box (T_camera_box), not both");
    option.bin = io::BinFromJson(j, path);
  }
  if (j.contains("min_depth_mm")) roi.min_depth_mm = number(j["min_depth_mm"], "min_depth_mm");
  if (j.contains("max_depth_mm")) roi.max_depth_mm = number(j["max_depth_mm"], "max_depth_mm");
  if (j.contains("T_camera_box") != j.contains("size_mm"))
    throw InputError(path, "a bin box needs both 'T_camera_box' and 'size_mm'");
  if (j.contains("T_camera_box")) {
    const auto& T = j["T_camera_box"];
    if (!T.is_object() || !T.contains("R") || !T.contains("t"))
      throw InputError(path, "'T_camera_box' must be {\"R\": [9 numbers, row-major], \"t\": [3 numbers, mm]}");
    const auto R = numbers("T_camera_box.R", T["R"], 9), t = numbers("T_camera_box.t", T["t"], 3);
    Pose3d P = Pose3d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) P.linear()(r, c) = R[std::size_t(r * 3 + c)];
    P.translation() = Vec3d(t[0], t[1], t[2]);
    if (!IsRotation(P.linear(), 1e-3)) throw InputError(path, "'T_camera_box.R' is not a rotation matrix");
    roi.T_camera_box = OrthonormalizePose(P);
    const auto s = numbers("size_mm", j["size_mm"], 3);
    roi.box_size = Vec3d(s[0], s[1], s[2]);
    if ((roi.box_size.array() <= 0).any()) throw InputError(path, "'size_mm' must be three positive extents in mm");
  }
  if (roi.min_depth_mm < 0 || roi.max_depth_mm < 0) throw InputError(path, "depth limits must be >= 0 (0 = none)");
  return option;
}

nlohmann::json PoseJson(const Pose3d& T) {
  std::vector<double> R, t;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R.push_back(T.linear()(r, c));
  for (int i = 0; i < 3; ++i) t.push_back(T.translation()[i]);
  return {{"R", R}, {"t", t}};
}

nlohmann::json ResultJson(const DetectResult& r, bool o_noise_given, const std::optional<BinSearchResult>& searched) {
  nlohmann::json inst = nlohmann::json::array();
  for (const Detection& d : r.instances) {
    nlohmann::json alternatives = nlohmann::json::array();
    for (const Pose3d& T : d.alternatives) alternatives.push_back(PoseJson(T));
    inst.push_back({{"part", d.part},
                    {"model_index", d.model_index},
                    {"T_camera_object", PoseJson(d.T_camera_object)},
                    {"score", d.score},
                    {"visible_fraction", d.visible_fraction},
                    {"free_space_violation", d.free_space_violation},
                    {"occluded_fraction", d.occluded_fraction},
                    {"vote_score", d.vote_score},
                    {"icp_rms_mm", d.icp_rms_mm},
                    {"icp_improved", d.icp_improved},
                    {"inlier_count", d.inlier_count},
                    {"confidence", d.confidence},
                    {"alternatives", alternatives}});
  }
  const DetectTimings& t = r.timings;
  nlohmann::json plane = nullptr;  // null: no ROI box and no dominant plane, or an ROI box
  if (r.support_plane)
    plane = {{"normal", {r.support_plane->normal.x(), r.support_plane->normal.y(), r.support_plane->normal.z()}},
             {"offset_mm", r.support_plane->offset},
             {"scene_points", r.support_plane->points}};
  // The bin searched (bin JSON, as `binpick bin detect` writes it), null when none.
  nlohmann::json bin = nullptr;
  if (searched && searched->bin) bin = io::BinToJson(*searched->bin);
  return {{"instances", inst},
          {"bin", bin},
          {"bin_source", !searched ? "none" : searched->bin ? (searched->bin_detected ? "detected" : "given") : "none"},
          {"bins_in_view", searched ? std::max<std::size_t>(searched->bins_in_view.size(), searched->bin ? 1 : 0) : 0},
          {"scene_points", r.scene_points},
          {"depth_noise", {{"sigma_mm", r.depth_noise_mm}, {"source", o_noise_given ? "given" : "estimated"}}},
          {"search", r.fast_search ? "fast" : "default"},
          {"support_plane", plane},
          {"other_planes", r.other_planes},
          {"warnings", r.warnings},
          {"timings_ms",
           {{"preprocess", t.preprocess_ms},
            {"voting", t.voting_ms},
            {"clustering", t.clustering_ms},
            {"verification", t.verification_ms},
            {"icp", t.icp_ms},
            {"conflicts", t.conflicts_ms},
            {"near_symmetry", t.near_symmetry_ms},
            {"support_height", t.support_height_ms},
            {"plates", t.plates_ms},
            {"bin", searched ? searched->bin_ms : 0.0},
            {"total", t.total_ms}}}};
}

// Each instance's model contour (its silhouette and depth edges at its pose),
// coloured from red (score 0) to green (score 1), with its rank, over the
// colour or gray image (--rgb) or the depth in gray.
void WriteOverlay(const std::string& path, const DetectScene& scene, const std::vector<const PartModel*>& models,
                  const DetectResult& r, const std::optional<RgbImage>& background) {
  if (!scene.depth || !scene.K) throw UsageError("--overlay needs a depth image (not a cloud)");
  Canvas cv = CanvasOver(*scene.depth, background);
  const CameraIntrinsics& K = *scene.K;
  for (std::size_t k = r.instances.size(); k-- > 0;) {
    const Detection& d = r.instances[k];
    const double s = std::clamp(d.score, 0.0, 1.0);
    const Colour c{(unsigned char)(255 * (1 - s)), (unsigned char)(255 * s), 40};
    cv.Contour(*models[std::size_t(d.model_index)], d.T_camera_object, K, c);
    if (const auto uv = K.Project(d.T_camera_object.translation()))
      cv.Number(int((*uv)[0]) + 6, int((*uv)[1]) - 12, int(k) + 1, c);
  }
  io::WriteRgbPng(path, cv.img);
}

// --bin, --min-depth-mm and --max-depth-mm (the depth band overrides the bin
// file's).
BinOption BinFromOptions(const DetectOptions& o) {
  BinOption option;
  if (!o.bin.empty()) option = ReadBinOption(o.bin);
  if (o.min_depth_mm > 0) option.roi.min_depth_mm = o.min_depth_mm;
  if (o.max_depth_mm > 0) option.roi.max_depth_mm = o.max_depth_mm;
  return option;
}

// The detection of one scene. A depth image is searched in its bin (the
// given one, else the one detected: DetectInBin), a cloud or a search box as
// given. `searched` gets the bin search when there was one.
DetectResult DetectIn(const DetectScene& scene, const std::vector<const PartModel*>& models, const DetectConfig& config,
                      const BinOption& option, const std::optional<PixelRect>& pixels, bool detect_bin,
                      std::optional<BinSearchResult>* searched) {
  searched->reset();
  if (!scene.depth || option.roi.T_camera_box || (!option.bin && !detect_bin)) {
    DetectRoi roi = option.roi;
    roi.pixels = pixels;
    return Detect(scene, models, config, roi);
  }
  PickConfig pc;
  pc.bin = option.bin;
  pc.detect_bin = detect_bin && !option.bin;
  pc.roi_px = pixels;
  pc.depth_noise_mm = config.depth_noise_mm;
  pc.threads = config.threads;
  const DetectFn detect = [&](const DetectRoi& bin_roi, double depth_noise_mm) {
    DetectRoi roi = bin_roi;
    if (option.roi.min_depth_mm > 0) roi.min_depth_mm = option.roi.min_depth_mm;
    if (option.roi.max_depth_mm > 0) roi.max_depth_mm = option.roi.max_depth_mm;
    DetectConfig c = config;
    if (c.depth_noise_mm < 0) c.depth_noise_mm = std::max(0.0, depth_noise_mm);
    return Detect(scene, models, c, roi);
  };
  *searched = DetectInBin(scene, models, detect, pc);
  DetectResult r = (*searched)->found;
  r.warnings.insert(r.warnings.begin(), (*searched)->warnings.begin(), (*searched)->warnings.end());
  r.timings.total_ms += (*searched)->bin_ms;
  return r;
}

int RunSingle(const DetectOptions& o, const GlobalOptions& g) {
  if (o.models.empty()) throw UsageError("give at least one --model part.bpm (or use --bop DIR)");
  if (o.depth.empty() == o.cloud.empty()) throw UsageError("give exactly one of --depth d.png or --cloud scene.ply|pcd");
  if (o.out.empty()) throw UsageError("--out result.json is required");
  std::vector<PartModel> models;
  for (const std::string& p : o.models) models.push_back(io::ReadModel(p));
  std::vector<const PartModel*> ptrs;
  for (const PartModel& m : models) ptrs.push_back(&m);
  DetectScene scene;
  if (!o.depth.empty()) {
    if (o.K.empty()) throw UsageError("--depth needs --K fx,fy,cx,cy");
    if (!(o.depth_scale > 0) || !std::isfinite(o.depth_scale)) throw UsageError("--depth-scale must be positive");
    scene.depth = io::ReadDepthImage(o.depth, o.depth_scale);
    scene.K = ParseK(o.K, scene.depth->width, scene.depth->height);
    if (!o.gray.empty() && o.overlay.empty()) throw UsageError("--rgb is the background of --overlay: give --overlay o.png too");
  } else {
    scene.cloud = io::ReadPointCloud(o.cloud);
  }
  DetectConfig config = o.fast ? WithFastSearch(o.config) : o.config;
  config.threads = g.threads;
  const BinOption bin = BinFromOptions(o);
  std::optional<PixelRect> pixels;
  if (!o.roi.empty()) {
    if (!scene.depth) throw UsageError("--roi needs --depth (a pixel rectangle of the depth image)");
    pixels = ParseRoiRect(o.roi, scene.depth->width, scene.depth->height);
  }
  std::optional<RgbImage> background;
  if (!o.gray.empty()) background = ReadOverlayBackground(o.gray, *scene.depth);  // before detecting: a bad file fails fast
  std::optional<BinSearchResult> searched;
  const DetectResult r = DetectIn(scene, ptrs, config, bin, pixels, o.detect_bin, &searched);
  const nlohmann::json j = ResultJson(r, o.config.depth_noise_mm >= 0, searched);
  io::WriteFileAtomic(o.out, j.dump(2) + "\n");
  if (!o.overlay.empty()) WriteOverlay(o.overlay, scene, ptrs, r, background);
  for (const std::string& w : r.warnings) LogWarn(w);
  if (g.json) PrintJson(j);
  else {
    std::ostringstream os;
    os << "found " << r.instances.size() << " instance(s) in " << r.timings.total_ms << " ms; wrote " << o.out;
    LogInfo(os.str());
  }
  return kExitOk;
}

// BOP mode: train or load each object's model (cached in <out>.models/), detect
// in every target image, write the official results CSV.
int RunBop(const DetectOptions& o, const GlobalOptions& g) {
  if (o.out.empty()) throw UsageError("--out results.csv is required");
  const io::BopDatasetIndex index = io::IndexBopDataset(o.bop, o.split);
  const BopCamera cam = io::ReadBopCamera((fs::path(o.bop) / "camera.json").string());
  // Targets: the file when given or present, else every object of every image's ground truth.
  std::map<std::pair<int, int>, std::map<int, int>> wanted;  // (scene, im) -> obj -> inst_count
  std::string targets = o.targets;
  if (targets.empty() && fs::exists(fs::path(o.bop) / "test_targets_bop19.json"))
    targets = (fs::path(o.bop) / "test_targets_bop19.json").string();
  if (!targets.empty()) {
    for (const BopTarget& t : io::ReadTargets(targets)) wanted[{t.scene_id, t.im_id}][t.obj_id] += t.inst_count;
  } else {
    for (const auto& [scene_id, ims] : index.images) {
      const std::string dir = io::BopSceneDir(o.bop, index.split, scene_id);
      const auto gt = io::ReadSceneGt((fs::path(dir) / "scene_gt.json").string());
      for (int im : ims) {
        auto it = gt.find(im);
        if (it == gt.end()) continue;
        for (const auto& inst : it->second) wanted[{scene_id, im}][inst.obj_id] += 1;
      }
    }
  }
  if (wanted.empty()) throw InputError(o.bop, "no target images (empty targets file or ground truth)");
  const Shard shard = o.shard.empty() ? Shard{} : ParseShard(o.shard);
  for (auto it = wanted.begin(); it != wanted.end();) it = shard.Holds(it->first.first) ? std::next(it) : wanted.erase(it);
  if (wanted.empty()) {
    io::WriteResultsCsv(o.out, {});
    LogWarn("shard " + o.shard + " holds none of the dataset's scenes: wrote an empty " + o.out);
    return kExitOk;
  }
  std::set<int> obj_ids;
  for (const auto& [key, objs] : wanted)
    for (const auto& [obj, n] : objs) obj_ids.insert(obj);

  const fs::path cache = fs::path(o.out).parent_path() / (fs::path(o.out).stem().string() + ".models");
  fs::create_directories(cache);
  std::map<int, PartModel> models;
  const auto info = ReadModelsInfoIfPresent(o.bop);
  for (int obj : obj_ids) models[obj] = BopObjectModel(o.bop, obj, info, cache, g.threads);

  std::vector<BopResult> results;
  DetectConfig config = o.fast ? WithFastSearch(o.config) : o.config;
  config.threads = g.threads;
  const BinOption bin = BinFromOptions(o);  // the same for every image of the dataset
  std::map<int, std::map<int, BopSceneCamera>> cameras;
  for (const auto& [key, objs] : wanted) {
    const auto [scene_id, im_id] = key;
    const std::string dir = io::BopSceneDir(o.bop, index.split, scene_id);
    if (!cameras.count(scene_id))
      cameras[scene_id] = io::ReadSceneCamera((fs::path(dir) / "scene_camera.json").string(), cam.K.width, cam.K.height);
    const auto cit = cameras[scene_id].find(im_id);
    if (cit == cameras[scene_id].end())
      throw InputError(dir + "/scene_camera.json", "image " + std::to_string(im_id) + " is a target but has no camera");
    DetectScene scene;
    const auto t0 = std::chrono::steady_clock::now();
    const std::string depth_path = io::BopImagePath(dir, "depth", im_id);
    scene.depth = io::ReadDepthImage(depth_path, cit->second.depth_scale);
    scene.K = cit->second.K;
    std::vector<const PartModel*> ptrs;
    std::vector<int> ids;
    for (const auto& [obj, n] : objs) {
      ptrs.push_back(&models.at(obj));
      ids.push_back(obj);
    }
    DetectResult r;
    try {
      std::optional<BinSearchResult> searched;
      r = DetectIn(scene, ptrs, config, bin, std::nullopt, o.detect_bin, &searched);
    } catch (const InputError& e) {
      throw InputError(depth_path, e.what());  // which image of the dataset
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (const Detection& d : r.instances) {
      BopResult b;
      b.scene_id = scene_id;
      b.im_id = im_id;
      b.obj_id = ids[std::size_t(d.model_index)];
      b.score = d.confidence;  // BOP ranks a part's estimates by it (Detection::confidence)
      b.T_camera_object = d.T_camera_object;
      b.time_s = seconds;
      results.push_back(b);
    }
    LogInfo("scene " + std::to_string(scene_id) + " image " + std::to_string(im_id) + ": " +
            std::to_string(r.instances.size()) + " instance(s), " + std::to_string(int(seconds * 1000)) + " ms");
  }
  io::WriteResultsCsv(o.out, results);
  LogInfo("wrote " + std::to_string(results.size()) + " estimates to " + o.out);
  return kExitOk;
}

const Registrar kDetect{
    "detect", "Find every visible part in a depth image, a cloud or a BOP dataset",
    [](CLI::App& app, const GlobalOptions& g) -> Action {
      auto o = std::make_shared<DetectOptions>();
      AddModelAndDepthOptions(app, o->models, o->depth, o->K, o->depth_scale);
      app.add_option("--rgb,--gray", o->gray, "Colour or gray image registered with the depth: the background of --overlay (default: the depth in gray)");
      app.add_option("--cloud", o->cloud, "Unorganized scene cloud (.ply or .pcd, mm) instead of --depth");
      auto* bin = app.add_option("--bin", o->bin, "Bin JSON from `binpick bin detect` (T_camera_bin, inner_size_mm), or a search box (T_camera_box, size_mm); min_depth_mm, max_depth_mm. Default: the bin is detected in the depth image (of several, the one holding the parts) and only its inside searched");
      app.add_flag("!--no-bin", o->detect_bin, "Do not detect a bin: search the whole depth image")->excludes(bin);
      app.add_option("--min-depth-mm", o->min_depth_mm, "Depth band: nearest depth kept (0 = no limit)");
      app.add_option("--max-depth-mm", o->max_depth_mm, "Depth band: farthest depth kept (0 = no limit)");
      app.add_option("--min-score", o->config.min_score, "Reject instances scoring below this")->capture_default_str();
      app.add_option("--max-instances", o->config.conflicts.max_instances, "Report at most this many (0 = all)")->capture_default_str();
      auto* stride = app.add_option("--reference-stride", o->config.vote.reference_stride, "Every k-th scene point votes")
                         ->capture_default_str();
      app.add_option("--max-references", o->config.vote.max_references,
                     "At most this many reference points per model and pass: beyond it the stride grows (whole "
                     "frames without a bin ROI; 0 = no limit)")
          ->check(CLI::NonNegativeNumber)
          ->capture_default_str();
      auto* refined = app.add_option("--refined-clusters", o->config.cluster.refined_clusters,
                     "Refine only the best N clustered poses by their unrefined score, plus the best "
                     "--refined-by-votes by votes (0 = refine all; faster, a little lower recall)")
          ->check(CLI::NonNegativeNumber)
          ->capture_default_str();
      auto* by_votes = app.add_option("--refined-by-votes", o->config.cluster.refined_by_votes,
                     "With --refined-clusters: the clusters with the most votes refined in any case")
          ->check(CLI::NonNegativeNumber)
          ->capture_default_str();
      app.add_flag("--fast", o->fast,
                   "Fast search: a coarse first pass (every 24th point votes, the best 350 clusters refined) and a "
                   "dense second pass over what it leaves; about half the time on a bin, more parts read end for "
                   "end. A whole frame the reference budget thins anyway gets the default search (\"search\" in the "
                   "result)")
          ->excludes(stride)
          ->excludes(refined)
          ->excludes(by_votes);
      app.add_option("--vote-spread", o->config.vote.spread_fraction,
                     "Also vote into the neighbouring feature bin when within this fraction of a bin of its edge "
                     "(0..0.5; more robust to noisy normals, slower)")
          ->check(CLI::Range(0.0, 0.5))
          ->capture_default_str();
      app.add_option("--max-flush-outline", o->config.verify.max_flush_outline_fraction,
                     "Reject a pose when the scene continues its faces flush past more than this fraction of its "
                     "outline (a face laid into the floor; 1 = off)")
          ->check(CLI::Range(0.0, 1.0))
          ->capture_default_str();
      app.add_option("--second-pass", o->config.second_pass.enabled,
                     "Search again in the scene points the found instances leave unexplained (true/false)")
          ->capture_default_str();
      app.add_option("--plates-on-support", o->config.plates.enabled,
                     "Search plate-like parts (thinner than two sampling steps, a card) lying flat on the bin floor or "
                     "the support plane by their footprints (true/false)")
          ->capture_default_str();
      app.add_option("--depth-noise-mm", o->config.depth_noise_mm, "Sensor depth noise (1 sigma, mm) that the noise-aware tolerances follow; default: measured on the depth image")
          ->check(CLI::NonNegativeNumber);
      app.add_option("--support-plane-fraction", o->config.planes.support_min_fraction,
                     "Without a --bin box: the scene's dominant plane (a table, a bin floor) holding at least this "
                     "fraction of the scene points neither votes nor claims points (0 = off)")
          ->check(CLI::Range(0.0, 1.0))
          ->capture_default_str();
      app.add_option("--overlay", o->overlay, "Write a PNG with the found parts drawn over the image");
      app.add_option("--roi", o->roi, "Search only the pixels x,y,w,h of the depth image (where the bin is)");
      app.add_option("--bop", o->bop, "BOP dataset root: detect in every target image");
      app.add_option("--targets", o->targets, "BOP targets file (default: DIR/test_targets_bop19.json when present)");
      app.add_option("--split", o->split, "BOP split")->capture_default_str();
      app.add_option("--out", o->out, "Result JSON (or results CSV in --bop mode)");
      app.add_option("--shard", o->shard, "With --bop: only scenes I, I+N, ... (shard I of N; `binpick merge` joins the CSVs)");
      return [o, &g]() -> int { return o->bop.empty() ? RunSingle(*o, g) : RunBop(*o, g); };
    }};

}  // namespace
}  // namespace binpick::cli

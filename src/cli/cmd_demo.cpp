// `binpick demo`: the whole job on a built-in default, no arguments needed.
//   1. simulate a settled bin of a built-in part, seen by the Kinect-like preset with noise;
//   2. train the part's model;
//   3. detect and plan picks layer by layer (seed 000 Algorithm 1) with a suction gripper;
//   4. print the ranked table, check the top pick against the simulator's ground truth,
//      and write picks.json, overlay.png, depth.png and index.html to out/demo/.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <sstream>

#include "cli/command.hpp"
#include "cli/pick_output.hpp"
#include "detect/detect.hpp"
#include "io/atomic_file.hpp"
#include "io/image_io.hpp"
#include "io/pick_json.hpp"
#include "model/symmetry.hpp"
#include "model/train.hpp"
#include "pick/pick.hpp"
#include "sim/camera_presets.hpp"
#include "sim/simulate.hpp"

namespace binpick::cli {
namespace {

struct DemoOptions {
  std::string part = "disc";
  int count = 20;
  std::string camera = "kinect-640x480";
  std::string out = "out/demo";
};

// Mean distance from each model sample at T_est to the nearest model sample at
// T_gt (ADI, BOP's definition over the model's samples), mm.
double Adi(const PartModel& model, const Pose3d& T_est, const Pose3d& T_gt) {
  const auto& pts = model.samples.positions;
  double sum = 0;
  for (const Vec3f& p : pts) {
    const Vec3d a = T_est * p.cast<double>();
    double best = 1e30;
    for (const Vec3f& q : pts) best = std::min(best, (a - T_gt * q.cast<double>()).squaredNorm());
    sum += std::sqrt(best);
  }
  return pts.empty() ? 0 : sum / double(pts.size());
}

std::string HtmlPage(const DemoOptions& o, const PickResult& r, const std::string& check) {
  std::ostringstream h;
  h << "<!doctype html><html><head><meta charset=\"utf-8\"><title>binpick demo</title>"
    << "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:4px 8px}"
    << "img{max-width:100%;border:1px solid #888}</style></head><body>"
    << "<h1>binpick demo</h1><p>A simulated bin of " << o.count << " &times; <b>" << o.part << "</b> seen by the " << o.camera
    << " preset with sensor noise. Strategy: " << r.strategy << ". Perception time " << std::lround(r.timings.total_ms)
    << " ms.</p><p>" << check << "</p>"
    << "<p><img src=\"overlay.png\" alt=\"overlay\"><br>Green: the chosen grasp; yellow: other feasible picks; red cross: rejected instances.</p>"
    << "<h2>Ranked picks</h2><table><tr><th>rank</th><th>instance</th><th>score</th><th>occluded</th><th>layer</th><th>tilt</th><th>T_camera_grasp t (mm)</th></tr>";
  for (std::size_t k = 0; k < r.picks.size(); ++k) {
    const Pick& p = r.picks[k];
    const Vec3d t = p.T_camera_grasp.translation();
    char row[256];
    std::snprintf(row, sizeof row, "<tr><td>%zu</td><td>%d</td><td>%.3f</td><td>%.1f %%</td><td>%d</td><td>%.1f&deg;</td><td>(%.1f, %.1f, %.1f)</td></tr>",
                  k + 1, p.instance, p.score, 100 * p.occluded_fraction, p.layer, p.grasp.tilt_rad * 180 / M_PI, t.x(), t.y(), t.z());
    h << row;
  }
  h << "</table><h2>Rejected</h2><ul>";
  for (const Rejection& x : r.rejected) h << "<li>instance " << x.instance << ": " << x.reason << "</li>";
  h << "</ul><p>Files: <a href=\"picks.json\">picks.json</a>, <a href=\"depth.png\">depth.png</a> (16-bit, 0.1 mm per unit).</p></body></html>\n";
  return h.str();
}

int RunDemo(const DemoOptions& o, const GlobalOptions& g) {
  namespace fs = std::filesystem;
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point a) { return std::chrono::duration<double, std::milli>(Clock::now() - a).count(); };
  fs::create_directories(o.out);

  // 1. Simulate.
  auto t0 = Clock::now();
  sim::SimConfig sc;
  sc.parts.push_back({sim::BuiltinSimPart(o.part), o.count});
  sc.seed = g.seed;
  const sim::SimBin bin = sim::SimulateBin(sc);
  const sim::CameraPreset preset = sim::FindCameraPreset(o.camera);
  std::mt19937_64 rng(g.seed);
  const Pose3d T_camera_world = sim::TopDownCameraPose(preset.mounting_distance_mm, 0, rng).inverse();
  sim::SceneImageConfig ic;
  ic.threads = g.threads;
  const sim::SceneImage image = sim::RenderSceneImage(bin, T_camera_world, preset.K, ic);
  const DepthImage depth = sim::ApplySensorNoise(image.depth, image.normals, preset.K, preset.noise, rng);
  std::printf("simulated %zu %s part(s) settled in a %.0fx%.0fx%.0f mm bin (%.0f ms)\n", bin.instances.size(), o.part.c_str(),
              bin.bin.inner_size_mm.x(), bin.bin.inner_size_mm.y(), bin.bin.inner_size_mm.z(), ms(t0));

  // 2. Train.
  t0 = Clock::now();
  TrainConfig tc;
  tc.threads = g.threads;
  std::optional<Symmetries> declared;  // a built-in part's exact symmetries; a user mesh's are detected
  if (const auto known = sim::KnownSymmetries(bin.types[0])) declared = DeclaredSymmetries(known->discrete, known->continuous);
  const PartModel model = TrainFromMesh(bin.types[0].mesh, tc, o.part, {}, declared);
  std::printf("trained %s: %zu points, %zu pairs, %zu suction grasps (%.0f ms)\n", o.part.c_str(), model.samples.size(),
              model.ppf.entries.size(), model.grasps.suction.size(), ms(t0));

  // 3. Detect and plan, top layer first.
  DetectScene scene;
  scene.depth = depth;
  scene.K = preset.K;
  scene.gray = image.gray;
  PickConfig pc;
  pc.threads = g.threads;
  BinModel bm;
  bm.T_camera_bin = T_camera_world;  // world = bin frame: floor centre, z up
  bm.inner_size_mm = bin.bin.inner_size_mm;
  bm.wall_thickness_mm = bin.bin.wall_thickness_mm;
  pc.bin = bm;
  // Depth tolerances follow the sensor's noise, measured on the depth (PickConfig::depth_noise_mm).
  DetectConfig dc;
  dc.threads = g.threads;
  const std::vector<const PartModel*> models{&model};
  const PickResult r = LayeredSearch(scene, models, dc, pc);
  PrintPickTable(r);

  // 4. Check the top pick against the simulator's ground truth.
  std::string check = "No feasible pick was found.";
  if (!r.picks.empty()) {
    const Pick& top = r.picks[0];
    double best = 1e30;
    int best_i = -1;
    for (std::size_t i = 0; i < bin.instances.size(); ++i) {
      const Pose3d T_gt = T_camera_world * bin.instances[i].T_world_object;
      if ((T_gt.translation() - top.T_camera_object.translation()).norm() > model.diameter) continue;
      const double e = Adi(model, top.T_camera_object, T_gt);
      if (e < best) best = e, best_i = int(i);
    }
    std::ostringstream os;
    if (best_i < 0) {
      os << "Top pick: no ground-truth part near it (a false detection).";
    } else {
      const bool ok = best <= 0.1 * model.diameter;
      os << "Top pick vs ground truth: part " << best_i << ", ADI error " << std::fixed;
      os.precision(2);
      os << best << " mm (" << (ok ? "correct" : "WRONG") << " at 0.1 x diameter = " << 0.1 * model.diameter
         << " mm), visible fraction " << image.gt[std::size_t(best_i)].visib_fract << ".";
    }
    check = os.str();
  }
  std::printf("%s\n", check.c_str());

  io::WriteFileAtomic(o.out + "/picks.json", io::PickResultToJson(r).dump(2) + "\n");
  // Over the simulated camera's gray image, as over a real cell's.
  RgbImage gray;
  gray.width = image.gray.width, gray.height = image.gray.height;
  for (const std::uint8_t g : image.gray.data) gray.data.insert(gray.data.end(), {g, g, g});
  WritePickOverlay(o.out + "/overlay.png", scene, r, pc, models, gray);
  io::WriteDepthPng(o.out + "/depth.png", depth, 0.1);
  io::WriteFileAtomic(o.out + "/index.html", HtmlPage(o, r, check));
  std::printf("wrote %s/{picks.json, overlay.png, depth.png, index.html}\n", o.out.c_str());
  return kExitOk;
}

const Registrar kDemo{"demo", "Simulate a bin, train, detect and plan picks on a built-in default (no arguments needed)",
                      [](CLI::App& app, const GlobalOptions& g) -> Action {
                        auto o = std::make_shared<DemoOptions>();
                        app.add_option("--part", o->part, "Built-in part (see `binpick parts list`)")->capture_default_str();
                        app.add_option("--count", o->count, "Parts in the bin")->check(CLI::Range(1, 200))->capture_default_str();
                        app.add_option("--camera", o->camera, "Camera preset")->capture_default_str();
                        app.add_option("--out", o->out, "Output folder")->capture_default_str();
                        return [o, &g]() -> int { return RunDemo(*o, g); };
                      }};

}  // namespace
}  // namespace binpick::cli

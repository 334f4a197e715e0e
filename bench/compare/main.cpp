// binpick_compare: end-to-end comparison of binpick against OpenCV contrib's
// ppf_match_3d on the same scenes, in the same run (see README.md).
//
//   binpick_compare [--quick] --out DIR       plan suites, generate scenes, run every
//                                             method in a fresh child process, evaluate,
//                                             write DIR/compare.{md,json} and DIR/*.png
//   binpick_compare worker ...                one method on one suite (internal)
//
// Each (suite, method) runs in its own child process (fork + exec of this
// binary) so that its peak memory is its own: VmHWM of the fresh process, which
// includes the scene images, the model and everything the method allocates.
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.hpp"
#include "core/memory.hpp"
#include "detect/detect.hpp"
#include "detect/scene.hpp"
#include "eval/bop_eval.hpp"
#include "io/atomic_file.hpp"
#include "io/bop.hpp"
#include "io/image_io.hpp"
#include "io/mesh_io.hpp"
#include "methods.hpp"
#include "model/sampling.hpp"
#include "pick/gripper.hpp"
#include "plot.hpp"
#include "sim/dataset.hpp"
#include "sim/parts.hpp"
#include "sim/simulate.hpp"
#include "suite.hpp"

namespace binpick::bench {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// ---------------------------------------------------------------------------
// Worker: one method, one suite, results as JSON.

// The worker's start (static initialisation, right after exec): its checkpoints
// say how old it was, so that the parent can tell how long an unfinished phase ran.
const auto kProcessStart = std::chrono::steady_clock::now();

struct WorkerOptions {
  std::string method = "binpick";  // binpick | binpick-fast | ppf-sample | ppf-tuned | ppf-0.05
  std::string kind = "bop";        // bop | uwa
  std::string root, uwa_model, uwa_scene, icbin_dir;
  int peer_count = 10;
  std::vector<double> bin{0, 0, 0};
  bool oracle_from_targets = false;
  int threads = 0, max_scenes = 0;
  std::string out;
};

std::unique_ptr<Method> MakeMethod(const std::string& name, int threads) {
  if (name == "binpick") return MakeBinpickMethod(threads);
  if (name == "binpick-fast") return MakeBinpickMethod(threads, true);
  if (name == "ppf-sample" || name == "ppf-tuned" || name == "ppf-0.05") {
    auto m = MakeOpenCvPpfMethod(name.substr(4));
    if (!m) throw UsageError("binpick_compare was built without BINPICK_WITH_OPENCV_CONTRIB; '" + name + "' is not available");
    return m;
  }
  throw UsageError("unknown method '" + name + "' (binpick, binpick-fast, ppf-sample, ppf-tuned, ppf-0.05)");
}

long VmHwmKb() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

int RunWorker(const WorkerOptions& o) {
  const BopSuite suite = o.kind == "uwa"     ? LoadUwaSuite(o.uwa_model, o.uwa_scene)
                         : o.kind == "icbin" ? LoadIcbinSuite(o.icbin_dir, o.peer_count)
                                             : LoadBopSuite(o.root, Vec3d(o.bin[0], o.bin[1], o.bin[2]),
                                                        o.oracle_from_targets, o.max_scenes);
  const long rss_loaded_kb = VmHwmKb();
  std::unique_ptr<Method> method = MakeMethod(o.method, o.threads);
  // The output is rewritten (atomically) after training and after every
  // scene, so that a child stopped at its time limit leaves what it finished;
  // "complete" is set by the last write, "elapsed_s" is the child's age at each.
  json j;
  j["method"] = o.method;
  j["threads"] = o.threads;
  j["complete"] = false;
  j["scenes_planned"] = suite.scenes.size();
  auto checkpoint = [&] {
    j["elapsed_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - kProcessStart).count();
    io::WriteFileAtomic(o.out, j.dump(1));
  };
  j["train_ms"] = method->Train(suite.objects);
  j["train_info"] = method->TrainInfo();
  j["scenes"] = json::array();
  checkpoint();
  for (const MethodScene& s : suite.scenes) {
    const SceneOutput r = method->Run(s);
    json js{{"scene_id", s.scene_id}, {"im_id", s.im_id}, {"detect_ms", r.detect_ms}, {"pick_ms", r.pick_ms},
            {"normals_ms", r.normals_ms}, {"picks", r.picks}, {"scene_points", r.scene_points},
            {"warnings", r.warnings}, {"estimates", json::array()}};
    int oracle = 0;
    for (const auto& [obj, n] : s.oracle_count) oracle += n;
    js["oracle_count"] = oracle;
    js["stage_ms"] = json::object();
    for (const auto& [stage, ms] : r.stage_ms) js["stage_ms"][stage] = ms;
    for (const Estimate& e : r.estimates) {
      std::vector<double> m;
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) m.push_back(e.T_camera_object.matrix()(a, b));
      js["estimates"].push_back({{"obj_id", e.obj_id}, {"score", e.score}, {"T", m}});
    }
    js["pick_list"] = json::array();
    for (const PlannedPick& p : r.pick_list) {
      std::vector<double> m;
      std::vector<double> o;
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) m.push_back(p.T_camera_grasp.matrix()(a, b)), o.push_back(p.T_camera_object.matrix()(a, b));
      js["pick_list"].push_back({{"T_camera_object", o}, {"T_camera_grasp", m}});
    }
    j["scenes"].push_back(js);
    j["vm_hwm_kb"] = VmHwmKb();
    checkpoint();
  }
  j["symmetries"] = json::object();
  for (const auto& [obj, text] : method->SymmetriesJson()) j["symmetries"][std::to_string(obj)] = json::parse(text);
  j["rss_after_loading_kb"] = rss_loaded_kb;
  j["vm_hwm_kb"] = VmHwmKb();
  j["complete"] = true;
  checkpoint();
  return 0;
}

// ---------------------------------------------------------------------------
// Planning: which suites, which methods.

struct MethodSpec {
  std::string method;
  int threads = 2;
  int max_scenes = 0;  // 0 = every scene of the suite
  double timeout_s = 0;  // this child's limit; 0 = the Options' default for its kind
  bool Ours() const { return method.rfind("binpick", 0) == 0; }
  std::string Label() const { return method + (Ours() ? " (" + std::to_string(threads) + "T)" : ""); }
};

struct SuiteSpec {
  std::string name;    // folder name and table label
  std::string group;   // "main", "parts", "resolution", "lmo", "uwa", "icbin"
  std::string kind = "bop";
  std::string part;    // sim: built-in part
  int parts = 25;      // sim: parts dropped
  std::string camera = "kinect-640x480";
  int scenes = 1;      // sim: scenes generated (= evaluated)
  std::string root;    // dataset root (sim: under the work folder)
  std::vector<MethodSpec> methods;
};

struct Options {
  bool quick = false;
  bool opencv = true;
  std::string out = "bench-results";
  std::string work;  // default OUT/data
  std::string data = "/work/shared/data";
  std::uint64_t seed = 7;
  double timeout_s = 0;  // per (suite, method) child of a peer; 0 = 240 s (full) / 150 s (--quick)
  double binpick_timeout_s = 600;  // per (suite, method) child of binpick
  std::string only;  // run only the suites whose name contains this (debugging); empty = all
};

// The run sizes. Full: about 25 minutes on a 2-core machine (OpenCV's PPF
// dominates); quick: a couple of minutes.
std::vector<SuiteSpec> PlanSuites(const Options& o) {
  std::vector<SuiteSpec> suites;
  const bool ocv = o.opencv && OpenCvPpfAvailable();
  const int main_scenes = o.quick ? 1 : 3;
  std::vector<std::string> parts;
  for (const auto& p : sim::BuiltinParts()) parts.push_back(p.name);
  if (o.quick) parts.resize(std::min<std::size_t>(parts.size(), 2));
  for (const std::string& part : parts) {
    SuiteSpec s;
    s.name = part + "-25-kinect";
    s.group = "main";
    s.part = part;
    s.scenes = main_scenes;
    // binpick-fast: WithFastSearch (`binpick detect --fast`).
    s.methods = {{"binpick", 2}, {"binpick", 1}, {"binpick-fast", 2}};
    // OpenCV's trainModel cannot train these CAD parts at the sample's 0.025
    // in bounded time (README.md, "Peers"): the sample setting runs on the first
    // part only, to show it (one scene, stopped at the limit); the tuned one on
    // every scene of the first three parts (quick: the first).
    const std::size_t k = std::size_t(&part - parts.data());
    // 120 s is enough to show it: its training needs ~1.3e12 chain visits (hours).
    if (ocv && k == 0) s.methods.push_back({"ppf-sample", 2, 1, 120});
    if (ocv && k < (o.quick ? 1u : 3u)) s.methods.push_back({"ppf-tuned", 2});
    // OpenCV at its default model sampling (PPF3DDetector()'s 0.05) on the same
    // three parts: trainModel takes 1-11 minutes each, so not in --quick.
    if (ocv && !o.quick && k < 3u) s.methods.push_back({"ppf-0.05", 2, 0, 900});
    suites.push_back(s);
  }
  const std::string scaling_part = parts.front();
  const std::vector<int> counts = o.quick ? std::vector<int>{5, 30, 60} : std::vector<int>{5, 10, 20, 30, 45, 60};
  for (int n : counts) {
    SuiteSpec s;
    s.name = scaling_part + "-" + std::to_string(n) + "-kinect";
    s.group = "parts";
    s.part = scaling_part;
    s.parts = n;
    s.scenes = o.quick ? 1 : 2;
    s.methods = {{"binpick", 2}};
    suites.push_back(s);
  }
  for (const char* cam : {"ensenso-n35-1280x1024", "zivid-1944x1200"}) {
    SuiteSpec s;
    s.name = scaling_part + "-25-" + std::string(cam).substr(0, std::string(cam).find('-'));
    s.group = "resolution";
    s.part = scaling_part;
    s.camera = cam;
    s.scenes = o.quick ? 1 : 2;
    s.methods = {{"binpick", 2}};
    suites.push_back(s);
  }
  if (fs::exists(fs::path(o.data) / "lmo" / "test_targets_bop19.json")) {
    SuiteSpec s;
    s.name = "lmo";
    s.group = "lmo";
    s.root = (fs::path(o.data) / "lmo").string();
    // ppf-sample is not run: its 0.025 sampling does not train LM-O's models in
    // bounded time either (README.md, "Peers").
    s.methods = {{"binpick", 2}, {"binpick-fast", 2}};
    if (ocv) s.methods.push_back({"ppf-tuned", 2});
    suites.push_back(s);
  }
  if (fs::exists(fs::path(o.data) / "uwa" / "rs1_normals.ply")) {
    SuiteSpec s;
    s.name = "uwa-rs1";
    s.group = "uwa";
    s.kind = "uwa";
    s.methods = {{"binpick", 2}, {"binpick-fast", 2}};
    // The sample's own model and scene: both settings.
    if (ocv) s.methods.push_back({"ppf-sample", 2});
    if (ocv) s.methods.push_back({"ppf-tuned", 2});
    suites.push_back(s);
  }
  if (fs::exists(fs::path(o.data) / "icbin-cups" / "depth" / "0000.png")) {
    SuiteSpec s;
    s.name = "icbin-cups";
    s.group = "icbin";
    s.kind = "icbin";
    s.methods = {{"binpick", 2}, {"binpick-fast", 2}};
    if (ocv) s.methods.push_back({"ppf-tuned", 2});
    suites.push_back(s);
  }
  return suites;
}

// ---------------------------------------------------------------------------
// Simulated scenes (cached: regenerated only when the settings change).

const Vec3d kBinInner{400, 300, 200};
// IC-BIN has no ground truth: peers that return a ranked list get their top 10.
constexpr int kIcbinPeerCount = 10;

void EnsureSimDataset(const SuiteSpec& s, const Options& o) {
  const json settings{{"part", s.part}, {"parts", s.parts}, {"camera", s.camera}, {"scenes", s.scenes},
                      {"seed", o.seed}, {"noise", true}, {"bin", {kBinInner.x(), kBinInner.y(), kBinInner.z()}}};
  const fs::path marker = fs::path(s.root) / "bench_suite.json";
  if (fs::exists(marker)) {
    std::ifstream f(marker);
    json old;
    try {
      f >> old;
    } catch (const json::exception&) {
    }
    if (old == settings) return;
  }
  sim::DatasetConfig dc;
  dc.sim.bin.inner_size_mm = kBinInner;
  dc.sim.parts.push_back({sim::BuiltinSimPart(s.part), s.parts});
  dc.sim.seed = o.seed;
  dc.camera = s.camera;
  dc.noise = true;
  dc.scenes = s.scenes;
  dc.overwrite = true;
  dc.threads = 2;
  std::cerr << "compare: simulating " << s.name << " (" << s.scenes << " scenes)\n";
  sim::WriteBopDataset(dc, s.root);
  // Targets: every image, the part, inst_count = GT with visib_fract >= 0.1 (BOP19).
  std::vector<BopTarget> targets;
  for (int scene = 0; scene < s.scenes; ++scene) {
    const std::string dir = io::BopSceneDir(s.root, "test", scene);
    const auto info = io::ReadSceneGtInfo((fs::path(dir) / "scene_gt_info.json").string());
    int n = 0;
    for (const BopGtInfo& gi : info.at(0)) n += gi.visib_fract >= 0.1;
    targets.push_back({scene, 0, 1, n});
  }
  io::WriteTargets((fs::path(s.root) / "test_targets_bop19.json").string(), targets);
  io::WriteFileAtomic(marker.string(), settings.dump(1));
}

std::string Fmt(double v, int digits = 1);

// ---------------------------------------------------------------------------
// Child processes.

struct MethodRun {
  MethodSpec spec;
  json output;
  long max_rss_kb = -1;  // ru_maxrss of the child
  double wall_s = 0;
  bool timed_out = false;  // killed after Options::timeout_s
};

MethodRun RunChild(const SuiteSpec& s, const MethodSpec& m, const Options& o) {
  const std::string out = (fs::path(o.work) / (s.name + "." + m.method + "." + std::to_string(m.threads) + ".json")).string();
  std::vector<std::string> args{"binpick_compare", "worker", "--method", m.method, "--threads", std::to_string(m.threads),
                                "--out", out, "--kind", s.kind, "--max-scenes", std::to_string(m.max_scenes)};
  if (s.kind == "icbin") {
    args.insert(args.end(), {"--icbin-dir", (fs::path(o.data) / "icbin-cups").string(), "--peer-count",
                             std::to_string(kIcbinPeerCount)});
  } else if (s.kind == "uwa") {
    args.insert(args.end(), {"--uwa-model", (fs::path(o.data) / "uwa" / "parasaurolophus_6700.ply").string(),
                             "--uwa-scene", (fs::path(o.data) / "uwa" / "rs1_normals.ply").string()});
  } else {
    args.insert(args.end(), {"--root", s.root});
    if (s.group == "lmo") args.push_back("--oracle-from-targets");
    else args.insert(args.end(), {"--bin", std::to_string(kBinInner.x()), std::to_string(kBinInner.y()), std::to_string(kBinInner.z())});
  }
  std::cerr << "compare: " << s.name << ": " << m.Label() << "\n";
  fs::remove(out);  // a stale file must not pass for this run's (partial) output
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);  // a stopped or killed parent takes its worker with it
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv("/proc/self/exe", argv.data());
    _exit(127);
  }
  int status = 0;
  rusage ru{};
  MethodRun r;
  const double limit_s = m.timeout_s > 0 && o.timeout_s <= 0 ? m.timeout_s
                       : m.Ours()                     ? o.binpick_timeout_s
                                              : (o.timeout_s > 0 ? o.timeout_s : (o.quick ? 150.0 : 240.0));
  for (;;) {
    const pid_t done = wait4(pid, &status, WNOHANG, &ru);
    if (done < 0) throw std::runtime_error("wait4 failed");
    if (done == pid) break;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > limit_s && !r.timed_out) {
      kill(pid, SIGKILL);
      r.timed_out = true;
    }
    usleep(20000);
  }
  r.spec = m;
  r.max_rss_kb = ru.ru_maxrss;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::cerr << "compare: " << s.name << ": " << m.Label()
              << (r.timed_out ? " timed out after " + Fmt(limit_s, 0) + " s" : " failed (status " + std::to_string(status) + ")")
              << "\n";
    // A stopped child leaves its last checkpoint (training done, scenes so far).
    if (r.timed_out && fs::exists(out)) {
      try {
        std::ifstream f(out);
        f >> r.output;
      } catch (const json::exception&) {
        r.output = nullptr;
      }
    }
    return r;
  }
  std::ifstream f(out);
  f >> r.output;
  return r;
}

// ---------------------------------------------------------------------------
// Metrics.

struct RunMetrics {
  std::string label;
  bool ok = false;
  bool timed_out = false;
  double timeout_s = 0;     // the child's wall time when it was stopped
  // Stopped children: what they finished. scenes_planned = 0 when training did
  // not finish; unfinished_ms = how long the phase it was stopped in had run
  // (a lower bound of that scene's latency when training had finished).
  int scenes_planned = 0;
  bool trained = false;
  double unfinished_ms = NAN;
  std::string train_info;
  int scenes = 0, targets = 0, estimates = 0;
  double recall = NAN, precision = NAN, ar = NAN;
  double recall_add = NAN;  // ADD (ADI for the parts with symmetries), stricter than `recall`'s ADI
  double judged = 0;        // estimates judged for the precision (those on GT with visib_fract < 0.5 are not)
  double median_ms = NAN, max_ms = NAN, median_detect_ms = NAN, median_pick_ms = NAN, median_normals_ms = NAN;
  double train_ms = NAN, peak_rss_mb = NAN, wall_s = 0;
  double mean_visible = NAN;  // GT with visib_fract >= 0.5 per scene
  // UWA: top estimate's surface agreement.
  double uwa_inlier_fraction = NAN;
  bool uwa_found = false;
  // IC-BIN: distinct plausible cups (see FillIcbin), feasible picks, the overlay (file name under OUT).
  int icbin_cups = -1, icbin_picks = -1;
  std::string overlay;
  std::string rejections;  // pick planning's rejection reasons, counted ("3x approach tilt, ...")
};

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

Pose3d PoseFromJson(const json& m) {
  Eigen::Matrix4d T;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) T(a, b) = m.at(std::size_t(a * 4 + b)).get<double>();
  return Pose3d(T);
}

void FillLatency(const MethodRun& run, RunMetrics& m) {
  std::vector<double> total, detect, pick, normals;
  double visible = 0;
  for (const json& s : run.output.at("scenes")) {
    const double d = s.at("detect_ms").get<double>(), p = s.at("pick_ms").get<double>();
    total.push_back(d + p);
    detect.push_back(d);
    if (s.at("picks").get<int>() >= 0) pick.push_back(p);  // peers plan no picks: "–", not 0
    if (s.at("normals_ms").get<double>() >= 0) normals.push_back(s.at("normals_ms").get<double>());
    visible += s.at("oracle_count").get<double>();
  }
  m.scenes = int(total.size());
  m.mean_visible = m.scenes ? visible / m.scenes : NAN;
  m.median_ms = Median(total);
  m.max_ms = total.empty() ? NAN : *std::max_element(total.begin(), total.end());
  m.median_detect_ms = Median(detect);
  m.median_pick_ms = Median(pick);
  m.median_normals_ms = Median(normals);
  m.train_ms = run.output.at("train_ms").get<double>();
  // VmHWM of the worker's own address space (exec starts a fresh one); the
  // wait4 ru_maxrss also counts the parent's pages at fork time, so it is kept
  // only as a fallback.
  const long hwm = run.output.value("vm_hwm_kb", -1L);
  m.peak_rss_mb = (hwm > 0 ? hwm : run.max_rss_kb) / 1024.0;
  m.wall_s = run.wall_s;
}

std::vector<BopResult> ToBopResults(const json& output) {
  std::vector<BopResult> results;
  for (const json& s : output.at("scenes")) {
    const double t = (s.at("detect_ms").get<double>() + s.at("pick_ms").get<double>()) / 1000.0;
    for (const json& e : s.at("estimates"))
      results.push_back({s.at("scene_id").get<int>(), s.at("im_id").get<int>(), e.at("obj_id").get<int>(),
                         e.at("score").get<double>(), PoseFromJson(e.at("T")), t});
  }
  return results;
}

void ApplySymmetries(const json& sym, eval::EvalDataset& dataset) {
  for (auto& [obj, object] : dataset.objects) {
    const auto it = sym.find(std::to_string(obj));
    if (it == sym.end()) continue;
    object.info.symmetries_discrete.clear();
    object.info.symmetries_continuous.clear();
    for (const json& m : it->at("discrete")) object.info.symmetries_discrete.push_back(PoseFromJson(m));
    for (const json& c : it->at("continuous")) {
      BopContinuousSymmetry s;
      s.axis = Vec3d(c.at("axis")[0], c.at("axis")[1], c.at("axis")[2]);
      s.offset = Vec3d(c.at("offset")[0], c.at("offset")[1], c.at("offset")[2]);
      object.info.symmetries_continuous.push_back(s);
    }
  }
}

// BOP19 AR (standard settings), and recall / precision as the detect issue
// defines them: ADI < 0.1 diameter over GT with visib_fract >= 0.5, every
// returned estimate evaluated; an estimate on a GT instance less visible than
// that is not judged (eval::EvaluateBop). The stricter ADD recall (ADI only
// for the parts with symmetries) is reported beside it.
void FillAccuracy(const eval::EvalDataset& dataset, const std::vector<BopTarget>& all_targets, const MethodRun& run,
                  RunMetrics& m) {
  const std::vector<BopResult> results = ToBopResults(run.output);
  // Only the images this method ran on (peers may run on fewer scenes).
  std::vector<BopTarget> ran;
  for (const BopTarget& t : all_targets)
    for (const json& s : run.output.at("scenes"))
      if (s.at("scene_id").get<int>() == t.scene_id && s.at("im_id").get<int>() == t.im_id) {
        ran.push_back(t);
        break;
      }
  const std::vector<BopTarget>& targets = ran;
  eval::EvalConfig ar_cfg;
  ar_cfg.add = ar_cfg.adi = ar_cfg.vsd_fixed = false;
  ar_cfg.threads = 2;
  m.ar = eval::EvaluateBop(dataset, results, targets, ar_cfg).ar;

  eval::EvalConfig rp;
  rp.vsd = rp.mssd = rp.mspd = rp.vsd_fixed = false;
  rp.n_top = 0;
  rp.visib_gt_min = 0.5;
  rp.threads = 2;
  const eval::EvalResult r = eval::EvaluateBop(dataset, results, targets, rp);
  const eval::MetricScore& adi = r.Score(eval::Metric::kAdi);
  m.targets = r.targets;
  m.estimates = int(results.size());
  m.judged = adi.judged_estimates;
  m.recall = m.targets ? adi.average_recall : NAN;
  m.precision = m.judged > 0 ? adi.average_precision : NAN;
  double tp_add = 0;
  for (const eval::ObjectScore& os : r.objects) {
    const eval::EvalObject& obj = dataset.objects.at(os.obj_id);
    const bool sym = !obj.info.symmetries_discrete.empty() || !obj.info.symmetries_continuous.empty();
    tp_add += os.metrics[int(sym ? eval::Metric::kAdi : eval::Metric::kAdd)].average_recall * os.targets;
  }
  m.recall_add = m.targets ? tp_add / m.targets : NAN;
}

// UWA has no ground truth: the top pose counts as found when at least 25 % of
// the model's points land within 1 % of the model diameter of the scene
// surface (the scan shows one side of the part, partly occluded).
void FillUwa(const Options& o, const MethodRun& run, RunMetrics& m) {
  static const PointCloud scene = RemoveInvalid(io::ReadPointCloud((fs::path(o.data) / "uwa" / "rs1_normals.ply").string()));
  static const PointCloud model = RemoveInvalid(io::ReadPointCloud((fs::path(o.data) / "uwa" / "parasaurolophus_6700.ply").string()));
  static const SceneKdTree tree(scene.positions);
  Vec3f lo, hi;
  Bounds(model, lo, hi);
  const double tol = 0.01 * (hi - lo).norm();
  const json& est = run.output.at("scenes").at(0).at("estimates");
  m.estimates = int(est.size());
  if (est.empty()) {
    m.uwa_inlier_fraction = 0;
    return;
  }
  const Pose3f T = PoseFromJson(est.at(0).at("T")).cast<float>();
  int in = 0;
  for (const Vec3f& p : model.positions) {
    std::uint32_t idx = 0;
    float d2 = 0;
    if (tree.Nearest(T * p, idx, d2) && d2 <= tol * tol) ++in;
  }
  m.uwa_inlier_fraction = double(in) / double(model.size());
  m.uwa_found = m.uwa_inlier_fraction >= 0.25;
}

// IC-BIN has no ground truth. A returned pose counts as a plausible cup when
// at least half of the model's camera-facing sample points that land on valid
// depth agree with it (|z_scene - z_model| <= 2 % of the diameter), and as a
// distinct one when its centre is more than half a diameter from every cup
// counted before it (in the method's order). The same test for every method.
struct CupCheck {
  std::vector<bool> plausible;
  int distinct = 0;
};
CupCheck CheckCups(const DepthImage& depth, const CameraIntrinsics& K, const std::vector<Vec3f>& model_points,
                   const std::vector<Vec3f>& model_normals, double diameter, const std::vector<Pose3d>& poses) {
  CupCheck c;
  std::vector<Vec3d> centres;
  const double tol = 0.02 * diameter;
  for (const Pose3d& T : poses) {
    int on = 0, seen = 0;
    for (std::size_t i = 0; i < model_points.size(); ++i) {
      const Vec3d p = T * model_points[i].cast<double>();
      if ((T.linear() * model_normals[i].cast<double>()).dot(-p) <= 0) continue;  // faces away from the camera
      const auto uv = K.Project(p);
      if (!uv) continue;
      const int u = int(std::lround(uv->x())), v = int(std::lround(uv->y()));
      if (u < 0 || v < 0 || u >= depth.width || v >= depth.height || !(depth.at(u, v) > 0)) continue;
      ++seen;
      on += std::abs(depth.at(u, v) - p.z()) <= tol;
    }
    const bool ok = seen > 0 && 2 * on >= seen;
    c.plausible.push_back(ok);
    if (!ok) continue;
    const Vec3d centre = T.translation();
    bool fresh = true;
    for (const Vec3d& q : centres) fresh = fresh && (q - centre).norm() > 0.5 * diameter;
    if (fresh) centres.push_back(centre), ++c.distinct;
  }
  return c;
}

// The photo, dimmed; every returned cup's camera-facing points (green: the
// first pick, yellow: other picks, cyan: plausible, not picked, red: not
// plausible) and a white circle of the suction cup's lip at each pick.
void WriteIcbinOverlay(const std::string& path, const RgbImage& photo, const CameraIntrinsics& K,
                       const std::vector<Vec3f>& model_points, const std::vector<Vec3f>& model_normals,
                       const std::vector<Pose3d>& poses, const CupCheck& check, const json& picks) {
  RgbImage img = photo;
  for (unsigned char& c : img.data) c = static_cast<unsigned char>(c * 6 / 10);
  auto put = [&](const Vec3d& p, std::array<unsigned char, 3> col) {
    const auto uv = K.Project(p);
    if (!uv) return;
    const int u = int(std::lround(uv->x())), v = int(std::lround(uv->y()));
    if (u < 0 || v < 0 || u >= img.width || v >= img.height) return;
    for (int k = 0; k < 3; ++k) img.data[(std::size_t(v) * img.width + u) * 3 + k] = col[k];
  };
  auto draw = [&](const Pose3d& T, std::array<unsigned char, 3> col) {
    for (std::size_t i = 0; i < model_points.size(); ++i) {
      const Vec3d p = T * model_points[i].cast<double>();
      if ((T.linear() * model_normals[i].cast<double>()).dot(-p) > 0) put(p, col);
    }
  };
  for (std::size_t k = poses.size(); k-- > 0;)
    draw(poses[k], check.plausible[k] ? std::array<unsigned char, 3>{60, 200, 230} : std::array<unsigned char, 3>{230, 50, 50});
  for (std::size_t r = picks.size(); r-- > 0;)
    draw(PoseFromJson(picks[r].at("T_camera_object")),
         r == 0 ? std::array<unsigned char, 3>{40, 230, 40} : std::array<unsigned char, 3>{240, 220, 40});
  const double radius = SuctionGripperPreset().cup_radius_mm;
  for (const json& p : picks) {
    const Pose3d T = PoseFromJson(p.at("T_camera_grasp"));
    for (int i = 0; i < 96; ++i) {
      const double a = 2 * M_PI * i / 96;
      put(T * Vec3d(radius * std::cos(a), radius * std::sin(a), 0), {255, 255, 255});
    }
  }
  io::WriteRgbPng(path, img);
}

void FillIcbin(const Options& o, const MethodRun& run, RunMetrics& m) {
  const fs::path dir = fs::path(o.data) / "icbin-cups";
  static const TriangleMesh mesh = io::ReadPly((dir / "coffee_cup.ply").string());
  static const DepthImage depth = io::ReadDepthImage((dir / "depth" / "0000.png").string(), 1.0);
  CameraIntrinsics K;
  K.width = 640, K.height = 480, K.fx = 550, K.fy = 540, K.cx = 316, K.cy = 244;
  Vec3f lo = mesh.vertices[0], hi = lo;
  for (const Vec3f& v : mesh.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  const double diameter = (hi - lo).norm();
  static const DenseSurface surface = SampleSurfaceDense(mesh, diameter / 100, 1, 50'000);
  const json& scene = run.output.at("scenes").at(0);
  std::vector<Pose3d> poses;
  for (const json& e : scene.at("estimates")) poses.push_back(PoseFromJson(e.at("T")));
  m.estimates = int(poses.size());
  const CupCheck check = CheckCups(depth, K, surface.positions, surface.normals, diameter, poses);
  m.icbin_cups = check.distinct;
  const json picks = scene.value("pick_list", json::array());
  m.icbin_picks = scene.at("picks").get<int>();
  std::map<std::string, int> reasons;  // "pick: instance 3 rejected: occluded 8 % by ..." -> "occluded"
  for (const json& w : scene.at("warnings")) {
    const std::string t = w.get<std::string>();
    const std::size_t at = t.find("rejected: ");
    if (t.rfind("pick: instance", 0) != 0 || at == std::string::npos) continue;
    std::string reason = t.substr(at + 10);
    reason = reason.substr(0, reason.find_first_of("0123456789"));
    while (!reason.empty() && reason.back() == ' ') reason.pop_back();
    ++reasons[reason];
  }
  for (const auto& [reason, n] : reasons) m.rejections += (m.rejections.empty() ? "" : ", ") + std::to_string(n) + "× " + reason;
  const fs::path rgb = dir / "rgb" / "0000.png";
  if (!fs::exists(rgb)) return;
  // Lower case and '_' only: bench/run-all rewrites "](name.png)" links with that pattern.
  std::string method = run.spec.method;
  std::replace(method.begin(), method.end(), '-', '_');
  m.overlay = "icbin_picks_" + method + ".png";
  WriteIcbinOverlay((fs::path(o.out) / m.overlay).string(), io::ReadRgbImage(rgb.string()), K, surface.positions,
                    surface.normals, poses, check, picks);
}

struct SuiteResult {
  SuiteSpec spec;
  std::vector<RunMetrics> runs;
};

SuiteResult RunSuite(SuiteSpec s, const Options& o) {
  if (s.kind == "bop" && s.group != "lmo") {
    s.root = (fs::path(o.work) / s.name).string();
    EnsureSimDataset(s, o);
  }
  std::vector<MethodRun> runs;
  for (const MethodSpec& m : s.methods) runs.push_back(RunChild(s, m, o));
  SuiteResult result;
  result.spec = s;
  std::optional<eval::EvalDataset> dataset;
  std::vector<BopTarget> targets;
  if (s.kind == "bop") {
    targets = io::ReadTargets((fs::path(s.root) / "test_targets_bop19.json").string());
    eval::EvalConfig cfg;
    dataset = eval::LoadEvalDataset(s.root, "test", targets, cfg);
    // Simulated parts: symmetries as binpick's training found them (the sim
    // writes none); LM-O: the dataset's own.
    if (s.group != "lmo" && !runs.empty() && runs[0].output.contains("symmetries"))
      ApplySymmetries(runs[0].output.at("symmetries"), *dataset);
  }
  for (const MethodRun& run : runs) {
    RunMetrics m;
    m.label = run.spec.Label();
    m.timed_out = run.timed_out;
    m.timeout_s = run.wall_s;
    if (run.output.is_null()) {
      result.runs.push_back(m);
      continue;
    }
    m.trained = true;
    m.train_ms = run.output.value("train_ms", NAN);
    m.train_info = run.output.value("train_info", std::string());
    m.scenes_planned = run.output.value("scenes_planned", 0);
    if (run.timed_out) m.unfinished_ms = 1000 * (run.wall_s - run.output.value("elapsed_s", 0.0));
    if (run.output.at("scenes").empty()) {
      result.runs.push_back(m);
      continue;
    }
    m.ok = true;
    FillLatency(run, m);
    if (s.kind == "uwa") FillUwa(o, run, m);
    else if (s.kind == "icbin") FillIcbin(o, run, m);
    else FillAccuracy(*dataset, targets, run, m);
    result.runs.push_back(m);
  }
  return result;
}

// ---------------------------------------------------------------------------
// Report.

std::string Fmt(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

const RunMetrics* Find(const SuiteResult& s, const std::string& label) {
  for (const RunMetrics& m : s.runs)
    if (m.label == label && m.ok) return &m;
  return nullptr;
}

json ToJson(const RunMetrics& m) {
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  return {{"method", m.label}, {"ok", m.ok}, {"scenes", m.scenes}, {"targets", m.targets}, {"estimates", m.estimates},
          {"recall", num(m.recall)}, {"recall_add", num(m.recall_add)}, {"precision", num(m.precision)},
          {"judged", m.judged}, {"ar", num(m.ar)},
          {"median_ms", num(m.median_ms)}, {"max_ms", num(m.max_ms)}, {"median_detect_ms", num(m.median_detect_ms)},
          {"median_pick_ms", num(m.median_pick_ms)}, {"median_normals_ms", num(m.median_normals_ms)},
          {"train_ms", num(m.train_ms)}, {"peak_rss_mb", num(m.peak_rss_mb)}, {"mean_visible", num(m.mean_visible)},
          {"uwa_inlier_fraction", num(m.uwa_inlier_fraction)}, {"uwa_found", m.uwa_found}, {"wall_s", m.wall_s},
          {"timed_out", m.timed_out}, {"stopped_after_s", m.timed_out ? json(m.timeout_s) : json(nullptr)},
          {"trained", m.trained}, {"scenes_planned", m.scenes_planned}, {"unfinished_ms", num(m.unfinished_ms)},
          {"train_info", m.train_info}};
}

// Least-squares slope of log(y) against log(x): 1 = linear growth.
double LogLogSlope(const std::vector<double>& x, const std::vector<double>& y) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(x[i] > 0) || !(y[i] > 0)) continue;
    const double a = std::log(x[i]), b = std::log(y[i]);
    sx += a, sy += b, sxx += a * a, sxy += a * b, ++n;
  }
  if (n < 2 || n * sxx - sx * sx <= 0) return NAN;
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

// What a row without results says: why, and for how long it ran.
std::string StoppedText(const RunMetrics& m) {
  if (!m.timed_out) return "failed";
  if (!m.trained) return "stopped at its limit after " + Fmt(m.timeout_s, 0) + " s: training not finished";
  return "stopped at its limit after " + Fmt(m.timeout_s, 0) + " s: trained in " + Fmt(m.train_ms / 1000, 0) +
         " s, scene 1 of " + std::to_string(m.scenes_planned) + " unfinished after " + Fmt(m.unfinished_ms / 1000, 0) + " s";
}

// Latency ratio to binpick: measured, or a lower bound ("> x") for a scene
// stopped at the time limit (its latency is at least how long it had run).
std::string LatencyRatio(const RunMetrics& m, const RunMetrics* ref) {
  if (!ref || !(ref->median_ms > 0)) return "–";
  if (m.ok) return Fmt(m.median_ms / ref->median_ms, 1);
  if (m.trained && m.unfinished_ms > 0) return "> " + Fmt(m.unfinished_ms / ref->median_ms, 0);
  return "–";
}

void WriteAccuracyTable(std::ostream& md, const std::vector<SuiteResult>& results, const std::string& group) {
  md << "| scenes | method | scenes | GT (visib ≥ 0.5) | returned | recall | precision | ADD recall | BOP AR | median ms | max ms | "
        "detect ms | pick ms | train ms | peak RSS MB | latency ×binpick | memory ×binpick |\n"
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  std::vector<std::string> notes;
  for (const SuiteResult& s : results) {
    if (s.spec.group != group) continue;
    const RunMetrics* ref = Find(s, "binpick (2T)");
    for (const RunMetrics& m : s.runs) {
      md << "| " << s.spec.name << " | " << m.label << " | ";
      if (!m.train_info.empty()) notes.push_back(s.spec.name + ", " + m.label + ": " + m.train_info);
      if (!m.ok) {
        md << StoppedText(m) << " | | | | | | | | | | | " << (m.trained ? Fmt(m.train_ms, 0) : "–") << " | | "
           << LatencyRatio(m, ref) << " | – |\n";
        continue;
      }
      md << m.scenes;
      if (m.timed_out)
        md << " of " << m.scenes_planned << " (stopped at its limit after " << Fmt(m.timeout_s, 0) << " s; scene "
           << m.scenes + 1 << " unfinished after " << Fmt(m.unfinished_ms / 1000, 0) << " s)";
      md << " | " << m.targets << " | " << m.estimates << " | " << Fmt(m.recall, 3) << " | "
         << Fmt(m.precision, 3) << " | " << Fmt(m.recall_add, 3) << " | " << Fmt(m.ar, 3) << " | " << Fmt(m.median_ms) << " | " << Fmt(m.max_ms) << " | "
         << Fmt(m.median_detect_ms) << " | " << Fmt(m.median_pick_ms) << " | " << Fmt(m.train_ms, 0) << " | "
         << Fmt(m.peak_rss_mb, 0) << " | " << LatencyRatio(m, ref) << " | "
         << (ref ? Fmt(m.peak_rss_mb / ref->peak_rss_mb, 2) : "–") << " |\n";
    }
  }
  if (!notes.empty()) {
    md << "\nOpenCV training (relativeSamplingStep chosen, points paired, predicted hash-insert cost; see bench/compare/README.md):\n\n";
    for (const std::string& n : notes) md << "- " << n << "\n";
  }
}

void WriteIcbinSection(std::ostream& md, const std::vector<SuiteResult>& results) {
  bool any = false;
  for (const SuiteResult& s : results) any = any || s.spec.group == "icbin";
  if (!any) return;
  md << "\n### IC-BIN cups (one real 640x480 frame of a box of coffee cups, no ground truth)\n\n"
        "A returned pose is a plausible cup when at least half of the model's camera-facing points agree with the depth "
        "(within 2 % of the diameter); distinct cups are more than half a diameter apart. binpick plans suction picks "
        "without a bin model (the cups are piled above the low box's rim); ppf_match_3d gets its top "
     << kIcbinPeerCount << " poses (there is no ground-truth count).\n\n"
        "| method | returned | plausible distinct cups | feasible picks | median ms | detect ms | pick ms | train ms | peak RSS MB | latency ×binpick |\n"
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  std::vector<std::string> images, notes;
  for (const SuiteResult& s : results) {
    if (s.spec.group != "icbin") continue;
    const RunMetrics* ref = Find(s, "binpick (2T)");
    for (const RunMetrics& m : s.runs) {
      if (!m.train_info.empty()) notes.push_back(m.label + " training: " + m.train_info);
      if (!m.ok) {
        md << "| " << m.label << " | " << StoppedText(m) << " | | | | | | " << (m.trained ? Fmt(m.train_ms, 0) : "–")
           << " | | " << LatencyRatio(m, ref) << " |\n";
        continue;
      }
      md << "| " << m.label << " | " << m.estimates << " | " << m.icbin_cups << " | "
         << (m.icbin_picks >= 0 ? std::to_string(m.icbin_picks) : std::string("–")) << " | " << Fmt(m.median_ms) << " | "
         << Fmt(m.median_detect_ms) << " | " << Fmt(m.median_pick_ms) << " | " << Fmt(m.train_ms, 0) << " | "
         << Fmt(m.peak_rss_mb, 0) << " | " << LatencyRatio(m, ref) << " |\n";
      if (!m.overlay.empty()) images.push_back("![IC-BIN " + m.label + "](" + m.overlay + ")");
      if (!m.rejections.empty()) notes.push_back(m.label + " pick planning rejected: " + m.rejections);
    }
  }
  md << "\n";
  for (const std::string& n : notes) md << "- " << n << "\n";
  md << "\nOverlays: green = first pick, yellow = other picks, cyan = plausible cup not picked, red = not plausible; white "
        "circles = the suction cup's lip at each pick.\n\n";
  for (const std::string& i : images) md << i << "\n";
}

struct Totals {
  double targets = 0, tp = 0, est = 0, tp_est = 0;
  std::vector<double> latency_ratio, latency_ratio_1t;  // peer / binpick 2 threads, / binpick 1 thread
};

void WriteReport(const Options& o, const std::vector<SuiteResult>& results, double run_s) {
  fs::create_directories(o.out);
  json j;
  j["quick"] = o.quick;
  j["run_seconds"] = run_s;
  j["suites"] = json::array();
  for (const SuiteResult& s : results) {
    json js{{"name", s.spec.name}, {"group", s.spec.group}, {"part", s.spec.part}, {"parts", s.spec.parts},
            {"camera", s.spec.camera}, {"runs", json::array()}};
    for (const RunMetrics& m : s.runs) js["runs"].push_back(ToJson(m));
    j["suites"].push_back(js);
  }
  io::WriteFileAtomic((fs::path(o.out) / "compare.json").string(), j.dump(1));

  std::ostringstream md;
  md << "### Simulated bins: every built-in part, 25 parts, kinect-640x480, noise on\n\n";
  WriteAccuracyTable(md, results, "main");
  // Targets.
  std::map<std::string, Totals> totals;
  std::vector<double> bp_median, fast_median;
  for (const SuiteResult& s : results) {
    if (s.spec.group != "main") continue;
    const RunMetrics* ref = Find(s, "binpick (2T)");
    const RunMetrics* ref1 = Find(s, "binpick (1T)");
    for (const RunMetrics& m : s.runs) {
      if (!m.ok) continue;
      Totals& t = totals[m.label];
      if (ref1) t.latency_ratio_1t.push_back(m.median_ms / ref1->median_ms);
      t.targets += m.targets, t.tp += m.recall * m.targets, t.est += m.judged, t.tp_est += m.precision * m.judged;
      if (ref) t.latency_ratio.push_back(m.median_ms / ref->median_ms);
      if (m.label == "binpick (2T)") bp_median.push_back(m.median_ms);
      if (m.label == "binpick-fast (2T)") fast_median.push_back(m.median_ms);
    }
  }
  md << "\nOver all simulated parts above (recall over all GT with visib ≥ 0.5, precision over all judged instances, "
        "speed ratio = median over the parts of the method's median latency / binpick's):\n\n"
        "| method | recall | precision | latency ×binpick 2T | latency ×binpick 1T |\n|---|---:|---:|---:|---:|\n";
  for (const auto& [label, t] : totals)
    md << "| " << label << " | " << Fmt(t.targets ? t.tp / t.targets : NAN, 3) << " | "
       << Fmt(t.est ? t.tp_est / t.est : NAN, 3) << " | " << Fmt(Median(t.latency_ratio), 1) << " | "
       << Fmt(Median(t.latency_ratio_1t), 1) << " |\n";

  // Scaling: parts.
  std::vector<double> xs, ys, yd, vis;
  for (const SuiteResult& s : results)
    if (s.spec.group == "parts")
      if (const RunMetrics* m = Find(s, "binpick (2T)")) {
        xs.push_back(s.spec.parts);
        ys.push_back(m->median_ms);
        yd.push_back(m->median_detect_ms);
        vis.push_back(m->mean_visible);
      }
  std::string scaling_part;
  for (const SuiteResult& s : results)
    if (s.spec.group == "parts") scaling_part = s.spec.part;
  md << "\n### Scaling with the number of parts (" << scaling_part
     << ", kinect-640x480, binpick, 2 threads)\n\n| parts in bin | visible (visib ≥ 0.5, mean) | median detect + pick ms | median detect ms |\n|---:|---:|---:|---:|\n";
  for (std::size_t i = 0; i < xs.size(); ++i)
    md << "| " << xs[i] << " | " << Fmt(vis[i]) << " | " << Fmt(ys[i]) << " | " << Fmt(yd[i]) << " |\n";
  md << "\nLog-log slope of latency against visible parts: " << Fmt(LogLogSlope(vis, ys), 2)
     << " (against parts in the bin: " << Fmt(LogLogSlope(xs, ys), 2) << "); 1.0 = linear, < 1 = sub-linear.\n\n"
     << "![latency vs parts](latency_vs_parts.png)\n";
  {
    PlotSpec p;
    p.title = "binpick latency vs parts in the bin (640x480, 2 threads)";
    p.x_label = "parts in the bin";
    p.y_label = "median ms";
    p.series = {{"detect + pick", xs, ys}, {"detect", xs, yd}};
    p.reference_y = 50;
    p.reference_label = "target 50 ms (20-30 parts)";
    WriteLinePlot(p, (fs::path(o.out) / "latency_vs_parts.png").string());
  }

  // Scaling: resolution.
  std::vector<double> mp, ry, rd;
  std::vector<std::string> cams;
  for (const SuiteResult& s : results) {
    const bool base = s.spec.group == "parts" && s.spec.parts == 25;
    const bool main_base = s.spec.group == "main" && s.spec.part == results.front().spec.part;
    if (s.spec.group != "resolution" && !main_base && !base) continue;
    if (const RunMetrics* m = Find(s, "binpick (2T)")) {
      const sim::CameraPreset cam = sim::FindCameraPreset(s.spec.camera);
      mp.push_back(cam.K.width * cam.K.height / 1e6);
      ry.push_back(m->median_ms);
      rd.push_back(m->median_detect_ms);
      cams.push_back(s.spec.camera);
    }
  }
  md << "\n### Scaling with the image resolution (" << results.front().spec.part
     << ", 25 parts, binpick, 2 threads)\n\n| camera | megapixels | median detect + pick ms | median detect ms |\n|---|---:|---:|---:|\n";
  for (std::size_t i = 0; i < mp.size(); ++i)
    md << "| " << cams[i] << " | " << Fmt(mp[i], 2) << " | " << Fmt(ry[i]) << " | " << Fmt(rd[i]) << " |\n";
  md << "\n![latency vs resolution](latency_vs_resolution.png)\n";
  {
    PlotSpec p;
    p.title = "binpick latency vs image size (25 parts, 2 threads)";
    p.x_label = "megapixels";
    p.y_label = "median ms";
    p.series = {{"detect + pick", mp, ry}, {"detect", mp, rd}};
    WriteLinePlot(p, (fs::path(o.out) / "latency_vs_resolution.png").string());
  }

  // Scaling: threads.
  PlotSpec pt;
  pt.title = "binpick latency vs threads (25 parts, 640x480)";
  pt.x_label = "threads";
  pt.y_label = "median detect + pick ms";
  md << "\n### Scaling with the thread count (binpick, 25 parts, 640x480)\n\n| part | 1 thread ms | 2 threads ms | speed-up |\n|---|---:|---:|---:|\n";
  for (const SuiteResult& s : results) {
    if (s.spec.group != "main") continue;
    const RunMetrics* a = Find(s, "binpick (1T)");
    const RunMetrics* b = Find(s, "binpick (2T)");
    if (!a || !b) continue;
    md << "| " << s.spec.part << " | " << Fmt(a->median_ms) << " | " << Fmt(b->median_ms) << " | "
       << Fmt(a->median_ms / b->median_ms, 2) << " |\n";
    pt.series.push_back({s.spec.part, {1, 2}, {a->median_ms, b->median_ms}});
  }
  md << "\n![latency vs threads](latency_vs_threads.png)\n";
  WriteLinePlot(pt, (fs::path(o.out) / "latency_vs_threads.png").string());

  md << "\n### LM-O (one real Kinect frame, 8 targets; BOP19 protocol: inst_count known)\n\n";
  WriteAccuracyTable(md, results, "lmo");
  md << "\n### UWA rs1 (real laser scan, one parasaurolophus, no ground truth)\n\n"
        "| method | found | model points on the scan surface | returned | median ms | train ms | peak RSS MB | latency ×binpick |\n"
        "|---|---|---:|---:|---:|---:|---:|---:|\n";
  std::vector<std::string> uwa_notes;
  for (const SuiteResult& s : results)
    if (s.spec.group == "uwa")
      for (const RunMetrics& m : s.runs) {
        if (!m.train_info.empty()) uwa_notes.push_back(m.label + ": " + m.train_info);
        md << "| " << m.label << " | " << (m.ok ? (m.uwa_found ? "yes" : "no") : StoppedText(m)) << " | "
           << (m.ok ? Fmt(100 * m.uwa_inlier_fraction) + " %" : "–") << " | " << m.estimates << " | " << Fmt(m.median_ms)
           << " | " << Fmt(m.train_ms, 0) << " | " << Fmt(m.peak_rss_mb, 0) << " | " << LatencyRatio(m, Find(s, "binpick (2T)"))
           << " |\n";
      }
  if (!uwa_notes.empty()) {
    md << "\nOpenCV training:\n\n";
    for (const std::string& n : uwa_notes) md << "- " << n << "\n";
  }
  WriteIcbinSection(md, results);

  // Target verdicts.
  md << "\n### Targets\n\n";
  const Totals* bp = totals.count("binpick (2T)") ? &totals.at("binpick (2T)") : nullptr;
  const double bp_lat = Median(bp_median);
  md << "- Median end-to-end latency (detect + pick), 640x480, 25 parts, 2 threads: median over parts "
     << Fmt(bp_lat) << " ms (target ≤ 50 ms): **" << (std::isfinite(bp_lat) ? (bp_lat <= 50 ? "met" : "missed") : "not measured")
     << "**.\n";
  if (!fast_median.empty()) {
    const double fast_lat = Median(fast_median);
    md << "- The same with the fast search (binpick-fast, `--fast`): median over parts " << Fmt(fast_lat)
       << " ms (target ≤ 50 ms): **" << (fast_lat <= 50 ? "met" : "missed") << "**.\n";
  }
  for (const SuiteResult& s : results)
    for (const RunMetrics& m : s.runs)
      if (m.timed_out)
        md << "- " << s.spec.name << ", " << m.label << ": "
           << (m.ok ? "stopped at its limit after " + Fmt(m.timeout_s, 0) + " s with " + std::to_string(m.scenes) + " of " +
                          std::to_string(m.scenes_planned) + " scenes done (the table shows those)"
                    : StoppedText(m))
           << ".\n";
  for (const char* peer : {"ppf-sample", "ppf-tuned", "ppf-0.05"}) {
    if (!bp) break;
    bool ran = false;  // ppf-0.05 does not run in --quick
    for (const SuiteResult& s : results)
      for (const RunMetrics& m : s.runs) ran = ran || m.label == peer;
    if (!ran && std::string(peer) == "ppf-0.05") continue;
    // Speed over the simulated parts where both ran; a stopped scene counts with its lower bound.
    std::vector<double> ratio;
    bool lower_bound = false;
    for (const SuiteResult& s : results) {
      if (s.spec.group != "main") continue;
      const RunMetrics* ref = Find(s, "binpick (2T)");
      for (const RunMetrics& m : s.runs) {
        if (m.label != peer || !ref) continue;
        if (m.ok) ratio.push_back(m.median_ms / ref->median_ms);
        else if (m.trained && m.unfinished_ms > 0) ratio.push_back(m.unfinished_ms / ref->median_ms), lower_bound = true;
      }
    }
    if (ratio.empty()) {
      md << "- Against ppf_match_3d (" << peer << "): no simulated bin gave a result or a latency bound (see the rows above).\n";
      continue;
    }
    const double speed = Median(ratio);
    const double r_bp = bp->tp / bp->targets;
    const double r_pk = totals.count(peer) && totals.at(peer).targets ? totals.at(peer).tp / totals.at(peer).targets : 0;
    md << "- Against ppf_match_3d (" << peer << "), simulated bins: binpick " << (lower_bound ? "> " : "") << Fmt(speed, 1)
       << "× faster (target ≥ 20×): **" << (speed >= 20 ? "met" : (lower_bound ? "not shown" : "missed"))
       << "**; recall " << Fmt(r_bp, 3) << " vs " << Fmt(r_pk, 3) << " (over the scenes each ran): **"
       << (r_bp > r_pk ? "higher" : "not higher") << "**.\n";
  }
  const double slope = LogLogSlope(vis, ys);
  md << "- Latency growth with the visible parts: log-log slope " << Fmt(slope, 2) << " (target ≤ 1): **"
     << (std::isfinite(slope) ? (slope <= 1.0 ? "met" : "missed") : "not measured") << "**.\n";
  md << "\nWhole comparison run: " << Fmt(run_s / 60, 1) << " min" << (o.quick ? " (--quick)" : "") << ".\n";
  io::WriteFileAtomic((fs::path(o.out) / "compare.md").string(), md.str());
}

int RunAll(Options o) {
  if (o.work.empty()) o.work = (fs::path(o.out) / "data").string();
  fs::create_directories(o.work);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<SuiteResult> results;
  for (const SuiteSpec& s : PlanSuites(o))
    if (o.only.empty() || s.name.find(o.only) != std::string::npos) results.push_back(RunSuite(s, o));
  if (results.empty()) throw UsageError("no suite matches --only '" + o.only + "'");
  WriteReport(o, results, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  std::cerr << "compare: wrote " << (fs::path(o.out) / "compare.md").string() << "\n";
  return 0;
}

}  // namespace
}  // namespace binpick::bench

int main(int argc, char** argv) {
  using namespace binpick::bench;
  binpick::RetainFreedMemory();  // every method's child too (exec of this binary)
  CLI::App app{"binpick_compare: binpick vs OpenCV ppf_match_3d on the same scenes"};
  Options o;
  app.add_flag("--quick", o.quick, "Small run for development (2 parts, 1 scene each)");
  app.add_flag("!--no-opencv", o.opencv, "Skip the OpenCV peers");
  app.add_option("--out", o.out, "Folder for compare.md, compare.json and the plots");
  app.add_option("--work", o.work, "Folder for simulated scenes and raw results (default OUT/data)");
  app.add_option("--data", o.data, "Shared real data (lmo/, uwa/)");
  app.add_option("--seed", o.seed, "Base seed of the simulated scenes");
  app.add_option("--timeout", o.timeout_s, "Seconds one peer (scenes, method) child may run, training included, before it is stopped; what it finished is reported (default 240, --quick 150)");
  app.add_option("--binpick-timeout", o.binpick_timeout_s, "The same limit for binpick's children (default 600)");
  app.add_option("--only", o.only, "Run only the suites whose name contains this text (debugging; the report then holds only them)");
  WorkerOptions w;
  CLI::App* worker = app.add_subcommand("worker", "Run one method on one suite (used by the comparison itself)");
  worker->add_option("--method", w.method)->required();
  worker->add_option("--kind", w.kind);
  worker->add_option("--root", w.root);
  worker->add_option("--uwa-model", w.uwa_model);
  worker->add_option("--uwa-scene", w.uwa_scene);
  worker->add_option("--icbin-dir", w.icbin_dir);
  worker->add_option("--peer-count", w.peer_count);
  worker->add_option("--bin", w.bin)->expected(3);
  worker->add_flag("--oracle-from-targets", w.oracle_from_targets);
  worker->add_option("--threads", w.threads);
  worker->add_option("--max-scenes", w.max_scenes);
  worker->add_option("--out", w.out)->required();
  CLI11_PARSE(app, argc, argv);
  try {
    if (*worker) return RunWorker(w);
    return RunAll(o);
  } catch (const binpick::InputError& e) {
    std::cerr << "binpick_compare: " << e.what() << "\n";
    return 2;
  } catch (const binpick::UsageError& e) {
    std::cerr << "binpick_compare: " << e.what() << "\n";
    return 64;
  } catch (const std::exception& e) {
    std::cerr << "binpick_compare: " << e.what() << "\n";
    return 1;
  }
}

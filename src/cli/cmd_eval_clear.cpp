// `binpick eval clear`: pick until the bin is empty, in simulation (eval/bin_clearing.hpp).
//   binpick eval clear --part bracket --bins 20 --count 30 --camera kinect-640x480 --seed 1
//                      [--max-failures 3] [--max-stirs 3] [--gripper auto|suction|parallel|file.json] [--report DIR]
// A thin adapter: options in, RunBinClearing(), a table (or --json) out.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "cli/clear_json.hpp"
#include "cli/command.hpp"
#include "core/error.hpp"
#include "eval/bin_clearing.hpp"
#include "io/atomic_file.hpp"
#include "io/merge.hpp"
#include "io/mesh_io.hpp"
#include "io/pick_json.hpp"
#include "sim/parts.hpp"

namespace binpick::cli {
namespace {

struct ClearOptions {
  std::string part = "bracket";
  std::string gripper = "auto";
  std::string report;
  std::string out;    // the result JSON, every cycle included (what `binpick merge` joins)
  std::string shard;  // "I/N"
  double tilt_deg = 0;
  bool no_noise = false;
  std::string material = "matte";
  bool per_cycle = false;
  eval::BinClearingConfig config;
};

std::string Counts(const std::map<std::string, int>& m) {
  std::string s;
  for (const auto& [name, n] : m) s += (s.empty() ? "" : ", ") + std::to_string(n) + " " + name;
  return s.empty() ? "none" : s;
}

void PrintTable(const eval::BinClearingResult& r) {
  std::printf("bin clearing: %zu bin(s) of %s, %s %dx%d, gripper %s, strategy %s\n", r.bins.size(), r.part.c_str(),
              r.camera.c_str(), r.image_width, r.image_height, r.gripper.c_str(), r.strategy.c_str());
  std::printf("%4s %6s %6s %8s %6s %7s %6s %8s %6s %8s %5s %8s  %s\n", "bin", "parts", "cycles", "attempts", "picked", "failed",
              "empty", "retries", "stirs", "cleared", "left", "success", "stop");
  for (const eval::ClearingBin& b : r.bins) {
    std::printf("%4d %6d %6d %8d %6d %7d %6d %8d %6d %8d %5d %7.1f%%  %s", b.bin, b.parts, b.cycles, b.attempts, b.successes,
                b.failed_picks, b.empty_cycles, b.retries, b.stirs, b.cleared, b.left, 100 * b.success_rate, b.stop_reason.c_str());
    if (!b.left_behind.empty()) std::printf("; left behind: %s", Counts(b.left_behind).c_str());
    std::printf("\n");
  }
  std::printf("%4s %6d %6d %8d %6d %7d %6d %8d %6d %8d %5d %7.1f%%  %d of %zu bins emptied\n", "all", r.parts, r.cycles_total,
              r.attempts, r.successes, r.failed_picks, r.empty_cycles, r.retries, r.stirs, r.cleared, r.left, 100 * r.success_rate,
              r.bins_emptied, r.bins.size());
  std::printf("parts cleared %.1f %% (%d of %d, %.1f per bin), %d of %zu bins emptied; pick success rate %.1f %% (%d of %d picks tried)\n",
              100 * r.clear_rate, r.cleared, r.parts, r.mean_cleared_per_bin, r.bins_emptied, r.bins.size(),
              100 * r.success_rate, r.successes, r.attempts);
  std::printf("perception per cycle (detect + plan): median %.0f ms, mean %.0f ms (detect median %.0f ms, plan median %.0f ms); training %.0f ms\n",
              r.perception.median_ms, r.perception.mean_ms, r.detect.median_ms, r.plan.median_ms, r.train_ms);
  std::printf("failed cycles: %s\n", Counts(r.failures).c_str());
  if (r.stirs > 0) std::printf("stirs: %d (no part could be taken where it lay), %d part(s) tossed out of the bin\n", r.stirs, r.spilled);
  std::printf("left behind: %s\n", Counts(r.left_behind).c_str());
}

int RunClear(ClearOptions& o, const GlobalOptions& g) {
  eval::BinClearingConfig cfg = o.config;
  if (sim::IsBuiltinPart(o.part)) {
    cfg.part = o.part;
  } else if (std::filesystem::is_regular_file(o.part)) {
    std::string warning;
    cfg.sim_part = sim::MeshSimPart(io::ReadMesh(o.part), o.part, &warning);
    if (!warning.empty()) LogWarn(warning);
  } else {
    sim::MakeBuiltinPart(o.part);  // throws UsageError listing the built-in parts
  }
  cfg.choose_gripper = o.gripper == "auto";
  if (!cfg.choose_gripper) cfg.pick.gripper = io::LoadGripper(o.gripper == "parallel" ? "two-finger" : o.gripper);
  cfg.camera_tilt_deg = o.tilt_deg;
  cfg.sensor_noise = !o.no_noise;
  cfg.material = sim::ParseMaterial(o.material);
  cfg.seed = g.seed;
  cfg.threads = g.threads;
  if (!o.shard.empty()) {
    cfg.shard = ParseShard(o.shard);
    if (o.out.empty()) throw UsageError("--shard needs --out FILE.json: `binpick merge` joins the shards' files");
  }
  if (!o.out.empty() && io::LowerExtension(o.out) != "json") throw UsageError("--out '" + o.out + "': expected a .json file");
  eval::BinClearingResult r;
  {
    ProgressBar bar("eval clear");
    r = eval::RunBinClearing(cfg, bar.AsCallback());
  }
  if (!o.report.empty()) {
    eval::BinClearingReport(cfg, r).Write(o.report);
    LogInfo("wrote the report to " + o.report + "/index.html");
  }
  if (!o.out.empty()) {
    nlohmann::json doc = ClearingResultJson(r, true);
    if (!o.shard.empty()) doc["shard"] = io::ShardTagJson({cfg.shard, RunSignature(g)});  // what `binpick merge` checks
    io::WriteFileAtomic(o.out, doc.dump(2) + "\n");
    LogInfo("wrote the result to " + o.out);
  }
  if (g.json)
    PrintJson(ClearingResultJson(r, o.per_cycle));
  else
    PrintTable(r);
  return kExitOk;
}

const Registrar kEvalClear{
    "eval clear", "Pick until the bin is empty, in simulation: pick success rate, retries, what is left and why",
    [](CLI::App& app, const GlobalOptions& g) -> Action {
      auto o = std::make_shared<ClearOptions>();
      app.add_option("--part", o->part, "Built-in part (see `binpick parts list`) or a mesh file (mm)")->capture_default_str();
      app.add_option("--count", o->config.count, "Parts dropped into each bin")->check(CLI::Range(1, 500))->capture_default_str();
      app.add_option("--bins", o->config.bins, "Bins to clear (each with its own seed)")->check(CLI::Range(1, 10000))
          ->capture_default_str();
      app.add_option("--camera", o->config.camera, "Camera preset")->capture_default_str();
      app.add_option("--material", o->material, "The parts' material as the sensor sees it: matte, plastic, metal (as for `binpick sim`)")
          ->check(CLI::IsMember({"matte", "plastic", "metal"}))->capture_default_str();
      app.add_option("--max-failures", o->config.max_consecutive_failures, "Stop a bin after this many failed cycles in a row")
          ->check(CLI::Range(1, 1000))->capture_default_str();
      app.add_option("--max-stirs", o->config.max_stirs_in_a_row, "When no part can be taken where it lies, stir the bin and look again, up to this many times in a row (0: the cell cannot stir)")
          ->capture_default_str()->check(CLI::Range(0, 100));
      app.add_option("--gripper", o->gripper, "auto (suction when the part has a flat patch for the cup, else two-finger), suction, parallel (two-finger) or a gripper JSON file")->capture_default_str();
      app.add_option("--adi-k", o->config.adi_k, "A pick's pose is correct when ADI <= k * diameter")->capture_default_str();
      app.add_option("--tilt-deg", o->tilt_deg, "Random camera tilt per bin, up to this angle")->capture_default_str();
      app.add_option("--scale", o->config.resolution_scale, "Image resolution relative to the preset (0.5 = half)")
          ->capture_default_str();
      app.add_flag("--no-noise", o->no_noise, "Clean depth instead of the preset's sensor noise");
      app.add_flag("--full-search", o->config.full_search, "Detect in the whole bin at once instead of layer by layer");
      app.add_flag("--per-cycle", o->per_cycle, "With --json: list every cycle");
      app.add_option("--out", o->out, "Write the result as JSON, every cycle included (what `binpick merge` joins)");
      app.add_option("--shard", o->shard, "Clear only bins I, I+N, ... of --bins (shard I of N; needs --out)");
      app.add_option("--report", o->report, "Write an HTML + Markdown report with plots to this folder");
      return [o, &g]() -> int { return RunClear(*o, g); };
    }};

}  // namespace
}  // namespace binpick::cli

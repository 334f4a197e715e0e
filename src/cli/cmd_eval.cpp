// `binpick eval --dataset DIR --results results.csv`: BOP19 pose evaluation
// (eval/bop_eval.hpp). Later evaluation modes become subcommands of `eval`
// (e.g. `binpick eval clear ...`); the options here are the default action.
// `--report DIR` adds the visual report of eval/bop_report.hpp.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "cli/command.hpp"
#include "core/error.hpp"
#include "eval/bop_eval.hpp"
#include "eval/bop_report.hpp"
#include "eval/report.hpp"
#include "io/bop.hpp"

namespace binpick::cli {
namespace {

struct EvalOptions {
  std::string dataset;
  std::string results;
  std::string split = "test";
  std::string targets;  // default: DATASET/test_targets_bop19.json
  std::string report;   // --report DIR; empty = no report
  bool per_estimate = false;
  eval::EvalConfig config;
};

nlohmann::json MetricJson(const eval::MetricScore& m) {
  return {{"average_recall", m.average_recall}, {"average_precision", m.average_precision}};
}

// Raw errors of every evaluated estimate (mm, px, VSD fractions; null = infinite).
nlohmann::json EstimatesJson(const eval::EvalResult& r) {
  nlohmann::json list = nlohmann::json::array();
  for (const eval::EstimateEval& e : r.estimates) {
    nlohmann::json ej{{"scene_id", e.scene_id}, {"im_id", e.im_id}, {"obj_id", e.obj_id},
                      {"result_row", e.result_index}, {"score", e.score}};
    for (int m = 0; m < eval::kMetricCount; ++m)
      if (r.metrics[m].computed) ej["matched_fraction"][eval::MetricName(eval::Metric(m))] = e.matched_fraction[m];
    ej["errors"] = nlohmann::json::array();
    for (const eval::GtErrors& g : e.errors) {
      auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
      nlohmann::json gj{{"gt_id", g.gt_id}, {"visib_fract", g.visib_fract}};
      if (r.Score(eval::Metric::kVsd).computed) gj["vsd"] = g.vsd;
      if (r.Score(eval::Metric::kVsdFixed).computed) gj["vsd_fixed"] = g.vsd_fixed;
      if (r.Score(eval::Metric::kMssd).computed) gj["mssd_mm"] = num(g.mssd);
      if (r.Score(eval::Metric::kMspd).computed) gj["mspd_px"] = num(g.mspd);
      if (r.Score(eval::Metric::kAdd).computed) gj["add_mm"] = num(g.add);
      if (r.Score(eval::Metric::kAdi).computed) gj["adi_mm"] = num(g.adi);
      ej["errors"].push_back(gj);
    }
    list.push_back(ej);
  }
  return list;
}

nlohmann::json ResultJson(const eval::EvalResult& r) {
  nlohmann::json j;
  j["ar"] = r.ar;
  j["targets"] = r.targets;
  j["gt_count"] = r.gt_count;
  j["estimates"] = r.estimates.size();
  j["average_time_per_image_s"] = r.average_time_per_image_s;
  for (int m = 0; m < eval::kMetricCount; ++m)
    if (r.metrics[m].computed) j["metrics"][eval::MetricName(eval::Metric(m))] = MetricJson(r.metrics[m]);
  j["objects"] = nlohmann::json::array();
  for (const eval::ObjectScore& o : r.objects) {
    nlohmann::json oj{{"obj_id", o.obj_id}, {"targets", o.targets}, {"estimates", o.estimates}, {"ar", o.ar},
                      {"mean_time_s", o.mean_time_s}};
    for (int m = 0; m < eval::kMetricCount; ++m)
      if (o.metrics[m].computed) oj["metrics"][eval::MetricName(eval::Metric(m))] = MetricJson(o.metrics[m]);
    j["objects"].push_back(oj);
  }
  return j;
}

void PrintTable(const eval::EvalResult& r) {
  using eval::Metric;
  const Metric cols[] = {Metric::kVsd, Metric::kMssd, Metric::kMspd, Metric::kAdd, Metric::kAdi, Metric::kVsdFixed};
  std::printf("%-6s %7s %9s %6s", "object", "targets", "estimates", "AR");
  for (Metric m : cols)
    if (r.Score(m).computed) std::printf(" %9s", eval::MetricName(m));
  std::printf(" %9s %8s\n", "precision", "time_s");
  auto row = [&](const std::string& name, int targets, std::size_t estimates, double ar,
                 const std::array<eval::MetricScore, eval::kMetricCount>& metrics, double time_s) {
    std::printf("%-6s %7d %9zu %6.3f", name.c_str(), targets, estimates, ar);
    for (Metric m : cols)
      if (r.Score(m).computed) std::printf(" %9.3f", metrics[int(m)].average_recall);
    // Precision of the BOP19 metrics (mean over VSD, MSSD, MSPD and their thresholds).
    const double precision = (metrics[int(Metric::kVsd)].average_precision + metrics[int(Metric::kMssd)].average_precision +
                              metrics[int(Metric::kMspd)].average_precision) / 3.0;
    std::printf(" %9.3f %8.3f\n", precision, time_s);
  };
  for (const eval::ObjectScore& o : r.objects)
    row(std::to_string(o.obj_id), o.targets, std::size_t(o.estimates), o.ar, o.metrics, o.mean_time_s);
  row("all", r.targets, r.estimates.size(), r.ar, r.metrics, r.average_time_per_image_s);
}

// --report DIR: the BOP report over the photos (rgb/ or gray/) of the target images.
void WriteReport(const EvalOptions& o, const eval::EvalDataset& dataset, const std::vector<BopResult>& results,
                 const std::vector<BopTarget>& targets, const eval::EvalResult& r, int threads) {
  std::vector<std::pair<int, int>> images;
  for (const auto& [key, image] : dataset.images) images.push_back(key);
  const eval::PhotoMap photos = eval::LoadBopPhotos(o.dataset, o.split, images);
  eval::BopReportConfig config;
  std::string name = std::filesystem::path(o.dataset).lexically_normal().filename().string();
  if (name.empty()) name = std::filesystem::path(o.dataset).lexically_normal().parent_path().filename().string();
  config.title = "binpick eval: " + name;
  config.dataset_label = name + " (split " + o.split + "), results " +
                         std::filesystem::path(o.results).filename().string();
  config.eval = o.config;
  config.threads = threads;
  eval::BuildBopReport(r, dataset, results, targets, photos, config).Write(o.report);
  LogInfo("eval: report written to " + (std::filesystem::path(o.report) / "index.html").string());
}

const Registrar kEval{
    "eval", "Evaluate pose estimates against a BOP dataset (BOP19 AR: VSD, MSSD, MSPD; also ADD, ADI)",
    [](CLI::App& app, const GlobalOptions& g) -> Action {
      auto opts = std::make_shared<EvalOptions>();
      app.add_option("--dataset", opts->dataset, "BOP dataset root (camera.json, models/, models_eval/, <split>/)");
      app.add_option("--results", opts->results, "Results CSV (scene_id,im_id,obj_id,score,R,t,time)");
      app.add_option("--split", opts->split, "Dataset split")->capture_default_str();
      app.add_option("--targets", opts->targets, "Targets file (default: DATASET/test_targets_bop19.json)");
      app.add_option("--n-top", opts->config.n_top,
                     "Estimates per target: -1 = the target's inst_count (BOP19), 0 = all")
          ->capture_default_str();
      app.add_option("--visib-gt-min", opts->config.visib_gt_min,
                     "Minimum visible fraction of a GT target (negative: the inst_count most visible)")
          ->capture_default_str();
      app.add_option("--add-k", opts->config.add_k, "ADD/ADI correct below k * diameter")->capture_default_str();
      app.add_flag("--per-estimate", opts->per_estimate, "With --json: also list the raw errors of every estimate");
      app.add_option("--report", opts->report,
                     "Also write a visual report into DIR: index.html and report.md (tables per object, error "
                     "distributions, recall against threshold, time, overlays of correct/wrong/missed detections) "
                     "with their PNGs; opens offline. DIR must be new, empty or a previous binpick report, whose "
                     "files are then replaced; a folder holding anything else is refused (exit 3)")
          ->type_name("DIR");
      return [opts, &g]() -> int {
        if (opts->dataset.empty() || opts->results.empty())
          throw UsageError("eval needs --dataset DIR and --results FILE");
        if (opts->targets.empty())
          opts->targets = (std::filesystem::path(opts->dataset) / "test_targets_bop19.json").string();
        opts->config.threads = g.threads;
        const auto targets = io::ReadTargets(opts->targets);
        const auto results = io::ReadResultsCsv(opts->results);
        LogInfo("eval: " + std::to_string(results.size()) + " estimates, " + std::to_string(targets.size()) +
                " targets");
        if (!opts->report.empty()) eval::CheckReportDir(opts->report);  // refuse before the long part
        const eval::EvalDataset dataset = eval::LoadEvalDataset(opts->dataset, opts->split, targets, opts->config);
        eval::EvalResult r;
        {
          ProgressBar bar("eval");
          r = eval::EvaluateBop(dataset, results, targets, opts->config, bar.AsCallback());
        }
        if (!opts->report.empty()) WriteReport(*opts, dataset, results, targets, r, g.threads);
        if (g.json) {
          nlohmann::json j = ResultJson(r);
          if (opts->per_estimate) j["per_estimate"] = EstimatesJson(r);
          if (!opts->report.empty()) j["report"] = (std::filesystem::path(opts->report) / "index.html").string();
          PrintJson(j);
        } else {
          PrintTable(r);
        }
        return kExitOk;
      };
    }};

}  // namespace
}  // namespace binpick::cli

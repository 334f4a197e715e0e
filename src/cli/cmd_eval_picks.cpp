// `binpick eval picks`: pick metrics on BOP data with ground truth (eval/pick_metrics.hpp).
//   binpick pick --bop DIR --out picks.json
//   binpick eval picks --dataset DIR --picks picks.json [--split test] [--adi-k 0.1] [--json]
// A thin adapter: files in, EvaluatePicks(), a table (or --json) out.
#include <cstdio>
#include <memory>
#include <string>

#include "cli/command.hpp"
#include "core/error.hpp"
#include "eval/pick_metrics.hpp"

namespace binpick::cli {
namespace {

struct PicksOptions {
  std::string dataset, picks, split = "test";
  bool per_pick = false;
  eval::PickMetricsConfig config;
};

nlohmann::json ResultJson(const eval::PickMetricsResult& r, bool per_pick) {
  nlohmann::json j{{"images", r.images},
                   {"images_with_pick", r.images_with_pick},
                   {"top1_correct", r.top1_correct},
                   {"top1_correctness", r.top1_correctness},
                   {"picks", r.picks},
                   {"correct_picks", r.correct_picks},
                   {"declared_occlusion_free", r.declared_occlusion_free},
                   {"declared_true_positive", r.declared_true_positive},
                   {"declared_unoccluded", r.declared_unoccluded},
                   {"declared_wrong_pose", r.declared_wrong_pose},
                   {"occlusion_free_precision", r.occlusion_free_precision},
                   {"top1_declared_true_positive", r.top1_declared_true_positive},
                   {"top1_declared_unoccluded", r.top1_declared_unoccluded},
                   {"top1_occlusion_free_precision", r.top1_occlusion_free_precision},
                   {"mean_time_ms", r.mean_time_ms}};
  if (per_pick) {
    nlohmann::json list = nlohmann::json::array();
    for (const eval::PickJudged& p : r.judged)
      list.push_back({{"scene_id", p.scene_id}, {"im_id", p.im_id}, {"rank", p.rank + 1}, {"obj_id", p.obj_id},
                      {"gt_id", p.gt_id}, {"adi_mm", p.adi_mm}, {"correct", p.correct}, {"visib_fract", p.visib_fract},
                      {"declared_occlusion_free", p.declared_occlusion_free}});
    j["per_pick"] = list;
  }
  return j;
}

void PrintTable(const eval::PickMetricsResult& r, const eval::PickMetricsConfig& c) {
  auto pct = [](double f) { return 100 * f; };
  std::printf("%-36s %s\n", "metric", "value");
  std::printf("%-36s %d (%d with a pick)\n", "images", r.images, r.images_with_pick);
  std::printf("%-36s %.1f %% (%d of %d; ADI <= %.2f x diameter)\n", "top-1 pick correctness", pct(r.top1_correctness),
              r.top1_correct, r.images_with_pick, c.adi_k);
  std::printf("%-36s %.1f %% (%d of %d correct picks with GT visible >= %.0f %%)\n", "occlusion-free precision (all ranks)",
              pct(r.occlusion_free_precision), r.declared_unoccluded, r.declared_true_positive, pct(c.min_visib_fract));
  std::printf("%-36s %.1f %% (%d of %d)\n", "occlusion-free precision (top pick)", pct(r.top1_occlusion_free_precision),
              r.top1_declared_unoccluded, r.top1_declared_true_positive);
  std::printf("%-36s %d of %d picks (occluded <= %.0f %%); %d with a wrong pose\n", "declared occlusion-free",
              r.declared_occlusion_free, r.picks, pct(c.declared_max_occlusion), r.declared_wrong_pose);
  std::printf("%-36s %d of %d\n", "correct picks (all ranks)", r.correct_picks, r.picks);
  if (r.mean_time_ms >= 0) std::printf("%-36s %.0f ms\n", "mean time per image", r.mean_time_ms);
}

const Registrar kEvalPicks{
    "eval picks", "Pick metrics on BOP data: top-1 pick correctness and occlusion-free precision (003 Table 7)",
    [](CLI::App& app, const GlobalOptions& g) -> Action {
      auto o = std::make_shared<PicksOptions>();
      app.add_option("--dataset", o->dataset, "BOP dataset root (models/, <split>/ with scene_gt and scene_gt_info)");
      app.add_option("--picks", o->picks, "Picks JSON written by `binpick pick --bop DIR --out picks.json`");
      app.add_option("--split", o->split, "Dataset split")->capture_default_str();
      app.add_option("--adi-k", o->config.adi_k, "A pick is correct when ADI <= k * diameter")->capture_default_str();
      app.add_option("--min-visib", o->config.min_visib_fract, "GT visible fraction of an unoccluded part")
          ->check(CLI::Range(0.0, 1.0))->capture_default_str();
      app.add_option("--declared-max-occlusion", o->config.declared_max_occlusion,
                     "A pick at most this occluded (its occluded_fraction) was declared occlusion-free")
          ->check(CLI::Range(0.0, 1.0))->capture_default_str();
      app.add_flag("--per-pick", o->per_pick, "With --json: list every judged pick");
      return [o, &g]() -> int {
        if (o->dataset.empty() || o->picks.empty()) throw UsageError("eval picks needs --dataset DIR and --picks FILE");
        if (!(o->config.adi_k > 0)) throw UsageError("--adi-k must be positive");
        const auto images = eval::ReadPickImages(o->picks);
        const eval::PickMetricsResult r = eval::EvaluatePicks(o->dataset, o->split, images, o->config);
        if (g.json)
          PrintJson(ResultJson(r, o->per_pick));
        else
          PrintTable(r, o->config);
        return kExitOk;
      };
    }};

}  // namespace
}  // namespace binpick::cli

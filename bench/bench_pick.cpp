// Pick-planning targets over simulated bins (not a unit test):
//   top-1 pick correctness (ADI <= 0.1 d, GT visib_fract >= 0.95, no GT part in
//   the gripper sweep or above the cup, no bin contact), and the latency of the
//   layer search (seed 000 Algorithm 1) against the whole-bin search.
// Usage: bench_pick [bins_per_part=50] [parts_per_bin=12] [part ...]
// Reproduce: cmake -DBINPICK_BUILD_BENCH=ON ... && build/bin/bench_pick 50 12
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "../tests/pick/pick_sim_util.hpp"
#include "sim/parts.hpp"

using namespace binpick;
using namespace binpick::test;

int main(int argc, char** argv) {
  const int bins = argc > 1 ? std::atoi(argv[1]) : 50;
  const int count = argc > 2 ? std::atoi(argv[2]) : 12;
  std::vector<std::string> parts;
  for (int i = 3; i < argc; ++i) parts.push_back(argv[i]);
  if (parts.empty())
    for (const auto& p : sim::BuiltinParts()) parts.push_back(p.name);
  std::printf("| part | bins | with a pick | top-1 correct | full ms (median) | layered ms (median) | speedup |\n|---|---|---|---|---|---|---|\n");
  for (const std::string& part : parts) {
    const PartModel& model = TrainedModel(part);
    int picked = 0, correct = 0, no_pick_bins = 0;
    std::size_t detections_without_pick = 0;
    std::map<std::string, int> reasons;  // rejection codes in the bins without a pick
    std::map<std::string, int> wrong;    // failed criteria of the wrong top-1 picks
    std::vector<double> full_ms, layered_ms;
    for (int b = 0; b < bins; ++b) {
      const SimCase c = MakeSimCase(part, count, std::uint64_t(1000 + b));
      PickConfig cfg;
      cfg.bin = c.bin_model;
      cfg.depth_noise_mm = c.noise_sigma_mm;
      // Parts without a flat patch for the suction cup (ring rim, rod, tee
      // tubes) are picked with the two-finger preset.
      if (model.grasps.suction.empty()) cfg.gripper = TwoFingerGripperPreset();
      DetectConfig dc;
      const PickResult full = FullSearch(c.Scene(), {&model}, dc, cfg);
      const PickResult r = LayeredSearch(c.Scene(), {&model}, dc, cfg);
      full_ms.push_back(full.timings.total_ms);
      layered_ms.push_back(r.timings.total_ms);
      if (r.picks.empty()) {
        ++no_pick_bins;
        detections_without_pick += r.detections.size();
        for (const Rejection& rej : r.rejected) ++reasons[ToString(rej.code)];
        continue;
      }
      ++picked;
      const Pick& top = r.picks[0];
      double adi = 0;
      const int gt = MatchGt(c, model, top.T_camera_object, &adi);
      if (gt < 0) {
        ++wrong["no GT part at the pose"];
        continue;
      }
      const double opening = top.grasp.kind == GripperType::kParallel ? JawOpening(cfg.gripper, top.grasp.width_mm) : 0;
      const GtGraspCheck g = CheckGraspAgainstGt(c, gt, top.T_camera_grasp, cfg, opening);
      const bool pose_ok = adi <= 0.1 * model.diameter, free = c.image.gt[gt].visib_fract >= 0.95,
                 clear = g.points_in_sweep == 0 && g.points_above_cup == 0, no_bin = g.bin == detail::BinContact::kNone;
      correct += pose_ok && free && clear && no_bin;
      // Why a top-1 pick is wrong (every failed criterion counts).
      if (!pose_ok) ++wrong["wrong pose"];
      if (!free) ++wrong["GT visib < 0.95"];
      if (!clear) ++wrong["GT part in the gripper"];
      if (!no_bin) ++wrong["bin contact"];
    }
    auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v.empty() ? 0.0 : v[v.size() / 2];
    };
    const double fm = median(full_ms), lm = median(layered_ms);
    std::printf("| %s | %d | %d | %.1f %% | %.0f | %.0f | %.2fx |\n", part.c_str(), bins, picked,
                picked ? 100.0 * correct / picked : 0.0, fm, lm, lm > 0 ? fm / lm : 0.0);
    if (no_pick_bins > 0) {
      std::string why;
      for (const auto& [code, n] : reasons) why += (why.empty() ? "" : ", ") + code + " " + std::to_string(n);
      std::fprintf(stderr, "%s: %d bins without a pick (%zu detections; rejected: %s)\n", part.c_str(), no_pick_bins,
                   detections_without_pick, why.empty() ? "none" : why.c_str());
    }
    if (!wrong.empty()) {
      std::string why;
      for (const auto& [what, n] : wrong) why += (why.empty() ? "" : ", ") + what + " " + std::to_string(n);
      std::fprintf(stderr, "%s: wrong top-1 picks: %s\n", part.c_str(), why.c_str());
    }
    std::fflush(stdout);
  }
  return 0;
}

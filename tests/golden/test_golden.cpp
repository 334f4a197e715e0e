// The golden test of issue 36's refactor: detections, picks and a bin
// clearing on fixed simulated bins, compared with the stored results
// (tests/golden/golden.txt) to 1e-9. A refactor that is meant to leave the
// behaviour alone must pass it unchanged; a change that moves results
// regenerates the file in its own commit and says why:
//
//   BINPICK_UPDATE_GOLDEN=1 build/tests/golden/test_golden
//
// The cases cover both scene kinds (organized depth and a cloud), the plate
// search (cards), the fast search, the given and the detected bin, the layer search and the
// closed pick-and-remove loop. Threads are fixed at 2, and the one-thread run
// of one case must agree with it to the bit (determinism).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/camera.hpp"
#include "eval/bin_clearing.hpp"
#include "pick/pick_sim_util.hpp"

namespace binpick::test {
namespace {

namespace fs = std::filesystem;

// One line per value: "key v1 v2 ...", numbers at full precision.
class Record {
 public:
  void Num(const std::string& key, std::initializer_list<double> values) {
    std::ostringstream s;
    s << key;
    char buf[40];
    for (double v : values) {
      std::snprintf(buf, sizeof buf, " %.17g", v);
      s << buf;
    }
    lines_.push_back(s.str());
  }
  void Pose(const std::string& key, const Pose3d& T) {
    const Eigen::Matrix4d M = T.matrix();
    Num(key, {M(0, 0), M(0, 1), M(0, 2), M(0, 3), M(1, 0), M(1, 1), M(1, 2), M(1, 3), M(2, 0), M(2, 1), M(2, 2), M(2, 3)});
  }
  void Text(const std::string& key, const std::string& value) { lines_.push_back(key + " \"" + value + "\""); }
  const std::vector<std::string>& lines() const { return lines_; }

 private:
  std::vector<std::string> lines_;
};

void RecordDetections(Record& rec, const std::string& key, const std::vector<Detection>& ds) {
  rec.Num(key + "/count", {double(ds.size())});
  for (std::size_t i = 0; i < ds.size(); ++i) {
    const Detection& d = ds[i];
    const std::string k = key + "/" + std::to_string(i);
    rec.Num(k + "/model", {double(d.model_index)});
    rec.Pose(k + "/T_camera_object", d.T_camera_object);
    rec.Num(k + "/scores", {d.score, d.confidence, d.visible_fraction, d.occluded_fraction, d.free_space_violation,
                            d.vote_score, d.icp_rms_mm, double(d.icp_improved), double(d.inlier_count)});
    rec.Num(k + "/alternatives", {double(d.alternatives.size())});
    for (std::size_t a = 0; a < d.alternatives.size(); ++a) rec.Pose(k + "/alternative/" + std::to_string(a), d.alternatives[a]);
  }
}

void RecordPicks(Record& rec, const std::string& key, const PickResult& r) {
  RecordDetections(rec, key + "/detections", r.detections);
  rec.Num(key + "/noise", {r.depth_noise_mm, double(r.depth_noise_estimated), double(r.bin_detected)});
  if (r.bin) {
    rec.Pose(key + "/T_camera_bin", r.bin->T_camera_bin);
    rec.Num(key + "/bin_size", {r.bin->inner_size_mm.x(), r.bin->inner_size_mm.y(), r.bin->inner_size_mm.z()});
  }
  rec.Text(key + "/strategy", r.strategy);
  rec.Num(key + "/picks", {double(r.picks.size())});
  for (std::size_t i = 0; i < r.picks.size(); ++i) {
    const Pick& p = r.picks[i];
    const std::string k = key + "/pick/" + std::to_string(i);
    rec.Num(k + "/ids", {double(p.instance), double(p.layer), double(p.grasp.grasp_index), double(p.grasp.kind),
                         double(p.tight_clearance), double(p.conflicting_instance)});
    rec.Num(k + "/values", {p.score, p.rank_value, p.occluded_fraction, p.seen_through_fraction, p.grasp.width_mm,
                            p.height_mm, p.centre_distance_mm, p.support_fraction, p.flatness_mm, p.pose_conflict});
    rec.Pose(k + "/T_camera_grasp", p.T_camera_grasp);
  }
  rec.Num(key + "/rejected", {double(r.rejected.size())});
  for (std::size_t i = 0; i < r.rejected.size(); ++i) {
    const Rejection& j = r.rejected[i];
    const std::string k = key + "/rejection/" + std::to_string(i);
    rec.Num(k, {double(j.instance), double(j.layer), double(j.code), j.occluded_fraction, j.seen_through_fraction});
    rec.Text(k + "/reason", j.reason);
  }
}

DetectConfig GoldenDetectConfig(int threads) {
  DetectConfig d;
  d.threads = threads;
  return d;
}

PickConfig GoldenPickConfig(const SimCase& c, bool give_bin) {
  PickConfig p;
  if (give_bin) p.bin = c.bin_model;
  p.threads = 2;
  return p;
}

// The same depth as an unorganized cloud (the cloud path of Detect).
DetectScene AsCloud(const SimCase& c) {
  DetectScene s;
  PointCloud cloud;
  for (const Vec3f& p : BackProject(c.depth, c.K).positions)
    if (std::isfinite(p.z()) && p.z() > 0) cloud.positions.push_back(p);
  s.cloud = cloud;
  return s;
}

Record RunGoldenCases() {
  Record rec;
  struct Case {
    std::string part;
    int count, seed;
  };
  for (const Case& k : std::vector<Case>{{"bracket", 12, 3}, {"disc", 12, 5}, {"card", 12, 1001}, {"tee", 12, 7},
                                               {"rod", 12, 7}, {"ring", 12, 7}}) {
    const PartModel& model = TrainedModel(k.part);
    const SimCase c = MakeSimCase(k.part, k.count, std::uint64_t(k.seed));
    const std::string key = k.part + "-" + std::to_string(k.seed);
    const DetectResult d = Detect(c.Scene(), {&model}, GoldenDetectConfig(2));
    RecordDetections(rec, key + "/detect", d.instances);
    RecordPicks(rec, key + "/layered", LayeredSearch(c.Scene(), {&model}, GoldenDetectConfig(2), GoldenPickConfig(c, true)));
    if (k.part == "bracket") {
      RecordDetections(rec, key + "/detect-cloud", Detect(AsCloud(c), {&model}, GoldenDetectConfig(2)).instances);
      RecordPicks(rec, key + "/layered-bin-detected",
                  LayeredSearch(c.Scene(), {&model}, GoldenDetectConfig(2), GoldenPickConfig(c, false)));
      RecordDetections(rec, key + "/detect-box", Detect(c.Scene(), {&model}, GoldenDetectConfig(2), BinRoi(c.bin_model)).instances);
      const DetectResult fast = Detect(c.Scene(), {&model}, WithFastSearch(GoldenDetectConfig(2)), BinRoi(c.bin_model));
      rec.Num(key + "/detect-box-fast/ran", {double(fast.fast_search)});
      RecordDetections(rec, key + "/detect-box-fast", fast.instances);
      RecordPicks(rec, key + "/full", FullSearch(c.Scene(), {&model}, GoldenDetectConfig(2), GoldenPickConfig(c, true)));
    }
  }
  eval::BinClearingConfig cc;
  cc.part = "disc";
  cc.count = 3;
  cc.bins = 1;
  cc.seed = 5;
  cc.resolution_scale = 0.5;
  cc.threads = 2;
  const eval::BinClearingResult cr = eval::RunBinClearing(cc);
  rec.Num("clearing/totals", {double(cr.parts), double(cr.cleared), double(cr.left), double(cr.cycles_total),
                              double(cr.bins_emptied), cr.clear_rate});
  for (std::size_t i = 0; i < cr.cycles.size(); ++i) {
    const eval::ClearingCycle& y = cr.cycles[i];
    const std::string k = "clearing/cycle/" + std::to_string(i);
    rec.Num(k, {double(y.parts_in_bin), double(y.outcome), double(y.gt_instance), y.adi_mm, y.visib_fract, y.score,
                double(y.layer), double(y.detections), double(y.feasible_picks)});
    rec.Text(k + "/reason", y.reason);
  }
  return rec;
}

fs::path GoldenPath() { return fs::path(BINPICK_SOURCE_DIR) / "tests" / "golden" / "golden.txt"; }

std::vector<std::string> Split(const std::string& line) {
  std::istringstream s(line);
  std::vector<std::string> out;
  for (std::string w; s >> w;) out.push_back(w);
  return out;
}

// Numbers agree within 1e-9 (absolute, or relative above 1); the rest to the character.
bool SameLine(const std::string& a, const std::string& b) {
  if (a == b) return true;
  const std::vector<std::string> x = Split(a), y = Split(b);
  if (x.size() != y.size() || x.empty() || x[0] != y[0] || a.find('"') != std::string::npos) return false;
  for (std::size_t i = 1; i < x.size(); ++i) {
    char* ex = nullptr;
    char* ey = nullptr;
    const double u = std::strtod(x[i].c_str(), &ex), v = std::strtod(y[i].c_str(), &ey);
    if (*ex || *ey) return false;
    if (std::isnan(u) || std::isnan(v)) {
      if (std::isnan(u) != std::isnan(v)) return false;
      continue;
    }
    if (std::abs(u - v) > 1e-9 * std::max(1.0, std::abs(v))) return false;
  }
  return true;
}

TEST(Golden, DetectionsPicksAndClearingAreUnchanged) {
  const Record now = RunGoldenCases();
  if (std::getenv("BINPICK_UPDATE_GOLDEN")) {
    const fs::path tmp = GoldenPath().string() + ".tmp";
    {
      std::ofstream f(tmp);
      for (const std::string& l : now.lines()) f << l << '\n';
      ASSERT_TRUE(bool(f)) << "cannot write " << tmp;
    }
    fs::rename(tmp, GoldenPath());
    GTEST_SKIP() << "wrote " << GoldenPath() << " (" << now.lines().size() << " lines)";
  }
  std::ifstream f(GoldenPath());
  ASSERT_TRUE(bool(f)) << "no golden file at " << GoldenPath() << "; run with BINPICK_UPDATE_GOLDEN=1 to write it";
  std::vector<std::string> stored;
  for (std::string l; std::getline(f, l);) stored.push_back(l);
  int differences = 0;
  for (std::size_t i = 0; i < std::max(stored.size(), now.lines().size()) && differences < 20; ++i) {
    const std::string a = i < now.lines().size() ? now.lines()[i] : "(nothing)";
    const std::string b = i < stored.size() ? stored[i] : "(nothing)";
    if (!SameLine(a, b)) {
      ++differences;
      ADD_FAILURE() << "line " << i + 1 << "\n  now:    " << a << "\n  golden: " << b;
    }
  }
  EXPECT_EQ(now.lines().size(), stored.size());
}

// Results do not depend on the thread count: one thread gives the two-thread
// detections to the bit.
TEST(Golden, OneThreadGivesTheSameDetections) {
  const PartModel& model = TrainedModel("bracket");
  const SimCase c = MakeSimCase("bracket", 12, 3);
  Record one, two;
  RecordDetections(one, "d", Detect(c.Scene(), {&model}, GoldenDetectConfig(1)).instances);
  RecordDetections(two, "d", Detect(c.Scene(), {&model}, GoldenDetectConfig(2)).instances);
  EXPECT_EQ(one.lines(), two.lines());
}

}  // namespace
}  // namespace binpick::test

// The dataset layer: a tiny BOP dataset written with the io writers into a
// temporary folder, and (when present) the real LM-O image in /work/shared/data.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include "core/error.hpp"
#include "eval/bop_eval.hpp"
#include "eval/eval_test_util.hpp"
#include "io/bop.hpp"
#include "io/image_io.hpp"
#include "io/mesh_io.hpp"
#include "shared_data.hpp"

namespace binpick::eval {
namespace {

namespace fs = std::filesystem;
using testing::MakeScene;
using testing::Scene;

// Writes `scene` as a BOP dataset root (split "test", scene 1, image 1).
void WriteDataset(const Scene& s, const fs::path& root, bool models_eval) {
  fs::create_directories(root / "models");
  const EvalImage& image = s.dataset.images.at({1, 1});
  BopCamera camera;
  camera.K = image.K;
  io::WriteBopCamera((root / "camera.json").string(), camera);
  std::map<int, BopModelInfo> infos;
  for (const auto& [obj_id, object] : s.dataset.objects) {
    infos[obj_id] = object.info;
    io::WritePly(io::BopModelPath(root.string(), obj_id), object.mesh);
  }
  io::WriteModelsInfo((root / "models" / "models_info.json").string(), infos);
  if (models_eval) {
    // models_eval/ takes precedence: give it the same models.
    fs::create_directories(root / "models_eval");
    for (const auto& [obj_id, object] : s.dataset.objects) {
      char name[32];
      std::snprintf(name, sizeof(name), "obj_%06d.ply", obj_id);
      io::WritePly((root / "models_eval" / name).string(), object.mesh);
    }
    io::WriteModelsInfo((root / "models_eval" / "models_info.json").string(), infos);
  }
  const std::string scene_dir = io::BopSceneDir(root.string(), "test", 1);
  fs::create_directories(fs::path(scene_dir) / "depth");
  BopSceneCamera sc;
  sc.K = image.K;
  sc.depth_scale = 0.1;
  io::WriteSceneCamera((fs::path(scene_dir) / "scene_camera.json").string(), {{1, sc}});
  io::WriteSceneGt((fs::path(scene_dir) / "scene_gt.json").string(), {{1, image.gt}});
  io::WriteSceneGtInfo((fs::path(scene_dir) / "scene_gt_info.json").string(), {{1, image.gt_info}});
  io::WriteDepthPng(io::BopImagePath(scene_dir, "depth", 1), image.depth, 0.1);
  io::WriteTargets((root / "test_targets_bop19.json").string(), s.targets);
}

class TempDir {
 public:
  TempDir() : path_(fs::temp_directory_path() / ("binpick_eval_test_" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

TEST(BopDataset, GroundTruthFromFilesGivesArOneAndEmptyGivesZero) {
  const Scene s = MakeScene();
  TempDir tmp;
  WriteDataset(s, tmp.path(), /*models_eval=*/true);
  const auto targets = io::ReadTargets((tmp.path() / "test_targets_bop19.json").string());
  const std::string results_path = (tmp.path() / "gt_results.csv").string();
  io::WriteResultsCsv(results_path, s.gt_results);
  const auto results = io::ReadResultsCsv(results_path);

  const EvalResult r = EvaluateBop(tmp.path().string(), "test", results, targets);
  EXPECT_EQ(r.targets, 3);
  EXPECT_DOUBLE_EQ(r.ar, 1.0);
  EXPECT_DOUBLE_EQ(r.Score(Metric::kAdd).average_recall, 1.0);
  EXPECT_NEAR(r.average_time_per_image_s, 0.5, 1e-9);

  const EvalResult empty = EvaluateBop(tmp.path().string(), "test", {}, targets);
  EXPECT_DOUBLE_EQ(empty.ar, 0.0);
  EXPECT_EQ(empty.targets, 3);
}

TEST(BopDataset, FilesGiveTheSameErrorsAsMemory) {
  // Depth is quantised to 0.1 mm in the PNG; VSD may move by a pixel or so,
  // every other error must agree to float precision of the stored poses.
  const Scene s = MakeScene();
  TempDir tmp;
  WriteDataset(s, tmp.path(), /*models_eval=*/false);
  auto results = s.gt_results;
  results[0].T_camera_object.translation() += Vec3d(2, -3, 5);
  results[2].T_camera_object = results[2].T_camera_object * testing::MakePose(Vec3d(0, 1, 0), 0.05, Vec3d::Zero());
  const EvalResult from_files = EvaluateBop(tmp.path().string(), "test", results, s.targets);
  const EvalResult in_memory = EvaluateBop(s.dataset, results, s.targets);
  ASSERT_EQ(from_files.estimates.size(), in_memory.estimates.size());
  for (std::size_t i = 0; i < in_memory.estimates.size(); ++i)
    for (std::size_t g = 0; g < in_memory.estimates[i].errors.size(); ++g) {
      const GtErrors& a = from_files.estimates[i].errors[g];
      const GtErrors& b = in_memory.estimates[i].errors[g];
      // Infinite (no overlap of the bounding spheres) in both or close.
      auto same = [](double x, double y) { return std::isinf(x) ? std::isinf(y) : std::abs(x - y) < 1e-3; };
      EXPECT_TRUE(same(a.mssd, b.mssd)) << a.mssd << " vs " << b.mssd;
      EXPECT_TRUE(same(a.mspd, b.mspd)) << a.mspd << " vs " << b.mspd;
      EXPECT_TRUE(same(a.add, b.add)) << a.add << " vs " << b.add;
      for (std::size_t k = 0; k < a.vsd.size(); ++k) EXPECT_NEAR(a.vsd[k], b.vsd[k], 0.02);
    }
}

TEST(BopDataset, MissingFilesAreReported) {
  const Scene s = MakeScene();
  TempDir tmp;
  EXPECT_THROW(EvaluateBop((tmp.path() / "nope").string(), "test", s.gt_results, s.targets), InputError);
  WriteDataset(s, tmp.path(), false);
  auto targets = s.targets;
  targets.push_back({1, 1, 7, 1});  // object 7 has no model
  EXPECT_THROW(EvaluateBop(tmp.path().string(), "test", s.gt_results, targets), InputError);
  fs::remove(io::BopImagePath(io::BopSceneDir(tmp.path().string(), "test", 1), "depth", 1));
  EXPECT_THROW(EvaluateBop(tmp.path().string(), "test", s.gt_results, s.targets), InputError);
  // Without VSD the depth image is not needed.
  EvalConfig no_vsd;
  no_vsd.vsd = no_vsd.vsd_fixed = false;
  EXPECT_NO_THROW(EvaluateBop(tmp.path().string(), "test", s.gt_results, s.targets, no_vsd));
}

// The CLI adapter: `binpick --json eval --dataset DIR --results FILE` on the same tiny dataset.
TEST(BopDataset, CliPrintsTheSummary) {
  REQUIRE_CLI();
  const Scene s = MakeScene();
  TempDir tmp;
  WriteDataset(s, tmp.path(), false);
  auto results = s.gt_results;
  results[1].T_camera_object.translation().x() += 500;  // one of three targets lost
  const fs::path csv = tmp.path() / "results.csv";
  io::WriteResultsCsv(csv.string(), results);
  const fs::path out = tmp.path() / "out.json";
  const std::string cmd = std::string(BINPICK_CLI_PATH) + " --json --log-level error eval --dataset " +
                          tmp.path().string() + " --results " + csv.string() + " > " + out.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream f(out);
  const nlohmann::json j = nlohmann::json::parse(f);
  EXPECT_NEAR(j.at("ar").get<double>(), 2.0 / 3.0, 1e-12);
  EXPECT_EQ(j.at("targets").get<int>(), 3);
  EXPECT_EQ(j.at("objects").size(), 2u);
  // Missing --results is a usage error (exit code 2).
  const std::string bad = std::string(BINPICK_CLI_PATH) + " eval --dataset " + tmp.path().string() + " 2>/dev/null";
  const int status = std::system(bad.c_str());
  EXPECT_EQ(WEXITSTATUS(status), 2);
}

// LM-O (one real Kinect frame, 8 targets): the ground truth as results must
// score AR = 1 with the real depth image and the models_eval meshes.
TEST(BopDataset, LmoGroundTruthScoresOne) {
  const fs::path root = test::SharedDataPath("lmo");
  REQUIRE_SHARED_DATA("lmo/test_targets_bop19.json");
  const auto targets = io::ReadTargets((root / "test_targets_bop19.json").string());
  std::vector<BopResult> results;
  for (const auto& t : targets) {
    const auto gt = io::ReadSceneGt(io::BopSceneDir(root.string(), "test", t.scene_id) + "/scene_gt.json");
    for (const auto& g : gt.at(t.im_id)) {
      if (g.obj_id != t.obj_id) continue;
      BopResult r;
      r.scene_id = t.scene_id;
      r.im_id = t.im_id;
      r.obj_id = g.obj_id;
      r.score = 1;
      r.T_camera_object = g.T_camera_object;
      r.time_s = 1.0;
      results.push_back(r);
    }
  }
  const EvalResult r = EvaluateBop(root.string(), "test", results, targets);
  EXPECT_EQ(r.targets, 8);
  EXPECT_DOUBLE_EQ(r.ar, 1.0) << "VSD " << r.Score(Metric::kVsd).average_recall << ", MSSD "
                              << r.Score(Metric::kMssd).average_recall << ", MSPD "
                              << r.Score(Metric::kMspd).average_recall;
  // Each object appears once in this image, so every estimate is its own GT:
  // all errors vanish.
  for (const auto& e : r.estimates) {
    ASSERT_EQ(e.errors.size(), 1u);
    for (double v : e.errors[0].vsd) EXPECT_EQ(v, 0.0);
    EXPECT_EQ(e.errors[0].mssd, 0.0);
    EXPECT_EQ(e.errors[0].mspd, 0.0);
  }
}

}  // namespace
}  // namespace binpick::eval

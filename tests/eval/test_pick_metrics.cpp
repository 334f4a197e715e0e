// Pick metrics on hand-built BOP data with known answers: a correct top pick,
// a wrong one, a symmetric flip that ADI accepts, an occlusion-free declared
// pick whose GT is occluded; the picks-file parser and the dataset layer.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <iterator>
#include <filesystem>
#include <fstream>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include "core/error.hpp"
#include "eval/pick_metrics.hpp"
#include "eval/pose_error.hpp"
#include "eval_test_util.hpp"
#include "io/atomic_file.hpp"
#include "io/bop.hpp"
#include "io/mesh_io.hpp"
#include "shared_data.hpp"

namespace binpick::eval {
namespace {

using testing::MakeBox;
using testing::MakeCylinder;
using testing::MakePose;

constexpr int kBox = 1, kCylinder = 2;

// Box 60 x 40 x 20 (no symmetry that maps a 90-degree turn onto itself) and a
// cylinder r = 20, h = 40 (continuous symmetry about z, and a flip about x).
PickMetricsDataset HandBuiltDataset() {
  PickMetricsDataset d;
  const TriangleMesh box = MakeBox(60, 40, 20, 6), cyl = MakeCylinder(20, 40, 64);
  d.objects[kBox] = {box.vertices, std::sqrt(60.0 * 60 + 40 * 40 + 20 * 20)};
  d.objects[kCylinder] = {cyl.vertices, std::sqrt(40.0 * 40 + 40 * 40)};
  return d;
}

BopGtInfo Visib(double fract) {
  BopGtInfo info;
  info.px_count_all = 1000;
  info.px_count_visib = int(1000 * fract);
  info.px_count_valid = info.px_count_visib;
  info.visib_fract = fract;
  return info;
}

PickRecord MakePick(int obj, const Pose3d& T, double occluded_fraction) {
  PickRecord p;
  p.obj_id = obj;
  p.score = 0.9;
  p.occluded_fraction = occluded_fraction;
  p.T_camera_object = T;
  return p;
}

const Pose3d kGtA = MakePose(Vec3d(0.2, 1, 0.1), 0.7, Vec3d(10, -20, 800));
const Pose3d kGtB = MakePose(Vec3d(1, 0, 0.3), 1.9, Vec3d(-90, 40, 850));
const Pose3d kGtCyl = MakePose(Vec3d(0, 1, 0), 0.4, Vec3d(70, 60, 820));

// Scene 1: image 0 holds box A (visible 100 %), box B (40 % visible) and the cylinder (98 %).
PickMetricsDataset DatasetWithScene() {
  PickMetricsDataset d = HandBuiltDataset();
  PickMetricsImage im;
  im.gt = {{kBox, kGtA}, {kBox, kGtB}, {kCylinder, kGtCyl}};
  im.gt_info = {Visib(1.0), Visib(0.4), Visib(0.98)};
  for (int image = 0; image < 4; ++image) d.images[{1, image}] = im;
  return d;
}

TEST(PickMetrics, HandBuiltCaseHasTheKnownAnswers) {
  const PickMetricsDataset d = DatasetWithScene();
  std::vector<PickImage> images(4);
  for (int i = 0; i < 4; ++i) images[std::size_t(i)].scene_id = 1, images[std::size_t(i)].im_id = i;
  // Image 0: top pick exactly on A (correct, declared occlusion-free, truly unoccluded).
  images[0].picks = {MakePick(kBox, kGtA, 0.0)};
  // Image 1: top pick 30 mm off A along the box's 20 mm thickness (every
  // point >= 10 mm from the GT surface, ADI > 0.1 * 74.8 mm): wrong; second
  // pick exactly on B, declared occlusion-free but B is 40 % visible.
  const Pose3d off = kGtA * MakePose(Vec3d::UnitZ(), 0.0, Vec3d(0, 0, 30));
  images[1].picks = {MakePick(kBox, off, 0.0), MakePick(kBox, kGtB, 0.01)};
  // Image 2: the cylinder flipped by pi about its own x axis and turned about z:
  // wrong under ADD, correct under ADI (GT visible 98 %).
  const Pose3d flipped = kGtCyl * MakePose(Vec3d::UnitX(), M_PI, Vec3d::Zero()) * MakePose(Vec3d::UnitZ(), 1.0, Vec3d::Zero());
  images[2].picks = {MakePick(kCylinder, flipped, 0.02), MakePick(kBox, kGtB, 0.3)};
  // Image 3: nothing pickable.
  images[3].time_ms = 120;
  images[0].time_ms = 80;

  const PickMetricsResult r = EvaluatePicks(d, images);
  EXPECT_EQ(r.images, 4);
  EXPECT_EQ(r.images_with_pick, 3);
  EXPECT_EQ(r.top1_correct, 2);  // images 0 and 2
  EXPECT_DOUBLE_EQ(r.top1_correctness, 2.0 / 3.0);
  EXPECT_EQ(r.picks, 5);
  EXPECT_EQ(r.correct_picks, 4);
  // Declared occlusion-free (<= 5 %): image 0 top, image 1 both, image 2 top.
  EXPECT_EQ(r.declared_occlusion_free, 4);
  EXPECT_EQ(r.declared_wrong_pose, 1);
  EXPECT_EQ(r.declared_true_positive, 3);
  EXPECT_EQ(r.declared_unoccluded, 2);  // A and the cylinder; B is occluded
  EXPECT_DOUBLE_EQ(r.occlusion_free_precision, 2.0 / 3.0);
  EXPECT_EQ(r.top1_declared_true_positive, 2);
  EXPECT_EQ(r.top1_declared_unoccluded, 2);
  EXPECT_DOUBLE_EQ(r.top1_occlusion_free_precision, 1.0);
  EXPECT_DOUBLE_EQ(r.mean_time_ms, 100.0);

  ASSERT_EQ(r.judged.size(), 5u);
  EXPECT_EQ(r.judged[0].gt_id, 0);
  EXPECT_NEAR(r.judged[0].adi_mm, 0.0, 1e-9);
  EXPECT_EQ(r.judged[1].gt_id, 0);
  EXPECT_FALSE(r.judged[1].correct);
  EXPECT_GT(r.judged[1].adi_mm, 0.1 * d.objects.at(kBox).diameter);
  EXPECT_EQ(r.judged[2].gt_id, 1);
  EXPECT_DOUBLE_EQ(r.judged[2].visib_fract, 0.4);
  EXPECT_EQ(r.judged[3].gt_id, 2);
  EXPECT_TRUE(r.judged[3].correct);
  // The flip is far off under ADD: the oracle agrees the pose is not the identity.
  EXPECT_GT(Add(flipped, kGtCyl, d.objects.at(kCylinder).points), 10.0);
  EXPECT_FALSE(r.judged[4].declared_occlusion_free);
}

TEST(PickMetrics, NoPicksAndObjectsWithoutGtAreValidAndScoreZero) {
  PickMetricsDataset d = HandBuiltDataset();
  d.images[{0, 0}] = PickMetricsImage{{{kBox, kGtA}}, {Visib(1.0)}};
  std::vector<PickImage> images(1);
  PickMetricsResult r = EvaluatePicks(d, images);
  EXPECT_EQ(r.images, 1);
  EXPECT_EQ(r.images_with_pick, 0);
  EXPECT_EQ(r.top1_correctness, 0.0);
  EXPECT_EQ(r.occlusion_free_precision, 0.0);
  EXPECT_EQ(r.mean_time_ms, -1.0);
  // A cylinder pick in an image without any cylinder: no GT to match, wrong.
  images[0].picks = {MakePick(kCylinder, kGtA, 0.0)};
  r = EvaluatePicks(d, images);
  ASSERT_EQ(r.judged.size(), 1u);
  EXPECT_EQ(r.judged[0].gt_id, -1);
  EXPECT_FALSE(r.judged[0].correct);
  EXPECT_EQ(r.declared_wrong_pose, 1);
}

TEST(PickMetrics, MissingImageOrObjectIsAnInputError) {
  PickMetricsDataset d = HandBuiltDataset();
  std::vector<PickImage> images(1);
  images[0].scene_id = 7;
  EXPECT_THROW(EvaluatePicks(d, images), InputError);
  d.images[{7, 0}] = PickMetricsImage{{{kBox, kGtA}}, {Visib(1.0)}};
  images[0].picks = {MakePick(5, kGtA, 0.0)};
  try {
    EvaluatePicks(d, images);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("object 5"), std::string::npos) << e.what();
  }
}

const char* kPicksJson = R"({"images": [
  {"scene_id": 1, "im_id": 0, "strategy": "highest*1", "time_ms": 80, "rejected": [],
   "picks": [{"scene_id": 1, "im_id": 0, "obj_id": 1, "score": 0.8, "layer": 1, "occluded_fraction": 0.02,
              "T_camera_object": {"R": [1, 0, 0, 0, 1, 0, 0, 0, 1], "t": [10, 20, 800]},
              "T_camera_grasp": {"R": [1, 0, 0, 0, 1, 0, 0, 0, 1], "t": [10, 20, 790]}}]},
  {"scene_id": 1, "im_id": 3, "picks": [], "rejected": [], "time_ms": 70}]})";

TEST(PickMetrics, ParsesThePicksFileOfBinpickPickBop) {
  const std::vector<PickImage> images = ParsePickImages(kPicksJson, "picks.json");
  ASSERT_EQ(images.size(), 2u);
  EXPECT_EQ(images[0].scene_id, 1);
  EXPECT_EQ(images[0].im_id, 0);
  EXPECT_DOUBLE_EQ(images[0].time_ms, 80);
  ASSERT_EQ(images[0].picks.size(), 1u);
  EXPECT_EQ(images[0].picks[0].obj_id, 1);
  EXPECT_EQ(images[0].picks[0].layer, 1);
  EXPECT_DOUBLE_EQ(images[0].picks[0].occluded_fraction, 0.02);
  EXPECT_TRUE(images[0].picks[0].T_camera_object.translation().isApprox(Vec3d(10, 20, 800)));
  EXPECT_EQ(images[1].im_id, 3);
  EXPECT_TRUE(images[1].picks.empty());
}

TEST(PickMetrics, MalformedPicksFilesNameTheField) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{", "not valid JSON"},
      {R"({"picks": []})", "images"},
      {R"({"images": [{"im_id": 0, "picks": []}]})", "images[0].scene_id is missing"},
      {R"({"images": [{"scene_id": 0, "im_id": 0}]})", "images[0].picks must be an array"},
      {R"({"images": [{"scene_id": 0, "im_id": 0, "picks": [{"obj_id": 1}]}]})", "images[0].picks[0].T_camera_object is missing"},
      {R"({"images": [{"scene_id": 0, "im_id": 0, "picks": [{"obj_id": 1, "occluded_fraction": 2,
          "T_camera_object": {"R": [1,0,0,0,1,0,0,0,1], "t": [0,0,1]}}]}]})", "occluded_fraction must be in [0, 1]"},
      {R"({"images": [{"scene_id": 0, "im_id": 0, "picks": [{"obj_id": 1,
          "T_camera_object": {"R": [2,0,0,0,1,0,0,0,1], "t": [0,0,1]}}]}]})", "not a rotation"},
      {R"({"images": [{"scene_id": 0, "im_id": 0, "picks": []}, {"scene_id": 0, "im_id": 0, "picks": []}]})", "repeats"},
  };
  for (const auto& [text, needle] : cases) {
    try {
      ParsePickImages(text, "picks.json");
      ADD_FAILURE() << "no error for " << text;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("picks.json"), std::string::npos) << what;
      EXPECT_NE(what.find(needle), std::string::npos) << "'" << what << "' lacks '" << needle << "'";
    }
  }
}

// A BOP dataset root on disk: models, scene_gt, scene_gt_info; then the whole file path.
TEST(PickMetrics, DatasetLayerReadsABopRoot) {
  namespace fs = std::filesystem;
  static std::atomic<int> counter{0};
  const fs::path root = fs::temp_directory_path() /
                        ("binpick_pick_metrics_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  fs::create_directories(root / "models");
  fs::create_directories(root / "test" / "000001");
  const TriangleMesh box = MakeBox(60, 40, 20, 6);
  io::WritePly((root / "models" / "obj_000001.ply").string(), box);
  BopModelInfo info;
  info.diameter = std::sqrt(60.0 * 60 + 40 * 40 + 20 * 20);
  io::WriteModelsInfo((root / "models" / "models_info.json").string(), {{kBox, info}});
  const Pose3d gt = MakePose(Vec3d(0, 0, 1), 0.3, Vec3d(10, 20, 800));
  io::WriteSceneGt((root / "test" / "000001" / "scene_gt.json").string(), {{0, {{kBox, gt}}}});
  io::WriteSceneGtInfo((root / "test" / "000001" / "scene_gt_info.json").string(), {{0, {Visib(0.5)}}});
  const std::string picks = (root / "picks.json").string();
  io::WriteFileAtomic(picks, kPicksJson);

  std::vector<PickImage> images = ReadPickImages(picks);
  // Image 3 has no GT entry: the dataset layer says so.
  EXPECT_THROW(LoadPickMetricsDataset(root.string(), "test", images), InputError);
  images.pop_back();
  images[0].picks[0].T_camera_object = gt;
  const PickMetricsResult r = EvaluatePicks(root.string(), "test", images);
  EXPECT_EQ(r.top1_correct, 1);
  EXPECT_EQ(r.declared_true_positive, 1);
  EXPECT_EQ(r.declared_unoccluded, 0);  // GT 50 % visible
  EXPECT_DOUBLE_EQ(r.occlusion_free_precision, 0.0);
  EXPECT_THROW(LoadPickMetricsDataset((root / "nope").string(), "test", images), InputError);
  fs::remove_all(root);
}

// Real BOP files (LM-O, when /work/shared/data is present): picks placed at
// the GT poses are all correct, and the occlusion-free precision equals the
// fraction of GT instances at least 95 % visible, read independently.
TEST(PickMetrics, LmoGroundTruthPicksAreCorrect) {
  namespace fs = std::filesystem;
  const fs::path root = test::SharedDataPath("lmo");
  REQUIRE_SHARED_DATA("lmo/test_targets_bop19.json");
  const auto targets = io::ReadTargets((root / "test_targets_bop19.json").string());
  ASSERT_FALSE(targets.empty());
  const int scene_id = targets[0].scene_id, im_id = targets[0].im_id;
  const fs::path scene = fs::path(io::BopSceneDir(root.string(), "test", scene_id));
  const auto gt = io::ReadSceneGt((scene / "scene_gt.json").string()).at(im_id);
  const auto info = io::ReadSceneGtInfo((scene / "scene_gt_info.json").string()).at(im_id);
  PickImage im;
  im.scene_id = scene_id;
  im.im_id = im_id;
  int unoccluded = 0;
  for (std::size_t g = 0; g < gt.size(); ++g) {
    im.picks.push_back(MakePick(gt[g].obj_id, gt[g].T_camera_object, 0.0));
    unoccluded += info[g].visib_fract >= 0.95;
  }
  const PickMetricsResult r = EvaluatePicks(root.string(), "test", {im});
  EXPECT_EQ(r.top1_correct, 1);
  EXPECT_EQ(r.correct_picks, int(gt.size()));
  EXPECT_EQ(r.declared_true_positive, int(gt.size()));
  EXPECT_EQ(r.declared_unoccluded, unoccluded);
  for (const PickJudged& j : r.judged) EXPECT_LT(j.adi_mm, 1e-3) << "obj " << j.obj_id;
}

// The CLI adapter on a hand-written dataset: `binpick --json eval picks`.
TEST(PickMetrics, CliPrintsTheMetrics) {
  namespace fs = std::filesystem;
  REQUIRE_CLI();
  const fs::path root = fs::temp_directory_path() / ("binpick_pick_metrics_cli_" + std::to_string(::getpid()));
  fs::create_directories(root / "models");
  fs::create_directories(root / "test" / "000001");
  io::WritePly((root / "models" / "obj_000001.ply").string(), MakeBox(60, 40, 20, 6));
  BopModelInfo info;
  info.diameter = std::sqrt(60.0 * 60 + 40 * 40 + 20 * 20);
  io::WriteModelsInfo((root / "models" / "models_info.json").string(), {{kBox, info}});
  // The picks file's pose: identity rotation at (10, 20, 800).
  Pose3d gt = Pose3d::Identity();
  gt.translation() = Vec3d(10, 20, 800);
  io::WriteSceneGt((root / "test" / "000001" / "scene_gt.json").string(), {{0, {{kBox, gt}}}, {3, {}}});
  io::WriteSceneGtInfo((root / "test" / "000001" / "scene_gt_info.json").string(), {{0, {Visib(1.0)}}, {3, {}}});
  io::WriteFileAtomic((root / "picks.json").string(), kPicksJson);
  const std::string out = (root / "out.json").string();
  const std::string cmd = std::string(BINPICK_CLI_PATH) + " --json eval picks --dataset " + root.string() + " --picks " +
                          (root / "picks.json").string() + " > " + out;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(out);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"top1_correctness\": 1.0"), std::string::npos) << text;
  EXPECT_NE(text.find("\"occlusion_free_precision\": 1.0"), std::string::npos) << text;
  EXPECT_NE(text.find("\"images\": 2"), std::string::npos) << text;
  // A missing file is bad input: exit code 3.
  const std::string bad = std::string(BINPICK_CLI_PATH) + " eval picks --dataset " + root.string() +
                          " --picks " + (root / "nope.json").string() + " 2>/dev/null";
  const int rc = std::system(bad.c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 3);
  fs::remove_all(root);
}

}  // namespace
}  // namespace binpick::eval

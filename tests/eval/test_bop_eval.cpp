// BOP19 scoring (matching, targets, AR) on a hand-built in-memory dataset.
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"
#include "core/render.hpp"
#include "eval/bop_eval.hpp"
#include "eval/eval_test_util.hpp"
#include "eval/pose_error.hpp"

namespace binpick::eval {
namespace {

using testing::MakePose;
using testing::MakeScene;
using testing::Scene;
using testing::TestCamera;

double Recall(const EvalResult& r, Metric m) { return r.Score(m).average_recall; }

const ObjectScore& Object(const EvalResult& r, int obj_id) {
  for (const auto& o : r.objects)
    if (o.obj_id == obj_id) return o;
  throw std::runtime_error("no object " + std::to_string(obj_id));
}

TEST(BopEval, GroundTruthAsResultsGivesArOne) {
  const Scene s = MakeScene();
  const EvalResult r = EvaluateBop(s.dataset, s.gt_results, s.targets);
  EXPECT_EQ(r.targets, 3);
  EXPECT_EQ(r.gt_count, 3);
  ASSERT_EQ(r.estimates.size(), 3u);
  EXPECT_EQ(r.estimates[0].errors.size(), 2u);  // both instances of object 1
  EXPECT_DOUBLE_EQ(r.ar, 1.0);
  for (Metric m : {Metric::kVsd, Metric::kMssd, Metric::kMspd, Metric::kAdd, Metric::kAdi, Metric::kVsdFixed}) {
    EXPECT_DOUBLE_EQ(Recall(r, m), 1.0) << MetricName(m);
    EXPECT_DOUBLE_EQ(r.Score(m).average_precision, 1.0) << MetricName(m);
  }
  EXPECT_EQ(r.Score(Metric::kVsd).recalls.size(), 100u);
  EXPECT_EQ(r.Score(Metric::kMssd).recalls.size(), 10u);
  EXPECT_EQ(r.Score(Metric::kMspd).recalls.size(), 10u);
  for (const auto& e : r.estimates) {
    EXPECT_DOUBLE_EQ(e.matched_fraction[int(Metric::kVsd)], 1.0);
    // Each estimate's error w.r.t. its own GT instance (gt_id = its row) is zero.
    for (const auto& ge : e.errors) {
      if (ge.gt_id != int(e.result_index)) continue;
      EXPECT_EQ(ge.mssd, 0.0);
      EXPECT_EQ(ge.add, 0.0);
      EXPECT_EQ(ge.vsd_fixed, 0.0);
      for (double v : ge.vsd) EXPECT_EQ(v, 0.0);
    }
  }
  ASSERT_EQ(r.objects.size(), 2u);
  EXPECT_DOUBLE_EQ(Object(r, 1).ar, 1.0);
  EXPECT_EQ(Object(r, 1).targets, 2);
  EXPECT_DOUBLE_EQ(Object(r, 1).mean_time_s, 0.5);
  EXPECT_DOUBLE_EQ(r.average_time_per_image_s, 0.5);
}

TEST(BopEval, EmptyResultsGiveArZero) {
  const Scene s = MakeScene();
  const EvalResult r = EvaluateBop(s.dataset, {}, s.targets);
  EXPECT_EQ(r.targets, 3);
  EXPECT_TRUE(r.estimates.empty());
  EXPECT_DOUBLE_EQ(r.ar, 0.0);
  EXPECT_DOUBLE_EQ(r.average_time_per_image_s, -1.0);
}

TEST(BopEval, OneLostInstanceGivesTwoThirds) {
  const Scene s = MakeScene();
  auto results = s.gt_results;
  results[1].T_camera_object.translation().x() += 500;  // out of the view
  const EvalResult r = EvaluateBop(s.dataset, results, s.targets);
  EXPECT_NEAR(r.ar, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(Object(r, 1).ar, 0.5, 1e-12);
  EXPECT_NEAR(Object(r, 2).ar, 1.0, 1e-12);
  EXPECT_NEAR(Object(r, 1).metrics[int(Metric::kMssd)].average_precision, 0.5, 1e-12);
  // The far estimate: no overlap of bounding spheres -> VSD 1, MSSD / ADD infinite.
  const EstimateEval& far = r.estimates[1];
  for (const auto& ge : far.errors) {
    for (double v : ge.vsd) EXPECT_EQ(v, 1.0);
    EXPECT_TRUE(std::isinf(ge.mssd));
    EXPECT_TRUE(std::isinf(ge.add));
  }
  EXPECT_DOUBLE_EQ(far.matched_fraction[int(Metric::kMssd)], 0.0);
}

TEST(BopEval, SymmetricFlipIsCorrectExceptForAdd) {
  const Scene s = MakeScene();
  auto results = s.gt_results;
  results[2].T_camera_object = results[2].T_camera_object * MakePose(Vec3d::UnitZ(), M_PI, Vec3d::Zero());
  const EvalResult r = EvaluateBop(s.dataset, results, s.targets);
  EXPECT_DOUBLE_EQ(Recall(r, Metric::kMssd), 1.0);
  EXPECT_DOUBLE_EQ(Recall(r, Metric::kMspd), 1.0);
  EXPECT_DOUBLE_EQ(Recall(r, Metric::kVsd), 1.0);  // the box looks the same
  EXPECT_DOUBLE_EQ(Recall(r, Metric::kAdi), 1.0);
  EXPECT_NEAR(Recall(r, Metric::kAdd), 2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(r.ar, 1.0);
}

TEST(BopEval, OnlyTheInstCountTopScoringEstimatesAreEvaluated) {
  const Scene s = MakeScene();
  BopResult wrong = s.gt_results[2];
  wrong.T_camera_object.translation().y() += 40;
  {
    auto results = s.gt_results;
    wrong.score = 0.5;  // below the correct one: ignored (inst_count = 1)
    results.push_back(wrong);
    const EvalResult r = EvaluateBop(s.dataset, results, s.targets);
    EXPECT_EQ(r.estimates.size(), 3u);
    EXPECT_DOUBLE_EQ(r.ar, 1.0);
    EvalConfig all;
    all.n_top = 0;  // every estimate: the extra one lowers precision, not recall
    const EvalResult r_all = EvaluateBop(s.dataset, results, s.targets, all);
    EXPECT_EQ(r_all.estimates.size(), 4u);
    EXPECT_DOUBLE_EQ(r_all.ar, 1.0);
    EXPECT_DOUBLE_EQ(r_all.Score(Metric::kMssd).average_precision, 0.75);
  }
  {
    auto results = s.gt_results;
    wrong.score = 2.0;  // above: it takes the only slot
    results.push_back(wrong);
    const EvalResult r = EvaluateBop(s.dataset, results, s.targets);
    EXPECT_DOUBLE_EQ(Object(r, 2).metrics[int(Metric::kMssd)].average_recall, 0.0);
    EXPECT_NEAR(Recall(r, Metric::kMssd), 2.0 / 3.0, 1e-12);
  }
}

// With visib_gt_min 0.5, an instance 30 % visible is no target: an estimate
// on it is right, and recall does not ask for it, so precision leaves it out
// (it is not a false detection). An estimate on nothing is judged, and lowers it.
TEST(BopEval, AnEstimateOnAnInstanceTooLittleVisibleIsNotJudged) {
  Scene s = MakeScene();
  s.dataset.images.begin()->second.gt_info[1].visib_fract = 0.3;
  EvalConfig config;
  config.vsd = config.vsd_fixed = false;
  config.n_top = 0;
  config.visib_gt_min = 0.5;
  const EvalResult r = EvaluateBop(s.dataset, s.gt_results, s.targets, config);
  EXPECT_EQ(r.targets, 2);
  EXPECT_DOUBLE_EQ(Recall(r, Metric::kMssd), 1.0);
  EXPECT_DOUBLE_EQ(r.Score(Metric::kMssd).average_precision, 1.0);
  EXPECT_DOUBLE_EQ(r.Score(Metric::kAdi).average_precision, 1.0);
  auto results = s.gt_results;
  BopResult stray = s.gt_results[0];
  stray.T_camera_object.translation().y() += 150;
  stray.score = 0.1;
  results.push_back(stray);
  const EvalResult with_stray = EvaluateBop(s.dataset, results, s.targets, config);
  EXPECT_DOUBLE_EQ(with_stray.Score(Metric::kMssd).average_precision, 2.0 / 3.0);
}

TEST(BopEval, GreedyMatchingUsesEachGtOnce) {
  const Scene s = MakeScene();
  auto results = s.gt_results;
  results[1] = results[0];  // two estimates on the first instance of object 1
  results[1].score = 0.9;
  const EvalResult r = EvaluateBop(s.dataset, results, s.targets);
  EXPECT_NEAR(Object(r, 1).metrics[int(Metric::kMssd)].average_recall, 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(r.estimates[0].matched_fraction[int(Metric::kMssd)], 1.0);
  EXPECT_DOUBLE_EQ(r.estimates[1].matched_fraction[int(Metric::kMssd)], 0.0);
}

TEST(BopEval, BarelyVisibleGtIsNotATarget) {
  Scene s = MakeScene();
  s.dataset.images.at({1, 1}).gt_info[2].visib_fract = 0.05;
  const EvalResult r = EvaluateBop(s.dataset, s.gt_results, s.targets);
  EXPECT_EQ(r.targets, 2);
  EXPECT_DOUBLE_EQ(r.ar, 1.0);
  EXPECT_EQ(Object(r, 2).targets, 0);
  // The toolkit's newer rule (visib_gt_min < 0): the inst_count most visible instances.
  EvalConfig most_visible;
  most_visible.visib_gt_min = -1;
  EXPECT_EQ(EvaluateBop(s.dataset, s.gt_results, s.targets, most_visible).targets, 3);
}

TEST(BopEval, MspdIsNormalisedByImageWidth) {
  const Scene s = MakeScene();
  auto results = s.gt_results;
  results[0].T_camera_object.translation().x() += 4.0;
  const EvalResult r = EvaluateBop(s.dataset, results, s.targets);
  const auto& obj = s.dataset.objects.at(1);
  const double mspd = Mspd(results[0].T_camera_object, s.dataset.images.at({1, 1}).gt[0].T_camera_object,
                           TestCamera(), obj.mesh.vertices, SymmetryTransformations(obj.info));
  EXPECT_NEAR(r.estimates[0].errors[0].mspd, mspd, 1e-12);
  int correct = 0;
  for (int th = 5; th <= 50; th += 5) correct += mspd * 640.0 / 320.0 < th ? 1 : 0;
  ASSERT_GT(correct, 0);
  ASSERT_LT(correct, 10);
  EXPECT_DOUBLE_EQ(r.estimates[0].matched_fraction[int(Metric::kMspd)], correct / 10.0);
}

TEST(BopEval, ThreadCountDoesNotChangeResults) {
  const Scene s = MakeScene();
  auto results = s.gt_results;
  results[0].T_camera_object = results[0].T_camera_object * MakePose(Vec3d(1, 0, 0), 0.1, Vec3d(3, 2, 1));
  results[2].T_camera_object.translation().z() += 9;
  EvalConfig one, many;
  one.threads = 1;
  many.threads = 3;
  const EvalResult a = EvaluateBop(s.dataset, results, s.targets, one);
  const EvalResult b = EvaluateBop(s.dataset, results, s.targets, many);
  EXPECT_EQ(a.ar, b.ar);
  ASSERT_EQ(a.estimates.size(), b.estimates.size());
  for (std::size_t i = 0; i < a.estimates.size(); ++i)
    for (std::size_t g = 0; g < a.estimates[i].errors.size(); ++g) {
      EXPECT_EQ(a.estimates[i].errors[g].vsd, b.estimates[i].errors[g].vsd);
      EXPECT_EQ(a.estimates[i].errors[g].mssd, b.estimates[i].errors[g].mssd);
    }
  EXPECT_GT(a.ar, 0.0);
  EXPECT_LT(a.ar, 1.0);
}

TEST(BopEval, BadInputIsReported) {
  const Scene s = MakeScene();
  auto results = s.gt_results;
  results[1].time_s = 0.7;  // same image, different time
  EXPECT_THROW(EvaluateBop(s.dataset, results, s.targets), InputError);
  auto targets = s.targets;
  targets.push_back({1, 99, 1, 1});
  EXPECT_THROW(EvaluateBop(s.dataset, s.gt_results, targets), InputError);
  EXPECT_THROW(ThresholdRange(0, 1, 0), InputError);
  results = s.gt_results;
  results[0].T_camera_object.translation().x() = std::nan("");
  EXPECT_THROW(EvaluateBop(s.dataset, results, s.targets), InputError);
}

TEST(BopEval, ThresholdRangeMatchesNumpyArange) {
  const auto t = ThresholdRange(0.05, 0.5, 0.05);
  ASSERT_EQ(t.size(), 10u);
  EXPECT_DOUBLE_EQ(t.front(), 0.05);
  EXPECT_DOUBLE_EQ(t.back(), 0.5);
  EXPECT_EQ(ThresholdRange(5, 50, 5).size(), 10u);
}

}  // namespace
}  // namespace binpick::eval

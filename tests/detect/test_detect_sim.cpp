// Detection on simulated bins of every built-in part (10 parts, Bullet-settled,
// Kinect-like preset and sensor noise, two seeds): the well-visible instances
// (GT visib_fract >= 0.9) are found within a few mm (centre within 5 mm, ADI
// within 3 mm: symmetry-aware, also for the near-symmetries of the rod and
// tee that training does not list), and what is reported is real (detections
// within ADI 0.1 d of a ground-truth instance).
#include <gtest/gtest.h>

#include <tuple>

#include <cstdlib>
#include <optional>
#include <random>

#include "detect/detect.hpp"
#include "detect_test_util.hpp"
#include "model/train.hpp"
#include "sim/camera_presets.hpp"
#include "sim/noise.hpp"
#include "sim/parts.hpp"
#include "sim/simulate.hpp"
#include "model/symmetry.hpp"

namespace binpick {
namespace {

using test::Adi;
using test::ComputePoseError;
using test::PoseError;

struct BinCase {
  sim::SimBin bin;
  sim::SceneImage image;
  Pose3d T_camera_world;
  DetectScene scene;
  DetectRoi roi;
};

BinCase MakeBin(const std::string& part, int count, std::uint64_t seed) {
  BinCase c;
  sim::SimConfig sc;
  sc.parts.push_back({sim::BuiltinSimPart(part), count});
  sc.seed = seed;
  c.bin = sim::SimulateBin(sc);
  const sim::CameraPreset cam = sim::FindCameraPreset("kinect-640x480");
  std::mt19937_64 rng(seed);
  c.T_camera_world = sim::TopDownCameraPose(cam.mounting_distance_mm, 0.0, rng);
  sim::SceneImageConfig ic;
  ic.want_gray = false;
  ic.threads = 2;
  c.image = sim::RenderSceneImage(c.bin, c.T_camera_world, cam.K, ic);
  c.scene.depth = sim::ApplySensorNoise(c.image.depth, c.image.normals, cam.K, cam.noise, rng);
  c.scene.K = cam.K;
  const Vec3d inner = c.bin.bin.inner_size_mm;
  Pose3d T_world_box = Pose3d::Identity();
  T_world_box.translation() = Vec3d(0, 0, 3.0 + 0.5 * (inner.z() - 3.0));
  c.roi.T_camera_box = c.T_camera_world * T_world_box;
  c.roi.box_size = Vec3d(inner.x() - 2, inner.y() - 2, inner.z() - 3.0);
  return c;
}

// Each built-in part, with the default search and with the fast one
// (WithFastSearch).
class DetectSimBins : public ::testing::TestWithParam<std::tuple<std::string, bool>> {};

DetectConfig SearchConfig(bool fast) {
  DetectConfig config;
  config.threads = 2;
  return fast ? WithFastSearch(config) : config;
}

TEST_P(DetectSimBins, WellVisibleInstancesAreFoundWithinAFewMillimetresAndDegrees) {
  const auto& [part, fast] = GetParam();
  TrainConfig tc;
  tc.threads = 2;
  const sim::PartSymmetries known = sim::BuiltinSymmetries(part);
  const PartModel model =
      TrainFromMesh(sim::MakeBuiltinPart(part), tc, part, {}, DeclaredSymmetries(known.discrete, known.continuous));
  const DetectConfig config = SearchConfig(fast);
  int well_visible = 0, recovered = 0, detections = 0, real = 0;
  double worst_t = 0, worst_adi = 0;
  for (std::uint64_t seed : {1u, 2u}) {
    const BinCase c = MakeBin(part, 10, seed);
    const DetectResult r = Detect(c.scene, {&model}, config, c.roi);
    for (std::size_t g = 0; g < c.bin.instances.size(); ++g) {
      if (c.image.gt[g].visib_fract < 0.9) continue;
      ++well_visible;
      const Pose3d T_gt = c.T_camera_world * c.bin.instances[g].T_world_object;
      double best_t = 1e9, best_adi = 1e9;
      for (const Detection& d : r.instances) {
        const PoseError e = ComputePoseError(model, d.T_camera_object, T_gt);
        if (e.translation_mm > 10) continue;
        const double adi = Adi(model, d.T_camera_object, T_gt);
        if (adi < best_adi) best_adi = adi, best_t = e.translation_mm;
      }
      // A 2 mm card lying on other cards has no depth edge to fix it in its
      // plane: for it (thinner than two sampling steps) only the BOP-style
      // ADI <= 0.1 d is asserted; every other part within a few mm.
      const bool thin_plate = model.bbox_size.minCoeff() < 2 * model.sampling_step;
      const bool ok = thin_plate ? best_adi <= 0.1 * model.diameter : best_t <= 5.0 && best_adi <= 3.0;
      if (ok) {
        ++recovered;
        worst_t = std::max(worst_t, best_t);
        worst_adi = std::max(worst_adi, best_adi);
      }
    }
    for (const Detection& d : r.instances) {
      ++detections;
      for (const auto& inst : c.bin.instances)
        if (Adi(model, d.T_camera_object, c.T_camera_world * inst.T_world_object) <= 0.1 * model.diameter) {
          ++real;
          break;
        }
    }
  }
  ASSERT_GE(well_visible, 6) << "the simulated bins should show several parts in full";
  // 0.7: the bracket's 20 well-visible instances include one whose best pose
  // is 4.5-5.2 mm off centre depending on which near-duplicate wins the
  // overlap conflict (14 or 15 of 20 within 5 mm); detect_stages measures the
  // rule on 590 instances (BENCHMARKS.md).
  EXPECT_GE(double(recovered), 0.7 * well_visible)
      << part << (fast ? " (fast search)" : "") << ": " << recovered << " of " << well_visible
      << " well-visible recovered (worst centre error " << worst_t << " mm, ADI " << worst_adi << " mm)";
  EXPECT_GE(double(real), 0.9 * detections)
      << part << (fast ? " (fast search)" : "") << ": " << real << " of " << detections << " detections real";
}

// The confidence follows the surface the scene shows of an instance: with
// half of a lone part hidden behind a board held above it, the part is still
// found, with about half the confidence (the score, a fraction of what is
// expected visible, drops less: hidden points count only partly against it).
// The fast search finds it too: its 24-sample stride would leave half a
// lone bracket a handful of references, vote.min_references keeps 300.
class DetectSimConfidence : public ::testing::TestWithParam<bool> {};

TEST_P(DetectSimConfidence, HidingHalfOfAPartHalvesItsConfidence) {
  TrainConfig tc;
  tc.threads = 2;
  const PartModel model = TrainFromMesh(sim::MakeBuiltinPart("bracket"), tc, "bracket");
  const DetectConfig config = SearchConfig(GetParam());
  const BinCase c = MakeBin("bracket", 1, 2);
  const Pose3d T_gt = c.T_camera_world * c.bin.instances[0].T_world_object;
  auto find = [&](const DetectScene& scene) -> std::optional<Detection> {
    for (const Detection& d : Detect(scene, {&model}, config, c.roi).instances)
      if (Adi(model, d.T_camera_object, T_gt) <= 0.1 * model.diameter) return d;
    return std::nullopt;
  };
  const std::optional<Detection> whole = find(c.scene);
  ASSERT_TRUE(whole.has_value());
  // The board: 30 mm nearer than the part's nearest point, over the pixels
  // left of the part's projected centre.
  const CameraIntrinsics& K = *c.scene.K;
  double u_min = 1e9, u_max = -1e9, v_min = 1e9, v_max = -1e9, z_min = 1e9;
  for (const Vec3f& p : model.samples.positions) {
    const Vec3d q = T_gt * p.cast<double>();
    const double u = K.fx * q.x() / q.z() + K.cx, v = K.fy * q.y() / q.z() + K.cy;
    u_min = std::min(u_min, u), u_max = std::max(u_max, u), z_min = std::min(z_min, q.z());
    v_min = std::min(v_min, v), v_max = std::max(v_max, v);
  }
  const double u_cut = 0.5 * (u_min + u_max);
  DetectScene covered = c.scene;
  DepthImage& depth = *covered.depth;
  for (int v = std::max(0, int(v_min) - 5); v <= std::min(depth.height - 1, int(v_max) + 5); ++v)
    for (int u = std::max(0, int(u_min) - 5); u < std::min(depth.width, int(u_cut)); ++u)
      depth.at(u, v) = float(z_min - 30.0);
  const std::optional<Detection> half = find(covered);
  ASSERT_TRUE(half.has_value()) << "half of the part stays in view";
  SCOPED_TRACE(::testing::Message() << "whole: score " << whole->score << " confidence " << whole->confidence
                                    << "; half hidden: score " << half->score << " confidence " << half->confidence);
  for (const Detection* d : {&*whole, &*half}) {
    EXPECT_GE(d->confidence, 0.0);
    EXPECT_LE(d->confidence, 1.0);
  }
  EXPECT_GT(whole->confidence, 0.5) << "a part in full view shows most of what its best view can";
  EXPECT_LT(half->confidence, 0.7 * whole->confidence);
  EXPECT_GT(half->confidence, 0.3 * whole->confidence);
  EXPECT_LT(half->confidence / whole->confidence, half->score / whole->score);
}

INSTANTIATE_TEST_SUITE_P(BuiltinParts, DetectSimBins,
                         ::testing::Combine(::testing::Values("bracket", "tee", "ring", "disc", "rod", "card"),
                                            ::testing::Bool()),
                         [](const auto& info) {
                           return std::get<0>(info.param) + (std::get<1>(info.param) ? "_fast" : "");
                         });
INSTANTIATE_TEST_SUITE_P(Search, DetectSimConfidence, ::testing::Bool(),
                         [](const auto& info) { return std::string(info.param ? "fast" : "default"); });

// Screening (DetectConfig::cluster.refined_clusters): with only the 60 clustered
// poses that score best as they stand refined (none kept for their votes),
// the well-visible brackets of a 10-part bin are found as with every cluster
// refined (at most one fewer; ADI within 0.1 d), and nothing found is false:
// the unrefined score ranks their poses near the top.
TEST(DetectSimScreening, RefiningOnlyTheBestScoredClustersStillFindsTheWellVisibleParts) {
  TrainConfig tc;
  tc.threads = 2;
  const PartModel model = TrainFromMesh(sim::MakeBuiltinPart("bracket"), tc, "bracket");
  const BinCase c = MakeBin("bracket", 10, 1);
  DetectConfig all;
  all.threads = 2;
  DetectConfig screened = all;
  screened.cluster.refined_clusters = 60;
  screened.cluster.refined_by_votes = 0;
  auto found = [&](const DetectResult& r) {
    int n = 0, visible = 0;
    for (std::size_t g = 0; g < c.bin.instances.size(); ++g) {
      if (c.image.gt[g].visib_fract < 0.9) continue;
      ++visible;
      const Pose3d T_gt = c.T_camera_world * c.bin.instances[g].T_world_object;
      for (const Detection& d : r.instances)
        if (Adi(model, d.T_camera_object, T_gt) <= 0.1 * model.diameter) {
          ++n;
          break;
        }
    }
    return std::pair(n, visible);
  };
  const DetectResult r_all = Detect(c.scene, {&model}, all, c.roi);
  const DetectResult r_screened = Detect(c.scene, {&model}, screened, c.roi);
  const auto [n_all, visible] = found(r_all);
  const int n_screened = found(r_screened).first;
  ASSERT_GE(visible, 4);
  EXPECT_GE(double(n_all), 0.7 * visible)  // as DetectSimBins asserts for the bracket
      << n_all << " of " << visible << " well-visible found refining all clusters";
  EXPECT_GE(n_screened, n_all - 1) << visible << " well-visible: " << n_all << " found refining all clusters, "
                                   << n_screened << " refining 60";
  for (const Detection& d : r_screened.instances) {
    bool real = false;
    for (const auto& inst : c.bin.instances)
      real = real || Adi(model, d.T_camera_object, c.T_camera_world * inst.T_world_object) <= 0.1 * model.diameter;
    EXPECT_TRUE(real) << "score " << d.score;
  }
}

// The fast search runs where its coarse first pass saves references and a
// dense second pass follows it: on a bin. Where the reference budget
// (vote.max_references) would thin the coarse pass's references too, as on a
// whole frame, the configured search runs instead, and the result is the
// default search's to the bit.
TEST(DetectSimFastSearch, RunsOnlyWhereTheReferenceBudgetLeavesItSomethingToSave) {
  TrainConfig tc;
  tc.threads = 2;
  const PartModel model = TrainFromMesh(sim::MakeBuiltinPart("tee"), tc, "tee");
  const BinCase c = MakeBin("tee", 10, 3);
  const DetectResult by_default = Detect(c.scene, {&model}, SearchConfig(false), c.roi);
  const DetectResult fast = Detect(c.scene, {&model}, SearchConfig(true), c.roi);
  EXPECT_FALSE(by_default.fast_search);
  EXPECT_TRUE(fast.fast_search);
  ASSERT_GT(by_default.scene_points, 24u * 60u);
  // A budget under the coarse pass's references: a whole frame's situation.
  DetectConfig budget = SearchConfig(false);
  budget.vote.max_references = int(by_default.scene_points / 24 / 2);
  const DetectResult plain = Detect(c.scene, {&model}, budget, c.roi);
  const DetectResult asked_fast = Detect(c.scene, {&model}, WithFastSearch(budget), c.roi);
  EXPECT_FALSE(asked_fast.fast_search);
  ASSERT_EQ(asked_fast.instances.size(), plain.instances.size());
  for (std::size_t i = 0; i < plain.instances.size(); ++i) {
    EXPECT_EQ(asked_fast.instances[i].score, plain.instances[i].score);
    EXPECT_TRUE(asked_fast.instances[i].T_camera_object.isApprox(plain.instances[i].T_camera_object, 0));
  }
  // On the bin itself the two searches differ (another reference set).
  bool differ = fast.instances.size() != by_default.instances.size();
  for (std::size_t i = 0; !differ && i < fast.instances.size(); ++i)
    differ = fast.instances[i].score != by_default.instances[i].score;
  EXPECT_TRUE(differ);
  // A scene the coarse pass leaves mostly unexplained (here: brackets looked
  // for among tees): the plan holds, its dense second pass searches all the
  // coarse pass leaves, and no bracket is found among the tees, as by the
  // configured search.
  const PartModel bracket = TrainFromMesh(sim::MakeBuiltinPart("bracket"), tc, "bracket");
  const DetectResult other_default = Detect(c.scene, {&bracket}, SearchConfig(false), c.roi);
  const DetectResult other_fast = Detect(c.scene, {&bracket}, SearchConfig(true), c.roi);
  EXPECT_TRUE(other_fast.fast_search);
  EXPECT_EQ(other_fast.instances.size(), 0u);
  EXPECT_EQ(other_default.instances.size(), 0u);
}

}  // namespace
}  // namespace binpick

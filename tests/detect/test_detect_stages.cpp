// Stage oracles with a trained model: voting on the model's own samples,
// clustering of hand-made hypotheses, verification at true and displaced
// poses, ICP convergence, and the whole pipeline on rendered scenes with
// known poses (accuracy, thread-count independence, negatives, bad input).
#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <set>

#include "core/depth_noise.hpp"
#include "core/error.hpp"
#include "core/render.hpp"
#include "detect/cluster.hpp"
#include "detect/conflicts.hpp"
#include "detect/near_symmetry.hpp"
#include "detect/planes.hpp"
#include "detect/refine.hpp"
#include "detect/verify.hpp"
#include "detect/vote.hpp"
#include "detect_test_util.hpp"
#include "model/train.hpp"
#include "sim/camera_presets.hpp"
#include "sim/mesh_builders.hpp"
#include "sim/noise.hpp"
#include "sim/parts.hpp"
#include "model/symmetry.hpp"

namespace binpick {
namespace {

using test::MakePose;
using test::TestCamera;

DetectRoi AboveFloor() {
  DetectRoi roi;
  roi.max_depth_mm = 555;
  return roi;
}

const PartModel& Model(const std::string& name) {
  static std::map<std::string, std::unique_ptr<PartModel>> cache;
  auto& m = cache[name];
  if (!m) {
    TrainConfig tc;
    tc.threads = 2;
    const sim::PartSymmetries known = sim::BuiltinSymmetries(name);
    m = std::make_unique<PartModel>(
        TrainFromMesh(sim::MakeBuiltinPart(name), tc, name, {}, DeclaredSymmetries(known.discrete, known.continuous)));
  }
  return *m;
}

// The parts in front of a floor at z = 560 mm (like a bin floor): a model
// hanging over a part's outline then has the floor behind it, a free-space
// violation.
const TriangleMesh& Floor() {
  static const TriangleMesh floor = sim::MakeBox(Vec3f(1200, 1200, 10));
  return floor;
}
DetectScene DepthScene(const std::vector<RenderInstance>& parts, const CameraIntrinsics& K, double sigma) {
  std::vector<RenderInstance> inst = parts;
  inst.push_back({&Floor(), MakePose(0, 0, 0, Vec3d(0, 0, 565))});
  DetectScene s;
  s.depth = test::RenderTestDepth(inst, K, sigma);
  s.K = K;
  return s;
}

// The ADI of `T` to the nearest of `truth`.
double NearestAdi(const PartModel& model, const Pose3d& T, const std::vector<Pose3d>& truth) {
  double best = 1e9;
  for (const Pose3d& G : truth) best = std::min(best, test::Adi(model, T, G));
  return best;
}

// Every detection within ADI 0.1 d of one of `poses`, and all of them but
// one at most found.
void ExpectAllButOneFoundAndNothingElse(const DetectResult& r, const PartModel& model, const std::vector<Pose3d>& poses) {
  std::size_t right = 0;
  for (const Detection& d : r.instances) {
    const double adi = NearestAdi(model, d.T_camera_object, poses);
    EXPECT_LT(adi, 0.1 * model.diameter) << "at " << d.T_camera_object.translation().transpose() << ", score " << d.score;
    right += adi < 0.1 * model.diameter;
  }
  EXPECT_GE(right, poses.size() - 1);
}

// The model's own samples at pose T, as a scene.
ScenePoints ModelSurfaceScene(const PartModel& model, const Pose3d& T) {
  ScenePoints scene;
  for (std::size_t i = 0; i < model.samples.size(); ++i) {
    scene.positions.push_back(T.cast<float>() * model.samples.positions[i]);
    scene.normals.push_back(T.linear().cast<float>() * model.samples.normals[i]);
    scene.edge.push_back(0);
  }
  return scene;
}

// The best-voted cluster of `hyps` lies within 0.1 d and 15 deg of T.
void ExpectBestClusterAt(const std::vector<PoseHypothesis>& hyps, const PartModel& model, const DetectConfig& config,
                         const Pose3d& T) {
  const auto clusters = ClusterPoses(hyps, model, config);
  ASSERT_FALSE(clusters.empty());
  const test::PoseError e = test::ComputePoseError(model, clusters[0].T_camera_object, T);
  EXPECT_LT(e.translation_mm, 0.1 * model.diameter);
  EXPECT_LT(e.rotation_deg, 15.0);
}

TEST(DetectStages, VotingOnTheModelsOwnSurfaceFindsThePose) {
  const PartModel& model = Model("bracket");
  const Pose3d T = MakePose(0.3, -0.5, 1.1, Vec3d(10, -20, 400));
  const ScenePoints scene = ModelSurfaceScene(model, T);
  DetectConfig config;
  config.vote.reference_stride = 2;
  const auto hyps = VotePairs(scene, model, config);
  ASSERT_FALSE(hyps.empty());
  ExpectBestClusterAt(hyps, model, config, T);
}

// Scene pairs are formed within the model's diameter (its largest feature
// distance): the pairs counted by the voting are those of a brute-force count,
// and the true pose wins.
TEST(DetectStages, PairsAreFormedWithinTheModelsDiameter) {
  const PartModel& model = Model("bracket");
  const Pose3d T = MakePose(0.3, -0.5, 1.1, Vec3d(10, -20, 400));
  const ScenePoints scene = ModelSurfaceScene(model, T);
  DetectConfig config;
  config.vote.reference_stride = 1;
  config.vote.planar_reference_fraction = 1;  // every sample is a reference
  VoteStats stats;
  const auto hyps = VotePairs(scene, model, config, &stats);
  const double r = std::min(model.diameter, double(model.ppf.quantizer.distance_bins) * model.ppf.quantizer.distance_step);
  std::uint64_t expected = 0;
  for (const Vec3f& a : scene.positions)
    for (const Vec3f& b : scene.positions) {
      const double d2 = (a - b).cast<double>().squaredNorm();
      expected += d2 > 0 && d2 <= r * r;
    }
  EXPECT_NEAR(double(stats.pairs), double(expected), 1e-3 * double(expected));
  ExpectBestClusterAt(hyps, model, config, T);
}

// Above DetectConfig::vote.max_references only every k-th strided reference
// votes (k the smallest that fits the budget); the part is still found.
TEST(DetectStages, AReferenceBudgetThinsTheReferencesOfALargeScene) {
  const PartModel& model = Model("bracket");
  const Pose3d T = MakePose(0.3, -0.5, 1.1, Vec3d(10, -20, 400));
  const ScenePoints scene = ModelSurfaceScene(model, T);
  DetectConfig config;
  config.vote.planar_reference_fraction = 1;  // no reference skipped
  config.vote.reference_stride = 2;
  const std::size_t strided = (scene.size() + 1) / 2;
  auto vote = [&](int budget, VoteStats& stats) {
    config.vote.max_references = budget;
    return VotePairs(scene, model, config, &stats);
  };
  VoteStats all, capped, loose;
  vote(0, all);
  EXPECT_EQ(all.references, strided);
  vote(int(strided), loose);  // the budget holds them all: untouched
  EXPECT_EQ(loose.references, strided);
  const int budget = int(strided / 5);
  const auto hyps = vote(budget, capped);
  const std::size_t k = (strided + std::size_t(budget) - 1) / std::size_t(budget);
  EXPECT_EQ(capped.references, (strided + k - 1) / k);
  EXPECT_LE(capped.references, std::uint64_t(budget));
  EXPECT_LT(capped.votes, all.votes / 3);
  ExpectBestClusterAt(hyps, model, config, T);
}

TEST(DetectStages, ClusteringMergesSymmetricHypothesesAndSumsVotes) {
  PartModel model;
  model.diameter = 100;
  model.samples.positions = {Vec3f(-10, 0, 0), Vec3f(10, 0, 0)};
  model.samples.normals = {Vec3f(0, 0, 1), Vec3f(0, 0, 1)};
  Pose3d S = Pose3d::Identity();
  S.linear() = Eigen::AngleAxisd(M_PI, Vec3d::UnitZ()).toRotationMatrix();
  model.symmetries.discrete.push_back(S);
  const Pose3d T1 = MakePose(0.2, 0.1, 0.4, Vec3d(0, 0, 500));
  auto hyp = [](const Pose3d& T, float votes, std::uint32_t ref) {
    PoseHypothesis h;
    h.T_camera_object = T.cast<float>();
    h.votes = votes;
    h.reference = ref;
    return h;
  };
  const Pose3d small = MakePose(0.05, 0, 0, Vec3d(2, 0, 0));
  std::vector<PoseHypothesis> hyps{hyp(T1, 5, 0), hyp(T1 * S * small, 3, 1),
                                   hyp(MakePose(0.2, 0.1, 0.4, Vec3d(50, 0, 500)), 4, 2),
                                   hyp(T1 * MakePose(0, 1.0, 0, Vec3d::Zero()), 1, 3)};
  DetectConfig config;
  const auto clusters = ClusterPoses(hyps, model, config);
  ASSERT_EQ(clusters.size(), 3u);
  EXPECT_DOUBLE_EQ(clusters[0].votes, 8);
  EXPECT_EQ(clusters[0].members, 2);
  EXPECT_DOUBLE_EQ(clusters[1].votes, 4);
  EXPECT_DOUBLE_EQ(clusters[2].votes, 1);
  // The mean lies between T1 and the symmetry-aligned member, weighted 5:3.
  const Vec3d t_expected = (5 * T1.translation() + 3 * (T1 * S * small * S.inverse()).translation()) / 8;
  EXPECT_LT((clusters[0].T_camera_object.translation() - t_expected).norm(), 1e-3);
  EXPECT_LT(RotationAngle(clusters[0].T_camera_object.linear(), T1.linear()), 0.05);
}

TEST(DetectStages, VerificationScoresTrueDisplacedAndFloatingPoses) {
  const PartModel& model = Model("bracket");
  const CameraIntrinsics K = TestCamera();
  const TriangleMesh mesh = sim::MakeBuiltinPart("bracket");
  const Pose3d T = MakePose(2.5, 0.3, 0.7, Vec3d(0, 0, 450));
  const DetectScene scene = DepthScene({{&mesh, T}}, K, 0);
  DetectConfig config;
  const PreparedScene prep = PrepareScene(scene, {}, model.sampling_step, config);
  const VerifyResult good = VerifyOrganized(*prep.organized, model, T, config);
  // Not 1 and 0: samples at the rims of the 7 mm holes project into the holes.
  EXPECT_GT(good.visible_fraction, 0.8);
  EXPECT_LT(good.free_space_violation, 0.08);
  EXPECT_GT(good.score, 0.7);
  // 30 mm towards the camera: the model would hide the measured surface.
  Pose3d T_front = T;
  T_front.translation() *= (450.0 - 30) / 450.0;
  const VerifyResult front = VerifyOrganized(*prep.organized, model, T_front, config);
  EXPECT_GT(front.free_space_violation, 0.8);
  EXPECT_LT(front.score, 0.05);
  // 30 mm behind the surface: occluded, neither explained nor violating.
  Pose3d T_back = T;
  T_back.translation() *= (450.0 + 30) / 450.0;
  const VerifyResult back = VerifyOrganized(*prep.organized, model, T_back, config);
  EXPECT_LT(back.visible_fraction, 0.1);
  EXPECT_LT(back.free_space_violation, 0.1);
  EXPECT_LT(back.score, config.min_score);
}

// A plate lying 40 mm above half of a disc: the disc's points under it are
// expected visible and occluded (the scene nearer at their own pixel), so
// the occluded fraction says what lies on the part; the score credits them
// half (verify.occlusion_credit) and the part still passes.
TEST(DetectStages, APlateOverHalfADiscIsReportedAsItsOccludedFraction) {
  const PartModel& model = Model("disc");
  const CameraIntrinsics K = TestCamera();
  const TriangleMesh disc = sim::MakeBuiltinPart("disc");
  static const TriangleMesh plate = sim::MakeBox(Vec3f(200, 200, 4));
  const Pose3d T_camera_disc = MakePose(M_PI, 0, 0, Vec3d(0, 0, 500));
  // The plate's edge over the disc's centre line, 40 mm nearer the camera.
  const Pose3d T_camera_plate = MakePose(M_PI, 0, 0, Vec3d(-100, 0, 460));
  const DetectScene covered = DepthScene({{&disc, T_camera_disc}, {&plate, T_camera_plate}}, K, 0);
  DetectConfig config;
  const PreparedScene prep = PrepareScene(covered, {}, model.sampling_step, config);
  const VerifyResult r = VerifyOrganized(*prep.organized, model, T_camera_disc, config);
  EXPECT_GT(r.occluded_fraction, 0.35);
  EXPECT_LT(r.occluded_fraction, 0.65);
  EXPECT_NEAR(r.visible_fraction + r.occluded_fraction, 1.0, 0.1);
  EXPECT_GT(r.score, config.min_score);
  // Uncovered, nothing is occluded.
  const DetectScene bare = DepthScene({{&disc, T_camera_disc}}, K, 0);
  const PreparedScene prep_bare = PrepareScene(bare, {}, model.sampling_step, config);
  EXPECT_LT(VerifyOrganized(*prep_bare.organized, model, T_camera_disc, config).occluded_fraction, 0.05);
}

TEST(DetectStages, IcpConvergesFromAPerturbedPose) {
  const PartModel& model = Model("bracket");
  const CameraIntrinsics K = TestCamera();
  const TriangleMesh mesh = sim::MakeBuiltinPart("bracket");
  const Pose3d T = MakePose(2.5, 0.3, 0.7, Vec3d(5, 10, 450));
  const DetectScene scene = DepthScene({{&mesh, T}}, K, 0.3);
  DetectConfig config;
  const PreparedScene prep = PrepareScene(scene, {}, model.sampling_step, config);
  const Pose3d T0 = T * MakePose(0.06, -0.05, 0.04, Vec3d(2.0, -1.5, 1.5));
  const IcpResult r = RefineIcpOrganized(*prep.organized, model, T0, config);
  const test::PoseError e = test::ComputePoseError(model, r.T_camera_object, T);
  EXPECT_LT(e.translation_mm, 0.6);
  EXPECT_LT(e.rotation_deg, 1.0);
  EXPECT_GT(r.inliers, 50);
  EXPECT_LT(r.rms_mm, 1.0);
}

std::vector<Pose3d> ThreeBracketPoses() {
  return {MakePose(2.6, 0.2, 0.3, Vec3d(-70, -30, 480)), MakePose(0.4, 2.9, -1.0, Vec3d(60, -35, 500)),
          MakePose(-0.7, 0.3, 2.2, Vec3d(0, 55, 470))};
}

DetectScene ThreeBracketScene(const CameraIntrinsics& K, const TriangleMesh& mesh) {
  std::vector<RenderInstance> inst;
  for (const Pose3d& T : ThreeBracketPoses()) inst.push_back({&mesh, T});
  return DepthScene(inst, K, 0.5);
}

TEST(DetectPipeline, FindsEveryInstanceWithinAFewMillimetresAndDegrees) {
  const PartModel& model = Model("bracket");
  const CameraIntrinsics K = TestCamera();
  const TriangleMesh mesh = sim::MakeBuiltinPart("bracket");
  const DetectScene scene = ThreeBracketScene(K, mesh);
  DetectConfig config;
  config.threads = 2;
  const DetectResult r = Detect(scene, {&model}, config, AboveFloor());
  ASSERT_EQ(r.instances.size(), 3u);
  for (const Pose3d& T : ThreeBracketPoses()) {
    double best_t = 1e9, best_r = 1e9;
    for (const Detection& d : r.instances) {
      const test::PoseError e = test::ComputePoseError(model, d.T_camera_object, T);
      if (e.translation_mm < best_t) {
        best_t = e.translation_mm;
        best_r = e.rotation_deg;
      }
    }
    EXPECT_LT(best_t, 2.0);
    EXPECT_LT(best_r, 2.0);
  }
  for (const Detection& d : r.instances) {
    EXPECT_GE(d.score, config.min_score);
    EXPECT_EQ(d.part, "bracket");
    EXPECT_GE(d.icp_rms_mm, 0);
  }
}

TEST(DetectPipeline, ResultsDoNotDependOnTheThreadCount) {
  const PartModel& model = Model("bracket");
  const CameraIntrinsics K = TestCamera();
  const TriangleMesh mesh = sim::MakeBuiltinPart("bracket");
  const DetectScene scene = ThreeBracketScene(K, mesh);
  DetectConfig c1, c2;
  c1.threads = 1;
  c2.threads = 2;
  const DetectResult r1 = Detect(scene, {&model}, c1, AboveFloor());
  const DetectResult r2 = Detect(scene, {&model}, c2, AboveFloor());
  ASSERT_EQ(r1.instances.size(), r2.instances.size());
  ASSERT_FALSE(r1.instances.empty());
  for (std::size_t i = 0; i < r1.instances.size(); ++i) {
    EXPECT_TRUE(r1.instances[i].T_camera_object.matrix() == r2.instances[i].T_camera_object.matrix()) << i;
    EXPECT_EQ(r1.instances[i].score, r2.instances[i].score);
    EXPECT_EQ(r1.instances[i].vote_score, r2.instances[i].vote_score);
  }
}

TEST(DetectPipeline, ASceneWithoutThePartGivesNoDetections) {
  const PartModel& model = Model("bracket");
  const CameraIntrinsics K = TestCamera();
  const TriangleMesh other = sim::MakeBuiltinPart("tee");
  const DetectScene scene = DepthScene({{&other, MakePose(0.3, 0.2, 0.1, Vec3d(-40, 0, 450))},
                                        {&other, MakePose(1.5, 0.2, 0.9, Vec3d(50, 10, 470))}},
                                       K, 0.5);
  const DetectResult r = Detect(scene, {&model}, DetectConfig{}, AboveFloor());
  EXPECT_TRUE(r.instances.empty()) << r.instances.size() << " found, best score "
                                   << (r.instances.empty() ? 0.0 : r.instances[0].score) << " vis "
                                   << (r.instances.empty() ? 0.0 : r.instances[0].visible_fraction) << " occ "
                                   << (r.instances.empty() ? 0.0 : r.instances[0].occluded_fraction) << " fs "
                                   << (r.instances.empty() ? 0.0 : r.instances[0].free_space_violation) << " inl "
                                   << (r.instances.empty() ? 0 : r.instances[0].inlier_count) << " median view "
                                   << model.views.visible[0].size() << " samples " << model.samples.size();
}

TEST(DetectPipeline, TwoModelsInOneCallEachFindTheirOwnPart) {
  const PartModel& bracket = Model("bracket");
  const PartModel& tee = Model("tee");
  const CameraIntrinsics K = TestCamera();
  const TriangleMesh mb = sim::MakeBuiltinPart("bracket"), mt = sim::MakeBuiltinPart("tee");
  const Pose3d Tb = MakePose(2.6, 0.2, 0.3, Vec3d(-60, 0, 480)), Tt = MakePose(0.3, 0.2, 0.1, Vec3d(50, 0, 450));
  const DetectScene scene = DepthScene({{&mb, Tb}, {&mt, Tt}}, K, 0.5);
  const DetectResult r = Detect(scene, {&bracket, &tee}, DetectConfig{}, AboveFloor());
  ASSERT_EQ(r.instances.size(), 2u);
  for (const Detection& d : r.instances) {
    const PartModel& m = d.model_index == 0 ? bracket : tee;
    // ADI (BOP's metric for near-symmetric parts such as the tee): well under 0.1 d.
    const double adi = test::Adi(m, d.T_camera_object, d.model_index == 0 ? Tb : Tt);
    EXPECT_LT(adi, 0.05 * m.diameter) << d.part;
  }
  EXPECT_NE(r.instances[0].model_index, r.instances[1].model_index);
}

// Two models of one part trained at different sampling steps claim the same
// pixels: the overlap suppression must see that (claims in cells of one size
// for the whole call) and keep one instance, not one per model.
TEST(DetectPipeline, ModelsOfDifferentSamplingStepsClaimTheSamePixels) {
  const PartModel& fine = Model("ring");
  static const PartModel coarse = [] {
    TrainConfig tc;
    tc.threads = 2;
    tc.sampling_rel = 0.07;
    const sim::PartSymmetries known = sim::BuiltinSymmetries("ring");
    return TrainFromMesh(sim::MakeBuiltinPart("ring"), tc, "ring-coarse", {},
                         DeclaredSymmetries(known.discrete, known.continuous));
  }();
  ASSERT_GT(coarse.sampling_step, 1.5 * fine.sampling_step);
  const CameraIntrinsics K = TestCamera();
  const TriangleMesh mesh = sim::MakeBuiltinPart("ring");
  const Pose3d T = MakePose(0.4, 0.3, 0.2, Vec3d(10, 5, 470));
  const DetectScene scene = DepthScene({{&mesh, T}}, K, 0.5);
  // Each model alone finds the ring.
  for (const PartModel* m : {&fine, &coarse}) {
    const DetectResult alone = Detect(scene, {m}, DetectConfig{}, AboveFloor());
    ASSERT_EQ(alone.instances.size(), 1u) << m->name;
    EXPECT_LT(test::Adi(*m, alone.instances[0].T_camera_object, T), 0.05 * m->diameter) << m->name;
  }
  const DetectResult both = Detect(scene, {&fine, &coarse}, DetectConfig{}, AboveFloor());
  ASSERT_EQ(both.instances.size(), 1u) << "the same ring reported by both models";
  const PartModel& m = both.instances[0].model_index == 0 ? fine : coarse;
  EXPECT_LT(test::Adi(m, both.instances[0].T_camera_object, T), 0.05 * m.diameter);
}

// The second pass searches what the first pass's instances leave: with one
// cluster refined per pass, the first finds one part and the second another.
TEST(DetectPipeline, TheSecondPassFindsAPartTheFirstLeft) {
  const PartModel& model = Model("tee");
  const CameraIntrinsics K = TestCamera();
  const TriangleMesh mesh = sim::MakeBuiltinPart("tee");
  const std::vector<Pose3d> T = {MakePose(0.3, 0.2, 0.1, Vec3d(-70, -20, 450)), MakePose(1.2, 0.5, 0.4, Vec3d(60, 30, 460)),
                                 MakePose(2.1, 0.1, 1.0, Vec3d(0, 70, 470))};
  const DetectScene scene = DepthScene({{&mesh, T[0]}, {&mesh, T[1]}, {&mesh, T[2]}}, K, 0.5);
  DetectConfig config;
  config.cluster.max_hypotheses = 1;
  config.second_pass.max_hypotheses = 1;
  config.second_pass.enabled = false;
  const DetectResult one = Detect(scene, {&model}, config, AboveFloor());
  ASSERT_EQ(one.instances.size(), 1u);
  config.second_pass.enabled = true;
  // One tee of three explains a third of the scene: by default that is too
  // little for a second search (it would repeat the first at its full cost).
  EXPECT_EQ(Detect(scene, {&model}, config, AboveFloor()).instances.size(), 1u);
  config.second_pass.max_rest_fraction = 1.0;
  const DetectResult two = Detect(scene, {&model}, config, AboveFloor());
  ASSERT_EQ(two.instances.size(), 2u);
  std::set<std::size_t> matched;
  for (const Detection& d : two.instances) {
    std::size_t best = 0;
    for (std::size_t k = 1; k < T.size(); ++k)
      if (test::Adi(model, d.T_camera_object, T[k]) < test::Adi(model, d.T_camera_object, T[best])) best = k;
    EXPECT_LT(test::Adi(model, d.T_camera_object, T[best]), 0.05 * model.diameter);
    matched.insert(best);
  }
  EXPECT_EQ(matched.size(), 2u) << "both passes found the same part";
  // The first pass's instance is still there, at the same pose.
  bool kept = false;
  for (const Detection& d : two.instances)
    kept |= d.T_camera_object.isApprox(one.instances[0].T_camera_object, 1e-9);
  EXPECT_TRUE(kept);
}

TEST(DetectPipeline, CloudInputFindsThePart) {
  const PartModel& model = Model("bracket");
  const CameraIntrinsics K = TestCamera();
  const TriangleMesh mesh = sim::MakeBuiltinPart("bracket");
  const Pose3d T = ThreeBracketPoses()[0];
  DetectScene depth_scene = DepthScene({{&mesh, T}}, K, 0.3);
  DetectScene scene;
  scene.cloud = RemoveInvalid(BackProject(*depth_scene.depth, K));  // no normals: estimated
  const DetectResult r = Detect(scene, {&model}, DetectConfig{}, AboveFloor());
  ASSERT_GE(r.instances.size(), 1u);
  // Without a sensor model a bare cloud has no free-space test, so the
  // bracket's near-symmetric flip can win: check ADI (surface agreement).
  EXPECT_LT(test::Adi(model, r.instances[0].T_camera_object, T), 0.1 * model.diameter);  // BOP ADI criterion
}

TEST(DetectPipeline, ModelInTheWrongUnitsIsAnInputError) {
  PartModel metres = Model("bracket");
  const double s = 0.001;
  metres.diameter *= s;
  metres.sampling_step *= s;
  for (Vec3f& p : metres.samples.positions) p *= float(s);
  const CameraIntrinsics K = TestCamera();
  const TriangleMesh mesh = sim::MakeBuiltinPart("bracket");
  const DetectScene scene = DepthScene({{&mesh, ThreeBracketPoses()[0]}}, K, 0);
  try {
    Detect(scene, {&metres}, DetectConfig{});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("units"), std::string::npos) << e.what();
  }
}

TEST(DetectStages, AFlatFloorCastsNoVotes) {
  // (Almost) every reference point on a plane sees only coplanar neighbours: skipped
  // (a flat floor cannot localise a part; the bin ROI removes it in practice).
  const PartModel& model = Model("bracket");
  const CameraIntrinsics K = TestCamera();
  const DetectScene scene = DepthScene({}, K, 0.5);
  DetectConfig config;
  const PreparedScene prep = PrepareScene(scene, {}, model.sampling_step, config);
  ASSERT_GT(prep.samples.size(), 1000u);
  const auto hyps = VotePairs(prep.samples, model, config);
  std::set<std::uint32_t> voting;
  for (const PoseHypothesis& h : hyps) voting.insert(h.reference);
  // A few at the image border, where the normals come from half neighbourhoods.
  EXPECT_LT(voting.size(), prep.samples.size() / config.vote.reference_stride / 100);
}

// The same two readings seen by a Kinect from 1.2 m, the floor turned 20 deg
// (its preset's noise: 2.4 mm sigma, 4 mm disparity quanta): at a tolerance
// of 0.75 steps a fifth of the probes round the floor fit read as steps, as
// on the --realism bins where rings were fitted all over a table; at 1.5 x
// the noise measured on the image its outline is flush, and the true ring,
// 8 mm above the floor, still ends in steps.
TEST(DetectStages, AFaceLaidIntoANoisyFloorReadsFlushAtTheMeasuredNoise) {
  const PartModel& model = Model("ring");
  const sim::CameraPreset cam = sim::FindCameraPreset("kinect-640x480");
  const TriangleMesh mesh = sim::MakeBuiltinPart("ring");
  // The floor turned 20 deg, as a tilted camera sees it: its depth climbs the
  // disparity staircase across the image.
  const Pose3d T_camera_floor = Pose3d(Eigen::Translation3d(0, 0, 1205)) * Pose3d(Eigen::AngleAxisd(20 * M_PI / 180, Vec3d::UnitX()));
  const Pose3d T_true = T_camera_floor * MakePose(0, 0, 0, Vec3d(-80, 0, -9));
  const Pose3d T_in_floor = T_camera_floor * MakePose(0, 0, 0.3, Vec3d(80, 10, -1));
  RenderConfig rc;
  rc.want_normals = true;
  const RenderOutput clean = RenderDepth({{&mesh, T_true}, {&Floor(), T_camera_floor}}, cam.K, rc);
  std::mt19937_64 rng(5);
  DetectScene scene;
  scene.depth = sim::ApplySensorNoise(clean.depth, clean.normals, cam.K, cam.noise, rng);
  scene.K = cam.K;
  DetectConfig config;
  config.depth_noise_mm = EstimateDepthNoise(*scene.depth).sigma_mm;
  EXPECT_GT(config.depth_noise_mm, 1.5);
  const PreparedScene prep = PrepareScene(scene, {}, model.sampling_step, config);
  const auto flush_share = [&](const Pose3d& T, double noise_mm) {
    DetectConfig c = config;
    c.depth_noise_mm = noise_mm;
    const OutlineContrast oc = MeasureOutlineContrast(*prep.organized, model, T, c);
    EXPECT_GE(oc.flush + oc.step, config.verify.min_outline_probes);
    return double(oc.flush) / double(std::max(1, oc.flush + oc.step));
  };
  // At the measured noise the floor fit's outline is flush past the rule's
  // share, the true ring's a step all round.
  EXPECT_GT(flush_share(T_in_floor, config.depth_noise_mm), config.verify.max_flush_outline_fraction);
  EXPECT_LT(flush_share(T_true, config.depth_noise_mm), 0.1);
  // The step-relative tolerance alone (an ideal sensor assumed) reads more of
  // the floor's staircase as steps: the floor fit's share falls below the rule's.
  EXPECT_LT(flush_share(T_in_floor, 0), flush_share(T_in_floor, config.depth_noise_mm) - 0.05);
  const VerifyResult good = VerifyOrganized(*prep.organized, model, T_true, config);
  EXPECT_FALSE(good.outline_flush);
  EXPECT_GT(good.score, 0.5);
}

TEST(DetectStages, AFaceLaidIntoTheFloorIsRejected) {
  // A flat ring lying on the floor (front face z = 560), and the pose a
  // voting stage finds on bare floor: the ring's top face in the floor plane,
  // its body hidden below it. The floor explains that top face perfectly and
  // nothing is seen through the part, so only the outline tells them apart:
  // the true ring ends in an 8 mm step down to the floor all round, the floor
  // fit has the floor continuing flush past it.
  const PartModel& model = Model("ring");
  const CameraIntrinsics K = TestCamera();
  const TriangleMesh mesh = sim::MakeBuiltinPart("ring");
  const Pose3d T_true = MakePose(0, 0, 0, Vec3d(-60, 0, 556));
  const Pose3d T_in_floor = MakePose(0, 0, 0.3, Vec3d(60, 10, 564));
  const DetectScene scene = DepthScene({{&mesh, T_true}}, K, 0.5);
  DetectConfig config;
  const PreparedScene prep = PrepareScene(scene, {}, model.sampling_step, config);

  const OutlineContrast at_true = MeasureOutlineContrast(*prep.organized, model, T_true, config);
  EXPECT_GT(at_true.step, 20) << at_true.outline << " probes, " << at_true.flush << " flush";
  EXPECT_LT(at_true.flush, at_true.step / 10);
  const OutlineContrast in_floor = MeasureOutlineContrast(*prep.organized, model, T_in_floor, config);
  EXPECT_GT(in_floor.flush, 20) << in_floor.outline << " probes, " << in_floor.step << " steps";
  EXPECT_LT(in_floor.step, in_floor.flush / 10);

  const VerifyResult good = VerifyOrganized(*prep.organized, model, T_true, config);
  EXPECT_GT(good.score, 0.8);
  EXPECT_FALSE(good.outline_flush);
  const VerifyResult bad = VerifyOrganized(*prep.organized, model, T_in_floor, config);
  EXPECT_TRUE(bad.outline_flush);
  EXPECT_EQ(bad.score, 0);
  // Without the outline rule the floor fit scores as well as the true ring.
  DetectConfig no_rule = config;
  no_rule.verify.max_flush_outline_fraction = 1;
  EXPECT_GT(VerifyOrganized(*prep.organized, model, T_in_floor, no_rule).score, 0.8);

  // The whole pipeline without any ROI: the ring, and nothing in the floor.
  config.threads = 2;
  const DetectResult r = Detect(scene, {&model}, config);
  ASSERT_FALSE(r.instances.empty());
  for (const Detection& d : r.instances) {
    EXPECT_LT(test::Adi(model, d.T_camera_object, T_true), 3.0)
        << "at " << d.T_camera_object.translation().transpose() << ", score " << d.score;
  }
}

TEST(DetectStages, ADiscFlippedOverLosesTheConflictToTheRightPose) {
  // A disc lying hub up on the floor (plate z 0..4, hub z 4..10 in its frame;
  // turned by pi about x so that the hub faces the camera), and the same disc
  // flipped over: its plate's other face in the place of the plate's top, the
  // hub down into the floor, hidden. The flipped pose expects only its plate
  // and explains about as large a fraction of it as the right pose does of
  // plate and hub. It explains fewer scene points, which is what the conflict
  // rank counts.
  const PartModel& model = Model("disc");
  const CameraIntrinsics K = TestCamera();
  const TriangleMesh mesh = sim::MakeBuiltinPart("disc");
  const Pose3d T_true = MakePose(M_PI, 0, 0, Vec3d(0, 0, 560));
  const Pose3d T_flipped = MakePose(0, 0, 0, Vec3d(0, 0, 556));
  const DetectScene scene = DepthScene({{&mesh, T_true}}, K, 0.5);
  DetectConfig config;
  const PreparedScene prep = PrepareScene(scene, {}, model.sampling_step, config);
  DetectConfig fine = config;
  fine.verify.tolerance_rel *= 0.5;
  fine.verify.pixel_radius = 0;
  const VerifyResult right = VerifyOrganized(*prep.organized, model, T_true, fine);
  const VerifyResult flipped = VerifyOrganized(*prep.organized, model, T_flipped, fine);
  // A fraction of what it expects: nearly a tie (its hub's points behind the
  // floor count as occluded, and it scores 0.94 against 0.99).
  EXPECT_GT(flipped.score, right.score - 0.1);
  EXPECT_LT(flipped.score, right.score);
  EXPECT_GT(NetExplained(right, fine), 1.05 * NetExplained(flipped, fine))
      << "right: " << right.explained << " of " << right.expected << " (score " << right.score << "), flipped: "
      << flipped.explained << " of " << flipped.expected << " (score " << flipped.score << ")";
  // Free-space violations count against a pose: shifted sideways by 20 mm it
  // explains part of the plate and hangs over the floor.
  const VerifyResult aside = VerifyOrganized(*prep.organized, model, Pose3d(Eigen::Translation3d(20, 0, 0)) * T_true, fine);
  EXPECT_LT(NetExplained(aside, fine), double(aside.explained));
  EXPECT_LT(NetExplained(aside, fine), NetExplained(right, fine));

  config.threads = 2;
  const DetectResult r = Detect(scene, {&model}, config);
  ASSERT_EQ(r.instances.size(), 1u);
  // The right side up: the hub towards the camera (object +z to camera -z).
  const Vec3d hub_axis = r.instances[0].T_camera_object.linear() * Vec3d::UnitZ();
  EXPECT_LT(hub_axis.z(), -0.95) << hub_axis.transpose();
  EXPECT_LT(test::Adi(model, r.instances[0].T_camera_object, T_true), 2.0);
}

TEST(DetectStages, WithoutAnRoiTheFloorPlaneNeitherVotesNorClaims) {
  // Three rings lying on a noisy floor, no ROI at all (a whole camera frame).
  const PartModel& model = Model("ring");
  const CameraIntrinsics K = TestCamera();
  const TriangleMesh mesh = sim::MakeBuiltinPart("ring");
  const std::vector<Pose3d> poses = {MakePose(0, 0, 0, Vec3d(-70, -20, 556)), MakePose(0, 0, 0.4, Vec3d(30, 40, 556)),
                                     MakePose(0, 0, 1.1, Vec3d(80, -50, 556))};
  std::vector<RenderInstance> parts;
  for (const Pose3d& T : poses) parts.push_back({&mesh, T});
  const DetectScene scene = DepthScene(parts, K, 1.0);
  DetectConfig config;
  config.threads = 2;
  const PreparedScene prep = PrepareScene(scene, {}, model.sampling_step, config);
  const auto plane = FindSupportPlane(prep.samples, model.sampling_step, 0, config);
  ASSERT_TRUE(plane.has_value());
  EXPECT_GT(plane->normal.dot(-Vec3d::UnitZ()), 0.999);
  EXPECT_NEAR(plane->offset, -560, 1.0);  // the floor's front face, z = 560
  // The rings' top faces (z = 552) are not on it; the floor (z = 560) is.
  std::size_t ring_tops_on = 0, floor = 0, floor_on = 0;
  for (std::size_t i = 0; i < prep.samples.size(); ++i) {
    const float z = prep.samples.positions[i].z();
    if (z < 554) ring_tops_on += plane->on_plane[i];
    if (z > 559) ++floor, floor_on += plane->on_plane[i];
  }
  EXPECT_EQ(ring_tops_on, 0u);
  EXPECT_GT(double(floor_on), 0.85 * double(floor));
  EXPECT_EQ(WithoutPlane(prep.samples, *plane).size(), prep.samples.size() - plane->points);

  const DetectResult r = Detect(scene, {&model}, config);
  ASSERT_TRUE(r.support_plane.has_value());
  EXPECT_EQ(r.instances.size(), poses.size());
  for (const Detection& d : r.instances)
    EXPECT_LT(NearestAdi(model, d.T_camera_object, poses), 3.0)
        << "at " << d.T_camera_object.translation().transpose() << ", score " << d.score;
  // Disabled, the floor votes again: its fits (a ring's top face in the
  // floor) take every cluster and the rings are lost.
  DetectConfig no_plane = config;
  no_plane.planes.support_min_fraction = 0;
  no_plane.planes.max_others = 0;  // else the floor is kept out as one of the other planes
  const DetectResult without = Detect(scene, {&model}, no_plane);
  EXPECT_FALSE(without.support_plane.has_value());
  std::size_t right = 0;
  for (const Detection& d : without.instances) right += NearestAdi(model, d.T_camera_object, poses) <= 3.0;
  EXPECT_LT(right, poses.size());
}

// Six tees lying flat on a floor whose front face is floor_z from a Kinect
// (its preset's noise: the disparity staircase, sigma growing with depth):
// the run (x) and the branch (z) level, the tube's 24 mm across (y) upright,
// the run's axis 12 mm above the floor, at x0 + dx * i and y = +/- y.
// `config` has the noise measured on the image, `plane` is FindSupportPlane's
// over the prepared samples.
struct TeesOnAFloor {
  std::vector<Pose3d> poses;
  DetectScene scene;
  DetectConfig config;
  PreparedScene prep;
  std::optional<SupportPlane> plane;
};
TeesOnAFloor KinectTeesOnAFloor(double floor_z, double x0, double dx, double y, std::uint64_t seed) {
  const sim::CameraPreset cam = sim::FindCameraPreset("kinect-640x480");
  const TriangleMesh mesh = sim::MakeBuiltinPart("tee");
  const Pose3d T_camera_floor(Eigen::Translation3d(0, 0, floor_z + 5));
  TeesOnAFloor out;
  for (int i = 0; i < 6; ++i)
    out.poses.push_back(T_camera_floor * MakePose(M_PI / 2, 0, 0.9 * i, Vec3d(x0 + dx * i, (i % 2 ? y : -y), -17)));
  std::vector<RenderInstance> inst;
  for (const Pose3d& T : out.poses) inst.push_back({&mesh, T});
  inst.push_back({&Floor(), T_camera_floor});
  RenderConfig rc;
  rc.want_normals = true;
  const RenderOutput clean = RenderDepth(inst, cam.K, rc);
  std::mt19937_64 rng(seed);
  out.scene.depth = sim::ApplySensorNoise(clean.depth, clean.normals, cam.K, cam.noise, rng);
  out.scene.K = cam.K;
  const PartModel& model = Model("tee");
  out.config.threads = 2;
  out.config.depth_noise_mm = EstimateDepthNoise(*out.scene.depth).sigma_mm;
  out.prep = PrepareScene(out.scene, {}, model.sampling_step, out.config);
  const double min_area = out.config.planes.min_area_diam2 * model.diameter * model.diameter;
  out.plane = FindSupportPlane(out.prep.samples, model.sampling_step, min_area, out.config);
  return out;
}

// Tees lying on a bin floor seen by a Kinect from 1 m (its preset's noise:
// about 2 mm sigma and the disparity staircase). Normals estimated over a
// sampling step scatter by 30-50 deg there: at the fixed 25 deg the floor
// held too few samples to be the support, it voted, and tees fitted sunk into
// it outnumbered the real ones. At the measured noise it is found.
TEST(DetectStages, ANoisyFloorIsFoundAsTheSupportAtTheMeasuredNoise) {
  const PartModel& model = Model("tee");
  const TeesOnAFloor tees = KinectTeesOnAFloor(1000, -150, 60, 60, 11);
  const std::vector<Pose3d>& poses = tees.poses;
  const DetectScene& scene = tees.scene;
  const DetectConfig& config = tees.config;
  const PreparedScene& prep = tees.prep;
  const auto& plane = tees.plane;
  EXPECT_GT(config.depth_noise_mm, 1.5);
  EXPECT_GT(SupportPlaneNormalDeg(model.sampling_step, config), 40.0);
  ASSERT_TRUE(plane.has_value());
  EXPECT_GT(plane->normal.dot(-Vec3d::UnitZ()), 0.99);
  EXPECT_NEAR(plane->offset, -1000, 2.0);  // the floor's front face, z = 1000
  // It holds the floor's samples; an ideal sensor's normal tolerance holds
  // few of them (a bin's floor, between the parts and the walls, then falls
  // under planes.support_min_fraction).
  DetectConfig ideal = config;
  ideal.depth_noise_mm = 0;
  EXPECT_EQ(SupportPlaneNormalDeg(model.sampling_step, ideal), ideal.planes.normal_deg);
  const auto fixed = FindSupportPlane(prep.samples, model.sampling_step, 0, ideal);
  ASSERT_TRUE(fixed.has_value());
  std::size_t floor = 0, on = 0, on_fixed = 0;
  for (std::size_t i = 0; i < prep.samples.size(); ++i)
    if (prep.samples.positions[i].z() > 995) ++floor, on += plane->on_plane[i], on_fixed += fixed->on_plane[i];
  EXPECT_GT(double(on), 0.7 * double(floor));  // 79 %: 1 step = 1.1 sigma
  EXPECT_LT(double(on_fixed), 0.45 * double(floor));  // 37 %
  // The pipeline, noise measured, finds the tees and nothing sunk in the floor
  // (nor reaching through it: refine.max_floor_penetration_diam on the support).
  DetectConfig measured;
  measured.threads = 2;
  const DetectResult r = Detect(scene, {&model}, measured);
  ASSERT_TRUE(r.support_plane.has_value());
  ExpectAllButOneFoundAndNothingElse(r, model, poses);
}

// The same tees on a floor 1.25 m away, the far end of the Kinect's working
// range: the noise (about 2.8 mm) is wider than the tee's sampling step
// (2.6 mm), and the samples' normals scatter by 40-60 deg. The floor is found
// by planes through three samples, within 1.5 sigma of it; along single
// samples' normals and within one step it was not, and tees were reported all
// over it (a fresh --realism Kinect bin: 369 instances for 15 tees).
TEST(DetectStages, AFloorNoisierThanTheSamplingStepIsFound) {
  const PartModel& model = Model("tee");
  const TeesOnAFloor tees = KinectTeesOnAFloor(1250, -180, 72, 70, 12);
  const std::vector<Pose3d>& poses = tees.poses;
  const DetectScene& scene = tees.scene;
  const DetectConfig& config = tees.config;
  const PreparedScene& prep = tees.prep;
  const auto& plane = tees.plane;
  ASSERT_GT(1.5 * config.depth_noise_mm, model.sampling_step);
  EXPECT_NEAR(SupportPlaneMargin(model.sampling_step, config), 1.5 * config.depth_noise_mm, 1e-9);
  ASSERT_TRUE(plane.has_value());
  EXPECT_GT(plane->normal.dot(-Vec3d::UnitZ()), 0.995);
  EXPECT_NEAR(plane->offset, -1250, 3.0);  // the floor's front face, z = 1250
  std::size_t floor = 0, on = 0;
  for (std::size_t i = 0; i < prep.samples.size(); ++i)
    if (prep.samples.positions[i].z() > 1240) ++floor, on += plane->on_plane[i];
  EXPECT_GT(double(on), 0.6 * double(floor));
  // Nothing is reported in the floor.
  DetectConfig measured;
  measured.threads = 2;
  const DetectResult r = Detect(scene, {&model}, measured);
  ASSERT_TRUE(r.support_plane.has_value());
  for (const Detection& d : r.instances)
    EXPECT_LT(NearestAdi(model, d.T_camera_object, poses), 0.1 * model.diameter)
        << "at " << d.T_camera_object.translation().transpose() << ", score " << d.score;
}

TEST(DetectStages, AFlatPartFillingTheViewIsNoSupportPlane) {
  // A card 120 mm in front of the camera covers most of the image: the
  // dominant plane, but far smaller than a support for parts of its size.
  const PartModel& model = Model("card");
  const CameraIntrinsics K = TestCamera();
  const TriangleMesh mesh = sim::MakeBuiltinPart("card");
  DetectScene scene;
  scene.depth = test::RenderTestDepth({{&mesh, MakePose(0, 0, 0, Vec3d(0, 0, 120))}}, K, 0.2);
  scene.K = K;
  DetectConfig config;
  const PreparedScene prep = PrepareScene(scene, {}, model.sampling_step, config);
  const double min_area = config.planes.min_area_diam2 * model.diameter * model.diameter;
  EXPECT_FALSE(FindSupportPlane(prep.samples, model.sampling_step, min_area, config).has_value());
  // The same plane is found when any area would do.
  const auto any = FindSupportPlane(prep.samples, model.sampling_step, 0, config);
  ASSERT_TRUE(any.has_value());
  EXPECT_GT(double(any->points), 0.9 * double(prep.samples.size()));
}

// A rod lying across the view, collar (z 20..28 in its frame, 4 mm proud of
// the shaft) to one side, and its end-for-end turn about the centroid.
struct RodAcrossTheView {
  const PartModel& model = Model("rod");
  const CameraIntrinsics K = TestCamera(640, 480, 600);
  const TriangleMesh mesh = sim::MakeBuiltinPart("rod");
  const Pose3d T_true = MakePose(0.3, M_PI / 2, 0.2, Vec3d(10, -5, 550));
  const DetectScene scene = DepthScene({{&mesh, T_true}}, K, 0.5);
  const DetectConfig config = [] {
    DetectConfig c;
    c.threads = 2;
    // The end-for-end reading of this clean rod scores 0.57, under the
    // default min_score; the tests are about such a reading once it passes.
    c.min_score = 0.5;
    return c;
  }();
  const PreparedScene prep = PrepareScene(scene, {}, model.sampling_step, config);
  const Pose3d flip = RotationAboutLine(Vec3d::UnitX(), model.surface_centroid, M_PI);
  const Vec3d collar = Vec3d(0, 0, 24);
};

TEST(DetectStages, ARodReadEndForEndIsTurnedBackByItsRenderedDepth) {
  // End for end, the rod's samples fit the shaft and the ends as well as the
  // true pose does; the rendered depth sees the collar.
  const RodAcrossTheView rod;
  const auto& [model, K, mesh, T_true, scene, config, prep, flip, collar] = rod;
  Detection d;
  d.T_camera_object = RefineIcpOrganized(*prep.organized, model, T_true * flip, config).T_camera_object;
  d.icp_rms_mm = 0.5;
  ASSERT_GT((d.T_camera_object * collar - T_true * collar).norm(), 40.0);  // the collar at the other end
  EXPECT_GT(VerifyOrganized(*prep.organized, model, d.T_camera_object, config).score, config.min_score);  // and it passes
  const Pose3d read_flipped = d.T_camera_object;
  ASSERT_TRUE(ResolveNearSymmetries(*prep.organized, model, d, config));
  EXPECT_LT((d.T_camera_object * collar - T_true * collar).norm(), 3.0);
  EXPECT_GT((d.T_camera_object.linear() * Vec3d::UnitZ()).dot(T_true.linear() * Vec3d::UnitZ()), 0.99);
  ASSERT_FALSE(d.alternatives.empty());  // the reading it replaced, for pick planning
  EXPECT_LT((d.alternatives[0].translation() - read_flipped.translation()).norm(), 1e-9);
  // The depth agreement itself: the true pose explains more pixels.
  const auto agree = MeasureDepthAgreement(*prep.organized, model, {T_true, read_flipped}, 1.5);
  EXPECT_GT(agree[0].Net(1.0), agree[1].Net(1.0) + 30) << agree[0].explained << "/" << agree[0].silhouette << " vs "
                                                        << agree[1].explained << "/" << agree[1].silhouette;
  // From the true pose nothing changes.
  Detection right;
  right.T_camera_object = T_true;
  right.icp_rms_mm = 0.5;
  EXPECT_FALSE(ResolveNearSymmetries(*prep.organized, model, right, config));
  // The whole pipeline puts the collar at its end.
  const DetectResult r = Detect(scene, {&model}, config);
  ASSERT_EQ(r.instances.size(), 1u);
  EXPECT_LT((r.instances[0].T_camera_object * collar - T_true * collar).norm(), 4.0);
  // No alternatives asked for (0, or a negative count): the replaced pose is not kept either.
  for (const int none : {0, -1}) {
    DetectConfig no_alternatives = config;
    no_alternatives.conflicts.max_alternatives = none;
    Detection flipped;
    flipped.T_camera_object = read_flipped;
    flipped.icp_rms_mm = 0.5;
    ASSERT_TRUE(ResolveNearSymmetries(*prep.organized, model, flipped, no_alternatives));
    EXPECT_TRUE(flipped.alternatives.empty());
    for (const Detection& det : Detect(scene, {&model}, no_alternatives).instances) EXPECT_TRUE(det.alternatives.empty());
  }
}

TEST(DetectStages, ARodReadEndForEndAndDisplacedAlongItsAxisIsTurnedBackAndSlidIntoPlace) {
  // The flipped reading of the test above, also shifted 30 mm along the rod's
  // axis (how the voting's flips come: the shifted shaft still explains most
  // of the scene). Turned back about its own centroid it stays 30 mm off, and
  // ICP cannot slide a shaft along itself: the turned readings are first slid
  // along the long axis to where they verify best.
  const RodAcrossTheView rod;
  const auto& [model, K, mesh, T_true, scene, config, prep, flip, collar] = rod;
  Pose3d shifted = T_true * flip;
  shifted.translation() += shifted.linear() * Vec3d(0, 0, 30);
  Detection d;
  d.T_camera_object = RefineIcpOrganized(*prep.organized, model, shifted, config).T_camera_object;
  d.icp_rms_mm = 0.5;
  ASSERT_GT((d.T_camera_object * collar - T_true * collar).norm(), 40.0);
  // Turned back without the slide, the collar would still be ~30 mm off.
  const Pose3d turned_only = RefineIcpOrganized(*prep.organized, model, d.T_camera_object * flip, config).T_camera_object;
  ASSERT_GT((turned_only * collar - T_true * collar).norm(), 15.0);
  ASSERT_TRUE(ResolveNearSymmetries(*prep.organized, model, d, config));
  EXPECT_LT((d.T_camera_object * collar - T_true * collar).norm(), 4.0);
  EXPECT_GT((d.T_camera_object.linear() * Vec3d::UnitZ()).dot(T_true.linear() * Vec3d::UnitZ()), 0.99);
}

// A bracket on the floor (DepthScene's, at 560 mm), its base plate down and
// the upright standing straight up towards the camera, in depth with 2 mm of
// noise (a Kinect-class sensor): the view shows the plate and the upright's
// 4 mm edge. Turned about the base plate's long axis (one of its
// near-symmetries) the plate lies where it was and the upright points down
// through the floor; at this noise the rendered depth alone does not tell
// the two apart. With the floor known (the support), that reading cannot
// be: it gives way to the possible one, and the truth stays as it is.
TEST(DetectStages, AReadingThroughTheSupportGivesWayToThePossibleOne) {
  const PartModel& model = Model("bracket");
  const CameraIntrinsics K = TestCamera(640, 480, 600);
  const TriangleMesh mesh = sim::MakeBuiltinPart("bracket");
  // Object +z (the upright) towards the camera (camera -z), the plate's far edge on the floor.
  const Pose3d T_true = MakePose(M_PI, 0, 0.3, Vec3d(10, -5, 0));
  Pose3d T = T_true;
  double lowest = -1e9;  // the plate's farthest point on the floor
  for (const Vec3f& p : mesh.vertices) lowest = std::max(lowest, (T_true * p.cast<double>()).z());
  T.translation().z() = 560 - lowest;
  const DetectScene scene = DepthScene({{&mesh, T}}, K, 2.0);
  DetectConfig config;
  config.threads = 2;
  config.min_score = 0.3;
  const PreparedScene prep = PrepareScene(scene, {}, model.sampling_step, config);
  Floor3d floor;
  floor.up = Vec3d(0, 0, -1);
  floor.offset = -560;  // up . x = offset on the floor (z = 560)
  // The turn about the plate's long axis: the near-symmetry closest to a
  // half turn about x.
  Pose3d turn = Pose3d::Identity();
  for (const Pose3d& S : model.near_symmetries)
    if (std::abs(Eigen::AngleAxisd(S.linear()).axis().x()) > 0.99) turn = S;
  ASSERT_FALSE(turn.isApprox(Pose3d::Identity()));
  Detection d;
  d.T_camera_object = RefineIcpOrganized(*prep.organized, model, T * turn, config).T_camera_object;
  d.icp_rms_mm = 0.5;
  const Vec3d upright_top(-28, 0, 15);  // the upright's free edge
  ASSERT_GT((d.T_camera_object * upright_top).z(), 560 + 10);  // through the floor
  ASSERT_TRUE(ResolveNearSymmetries(*prep.organized, model, d, config, floor));
  EXPECT_LT((d.T_camera_object * upright_top - T * upright_top).norm(), 4.0);
  Detection right;
  right.T_camera_object = T;
  right.icp_rms_mm = 0.5;
  EXPECT_FALSE(ResolveNearSymmetries(*prep.organized, model, right, config, floor));
}

// Verification compares a model point with the pixels within a millimetre of
// its projection, whatever the pixel size. A rod (12 mm across) read 0.8 mm
// to the side of its true place: at 2 MP and 0.5 m (0.28 mm pixels) one
// pixel's neighbourhood puts its rim over the floor beside it, a few percent
// of its points in free space, where the millimetre finds the rod; at
// 640 x 480 and 1 m a pixel is 1.7 mm, and the millimetre changes nothing.
TEST(DetectStages, TheVerificationNeighbourhoodCoversAMillimetreAtAnyResolution) {
  const PartModel& model = Model("rod");
  const TriangleMesh mesh = sim::MakeBuiltinPart("rod");
  for (const bool high : {true, false}) {
    const CameraIntrinsics K = high ? TestCamera(1944, 1200, 1800) : TestCamera(640, 480, 585);
    const double z = high ? 500 : 540;  // in front of DepthScene's floor at 560 mm
    const Pose3d T_true = MakePose(0, M_PI / 2, 0.3, Vec3d(5, 0, z));
    const DetectScene scene = DepthScene({{&mesh, T_true}}, K, 0.0);
    DetectConfig config;
    config.threads = 2;
    const PreparedScene prep = PrepareScene(scene, {}, model.sampling_step, config);
    Pose3d off = T_true;
    off.translation() += 0.8 * (T_true.linear() * Vec3d::UnitY());  // across the rod's axis (object z), in the image
    DetectConfig one_pixel = config;
    one_pixel.verify.pixel_radius_min_mm = 0;
    const VerifyResult mm = VerifyOrganized(*prep.organized, model, off, config);
    const VerifyResult px = VerifyOrganized(*prep.organized, model, off, one_pixel);
    if (high) {
      EXPECT_GT(px.free_space_violation, 0.02) << px.score;
      EXPECT_LT(mm.free_space_violation, 0.2 * px.free_space_violation) << mm.score;
      EXPECT_GT(mm.score, px.score + 0.05);
    } else {
      EXPECT_EQ(mm.explained, px.explained);
      EXPECT_EQ(mm.score, px.score);
    }
  }
}

TEST(DetectStages, SensorNoiseAloneDoesNotPutAPosesPixelsBehindIt) {
  // A tee at its true pose in depth with 2 mm of per-pixel noise, judged at
  // a 1.5 mm tolerance (what the fit of voxel-averaged samples gives): at the
  // tolerance a tenth or more of its pixels lie "behind" it by noise alone.
  // Counted beyond 3 x the noise its pixels measure, nearly none do, while
  // a pose 10 mm in front of the part still has the part seen behind it.
  const PartModel& model = Model("tee");
  const CameraIntrinsics K = TestCamera(640, 480, 600);
  const TriangleMesh mesh = sim::MakeBuiltinPart("tee");
  const Pose3d T_true = MakePose(0.5, 0.4, 0.3, Vec3d(5, 10, 520));
  const DetectScene scene = DepthScene({{&mesh, T_true}}, K, 2.0);
  DetectConfig config;
  config.threads = 2;
  const PreparedScene prep = PrepareScene(scene, {}, model.sampling_step, config);
  Pose3d in_front = T_true;
  in_front.translation() -= 10.0 * T_true.translation().normalized();
  const auto plain = MeasureDepthAgreement(*prep.organized, model, {T_true, in_front}, 1.5);
  const auto noise_aware = MeasureDepthAgreement(*prep.organized, model, {T_true, in_front}, 1.5, 3.0);
  ASSERT_GT(plain[0].silhouette, 300);
  EXPECT_GT(plain[0].violated, plain[0].silhouette / 10);
  EXPECT_GT(noise_aware[0].noise_mm, 1.5);
  EXPECT_LT(noise_aware[0].noise_mm, 2.6);
  EXPECT_LT(noise_aware[0].violated, noise_aware[0].silhouette / 50) << noise_aware[0].violated << "/" << noise_aware[0].silhouette;
  // The explained pixels do not depend on how violations are counted.
  EXPECT_EQ(noise_aware[0].explained, plain[0].explained);
  EXPECT_DOUBLE_EQ(noise_aware[0].fit, plain[0].fit);
  // 10 mm in front: most of its pixels see the part behind it either way.
  EXPECT_GT(noise_aware[1].violated, noise_aware[1].silhouette / 2);
  EXPECT_GT(noise_aware[0].Net(1.0), noise_aware[1].Net(1.0) + 100);
}

}  // namespace
}  // namespace binpick

// The cloud path's verification and refinement on their own (VerifyCloud,
// RefineIcpCloud), against a scene whose truth is known: the bracket's
// surface sampled densely (independently of the model's samples), the side
// facing the camera at a known pose, with fixed-seed depth noise and clutter
// points kept clear of the part's surface.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "detect/refine.hpp"
#include "detect/scene.hpp"
#include "detect/verify.hpp"
#include "detect_test_util.hpp"
#include "model/sampling.hpp"
#include "model/train.hpp"
#include "sim/parts.hpp"

namespace binpick {
namespace {

using test::ComputePoseError;
using test::MakePose;
using test::PoseError;

// The bracket has no symmetry: a pose error is unambiguous.
const PartModel& Bracket() {
  static const PartModel model = [] {
    TrainConfig tc;
    tc.threads = 2;
    return TrainFromMesh(sim::MakeBuiltinPart("bracket"), tc, "bracket");
  }();
  return model;
}

// In the camera frame (looking along +z), tilted so that both plates face the camera.
const Pose3d kTrue = MakePose(2.5, 0.3, 0.7, Vec3d(5, 10, 450));

// VerifyCloud's tolerance (mm): a model point is explained by a scene point this near.
double Tolerance() { return DetectConfig{}.verify.tolerance_rel * Bracket().sampling_step; }

// T turned by `deg` about `axis` (camera frame) through the part's surface
// centroid, then shifted by `shift_mm`: the start poses of ICP.
Pose3d Perturbed(const Pose3d& T, const Vec3d& axis, double deg, const Vec3d& shift_mm) {
  const Vec3d centre = T * Bracket().surface_centroid;
  Pose3d D = Pose3d::Identity();
  D.linear() = Eigen::AngleAxisd(deg * M_PI / 180, axis.normalized()).toRotationMatrix();
  D.translation() = centre - D.linear() * centre + shift_mm;
  return D * T;
}

// A scan of the bracket at T_camera_object: dense surface points (half a
// sampling step apart) whose face looks at the camera, moved along their ray
// by Gaussian noise of noise_mm; then `clutter` points drawn in a box around
// the part, each more than three tolerances from every surface point, with
// normals facing the camera. The tree borrows `points.positions`: the scene
// is neither copied nor moved.
struct CloudScan {
  ScenePoints points;
  std::size_t surface = 0;  // points [0, surface) lie on the part, the rest are clutter
  std::unique_ptr<SceneKdTree> tree;

  CloudScan(const Pose3d& T_camera_object, double noise_mm, int clutter, std::uint64_t seed) {
    const PartModel& model = Bracket();
    const DenseSurface dense = SampleSurfaceDense(sim::MakeBuiltinPart("bracket"), 0.5 * model.sampling_step, seed);
    std::mt19937_64 rng(seed);
    std::normal_distribution<float> noise(0.0f, float(noise_mm));
    for (std::size_t i = 0; i < dense.positions.size(); ++i) {
      const Vec3f p = T_camera_object.cast<float>() * dense.positions[i];
      const Vec3f n = T_camera_object.linear().cast<float>() * dense.normals[i];
      const Vec3f ray = p.normalized();
      if (n.dot(-ray) < 0.1f) continue;  // back-facing or grazing: the sensor does not see it
      points.positions.push_back(p + noise(rng) * ray);
      points.normals.push_back(n);
    }
    surface = points.size();
    const SceneKdTree on_part(points.positions);
    const float clear = float(3 * Tolerance());
    const Vec3f centre = (T_camera_object * model.surface_centroid).cast<float>();
    std::uniform_real_distribution<float> box(-0.75f * float(model.diameter), 0.75f * float(model.diameter));
    std::normal_distribution<float> direction(0.0f, 1.0f);
    std::vector<Vec3f> extra, extra_normals;
    while (int(extra.size()) < clutter) {
      const Vec3f q = centre + Vec3f(box(rng), box(rng), box(rng));
      std::uint32_t j = 0;
      float d2 = 0;
      if (on_part.Nearest(q, j, d2) && d2 <= clear * clear) continue;
      Vec3f n(direction(rng), direction(rng), direction(rng));
      n.normalize();
      if (n.dot(-q.normalized()) < 0) n = -n;
      extra.push_back(q);
      extra_normals.push_back(n);
    }
    points.positions.insert(points.positions.end(), extra.begin(), extra.end());
    points.normals.insert(points.normals.end(), extra_normals.begin(), extra_normals.end());
    points.edge.assign(points.size(), 0);
    tree = std::make_unique<SceneKdTree>(points.positions);
  }
  CloudScan(const CloudScan&) = delete;
  CloudScan& operator=(const CloudScan&) = delete;
};

// The scan the tests read: 0.25 mm noise, 400 clutter points.
const CloudScan& Scan() {
  static const CloudScan scan(kTrue, 0.25, 400, 5);
  return scan;
}

TEST(VerifyCloud, TheTruePoseIsExplainedAndClaimsOnlyThePartsPoints) {
  const CloudScan& s = Scan();
  ASSERT_EQ(s.points.size(), s.surface + 400);
  const VerifyResult r = VerifyCloud(s.points, *s.tree, Bracket(), kTrue, DetectConfig{});
  ASSERT_GT(r.expected, 50) << "the visible side of the bracket";
  // Most, not all: the scan leaves out faces nearly edge-on to the camera,
  // and at a plate's edge the nearest scan point can lie on the adjoining
  // face, whose normal disagrees.
  EXPECT_GE(r.explained, 0.9 * r.expected) << r.explained << " of " << r.expected;
  EXPECT_GT(r.score, 0.9);
  EXPECT_DOUBLE_EQ(r.visible_fraction, double(r.explained) / r.expected);
  ASSERT_FALSE(r.claimed.empty());
  for (std::uint32_t j : r.claimed) EXPECT_LT(j, s.surface) << "a clutter point is claimed";
  for (std::size_t i = 1; i < r.claimed.size(); ++i) EXPECT_LT(r.claimed[i - 1], r.claimed[i]) << "sorted, unique";
}

TEST(VerifyCloud, APoseShiftedBySeveralTolerancesScoresClearlyLower) {
  const CloudScan& s = Scan();
  const DetectConfig config;
  const double at_true = VerifyCloud(s.points, *s.tree, Bracket(), kTrue, config).score;
  // Four tolerances along each camera axis. Along the view the whole visible
  // side leaves the scan; across it the faces that lie along the shift still
  // meet the scan, those across it do not.
  const double d = 4 * Tolerance();
  for (const Vec3d& shift : {Vec3d(d, 0, 0), Vec3d(0, d, 0), Vec3d(0, 0, d), Vec3d(0, 0, -d)}) {
    Pose3d T = kTrue;
    T.translation() += shift;
    const VerifyResult r = VerifyCloud(s.points, *s.tree, Bracket(), T, config);
    EXPECT_LT(r.score, 0.5 * at_true) << "shifted by " << shift.transpose() << " mm: " << r.explained << " of "
                                      << r.expected << " explained";
    EXPECT_LT(r.score, config.min_score) << "shifted by " << shift.transpose() << " mm";
  }
}

TEST(VerifyCloud, ClutterAloneExplainsNothing) {
  const CloudScan& s = Scan();
  ScenePoints clutter;
  clutter.positions.assign(s.points.positions.begin() + std::ptrdiff_t(s.surface), s.points.positions.end());
  clutter.normals.assign(s.points.normals.begin() + std::ptrdiff_t(s.surface), s.points.normals.end());
  clutter.edge.assign(clutter.size(), 0);
  const SceneKdTree tree(clutter.positions);
  const VerifyResult r = VerifyCloud(clutter, tree, Bracket(), kTrue, DetectConfig{});
  EXPECT_EQ(r.explained, 0);
  EXPECT_EQ(r.score, 0);
  EXPECT_TRUE(r.claimed.empty());
}

// Starts 4-5 mm and 4-5 degrees off, about several axes: each converges to
// the true pose within half a millimetre and half a degree, fitting the
// scan to about its noise.
TEST(RefineIcpCloud, ConvergesFromAFewMillimetresAndDegreesOff) {
  const CloudScan& s = Scan();
  const DetectConfig config;
  const int expected = VerifyCloud(s.points, *s.tree, Bracket(), kTrue, config).expected;
  const std::vector<std::pair<Vec3d, Vec3d>> starts = {
      {Vec3d(1, 0, 0), Vec3d(4.5, 0, 0)},   {Vec3d(0, 1, 0), Vec3d(0, -4.5, 0)},
      {Vec3d(0, 0, 1), Vec3d(0, 0, 4.5)},   {Vec3d(1, 1, 0), Vec3d(-3, 3, 0)},
      {Vec3d(-1, 0, 1), Vec3d(2.5, 2.5, -2.5)}, {Vec3d(1, -1, 1), Vec3d(-2.5, -2.5, 2.5)}};
  for (std::size_t k = 0; k < starts.size(); ++k) {
    const Pose3d T0 = Perturbed(kTrue, starts[k].first, k % 2 ? 4.0 : 5.0, starts[k].second);
    const PoseError before = ComputePoseError(Bracket(), T0, kTrue);
    ASSERT_GT(before.translation_mm, 3.5) << "start " << k;
    ASSERT_GT(before.rotation_deg, 3.5) << "start " << k;
    const IcpResult r = RefineIcpCloud(s.points, *s.tree, Bracket(), T0, config);
    const PoseError e = ComputePoseError(Bracket(), r.T_camera_object, kTrue);
    EXPECT_LT(e.translation_mm, 0.5) << "start " << k;
    EXPECT_LT(e.rotation_deg, 0.5) << "start " << k;
    EXPECT_GT(r.rms_mm, 0) << "start " << k;
    EXPECT_LT(r.rms_mm, 0.5) << "start " << k << ": the scan's noise is 0.25 mm";
    EXPECT_GE(r.inliers, 0.8 * expected) << "start " << k;
    EXPECT_GE(r.iterations, 2) << "start " << k;
  }
}

TEST(RefineIcpCloud, StartedAtTheTruthItStaysThere) {
  const CloudScan& s = Scan();
  const IcpResult r = RefineIcpCloud(s.points, *s.tree, Bracket(), kTrue, DetectConfig{});
  const PoseError e = ComputePoseError(Bracket(), r.T_camera_object, kTrue);
  EXPECT_LT(e.translation_mm, 0.2);
  EXPECT_LT(e.rotation_deg, 0.2);
  EXPECT_LT(r.rms_mm, 0.5);
}

// With no scene point within its association distance (refine.max_distance_rel,
// three sampling steps) ICP has nothing to align with: it returns the start
// unchanged, no iteration run, no inlier and no fit error (-1), not an
// improvement.
TEST(RefineIcpCloud, WithNothingInReachItReturnsTheStartAndNoFit) {
  const CloudScan& s = Scan();
  Pose3d T0 = kTrue;
  T0.translation() += Vec3d(3 * Bracket().diameter, 0, 0);
  const IcpResult r = RefineIcpCloud(s.points, *s.tree, Bracket(), T0, DetectConfig{});
  EXPECT_TRUE(r.T_camera_object.isApprox(T0, 0));
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(r.inliers, 0);
  EXPECT_EQ(r.rms_mm, -1);
}

// Turned 90 degrees about the view, the start is beyond ICP's basin: it
// settles on a pose that is not the truth, and what it reports says so
// (fewer inliers than the true pose's fit, and a pose verification rejects).
TEST(RefineIcpCloud, BeyondItsBasinItReportsNoFitItDoesNotHave) {
  const CloudScan& s = Scan();
  const DetectConfig config;
  const IcpResult at_truth = RefineIcpCloud(s.points, *s.tree, Bracket(), kTrue, config);
  const Pose3d T0 = Perturbed(kTrue, Vec3d::UnitZ(), 90, Vec3d::Zero());
  const IcpResult r = RefineIcpCloud(s.points, *s.tree, Bracket(), T0, config);
  const PoseError e = ComputePoseError(Bracket(), r.T_camera_object, kTrue);
  ASSERT_TRUE(e.translation_mm > 2 || e.rotation_deg > 2)
      << "the start is inside the basin now (" << e.translation_mm << " mm, " << e.rotation_deg
      << " deg off): take one farther off";
  EXPECT_LT(r.inliers, 0.7 * at_truth.inliers) << r.inliers << " inliers, " << at_truth.inliers << " at the truth";
  EXPECT_LT(VerifyCloud(s.points, *s.tree, Bracket(), r.T_camera_object, config).score, config.min_score);
}

}  // namespace
}  // namespace binpick

// Pose error functions against hand-computed answers.
#include <gtest/gtest.h>

#include <random>

#include "core/error.hpp"
#include "core/render.hpp"
#include "eval/eval_test_util.hpp"
#include "eval/pose_error.hpp"

namespace binpick::eval {
namespace {

using testing::MakeBox;
using testing::MakeCylinder;
using testing::MakePose;
using testing::TestCamera;

const Pose3d kGt = MakePose(Vec3d(1, 2, 3), 0.7, Vec3d(10, -20, 800));

TEST(PoseError, IdentityGivesZeroErrors) {
  const TriangleMesh box = MakeBox(60, 40, 20);
  const auto syms = SymmetryTransformations(BopModelInfo{});
  EXPECT_DOUBLE_EQ(Add(kGt, kGt, box.vertices), 0.0);
  EXPECT_DOUBLE_EQ(Adi(kGt, kGt, box.vertices), 0.0);
  EXPECT_DOUBLE_EQ(Mssd(kGt, kGt, box.vertices, syms), 0.0);
  EXPECT_DOUBLE_EQ(Mspd(kGt, kGt, TestCamera(), box.vertices, syms), 0.0);
}

TEST(PoseError, TranslationOffsetGivesItsLengthForAddAndMssd) {
  const TriangleMesh box = MakeBox(60, 40, 20);
  const auto syms = SymmetryTransformations(BopModelInfo{});
  Pose3d est = kGt;
  est.translation() += Vec3d(3, 4, 12);  // length 13
  EXPECT_NEAR(Add(est, kGt, box.vertices), 13.0, 1e-9);
  EXPECT_NEAR(Mssd(est, kGt, box.vertices, syms), 13.0, 1e-9);
  // ADI <= ADD: each GT point has the shifted copy of itself at 13 mm or something nearer.
  EXPECT_LE(Adi(est, kGt, box.vertices), 13.0 + 1e-9);
  EXPECT_GT(Adi(est, kGt, box.vertices), 0.0);
}

TEST(PoseError, AdiMatchesBruteForceNearestNeighbour) {
  const TriangleMesh cyl = MakeCylinder(30, 50, 24);
  const Pose3d est = kGt * MakePose(Vec3d(0.3, -1, 0.2), 0.4, Vec3d(5, 1, -2));
  double sum = 0;
  for (const Vec3f& p : cyl.vertices) {
    double best = 1e300;
    for (const Vec3f& q : cyl.vertices) best = std::min(best, (kGt * p.cast<double>() - est * q.cast<double>()).norm());
    sum += best;
  }
  EXPECT_NEAR(Adi(est, kGt, cyl.vertices), sum / double(cyl.vertices.size()), 1e-9);
}

TEST(PoseError, ModelPointIndexGivesTheSameAdi) {
  const TriangleMesh cyl = MakeCylinder(30, 50, 40);
  const ModelPointIndex index(cyl.vertices);
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 1);
  for (int k = 0; k < 20; ++k) {
    const Pose3d est = kGt * MakePose(Vec3d(n(rng), n(rng), n(rng)), 0.3 * n(rng), Vec3d(n(rng), n(rng), n(rng)) * 5);
    EXPECT_NEAR(index.Adi(est, kGt), Adi(est, kGt, cyl.vertices), 1e-9);
  }
  // A rotation with drift (as in BOP files) takes the direct path.
  Pose3d drift = kGt;
  drift.linear() *= 1.002;
  EXPECT_DOUBLE_EQ(index.Adi(drift, kGt), Adi(drift, kGt, cyl.vertices));
}

TEST(PoseError, FlippedSymmetricBoxIsCorrectUnderMssdAndAdiButNotAdd) {
  // A box is symmetric under 180 deg about z; the flipped pose is equivalent.
  const TriangleMesh box = MakeBox(80, 40, 20);
  BopModelInfo info;
  info.diameter = std::sqrt(80.0 * 80 + 40 * 40 + 20 * 20);
  info.symmetries_discrete.push_back(MakePose(Vec3d::UnitZ(), M_PI, Vec3d::Zero()));
  const auto syms = SymmetryTransformations(info);
  ASSERT_EQ(syms.size(), 2u);
  const Pose3d est = kGt * MakePose(Vec3d::UnitZ(), M_PI, Vec3d::Zero());
  EXPECT_NEAR(Mssd(est, kGt, box.vertices, syms), 0.0, 1e-9);
  EXPECT_NEAR(Adi(est, kGt, box.vertices), 0.0, 1e-9);
  EXPECT_NEAR(Mspd(est, kGt, TestCamera(), box.vertices, syms), 0.0, 1e-6);
  // Without the symmetry, MSSD is the largest displacement: a corner moves by 2 * its xy radius.
  EXPECT_NEAR(Mssd(est, kGt, box.vertices, SymmetryTransformations(BopModelInfo{})), 2 * std::hypot(40.0, 20.0), 1e-6);
  EXPECT_GT(Add(est, kGt, box.vertices), 0.1 * info.diameter);
}

TEST(PoseError, ContinuousSymmetryIsDiscretisedAsTheToolkit) {
  BopModelInfo info;
  info.diameter = 100;
  info.symmetries_continuous.push_back({Vec3d(0, 0, 2), Vec3d(0, 0, 0)});
  EXPECT_EQ(SymmetryTransformations(info, 0.01).size(), 315u);  // ceil(pi / 0.01)
  info.symmetries_discrete.push_back(MakePose(Vec3d::UnitX(), M_PI, Vec3d::Zero()));
  EXPECT_EQ(SymmetryTransformations(info, 0.01).size(), 630u);

  // A cylinder turned by any angle about its axis: MSSD is at most the
  // discretisation error (r * step / 2 along the rim), ADD is large.
  const TriangleMesh cyl = MakeCylinder(40, 60, 90);
  BopModelInfo cyl_info;
  cyl_info.diameter = std::hypot(80.0, 60.0);
  cyl_info.symmetries_continuous.push_back({Vec3d::UnitZ(), Vec3d::Zero()});
  const auto syms = SymmetryTransformations(cyl_info);
  const Pose3d est = kGt * MakePose(Vec3d::UnitZ(), 1.234, Vec3d::Zero());
  EXPECT_LT(Mssd(est, kGt, cyl.vertices, syms), 40 * (2 * M_PI / 315) / 2 + 1e-6);
  EXPECT_GT(Add(est, kGt, cyl.vertices), 30.0);
}

TEST(PoseError, SymmetryOffsetMovesTheAxis) {
  // Symmetry axis through (10, 0, 0): a 180 deg turn maps the origin to (20, 0, 0).
  BopModelInfo info;
  info.symmetries_continuous.push_back({Vec3d::UnitZ(), Vec3d(10, 0, 0)});
  const auto syms = SymmetryTransformations(info, 0.01);
  bool found = false;
  for (const Pose3d& S : syms)
    if ((S * Vec3d::Zero() - Vec3d(20, 0, 0)).norm() < 0.2) found = true;
  EXPECT_TRUE(found);
  for (const Pose3d& S : syms) EXPECT_NEAR((S * Vec3d(10, 0, 5) - Vec3d(10, 0, 5)).norm(), 0.0, 1e-9);
}

TEST(PoseError, MspdOfAKnownPixelShift) {
  // A flat square at z = 1000 mm facing the camera: moving it 10 mm along x
  // shifts every projection by fx * 10 / 1000 = 5 px.
  std::vector<Vec3f> pts;
  for (int i = -5; i <= 5; ++i)
    for (int j = -5; j <= 5; ++j) pts.emplace_back(float(4 * i), float(4 * j), 0.f);
  const Pose3d gt = MakePose(Vec3d::UnitZ(), 0.3, Vec3d(0, 0, 1000));
  Pose3d est = gt;
  est.translation().x() += 10;
  const auto syms = SymmetryTransformations(BopModelInfo{});
  EXPECT_NEAR(Mspd(est, gt, TestCamera(), pts, syms), 5.0, 1e-9);
}

TEST(PoseError, SphereProjectionOverlap) {
  EXPECT_TRUE(SphereProjectionsOverlap(50, Vec3d(0, 0, 1000), Vec3d(60, 0, 1000)));
  EXPECT_FALSE(SphereProjectionsOverlap(50, Vec3d(0, 0, 1000), Vec3d(120, 0, 1000)));
  EXPECT_FALSE(SphereProjectionsOverlap(50, Vec3d(0, 0, 0), Vec3d(0, 0, 1000)));
}

TEST(Vsd, IdentityIsZeroAndOutOfImageIsOne) {
  const TriangleMesh box = MakeBox(60, 40, 30);
  const CameraIntrinsics K = TestCamera();
  const DepthImage scene = RenderModelDepth(box, kGt, K);
  VsdParams p;
  p.delta_mm = 15;
  p.taus = {0.05, 0.2, 0.5};
  p.diameter_mm = std::sqrt(60.0 * 60 + 40 * 40 + 30 * 30);
  for (double e : Vsd(kGt, kGt, scene, K, box, p)) EXPECT_EQ(e, 0.0);
  Pose3d away = kGt;
  away.translation().x() += 5000;  // projects far outside the image
  for (double e : Vsd(away, kGt, scene, K, box, p)) EXPECT_EQ(e, 1.0);
  // Both outside: nothing visible, error 1 by definition.
  for (double e : Vsd(away, away, scene, K, box, p)) EXPECT_EQ(e, 1.0);
}

TEST(Vsd, DepthOffsetIsBelowLargeTauAndAboveSmallTau) {
  // Pushing the estimate 8 mm further keeps it visible (8 < delta = 15 mm);
  // the pixel distances differ by ~8 mm, so tau = 20 mm accepts the overlap and
  // tau = 4 mm rejects it.
  const TriangleMesh box = MakeBox(60, 40, 30);
  const CameraIntrinsics K = TestCamera();
  const Pose3d gt = MakePose(Vec3d::UnitX(), 0.05, Vec3d(0, 0, 600));
  const DepthImage scene = RenderModelDepth(box, gt, K);
  Pose3d est = gt;
  est.translation().z() += 8;
  VsdParams p;
  p.delta_mm = 15;
  p.taus = {4, 20};
  p.normalized_by_diameter = false;
  const auto e = Vsd(est, gt, scene, K, box, p);
  EXPECT_GT(e[0], 0.9);
  EXPECT_LT(e[1], 0.1);
  EXPECT_GT(e[1], 0.0);  // the silhouettes differ slightly
}

TEST(Vsd, OcclusionIsExcludedFromTheVisibleSurface) {
  // An occluder in front of the left half of the image hides the left part of
  // the object: the GT visibility mask keeps only the right part.
  const TriangleMesh box = MakeBox(60, 60, 30);
  const CameraIntrinsics K = TestCamera();
  const Pose3d gt = MakePose(Vec3d::UnitZ(), 0.0, Vec3d(0, 0, 600));
  DepthImage scene = RenderModelDepth(box, gt, K);
  for (int v = 0; v < scene.height; ++v)
    for (int u = 0; u < K.cx; ++u) scene.at(u, v) = 300;  // a wall 300 mm in front, left half
  const Image<double> dist_test = DepthToDistance(scene, K);
  const Image<double> dist_gt = DepthToDistance(RenderModelDepth(box, gt, K), K);
  const Mask visib_gt = EstimateVisibMaskGt(dist_test, dist_gt, 15);
  int visible_left = 0, visible_right = 0;
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u)
      if (visib_gt.at(u, v)) ++(u < K.cx ? visible_left : visible_right);
  EXPECT_EQ(visible_left, 0);
  EXPECT_GT(visible_right, 100);
  // Missing depth counts as visible (bop19 mode).
  DepthImage holes = scene;
  for (float& d : holes.data) d = 0;
  const Mask visib_holes = EstimateVisibMaskGt(DepthToDistance(holes, K), dist_gt, 15);
  int n_holes = 0, n_model = 0;
  for (std::size_t i = 0; i < visib_holes.data.size(); ++i) {
    n_holes += visib_holes.data[i] ? 1 : 0;
    n_model += dist_gt.data[i] > 0 ? 1 : 0;
  }
  EXPECT_EQ(n_holes, n_model);
}

TEST(Vsd, RejectsMismatchedImages) {
  VsdParams p;
  p.taus = {0.1};
  p.diameter_mm = 10;
  EXPECT_THROW(VsdFromRenders(DepthImage(10, 10), DepthImage(11, 10), DepthImage(10, 10), TestCamera(), p), InputError);
  p.diameter_mm = 0;
  EXPECT_THROW(VsdFromRenders(DepthImage(10, 10), DepthImage(10, 10), DepthImage(10, 10), TestCamera(), p), InputError);
}

TEST(PoseError, RejectsEmptyModels) {
  const std::vector<Vec3f> none;
  EXPECT_THROW(Add(kGt, kGt, none), InputError);
  EXPECT_THROW(Adi(kGt, kGt, none), InputError);
  EXPECT_THROW(Mssd(kGt, kGt, none, {Pose3d::Identity()}), InputError);
  EXPECT_THROW(Mssd(kGt, kGt, MakeBox(1, 1, 1).vertices, {}), InputError);
}

}  // namespace
}  // namespace binpick::eval

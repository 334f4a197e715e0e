#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "model/sampling.hpp"
#include "model/symmetry.hpp"
#include "model/test_meshes.hpp"

using namespace binpick;
using namespace binpick::testing;

namespace {

struct Prepared {
  DenseSurface dense;
  PointCloud samples;
  SymmetrySurface surface;
  SymmetryConfig config;
};

// The training pipeline's sampling: step 4% of the diameter, dense at step / 4,
// tolerance 1% of the diameter.
std::unique_ptr<Prepared> Prepare(const TriangleMesh& m) {
  auto p = std::make_unique<Prepared>();
  const double d = ComputeMeshStats(m).diameter;
  const double step = 0.04 * d;
  p->dense = SampleSurfaceDense(m, step / 4, 1);
  p->samples = SubsampleUniform(p->dense.positions, p->dense.normals, step, 30.0 * M_PI / 180.0, 2);
  p->surface.dense_positions = &p->dense.positions;
  p->surface.dense_normals = &p->dense.normals;
  p->surface.dense_spacing = p->dense.spacing;
  p->surface.probe = &p->samples;
  p->surface.centre = SurfaceCentroid(m);
  p->config.tolerance_mm = 0.01 * d;
  p->config.threads = 2;
  return p;
}

// Oracle for a polyhedron: the rotation maps the vertex set onto itself.
bool MapsVerticesOntoVertices(const TriangleMesh& m, const Pose3d& T, double tol) {
  for (const Vec3f& v : m.vertices) {
    const Vec3d q = T * v.cast<double>();
    bool hit = false;
    for (const Vec3f& w : m.vertices) hit = hit || (w.cast<double>() - q).norm() < tol;
    if (!hit) return false;
  }
  return true;
}

}  // namespace

TEST(Symmetry, CubeHasTheRotationGroupOfOrder24) {
  TriangleMesh m = Cube(40);
  for (Vec3f& v : m.vertices) v += Vec3f(5, -3, 7);  // off-origin: axes must pass through the centroid
  const auto p = Prepare(m);
  const Symmetries s = DetectSymmetries(p->surface, p->config);
  EXPECT_TRUE(s.continuous.empty());
  ASSERT_EQ(s.discrete.size(), 23u);
  for (std::size_t i = 0; i < s.discrete.size(); ++i) {
    EXPECT_TRUE(IsRotation(s.discrete[i].linear(), 1e-6));
    EXPECT_TRUE(MapsVerticesOntoVertices(m, s.discrete[i], 0.05)) << "element " << i;
    EXPECT_GT(RotationAngle(s.discrete[i].linear(), Mat3d::Identity()), 0.1);
    for (std::size_t j = 0; j < i; ++j) EXPECT_GT(RotationAngle(s.discrete[i].linear(), s.discrete[j].linear()), 0.1);
  }
}

TEST(Symmetry, BoxWithDistinctSidesHasThreeHalfTurns) {
  const TriangleMesh m = Box(60, 40, 20);
  const auto p = Prepare(m);
  const Symmetries s = DetectSymmetries(p->surface, p->config);
  EXPECT_TRUE(s.continuous.empty());
  ASSERT_EQ(s.discrete.size(), 3u);
  for (const Pose3d& T : s.discrete) {
    EXPECT_NEAR(RotationAngle(T.linear(), Mat3d::Identity()), M_PI, 1e-3);
    EXPECT_TRUE(MapsVerticesOntoVertices(m, T, 0.05));
  }
}

TEST(Symmetry, CylinderIsContinuousAboutItsAxis) {
  TriangleMesh m = Cylinder(20, 50, 96);
  const auto p = Prepare(m);
  const Symmetries s = DetectSymmetries(p->surface, p->config);
  ASSERT_EQ(s.continuous.size(), 1u);
  EXPECT_GT(std::abs(s.continuous[0].axis.z()), 0.9999);
  EXPECT_LT(Vec3d(s.continuous[0].offset.x(), s.continuous[0].offset.y(), 0).norm(), 0.05);
  // The end-over-end flip remains, once (other flips equal it up to the continuous rotation).
  ASSERT_EQ(s.discrete.size(), 1u);
  const Eigen::AngleAxisd flip(s.discrete[0].linear());
  EXPECT_NEAR(flip.angle(), M_PI, 1e-3);
  EXPECT_LT(std::abs(flip.axis().z()), 0.02);  // within the 2 degree resolution
}

TEST(Symmetry, RingIsContinuous) {
  TriangleMesh m = Annulus(40, 25, 12, 128);
  for (Vec3f& v : m.vertices) v = Eigen::AngleAxisf(0.7f, Vec3f(1, 1, 0).normalized()) * v + Vec3f(10, 20, 30);
  const auto p = Prepare(m);
  const Symmetries s = DetectSymmetries(p->surface, p->config);
  ASSERT_EQ(s.continuous.size(), 1u);
  const Vec3d axis = (Eigen::AngleAxisd(0.7, Vec3d(1, 1, 0).normalized()) * Vec3d::UnitZ());
  EXPECT_GT(std::abs(s.continuous[0].axis.dot(axis)), 0.9999);
  // The offset lies on the true axis through (10, 20, 30).
  const Vec3d off = s.continuous[0].offset - Vec3d(10, 20, 30);
  EXPECT_LT((off - off.dot(axis) * axis).norm(), 0.1);
  EXPECT_EQ(s.discrete.size(), 1u);
}

TEST(Symmetry, BracketWithHoleHasNone) {
  const TriangleMesh m = LBracketWithHole();
  const auto p = Prepare(m);
  const Symmetries s = DetectSymmetries(p->surface, p->config);
  EXPECT_TRUE(s.continuous.empty());
  EXPECT_TRUE(s.discrete.empty());
}

// A hexagonal prism: 6-fold about z plus six half-turns (dihedral D6, order 12).
TEST(Symmetry, HexagonalPrismIsDihedral) {
  const TriangleMesh m = Cylinder(30, 20, 6);
  const auto p = Prepare(m);
  const Symmetries s = DetectSymmetries(p->surface, p->config);
  EXPECT_TRUE(s.continuous.empty());
  ASSERT_EQ(s.discrete.size(), 11u);
  for (const Pose3d& T : s.discrete) EXPECT_TRUE(MapsVerticesOntoVertices(m, T, 0.05));
}

TEST(Symmetry, ErrorOfIdentityIsZeroAndOfAWrongTurnIsLarge) {
  const TriangleMesh m = LBracketWithHole();
  const auto p = Prepare(m);
  const SymmetryError e0 = MeasureSymmetryError(p->surface, Pose3d::Identity(), p->config);
  EXPECT_LT(e0.mean_mm, 1e-3);
  EXPECT_EQ(e0.outlier_fraction, 0.0);
  const SymmetryError e1 = MeasureSymmetryError(p->surface, RotationAboutLine(Vec3d::UnitZ(), p->surface.centre, M_PI / 2), p->config);
  EXPECT_GT(e1.outlier_fraction, 0.1);
}

namespace {

// Is sample p the image of a kept sample under one of the symmetries, within
// `radius` mm and 30 deg? Continuous axes: every turn, sampled at 0.25 deg.
bool CoveredByAKeptSample(const PointCloud& c, const std::vector<std::uint8_t>& keep, std::size_t p,
                          const Symmetries& s, double radius) {
  std::vector<Pose3d> group = {Pose3d::Identity()};
  for (const Pose3d& T : s.discrete) group.push_back(T);
  if (!s.continuous.empty()) {
    std::vector<Pose3d> turned;
    for (const Pose3d& g : group)
      for (int k = 0; k < 1440; ++k)
        turned.push_back(RotationAboutLine(s.continuous[0].axis, s.continuous[0].offset, k * M_PI / 720) * g);
    group = std::move(turned);
  }
  const Vec3d q = c.positions[p].cast<double>(), nq = c.normals[p].cast<double>();
  for (std::size_t r = 0; r < c.size(); ++r) {
    if (!keep[r]) continue;
    for (const Pose3d& g : group)
      if ((g * c.positions[r].cast<double>() - q).norm() <= radius * 1.01 &&
          (g.linear() * c.normals[r].cast<double>()).dot(nq) >= std::cos(30.0 * M_PI / 180.0) - 1e-6)
        return true;
  }
  return false;
}

}  // namespace

// One PPF reference per orbit: a symmetric part keeps a fraction of its
// samples as references, and every sample left out is the image of a kept one.
TEST(Symmetry, OneReferencePerOrbitCoversEverySample) {
  struct Case {
    TriangleMesh mesh;
    double max_kept_fraction;
  };
  // The hexagonal prism's group has order 12 (an image lands within half a
  // step of a sample about a third of the time); the cylinder's orbits are circles.
  for (const Case& c : {Case{Cylinder(30, 20, 6), 0.3}, Case{Cylinder(20, 50, 96), 0.1}}) {
    const auto p = Prepare(c.mesh);
    const Symmetries s = DetectSymmetries(p->surface, p->config);
    const double radius = 0.5 * 0.04 * ComputeMeshStats(c.mesh).diameter;
    const std::vector<std::uint8_t> keep = SymmetryReferenceMask(p->samples, s, radius);
    ASSERT_EQ(keep.size(), p->samples.size());
    std::size_t kept = 0;
    for (std::uint8_t k : keep) kept += k;
    EXPECT_GT(kept, 0u);
    EXPECT_LT(double(kept), c.max_kept_fraction * double(p->samples.size())) << kept << " of " << p->samples.size();
    for (std::size_t i = 0; i < keep.size(); i += 7)
      if (!keep[i]) {
        EXPECT_TRUE(CoveredByAKeptSample(p->samples, keep, i, s, radius)) << i;
      }
  }
  // An asymmetric part keeps every sample; candidates limit the choice.
  const auto b = Prepare(LBracketWithHole());
  const std::vector<std::uint8_t> all = SymmetryReferenceMask(b->samples, {}, 1.0);
  EXPECT_EQ(std::size_t(std::count(all.begin(), all.end(), 1)), b->samples.size());
  std::vector<std::uint8_t> half(b->samples.size(), 0);
  for (std::size_t i = 0; i < half.size(); i += 2) half[i] = 1;
  EXPECT_EQ(SymmetryReferenceMask(b->samples, {}, 1.0, &half), half);
}

// Training on the simulator's built-in parts, whose symmetries are known
// analytically (sim::BuiltinSymmetries): the symmetry detector against those
// lists, what declared symmetries do to the PPF table, and the near-symmetries
// (FindNearSymmetries) training stores.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "model/sampling.hpp"
#include "model/symmetry.hpp"
#include "model/train.hpp"
#include "sim/parts.hpp"
#include "sim/simulate.hpp"
#include "sim/symmetry_oracle.hpp"

namespace binpick {
namespace {

using namespace sim::oracle;
using sim::BuiltinSimPart;
using sim::BuiltinSymmetries;
using sim::KnownSymmetries;
using sim::PartSymmetries;
using sim::SimPartType;

// A built-in part trained as `binpick train <name>` trains it: with its known symmetries.
PartModel Trained(const std::string& name) {
  TrainConfig tc;
  tc.threads = 2;
  const PartSymmetries known = BuiltinSymmetries(name);
  return TrainFromMesh(sim::MakeBuiltinPart(name), tc, name, {}, DeclaredSymmetries(known.discrete, known.continuous));
}

// The training's detector (DetectSymmetries, set up as TrainFromMesh does)
// finds the same group on every part but the tee. The tee's half turn is a
// true symmetry of the shape and of the mesh's surface (mean 0.04 mm,
// tests/sim/test_sim_symmetries.cpp), but the marching-tetrahedra mesh has
// noisy face normals (about 3 % of the run's outer samples are more than 30
// degrees off the true normal, and the triangulation is not itself
// symmetric), so about 6 % of the
// detector's probe points find no normal-compatible match under the turn,
// more than its 2 % allowance. The rod agrees although its flat is only 2 mm
// deep (under the 1.2 mm x 2 outlier distance): the flat is about 6 % of the
// surface, and turned about the axis its normals miss the cylinder's.
TEST(BuiltinPartModels, DetectorAgreesWithTheAnalyticListExceptOnTheMeshedTee) {
  for (const std::string& n : Names()) {
    const Part& part = GetPart(n);
    const MeshStats stats = ComputeMeshStats(part.mesh);
    const TrainConfig tc;
    const double step = tc.sampling_rel * stats.diameter;
    const DenseSurface dense = SampleSurfaceDense(part.mesh, std::min(step / 4.0, tc.grasps.cup_radius_mm / 6.0), tc.seed);
    const PointCloud probe = SubsampleUniform(dense.positions, dense.normals, step, 30.0 * kDeg, tc.seed + 1);
    SymmetrySurface surface;
    surface.dense_positions = &dense.positions;
    surface.dense_normals = &dense.normals;
    surface.dense_spacing = dense.spacing;
    surface.probe = &probe;
    surface.centre = part.centroid;
    SymmetryConfig config;
    config.tolerance_mm = tc.symmetry_tolerance_rel * stats.diameter;
    config.threads = 1;
    const Symmetries found = DetectSymmetries(surface, config);
    const PartSymmetries declared = BuiltinSymmetries(n);
    SCOPED_TRACE(::testing::Message() << n << ": detector finds " << found.discrete.size() << " discrete, "
                                      << found.continuous.size() << " continuous (tolerance " << config.tolerance_mm
                                      << " mm)");
    if (n == "tee") {
      ASSERT_EQ(declared.discrete.size(), 1u);
      const SymmetryError e = MeasureSymmetryError(surface, declared.discrete[0], config);
      EXPECT_LT(e.mean_mm, config.tolerance_mm / 4) << "tee: half turn, detector's mean " << e.mean_mm << " mm";
      EXPECT_GT(e.outlier_fraction, config.max_outlier_fraction)
          << "tee: half turn, outliers " << 100 * e.outlier_fraction << " %";
      EXPECT_TRUE(found.discrete.empty());
      EXPECT_TRUE(found.continuous.empty());
      SymmetryConfig lenient = config;
      lenient.max_outlier_fraction = 0.1;
      const Symmetries relaxed = DetectSymmetries(surface, lenient);
      ASSERT_EQ(relaxed.discrete.size(), 1u);
      // The same half turn, up to the detector's 2-degree axis resolution.
      const Eigen::AngleAxisd diff(declared.discrete[0].linear().transpose() * relaxed.discrete[0].linear());
      EXPECT_LT(diff.angle(), 2 * kDeg) << relaxed.discrete[0].matrix();
      continue;
    }
    EXPECT_EQ(found.discrete.size(), declared.discrete.size()) << n;
    EXPECT_EQ(found.continuous.size(), declared.continuous.size()) << n;
    // The detector's rotations are in the declared group (about radial axes
    // other than x for the ring's flip), up to its 2-degree resolution.
    for (const Pose3d& D : found.discrete) EXPECT_LT(part.Measure(D).mean_mm, kFitMeanMm) << n << "\n" << D.matrix();
    for (std::size_t i = 0; i < std::min(found.continuous.size(), declared.continuous.size()); ++i) {
      EXPECT_GT(std::abs(found.continuous[i].axis.normalized().dot(declared.continuous[i].axis)), 0.999) << n;
      EXPECT_LT((found.continuous[i].offset - declared.continuous[i].offset).cross(declared.continuous[i].axis).norm(), 0.1) << n;
    }
  }
}

// By default a continuous symmetry's orbits have one PPF reference each (a
// ring's table shrinks to its profile's), a discrete one's keep every sample
// (the tee's table below is the same as without its half turn).
TEST(BuiltinPartModels, ByDefaultOnlyAContinuousSymmetryThinsTheReferences) {
  const SimPartType ring = BuiltinSimPart("ring");
  const std::optional<PartSymmetries> known = KnownSymmetries(ring);
  ASSERT_TRUE(known);
  ASSERT_EQ(known->continuous.size(), 1u);
  const Symmetries declared = DeclaredSymmetries(known->discrete, known->continuous);
  TrainConfig tc;
  tc.threads = 2;
  ASSERT_EQ(tc.orbit_references, TrainConfig::OrbitReferences::kContinuous);
  const PartModel orbits = TrainFromMesh(ring.mesh, tc, "ring", {}, declared);
  tc.orbit_references = TrainConfig::OrbitReferences::kNone;
  const PartModel every = TrainFromMesh(ring.mesh, tc, "ring", {}, declared);
  ASSERT_EQ(orbits.samples.positions, every.samples.positions);
  EXPECT_LT(double(orbits.ppf.entries.size()), 0.1 * double(every.ppf.entries.size()));
  // Every kept entry is one of the full table's: the same pairs, fewer references.
  std::vector<std::uint8_t> is_ref(orbits.samples.size(), 0);
  for (const PpfEntry& e : orbits.ppf.entries) is_ref[e.model_point] = 1;
  std::size_t kept_of_every = 0;
  for (const PpfEntry& e : every.ppf.entries) kept_of_every += is_ref[e.model_point];
  EXPECT_EQ(kept_of_every, orbits.ppf.entries.size());
}

// What detection misses on the meshed tee, training takes when it is
// declared: the declared half turn passes training's own check (no warning).
TEST(BuiltinPartModels, TheTeeTrainsWithItsDeclaredHalfTurn) {
  const SimPartType tee = BuiltinSimPart("tee");
  const std::optional<PartSymmetries> known = KnownSymmetries(tee);
  ASSERT_TRUE(known);
  ASSERT_EQ(known->discrete.size(), 1u);
  TrainConfig tc;
  tc.threads = 2;
  const PartModel detected = TrainFromMesh(tee.mesh, tc, "tee");
  EXPECT_TRUE(detected.symmetries.discrete.empty());
  const PartModel declared = TrainFromMesh(tee.mesh, tc, "tee", {}, DeclaredSymmetries(known->discrete, known->continuous));
  ASSERT_EQ(declared.symmetries.discrete.size(), 1u);
  EXPECT_TRUE(declared.symmetries.discrete[0].isApprox(known->discrete[0]));
  EXPECT_TRUE(declared.warnings.empty()) << declared.warnings[0];
  // The rest of the model is the same as detection's.
  EXPECT_EQ(declared.samples.positions, detected.samples.positions);
  EXPECT_EQ(declared.ppf.entries.size(), detected.ppf.entries.size());
}

TEST(BuiltinPartModels, NearSymmetriesAreTheTurnsThatNearlyMapThePartOntoItself) {
  // The rod: end for end (its axis z reversed) and the rolls about the axis,
  // all off only at the collar and the 2 mm flat.
  const PartModel rod_model = Trained("rod");
  const std::vector<Pose3d>& rod = rod_model.near_symmetries;
  bool flip = false, roll = false;
  for (const Pose3d& S : rod) {
    const double z = (S.linear() * Vec3d::UnitZ()).z();
    flip |= z < -0.99;
    roll |= z > 0.99;
    // About a line through the surface centroid.
    EXPECT_LT((S * rod_model.surface_centroid - rod_model.surface_centroid).norm(), 1e-6);
  }
  EXPECT_TRUE(flip);
  EXPECT_TRUE(roll);
  // The disc: face down, once (any in-plane axis is the same reading under
  // its axial symmetry).
  const std::vector<Pose3d> disc = Trained("disc").near_symmetries;
  ASSERT_EQ(disc.size(), 1u);
  EXPECT_LT((disc[0].linear() * Vec3d::UnitZ()).z(), -0.99);
  // The tee (run along x, branch along +z, the half turn about z declared):
  // rolls about its run, whose axis the branch moves off the centroid. Each
  // keeps the run's axis in place.
  const PartModel tee = Trained("tee");
  ASSERT_FALSE(tee.near_symmetries.empty());
  for (const Pose3d& S : tee.near_symmetries) {
    EXPECT_GT(std::abs((S.linear() * Vec3d::UnitX()).x()), 0.99);
    const Vec3d on_axis = S * Vec3d::Zero();
    EXPECT_LT(std::hypot(on_axis.y(), on_axis.z()), tee.sampling_step) << on_axis.transpose();
  }
  // Every half and quarter turn of the ring and the card is a symmetry or
  // moves most of it.
  EXPECT_TRUE(Trained("ring").near_symmetries.empty());
  EXPECT_TRUE(Trained("card").near_symmetries.empty());
  // The bracket (base plate 60 x 40 x 4 in x-y at z = -15..-11, upright at
  // x = -30..-26): no turn of the whole part comes close, but its base plate,
  // the largest face with its back, maps onto itself under its three half
  // turns (its holes symmetric about both its axes but for their offset
  // along x). A view of mostly the plate cannot tell those readings apart by
  // the plate: each is one near-symmetry, about a line through the plate's
  // middle (x, y = 0, z = -13), whatever it does to the upright.
  const PartModel bracket = Trained("bracket");
  ASSERT_EQ(bracket.near_symmetries.size(), 3u);
  bool about[3] = {false, false, false};
  for (const Pose3d& S : bracket.near_symmetries) {
    const Eigen::AngleAxisd aa(S.linear());
    EXPECT_NEAR(aa.angle(), M_PI, 0.05);
    int k = 0;
    aa.axis().cwiseAbs().maxCoeff(&k);
    EXPECT_GT(std::abs(aa.axis()[k]), 0.99) << aa.axis().transpose();
    about[k] = true;
    // The plate's middle stays within a sampling step of itself.
    const Vec3d middle(0, 0, -13);
    EXPECT_LT((S * middle - middle).norm(), 1.5 * bracket.sampling_step) << (S * middle).transpose();
  }
  EXPECT_TRUE(about[0] && about[1] && about[2]);
}

}  // namespace
}  // namespace binpick

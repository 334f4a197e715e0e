#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "io/model_file.hpp"
#include "model/sampling.hpp"
#include "model/symmetry.hpp"
#include "model/test_meshes.hpp"
#include "model/train.hpp"

using namespace binpick;
using namespace binpick::testing;

namespace {
TrainConfig Fast() {
  TrainConfig c;
  c.sampling_rel = 0.06;
  c.view_count = 60;
  return c;
}
}  // namespace

TEST(Train, MeshModelIsCompleteAndInTheMeshFrame) {
  TriangleMesh mesh = LBracketWithHole();
  std::vector<std::string> stages;
  const PartModel m = TrainFromMesh(mesh, Fast(), "bracket", [&](double, std::string_view s) { stages.emplace_back(s); });
  EXPECT_EQ(m.name, "bracket");
  EXPECT_NEAR(m.diameter, ComputeMeshStats(mesh).diameter, 1e-6);
  EXPECT_NEAR(m.sampling_step, 0.06 * m.diameter, 1e-9);
  EXPECT_EQ(m.bbox_min, Vec3f(0, 0, 0));  // not re-centred
  EXPECT_EQ(m.bbox_size, Vec3f(60, 50, 40));
  EXPECT_TRUE(m.warnings.empty());
  ASSERT_GT(m.samples.size(), 100u);
  EXPECT_EQ(m.views.view_dirs.size(), 60u);
  EXPECT_EQ(m.ppf.offsets.size(), std::size_t(m.ppf.quantizer.KeyCount()) + 1);
  EXPECT_GT(m.ppf.entries.size(), m.samples.size() * 10);
  EXPECT_LT(m.ppf.entries.size(), m.samples.size() * (m.samples.size() - 1));  // co-visibility removed some
  EXPECT_TRUE(m.symmetries.discrete.empty());
  EXPECT_TRUE(m.symmetries.continuous.empty());
  EXPECT_FALSE(m.grasps.suction.empty());
  EXPECT_FALSE(m.grasps.user_defined);
  EXPECT_FALSE(stages.empty());
  // Nearly every sample is seen from some view (a few deep in the concave
  // corner or the hole may be hidden from all 60).
  std::vector<bool> seen(m.samples.size(), false);
  for (const auto& v : m.views.visible)
    for (std::uint32_t i : v) seen[i] = true;
  EXPECT_LE(double(std::count(seen.begin(), seen.end(), false)), 0.01 * double(m.samples.size()));
}

TEST(Train, ThreadCountDoesNotChangeTheFile) {
  TrainConfig c = Fast();
  c.threads = 1;
  const std::string one = io::SerializeModel(TrainFromMesh(Annulus(30, 18, 12, 48), c, "ring"));
  c.threads = 2;
  const std::string two = io::SerializeModel(TrainFromMesh(Annulus(30, 18, 12, 48), c, "ring"));
  EXPECT_TRUE(one == two);
}

TEST(Train, InwardMeshIsRepairedAndWarned) {
  TriangleMesh mesh = Box(40, 30, 20);
  for (Vec3i& f : mesh.faces) std::swap(f[1], f[2]);
  const PartModel m = TrainFromMesh(mesh, Fast(), "inside-out");
  ASSERT_FALSE(m.warnings.empty());
  EXPECT_NE(m.warnings[0].find("inward"), std::string::npos);
  for (std::size_t i = 0; i < m.samples.size(); ++i)
    EXPECT_GT(m.samples.normals[i].dot(m.samples.positions[i]), 0.0f) << "normal " << i << " points inward";
}

TEST(Train, TinyModelIsWarnedAsProbablyMetres) {
  const PartModel m = TrainFromMesh(Box(0.1f, 0.06f, 0.04f), Fast(), "metres");
  bool warned = false;
  for (const auto& w : m.warnings) warned = warned || w.find("--unit m") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(Train, BadInputIsRefused) {
  EXPECT_THROW(TrainFromMesh(TriangleMesh{}, Fast(), "empty.ply"), InputError);
  TriangleMesh bad = Box(10, 10, 10);
  bad.faces[0][1] = 99;
  EXPECT_THROW(TrainFromMesh(bad, Fast(), "bad.ply"), InputError);
  TrainConfig c = Fast();
  c.sampling_rel = 0;
  EXPECT_THROW(TrainFromMesh(Box(10, 10, 10), c, "box"), UsageError);
  EXPECT_THROW(TrainFromCloud(PointCloud{}, Fast(), "empty.pcd"), InputError);
}

// A scanned segment: points of one side of a box seen by a camera at the
// origin looking along +z (no normals given) — normals come out facing the camera.
TEST(Train, CloudModelEstimatesNormalsTowardsTheSensor) {
  TriangleMesh box = Box(60, 40, 30);
  for (Vec3f& v : box.vertices) v += Vec3f(0, 0, 500);
  const DenseSurface d = SampleSurfaceDense(box, 1.0, 5);
  PointCloud scan;
  for (std::size_t i = 0; i < d.positions.size(); ++i)
    if (d.normals[i].z() < -0.5f) scan.positions.push_back(d.positions[i]);  // the face towards the camera
  scan.width = int(scan.size());
  scan.height = 1;
  const PartModel m = TrainFromCloud(scan, Fast(), "scan");
  ASSERT_GT(m.samples.size(), 30u);
  EXPECT_TRUE(m.mesh.faces.empty());
  for (const Vec3f& n : m.samples.normals) EXPECT_LT(n.z(), -0.99f);
  EXPECT_GT(m.ppf.entries.size(), 0u);
  const PartModel back = io::ParseModel(io::SerializeModel(m), "scan.bpm");
  EXPECT_EQ(back.samples.positions, m.samples.positions);
}

// Declared symmetries (BOP models_info.json's, a built-in part's) replace the
// detected ones; each is measured against the surface, and one that does not
// map it onto itself is kept but reported.
TEST(Train, DeclaredSymmetriesReplaceTheDetectedOnesAndAreChecked) {
  const TriangleMesh bracket = LBracketWithHole();  // asymmetric: nothing detected
  const Vec3d centre = TrainFromMesh(bracket, Fast(), "bracket").surface_centroid;
  Symmetries half_turn;
  half_turn.discrete.push_back(RotationAboutLine(Vec3d::UnitZ(), centre, M_PI));
  const PartModel wrong = TrainFromMesh(bracket, Fast(), "bracket", {}, half_turn);
  ASSERT_EQ(wrong.symmetries.discrete.size(), 1u);  // the user said so
  EXPECT_TRUE(wrong.symmetries.discrete[0].isApprox(half_turn.discrete[0]));
  ASSERT_EQ(wrong.warnings.size(), 1u);
  EXPECT_NE(wrong.warnings[0].find("declared symmetry 180 deg about (0.00, 0.00, 1.00) does not map the surface"),
            std::string::npos)
      << wrong.warnings[0];

  // A box 60 x 40 x 30 centred at the origin: its three half turns are true.
  const TriangleMesh box = Box(60, 40, 30);
  Symmetries d2;
  const Vec3d axes[] = {Vec3d::UnitX(), Vec3d::UnitY(), Vec3d::UnitZ()};
  for (const Vec3d& axis : axes) d2.discrete.push_back(RotationAboutLine(axis, Vec3d::Zero(), M_PI));
  const PartModel right = TrainFromMesh(box, Fast(), "box", {}, d2);
  EXPECT_EQ(right.symmetries.discrete.size(), 3u);
  EXPECT_TRUE(right.warnings.empty()) << right.warnings[0];
  // Declared asymmetric: nothing, although the box has three.
  EXPECT_EQ(TrainFromMesh(box, Fast(), "box").symmetries.discrete.size(), 3u);
  const PartModel none = TrainFromMesh(box, Fast(), "box", {}, Symmetries{});
  EXPECT_TRUE(none.symmetries.discrete.empty());
  EXPECT_TRUE(none.symmetries.continuous.empty());

  // A continuous axis that is not one: every turn is checked (the first misfit reported).
  Symmetries spin;
  spin.continuous.push_back({Vec3d::UnitZ(), Vec3d::Zero()});
  const PartModel spun = TrainFromMesh(box, Fast(), "box", {}, spin);
  ASSERT_EQ(spun.warnings.size(), 1u);
  EXPECT_NE(spun.warnings[0].find("every turn about the axis"), std::string::npos) << spun.warnings[0];

  Symmetries bad;
  bad.discrete.push_back(Pose3d::Identity());
  bad.discrete[0].linear() = Mat3d::Identity() * 2.0;
  EXPECT_THROW(TrainFromMesh(box, Fast(), "box", {}, bad), UsageError);
  Symmetries no_axis;
  no_axis.continuous.push_back({Vec3d::Zero(), Vec3d::Zero()});
  EXPECT_THROW(TrainFromMesh(box, Fast(), "box", {}, no_axis), UsageError);
}

// Settled piles: at rest, inside the bin, little interpenetration; determinism;
// RemoveAndSettle.
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "sim/simulate.hpp"

namespace binpick::sim {
namespace {

SimConfig SmallBin(const std::string& part, int count, std::uint64_t seed) {
  SimConfig c;
  c.bin.inner_size_mm = Vec3d(250, 200, 150);
  c.parts.push_back({BuiltinSimPart(part), count});
  c.seed = seed;
  return c;
}

// Tolerance on interpenetration between convex pieces after settling (mm).
constexpr double kPenetrationTolMm = 1.0;

void ExpectSettled(const SimBin& b) {
  EXPECT_TRUE(b.at_rest);
  EXPECT_LT(b.max_penetration_mm, kPenetrationTolMm);
  for (const SimInstance& s : b.instances) {
    const Vec3d p = s.T_world_object.translation();
    EXPECT_LE(std::abs(p.x()), b.bin.inner_size_mm.x() / 2);
    EXPECT_LE(std::abs(p.y()), b.bin.inner_size_mm.y() / 2);
    EXPECT_GT(p.z(), -kPenetrationTolMm);
    EXPECT_TRUE(IsRotation(s.T_world_object.linear()));
    // Every vertex above the floor (within the tolerance).
    for (const Vec3f& v : b.types[s.type].mesh.vertices) ASSERT_GT((s.T_world_object * v.cast<double>()).z(), -kPenetrationTolMm);
  }
}

TEST(Physics, MixedPileSettlesInsideTheBin) {
  SimConfig c = SmallBin("bracket", 4, 3);
  c.parts.push_back({BuiltinSimPart("ring"), 2});
  c.parts.push_back({BuiltinSimPart("card"), 2});
  const SimBin b = SimulateBin(c);
  EXPECT_EQ(b.requested, 8);
  EXPECT_EQ(int(b.instances.size()) + b.removed_outside, 8);
  EXPECT_GE(b.instances.size(), 7u);
  ExpectSettled(b);
}

TEST(Physics, SameSeedSameBinDifferentSeedDifferentBin) {
  const SimBin a = SimulateBin(SmallBin("tee", 6, 11));
  const SimBin b = SimulateBin(SmallBin("tee", 6, 11));
  const SimBin c = SimulateBin(SmallBin("tee", 6, 12));
  ASSERT_EQ(a.instances.size(), b.instances.size());
  for (std::size_t i = 0; i < a.instances.size(); ++i)
    EXPECT_EQ(a.instances[i].T_world_object.matrix(), b.instances[i].T_world_object.matrix());
  EXPECT_NE(a.instances[0].T_world_object.matrix(), c.instances[0].T_world_object.matrix());
}

TEST(Physics, RemoveAndSettleTakesOnePartOut) {
  BinSimulation sim(SmallBin("disc", 6, 5));
  const std::size_t n = sim.bin().instances.size();
  ASSERT_GE(n, 5u);
  // Remove the top-most part (as a pick would): the others should barely move.
  int top = 0;
  for (int i = 0; i < int(n); ++i)
    if (sim.bin().instances[i].T_world_object.translation().z() > sim.bin().instances[top].T_world_object.translation().z()) top = i;
  sim.RemoveAndSettle(top);
  EXPECT_EQ(sim.bin().instances.size() + std::size_t(sim.bin().removed_outside), n - 1);
  ExpectSettled(sim.bin());
  EXPECT_THROW(sim.RemoveAndSettle(100), UsageError);
}

// A stir tosses the parts: the pile settles again, inside the bin, with the
// parts turned (a third of them at least, by more than 20 deg); the same seed
// gives the same pile.
TEST(Physics, StirAndSettleTurnsThePartsOver) {
  BinSimulation a(SmallBin("bracket", 6, 7)), b(SmallBin("bracket", 6, 7));
  const SimBin before = a.bin();
  a.StirAndSettle(99);
  b.StirAndSettle(99);
  ExpectSettled(a.bin());
  ASSERT_EQ(a.bin().instances.size(), before.instances.size());  // a toss of about 33 mm leaves none outside
  ASSERT_EQ(a.bin().instances.size(), b.bin().instances.size());
  int turned = 0;
  for (std::size_t i = 0; i < a.bin().instances.size(); ++i) {
    EXPECT_EQ(a.bin().instances[i].T_world_object.matrix(), b.bin().instances[i].T_world_object.matrix());
    const Mat3d R = before.instances[i].T_world_object.linear().transpose() * a.bin().instances[i].T_world_object.linear();
    turned += Eigen::AngleAxisd(R).angle() > 20.0 * M_PI / 180.0;
  }
  EXPECT_GE(3 * turned, int(a.bin().instances.size()))
      << turned << " of " << a.bin().instances.size() << " parts turned by more than 20 deg";
}

TEST(Physics, PartLargerThanTheBinIsRejected) {
  SimConfig c = SmallBin("rod", 1, 1);
  c.bin.inner_size_mm = Vec3d(100, 100, 100);
  try {
    SimulateBin(c);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("does not fit"), std::string::npos);
  }
}

TEST(Physics, OpenOrFlatUserMeshes) {
  TriangleMesh flat;
  flat.vertices = {Vec3f(0, 0, 0), Vec3f(10, 0, 0), Vec3f(0, 10, 0)};
  flat.faces = {Vec3i(0, 1, 2)};
  EXPECT_THROW(MeshSimPart(flat, "flat.ply", nullptr), InputError);
  EXPECT_THROW(MeshSimPart(TriangleMesh{}, "empty.ply", nullptr), InputError);
}

}  // namespace
}  // namespace binpick::sim

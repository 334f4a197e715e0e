// Every built-in part is a closed, outward-wound mesh of the documented size.
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "sim/collision.hpp"
#include "sim/mesh_builders.hpp"
#include "sim/parts.hpp"

namespace binpick::sim {
namespace {

TEST(Parts, AtLeastSixBuiltinsAllWatertightWithPositiveVolume) {
  const auto parts = BuiltinParts();
  ASSERT_GE(parts.size(), 6u);
  for (const auto& p : parts) {
    SCOPED_TRACE(p.name);
    EXPECT_TRUE(IsBuiltinPart(p.name));
    const TriangleMesh m = MakeBuiltinPart(p.name);
    const MeshStats s = ComputeMeshStats(m);
    EXPECT_TRUE(s.closed);
    EXPECT_GT(s.signed_volume, 0);
    EXPECT_EQ(s.degenerate_faces, 0u);
    EXPECT_GT(s.diameter, 50);
    EXPECT_LT(s.diameter, 150);
    EXPECT_FALSE(BuiltinCollisionShape(p.name).pieces.empty());
  }
}

TEST(Parts, DocumentedSizes) {
  auto extent = [](const std::string& n) {
    const MeshStats s = ComputeMeshStats(MakeBuiltinPart(n));
    return Vec3f(s.max_corner - s.min_corner);
  };
  EXPECT_NEAR(extent("bracket").x(), 60, 1.5);
  EXPECT_NEAR(extent("bracket").y(), 40, 1.5);
  EXPECT_NEAR(extent("bracket").z(), 30, 1.5);
  EXPECT_NEAR(extent("ring").x(), 80, 0.1);
  EXPECT_NEAR(extent("card").x(), 85, 1e-3);
  EXPECT_NEAR(extent("card").z(), 2, 1e-3);
  EXPECT_NEAR(extent("rod").z(), 120, 1e-3);
  EXPECT_NEAR(extent("disc").x(), 70, 0.1);
  // The rod's flat: nothing beyond x = 4 mm in z = -55..-20.
  for (const Vec3f& v : MakeBuiltinPart("rod").vertices)
    if (v.z() >= -55 && v.z() <= -20) {
      EXPECT_LE(v.x(), 4.f + 1e-5f);
    }
}

TEST(Parts, LatheAndBoxVolumesMatchTheFormulae) {
  // Annulus volume pi (R^2 - r^2) h, polygonised with 96 segments.
  const double ring = ComputeMeshStats(MakeBuiltinPart("ring")).signed_volume;
  const double exact = M_PI * (40.0 * 40 - 30.0 * 30) * 8;
  EXPECT_NEAR(ring, exact, 0.005 * exact);
  EXPECT_NEAR(ComputeMeshStats(MakeBox(Vec3f(2, 3, 4))).signed_volume, 24.0, 1e-4);
}

TEST(Parts, SdfMeshOfASphereIsClosedAndAccurate) {
  const TriangleMesh m = MeshFromSdf([](const Vec3f& p) { return p.norm() - 10.f; }, Vec3f::Constant(-12), Vec3f::Constant(12), 0.7f);
  const MeshStats s = ComputeMeshStats(m);
  EXPECT_TRUE(s.closed);
  EXPECT_NEAR(s.signed_volume, 4.0 / 3.0 * M_PI * 1000, 0.03 * 4.0 / 3.0 * M_PI * 1000);
  for (const Vec3f& v : m.vertices) EXPECT_NEAR(v.norm(), 10.f, 0.1f);
}

TEST(Parts, UnknownNameListsTheKnownOnes) {
  try {
    MakeBuiltinPart("sprocket");
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("sprocket"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("bracket"), std::string::npos);
  }
}

}  // namespace
}  // namespace binpick::sim

// --cad-mismatch's part as made (sim/cad_mismatch.hpp): within its bounds,
// waved and with its detail where it was drawn, the same for the same seed,
// and the CAD itself untouched.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.hpp"
#include "core/mesh.hpp"
#include "sim/cad_mismatch.hpp"
#include "sim/mesh_builders.hpp"

namespace binpick::sim {
namespace {

// A 60 x 40 x 20 mm block (12 triangles: the shape terms need the subdivision)
// and the distance of a point to its surface.
const Vec3f kHalf(30, 20, 10);
SimPartType Block() {
  std::string warning;
  return MeshSimPart(MakeBox(2 * kHalf), "block", &warning);
}
double DistanceToSurface(const Vec3d& p) { return std::abs(SdfBox(p.cast<float>(), Vec3f::Zero(), kHalf)); }

TEST(CadMismatch, ThePartIsWavedScaledAndCarriesItsDetailWithinTheBounds) {
  const SimPartType cad = Block();
  const double pct = 3, R = cad.radius_mm;
  std::mt19937_64 rng(11);
  const CadMismatch m = DrawCadMismatch(cad, pct, rng);
  ASSERT_FALSE(m.Exact());
  EXPECT_LE(std::abs(m.scale - 1), 0.03);
  ASSERT_EQ(m.waves.size(), 3u);
  for (const SurfaceWave& w : m.waves) {
    const double wavelength = 2 * M_PI / w.wave_vector.norm();
    EXPECT_GE(wavelength, 2 * R - 1e-9);
    EXPECT_LE(wavelength, 4 * R + 1e-9);
    EXPECT_NEAR(w.displacement.norm(), 0.01 * pct * R / 4, 1e-9);
  }
  ASSERT_EQ(m.details.size(), 1u);
  const SurfaceDetail& d = m.details[0];
  EXPECT_NEAR(d.radius_mm, 0.1 * R, 1e-9);
  EXPECT_GE(std::abs(d.height_mm), 0.01 * pct * R - 1e-9);
  EXPECT_LE(std::abs(d.height_mm), 0.02 * pct * R + 1e-9);
  EXPECT_LT(DistanceToSurface(d.centre), 1e-3) << "the detail sits on the CAD surface";

  const SimPartType made = MismatchedSimPart(cad, m);
  EXPECT_EQ(made.name, cad.name);
  EXPECT_GT(made.mesh.faces.size(), cad.mesh.faces.size());
  EXPECT_TRUE(ComputeMeshStats(made.mesh).closed == ComputeMeshStats(cad.mesh).closed);
  // Undo the scale: every vertex lies within the field's bound of the CAD
  // surface, and the detail's centre moved by about its height.
  const double bound = 3 * 0.01 * pct * R / 4 + std::abs(d.height_mm);
  double largest = 0;
  for (const Vec3f& v : made.mesh.vertices) {
    const double dist = DistanceToSurface(v.cast<double>() / m.scale);
    EXPECT_LE(dist, bound + 0.05);
    largest = std::max(largest, dist);
  }
  EXPECT_GT(largest, 0.5 * std::abs(d.height_mm)) << "the part must differ from its CAD";
  const Vec3d moved = d.centre + MismatchDisplacement(m, d.centre);
  const Vec3d waves_only = MismatchDisplacement(CadMismatch{1, m.waves, {}}, d.centre);
  EXPECT_NEAR((moved - d.centre - waves_only).dot(d.normal), d.height_mm, 1e-9);

  // The same draw gives the same part; pct 0 is the CAD exactly.
  std::mt19937_64 again(11);
  const SimPartType twice = MismatchedSimPart(cad, DrawCadMismatch(cad, pct, again));
  ASSERT_EQ(twice.mesh.vertices.size(), made.mesh.vertices.size());
  for (std::size_t i = 0; i < made.mesh.vertices.size(); ++i) EXPECT_EQ(twice.mesh.vertices[i], made.mesh.vertices[i]);
  std::mt19937_64 none(11);
  const CadMismatch exact = DrawCadMismatch(cad, 0, none);
  EXPECT_TRUE(exact.Exact());
  EXPECT_EQ(MismatchedSimPart(cad, exact).mesh.vertices, cad.mesh.vertices);
  EXPECT_THROW(DrawCadMismatch(cad, 50, none), InputError);
}

}  // namespace
}  // namespace binpick::sim

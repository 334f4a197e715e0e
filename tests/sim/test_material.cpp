// The parts' material as the depth sensor sees it (sim/material.hpp): one
// rod lying on the floor of a bin under the Zivid preset, its clean depth
// changed by each material, against the rendered normals and instance ids.
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"
#include "sim/material.hpp"
#include "sim/noise.hpp"
#include "sim/simulate.hpp"

namespace binpick::sim {
namespace {

struct RodScene {
  CameraPreset cam = FindCameraPreset("zivid-1944x1200");
  SceneImage image;
  RodScene() {
    SimConfig c;
    c.bin.inner_size_mm = Vec3d(200, 160, 60);
    c.parts.push_back({BuiltinSimPart("rod"), 1});
    c.seed = 3;
    const SimBin bin = SimulateBin(c);
    std::mt19937_64 rng(1);
    cam.K = cam.K.Scaled(cam.K.width / 2, cam.K.height / 2);  // 0.5 mm pixels at 700 mm: fast enough
    image = RenderSceneImage(bin, TopDownCameraPose(cam.mounting_distance_mm, 0, rng).inverse(), cam.K);
  }
};

const RodScene& Rod() {
  static const RodScene s;
  return s;
}

// Pixels of the rod whose incidence angle lies in [lo, hi) degrees, and how many of them lost their depth.
struct Count {
  int n = 0, dropped = 0;
  double Fraction() const { return n ? double(dropped) / n : 0.0; }
};
Count DroppedAt(const SceneImage& image, const DepthImage& d, const CameraIntrinsics& K, double lo, double hi) {
  Count c;
  for (int v = 0; v < d.height; ++v)
    for (int u = 0; u < d.width; ++u) {
      const std::size_t i = std::size_t(v) * std::size_t(d.width) + std::size_t(u);
      if (image.instance.data[i] != 0 || !(image.depth.data[i] > 0)) continue;
      const double th = IncidenceAngle(K, u, v, image.normals.data[i]) * 180 / M_PI;
      if (th < lo || th >= hi) continue;
      ++c.n;
      c.dropped += !(d.data[i] > 0);
    }
  return c;
}

TEST(Material, MatteChangesNothingAndDrawsNothing) {
  const RodScene& s = Rod();
  std::mt19937_64 a(5), b(5);
  EXPECT_EQ(ApplyMaterial(s.image.depth, s.image, s.cam.K, MaterialResponseFor(Material::kMatte), a).data, s.image.depth.data);
  EXPECT_EQ(a(), b());
  EXPECT_EQ(ParseMaterial("metal"), Material::kMetal);
  EXPECT_THROW(ParseMaterial("chrome"), UsageError);
}

// Metal: no depth where the rod faces the camera (its top line: the streak
// along a shiny cylinder's axis), its sides lost from 50 deg on, where a
// matte rod keeps them; the floor beside it read raised towards it, the
// floor far from it untouched. Deterministic for a seed.
TEST(Material, MetalDropsTheHighlightAndTheGrazingSidesAndRaisesTheFloorBesideThePart) {
  const RodScene& s = Rod();
  const MaterialResponse metal = MaterialResponseFor(Material::kMetal);
  std::mt19937_64 rng(11), again(11);
  const DepthImage m = ApplyMaterial(s.image.depth, s.image, s.cam.K, metal, rng);
  EXPECT_EQ(ApplyMaterial(s.image.depth, s.image, s.cam.K, metal, again).data, m.data);

  const Count top = DroppedAt(s.image, m, s.cam.K, 0, 8);
  ASSERT_GT(top.n, 50);
  EXPECT_GT(top.Fraction(), 0.7);
  const Count mid = DroppedAt(s.image, m, s.cam.K, 20, 40);
  ASSERT_GT(mid.n, 50);
  EXPECT_LT(mid.Fraction(), 0.02);
  const Count sides = DroppedAt(s.image, m, s.cam.K, 60, 70);
  ASSERT_GT(sides.n, 20);
  EXPECT_GT(sides.Fraction(), 0.3);
  EXPECT_EQ(DroppedAt(s.image, s.image.depth, s.cam.K, 60, 70).dropped, 0);  // matte keeps them

  // The floor: raised within a few mm of the rod's outline, untouched 30 mm away.
  const int W = m.width, H = m.height;
  const double px_mm = s.cam.mounting_distance_mm / s.cam.K.fx;
  double raise_near = 0;
  int near = 0, far_changed = 0, far = 0;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const std::size_t i = std::size_t(v) * std::size_t(W) + std::size_t(u);
      if (s.image.instance.data[i] != -2 || !(s.image.depth.data[i] > 0)) continue;
      double d2 = 1e30;
      const int r = int(std::ceil(40 / px_mm));
      for (int y = std::max(0, v - r); y <= std::min(H - 1, v + r); y += 1)
        for (int x = std::max(0, u - r); x <= std::min(W - 1, u + r); x += 1)
          if (s.image.instance.data[std::size_t(y) * std::size_t(W) + std::size_t(x)] == 0)
            d2 = std::min(d2, double((x - u) * (x - u) + (y - v) * (y - v)));
      const double d_mm = std::sqrt(d2) * px_mm;
      if (d_mm < 3) raise_near += s.image.depth.data[i] - m.data[i], ++near;
      if (d_mm > 30 && d_mm < 40) far_changed += m.data[i] != s.image.depth.data[i], ++far;
    }
  ASSERT_GT(near, 50);
  ASSERT_GT(far, 50);
  EXPECT_GT(raise_near / near, 1.0) << "the floor beside the rod is not raised";
  EXPECT_EQ(far_changed, 0);
}

// Plastic: the rod's surface read half a mm deep, the floor unchanged.
TEST(Material, PlasticReadsThePartDeeperAndLeavesTheBin) {
  const RodScene& s = Rod();
  std::mt19937_64 rng(2);
  const DepthImage p = ApplyMaterial(s.image.depth, s.image, s.cam.K, MaterialResponseFor(Material::kPlastic), rng);
  double deeper = 0;
  int n = 0, bin_changed = 0;
  for (std::size_t i = 0; i < p.data.size(); ++i) {
    if (!(s.image.depth.data[i] > 0)) continue;
    if (s.image.instance.data[i] == 0) deeper += p.data[i] - s.image.depth.data[i], ++n;
    if (s.image.instance.data[i] == -2) bin_changed += p.data[i] != s.image.depth.data[i];
  }
  ASSERT_GT(n, 100);
  EXPECT_NEAR(deeper / n, 0.5, 0.15);
  EXPECT_EQ(bin_changed, 0);
}

}  // namespace
}  // namespace binpick::sim

// EstimateDepthNoise against depth images of known noise.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/depth_noise.hpp"

namespace binpick {
namespace {

// A tilted plane at about 800 mm with raised boxes (30 mm depth steps), noise
// of `sigma` and values rounded to `step` (0 = continuous).
DepthImage Plane(double sigma, double step, std::uint64_t seed, bool boxes = true) {
  DepthImage d(640, 480);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int v = 0; v < d.height; ++v)
    for (int u = 0; u < d.width; ++u) {
      double z = 800 + 0.15 * u - 0.1 * v;
      if (boxes && ((u / 80 + v / 80) % 3 == 0)) z -= 30;  // a checkerboard of steps
      z += sigma * n(rng);
      if (step > 0) z = step * std::round(z / step);
      d.at(u, v) = float(z);
    }
  return d;
}

TEST(DepthNoise, MeasuresTheNoiseOfASurfaceWithDepthSteps) {
  for (double sigma : {0.1, 0.5, 1.0, 2.0}) {
    const DepthNoiseEstimate e = EstimateDepthNoise(Plane(sigma, 0, 3));
    ASSERT_TRUE(e.valid());
    EXPECT_NEAR(e.sigma_mm, sigma, 0.12 * sigma) << "sigma " << sigma;
    EXPECT_NEAR(e.depth_mm, 800, 60);
  }
}

TEST(DepthNoise, QuantisedDepthCountsItsStep) {
  // 1 mm steps on a tilted plane: the residuals are the rounding's, step / sqrt(12).
  const DepthNoiseEstimate clean = EstimateDepthNoise(Plane(0, 1.0, 4));
  ASSERT_TRUE(clean.valid());
  EXPECT_NEAR(clean.quantum_mm, 1.0, 1e-6);
  EXPECT_NEAR(clean.sigma_mm, 1.0 / std::sqrt(12.0), 0.08);
  // Gaussian noise on top adds in quadrature.
  const DepthNoiseEstimate noisy = EstimateDepthNoise(Plane(1.5, 1.0, 5));
  EXPECT_NEAR(noisy.sigma_mm, std::sqrt(1.5 * 1.5 + 1.0 / 12), 0.15);
}

TEST(DepthNoise, AFrontoParallelStaircaseIsNotANoiseFreeSensor) {
  DepthImage d(320, 240, 1000.0f);
  const DepthNoiseEstimate e = EstimateDepthNoise(d);
  // Every window is flat to the bit; nothing shows a step: no noise measured.
  ASSERT_TRUE(e.valid());
  EXPECT_EQ(e.sigma_mm, 0.0);
  for (int v = 0; v < d.height; ++v)
    for (int u = 0; u < d.width; ++u) d.at(u, v) = float(1000 + ((u / 40) % 2));
  EXPECT_NEAR(EstimateDepthNoise(d).sigma_mm, 1.0 / std::sqrt(12.0), 1e-9);
}

TEST(DepthNoise, TheRoiAndMissingDepthAreRespected) {
  DepthImage d = Plane(0.4, 0, 6, false);
  // The left half is far noisier; the ROI keeps only the right half.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 3.0);
  for (int v = 0; v < d.height; ++v)
    for (int u = 0; u < d.width / 2; ++u) d.at(u, v) += float(n(rng));
  Mask roi(d.width, d.height, 0);
  for (int v = 0; v < d.height; ++v)
    for (int u = d.width / 2; u < d.width; ++u) roi.at(u, v) = 255;
  EXPECT_NEAR(EstimateDepthNoise(d, roi).sigma_mm, 0.4, 0.05);
  // No depth at all: no estimate, not a crash.
  EXPECT_FALSE(EstimateDepthNoise(DepthImage(64, 48, 0.0f)).valid());
  EXPECT_FALSE(EstimateDepthNoise(DepthImage(4, 4, 500.0f)).valid());
}

TEST(DepthNoise, IsDeterministic) {
  const DepthImage d = Plane(0.8, 0.1, 8);
  EXPECT_EQ(EstimateDepthNoise(d).sigma_mm, EstimateDepthNoise(d).sigma_mm);
}

}  // namespace
}  // namespace binpick

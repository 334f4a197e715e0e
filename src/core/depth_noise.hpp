#pragma once
// The depth sensor's noise, measured on the depth image itself. No I/O.
//
// The image is tiled into small windows; a plane is fitted to the depth of
// each window (z = a + b u + c v, least squares) and its residual spread taken.
// Windows on one smooth surface scatter about the sensor's noise; windows
// across a depth step or on strong curvature scatter far more. The estimate is
// the median spread of the smooth windows: those within kSmoothFactor of the
// spread that only a tenth of the windows beat. Quantised depth (1 mm PNGs, a
// disparity staircase) shows in the residuals of any surface that is not
// fronto-parallel; a floor of one quantum / sqrt(12) keeps a perfectly
// fronto-parallel staircase from reading as a noise-free sensor.
#include <cstddef>

#include "core/image.hpp"

namespace binpick {

struct DepthNoiseEstimate {
  double sigma_mm = 0;        // 1 sigma per pixel, at depth_mm; 0 when nothing could be measured
  double depth_mm = 0;        // median depth of the windows it was measured on
  double quantum_mm = 0;      // the depth's smallest step between neighbouring pixels (0: continuous)
  std::size_t windows = 0;    // smooth windows that gave the estimate
  bool valid() const { return windows > 0; }
};

struct DepthNoiseConfig {
  int window_px = 5;                  // window side, pixels (odd)
  double min_valid_fraction = 0.8;    // of a window's pixels with depth, or it is skipped
  std::size_t max_windows = 20000;    // windows fitted at most (a regular subset of the tiling beyond)
  std::size_t min_windows = 8;        // fewer smooth windows: no estimate
};

// `roi` (may be empty) restricts the pixels used to those where it is non-zero.
// Deterministic; O(pixels).
DepthNoiseEstimate EstimateDepthNoise(const DepthImage& depth, const Mask& roi = {},
                                      const DepthNoiseConfig& config = {});

}  // namespace binpick

#pragma once
// Depth-sensor noise model applied to a clean rendered depth image. No I/O.
// Effects, in the order applied:
//  1. Projector/stereo shadow: a point the projector (at +baseline along the
//     camera x axis, same orientation) cannot see gets no depth. This is the
//     dominant source of missing data beside objects on structured-light and
//     stereo sensors (Khoshelham & Elberink 2012, Sec. 2).
//  2. Dropout at grazing angles: with incidence angle theta between the surface
//     normal and the viewing ray, pixels are dropped with probability rising
//     linearly from 0 at dropout_start_deg to 1 at dropout_full_deg (Nguyen,
//     Izadi, Lovell 2012 observe that the Kinect loses data beyond ~70 deg).
//  3. Depth edges: a pixel whose 4-neighbour differs by more than
//     edge_jump_mm + edge_jump_rel * z is, with probability edge_hole_prob,
//     a hole; else, with probability mixed_pixel_prob, a mixed pixel (a random
//     blend of the two depths, as for a footprint straddling the edge).
//  4. Axial noise, Gaussian with sigma_z(z, theta) = sigma_a + sigma_b (z - sigma_z0)^2
//     + sigma_theta * theta^2 / (pi/2 - theta)^2 / sqrt(z / 1000) (all mm; the
//     form of Nguyen et al. 2012, Eq. 4, with z in mm).
//  5. Quantisation: depth from disparity d = f b / z is quantised to
//     1/disparity_subpixel of a pixel, i.e. steps of z^2 / (f b subpixel)
//     (Khoshelham & Elberink 2012, Eq. 8: resolution grows with z^2);
//     quant_fb_mm_px = f * b (px * mm), 0 = off. Then values are rounded to
//     output_step_mm (0 = off).
#include <random>

#include "core/camera.hpp"
#include "core/image.hpp"
#include "core/types.hpp"

namespace binpick::sim {

struct NoiseModel {
  bool enabled = true;
  double shadow_baseline_mm = 0;     // 0 = no shadow
  double dropout_start_deg = 70;
  double dropout_full_deg = 85;
  double edge_jump_mm = 10, edge_jump_rel = 0.02;
  double edge_hole_prob = 0.3, mixed_pixel_prob = 0.3;
  double sigma_a_mm = 0, sigma_b_per_mm = 0, sigma_z0_mm = 0, sigma_theta_mm = 0;
  double quant_fb_mm_px = 0;          // focal (px) * baseline (mm)
  double disparity_subpixel = 8;
  double output_step_mm = 0;
};

// Returns the noisy depth. `normals` (camera frame, towards the camera, one per
// pixel, zero where nothing was hit) comes from RenderDepth(want_normals).
// Draws from `rng` in a fixed pixel order: deterministic for a given state.
// A disabled model returns `depth` unchanged. Throws InputError on size mismatch.
DepthImage ApplySensorNoise(const DepthImage& depth, const Image<Vec3f>& normals, const CameraIntrinsics& K,
                            const NoiseModel& model, std::mt19937_64& rng);

// Incidence angle (radians) at pixel (u, v) for a camera-frame normal.
double IncidenceAngle(const CameraIntrinsics& K, int u, int v, const Vec3f& normal_camera);

}  // namespace binpick::sim

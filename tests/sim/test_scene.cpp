// Ground-truth consistency of rendered scenes, and the noise model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/depth_noise.hpp"
#include "core/render.hpp"
#include "sim/simulate.hpp"

namespace binpick::sim {
namespace {

struct Fixture {
  SimBin bin;
  CameraPreset cam = FindCameraPreset("kinect-640x480");
  Pose3d T_camera_world;
  Fixture() {
    SimConfig c;
    c.bin.inner_size_mm = Vec3d(300, 220, 150);
    c.parts.push_back({BuiltinSimPart("bracket"), 5});
    c.parts.push_back({BuiltinSimPart("rod"), 3});
    c.seed = 9;
    bin = SimulateBin(c);
    std::mt19937_64 rng(1);
    T_camera_world = TopDownCameraPose(cam.mounting_distance_mm, 0.2, rng).inverse();
  }
};

const Fixture& F() {
  static const Fixture f;
  return f;
}

TEST(Scene, RerenderingTheGroundTruthReproducesDepthMasksAndVisibility) {
  const auto& f = F();
  const SceneImage a = RenderSceneImage(f.bin, f.T_camera_world, f.cam.K);
  // Independent re-render from the ground-truth poses alone.
  std::vector<RenderInstance> inst;
  for (const auto& s : f.bin.instances) inst.push_back({&f.bin.types[s.type].mesh, f.T_camera_world * s.T_world_object});
  inst.push_back({&f.bin.bin_mesh, f.T_camera_world});
  const RenderOutput r = RenderDepth(inst, f.cam.K);
  EXPECT_EQ(a.depth.data, r.depth.data);
  int total_visible = 0;
  for (std::size_t i = 0; i < f.bin.instances.size(); ++i) {
    SCOPED_TRACE(i);
    const InstanceGt& g = a.gt[i];
    int visib = 0, all = 0;
    for (std::size_t p = 0; p < r.instance.data.size(); ++p) {
      const bool vis = r.instance.data[p] == int(i);
      EXPECT_EQ(g.mask_visib.data[p] != 0, vis);
      if (vis) {
        EXPECT_NE(g.mask.data[p], 0);  // visible is a subset of the full silhouette
      }
      visib += vis;
    }
    // Full mask = the instance rendered alone.
    const RenderOutput alone = RenderDepth({inst[i]}, f.cam.K);
    for (std::size_t p = 0; p < alone.instance.data.size(); ++p) {
      all += alone.instance.data[p] == 0;
      EXPECT_EQ(g.mask.data[p] != 0, alone.instance.data[p] == 0);
    }
    EXPECT_EQ(g.px_count_visib, visib);
    EXPECT_EQ(g.px_count_all, all);
    EXPECT_DOUBLE_EQ(g.visib_fract, all ? double(visib) / all : 0.0);
    EXPECT_LE(g.visib_fract, 1.0);
    total_visible += visib;
  }
  EXPECT_GT(total_visible, 1000);
  // Bin pixels are labelled -2 and seen around the parts.
  int bin_px = 0;
  for (int id : a.instance.data) bin_px += id == -2;
  EXPECT_GT(bin_px, 10000);
}

TEST(Scene, GrayImageIsLitFromTheCamera) {
  const auto& f = F();
  const SceneImage a = RenderSceneImage(f.bin, f.T_camera_world, f.cam.K);
  // Where something is hit, the gray value is non-zero; where nothing is hit, zero.
  for (std::size_t p = 0; p < a.depth.data.size(); ++p) EXPECT_EQ(a.gray.data[p] > 0, a.depth.data[p] > 0) << p;
}

TEST(Scene, NoiseModelIsDeterministicAndBounded) {
  const auto& f = F();
  const SceneImage a = RenderSceneImage(f.bin, f.T_camera_world, f.cam.K);
  std::mt19937_64 r1(5), r2(5);
  const DepthImage n1 = ApplySensorNoise(a.depth, a.normals, f.cam.K, f.cam.noise, r1);
  const DepthImage n2 = ApplySensorNoise(a.depth, a.normals, f.cam.K, f.cam.noise, r2);
  EXPECT_EQ(n1.data, n2.data);
  // Noise never creates depth where there was none; on the flat floor (away
  // from edges) the error stays within 5 sigma plus one quantisation step.
  int holes = 0, checked = 0;
  for (int v = 1; v + 1 < a.depth.height; ++v)
    for (int u = 1; u + 1 < a.depth.width; ++u) {
      const float z = a.depth.at(u, v), zn = n1.at(u, v);
      if (z == 0) {
        EXPECT_EQ(zn, 0);
      }
      if (zn == 0 && z > 0) ++holes;
      bool flat = a.instance.at(u, v) == -2;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) flat = flat && std::abs(a.depth.at(u + du, v + dv) - z) < 5;
      if (flat && zn > 0) {
        const double sigma = 1.2 + 1.9e-6 * (z - 400) * (z - 400) + 0.5;
        const double step = z * z / (585.6 * 75 * 8);
        EXPECT_LT(std::abs(zn - z), 5 * sigma + step);
        ++checked;
      }
    }
  EXPECT_GT(checked, 10000);
  EXPECT_GT(holes, 100);  // shadows and edge holes exist
  NoiseModel none;
  none.enabled = false;
  EXPECT_EQ(ApplySensorNoise(a.depth, a.normals, f.cam.K, none, r1).data, a.depth.data);
}

// The sensor noise read back from a simulated bin: the preset's axial sigma
// at the measured depth combined with its disparity quantisation, for the
// preset's noise scaled down and up.
TEST(Scene, NoiseIsEstimatedFromTheSimulatedDepth) {
  const auto& f = F();
  const SceneImage a = RenderSceneImage(f.bin, f.T_camera_world, f.cam.K);
  for (double scale : {0.5, 1.0, 2.0}) {
    NoiseModel m = f.cam.noise;
    m.sigma_a_mm *= scale, m.sigma_b_per_mm *= scale;
    std::mt19937_64 rng(11);
    const DepthNoiseEstimate e = EstimateDepthNoise(ApplySensorNoise(a.depth, a.normals, f.cam.K, m, rng));
    ASSERT_TRUE(e.valid());
    const double z = e.depth_mm;
    const double axial = m.sigma_a_mm + m.sigma_b_per_mm * (z - m.sigma_z0_mm) * (z - m.sigma_z0_mm);
    const double step = z * z / (m.quant_fb_mm_px * m.disparity_subpixel);
    const double expected = std::sqrt(axial * axial + step * step / 12);
    EXPECT_NEAR(e.sigma_mm, expected, 0.2 * expected) << "noise x" << scale << " at " << z << " mm";
  }
}

TEST(Scene, ShadowFallsBesideARaisedBoxOnTheProjectorSide) {
  // Camera 1000 mm over a floor, a 100 mm tall box; projector at +75 mm in x:
  // the floor just past the box edge on the -x side... is lit; the shadow is
  // on the side away from the projector (+x edge seen from a -x point of view
  // is the other way round), so check that some floor pixels next to the box
  // lose depth and that pixels far from the box never do.
  SimBin b;
  b.bin = BinGeometry{};
  b.bin_mesh = MakeBinMesh(b.bin);
  const CameraPreset cam = FindCameraPreset("kinect-640x480");
  std::mt19937_64 rng(1);
  const Pose3d T_camera_world = TopDownCameraPose(1000, 0, rng).inverse();
  SceneImage a = RenderSceneImage(b, T_camera_world, cam.K);
  NoiseModel shadow_only;
  shadow_only.shadow_baseline_mm = 75;
  shadow_only.edge_hole_prob = shadow_only.mixed_pixel_prob = 0;
  shadow_only.dropout_start_deg = shadow_only.dropout_full_deg = 90;
  const DepthImage n = ApplySensorNoise(a.depth, a.normals, cam.K, shadow_only, rng);
  // The inner side of a wall casts a shadow on the floor: the floor centre row
  // keeps its depth in the middle, and some floor pixels near one wall lose it.
  EXPECT_GT(n.at(320, 240), 0);
  int lost = 0;
  for (int u = 0; u < 640; ++u) lost += a.depth.at(u, 240) > 0 && n.at(u, 240) == 0;
  EXPECT_GT(lost, 3);
  EXPECT_LT(lost, 100);
}

// Camera placement (binpick sim --camera-tilt-deg, --camera-offset-mm): the
// optical axis off the vertical by at most the tilt, the camera moved
// sideways by at most the offset, so that the floor centre leaves the image
// centre; the same seed, the same pose; without either, no random draw.
TEST(Scene, TheCameraTiltsAndMovesOffTheBinCentreWithinItsBounds) {
  const double max_tilt = 25 * M_PI / 180, max_offset = 100, distance = 1000;
  const CameraPreset cam = FindCameraPreset("kinect-640x480");
  std::mt19937_64 rng(7);
  double largest_tilt = 0, largest_offset = 0, largest_shift_px = 0;
  for (int i = 0; i < 50; ++i) {
    std::mt19937_64 replay = rng;
    const Pose3d T_world_camera = TopDownCameraPose(distance, max_tilt, rng, max_offset);
    EXPECT_TRUE(T_world_camera.isApprox(TopDownCameraPose(distance, max_tilt, replay, max_offset)));
    const double tilt = std::acos(std::clamp(-T_world_camera.linear().col(2).z(), -1.0, 1.0));
    EXPECT_LE(tilt, max_tilt + 1e-9);
    largest_tilt = std::max(largest_tilt, tilt);
    const Vec3d centre_cam = T_world_camera.inverse() * Vec3d::Zero();
    const double u = cam.K.fx * centre_cam.x() / centre_cam.z(), v = cam.K.fy * centre_cam.y() / centre_cam.z();
    largest_shift_px = std::max(largest_shift_px, std::hypot(u, v));
  }
  EXPECT_GT(largest_tilt, 15 * M_PI / 180);
  // Straight down, the offset alone: the camera is at most max_offset off the vertical through the floor centre.
  for (int i = 0; i < 50; ++i) {
    const Pose3d T = TopDownCameraPose(distance, 0, rng, max_offset);
    EXPECT_NEAR(T.translation().z(), distance, 1e-9);
    const double offset = T.translation().head<2>().norm();
    EXPECT_LE(offset, max_offset + 1e-9);
    largest_offset = std::max(largest_offset, offset);
    EXPECT_TRUE(T.linear().isApprox(TopDownCameraPose(distance, 0, rng).linear()));
  }
  EXPECT_GT(largest_offset, 50);
  EXPECT_GT(largest_shift_px, 0.05 * cam.K.fx);  // the bin off the image centre by tens of pixels
  // Neither: exactly above the floor centre, and nothing drawn from the generator.
  std::mt19937_64 a(3), b(3);
  const Pose3d T = TopDownCameraPose(distance, 0, a, 0);
  EXPECT_TRUE(T.translation().isApprox(Vec3d(0, 0, distance)));
  EXPECT_EQ(a(), b());
}

}  // namespace
}  // namespace binpick::sim

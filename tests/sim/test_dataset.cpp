// The written dataset reads back through the BOP reader and matches the
// simulation; the same seed gives identical bytes; existing datasets are kept.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "core/error.hpp"
#include "core/render.hpp"
#include "io/atomic_file.hpp"
#include "io/bop.hpp"
#include "io/image_io.hpp"
#include "io/mesh_io.hpp"
#include "sim/camera_presets.hpp"
#include "sim/dataset.hpp"
#include "sim/noise.hpp"

namespace binpick::sim {
namespace {
namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("binpick_sim_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

DatasetConfig Small() {
  DatasetConfig c;
  c.sim.bin.inner_size_mm = Vec3d(250, 200, 120);
  c.sim.parts.push_back({BuiltinSimPart("bracket"), 3});
  c.sim.parts.push_back({BuiltinSimPart("ring"), 2});
  c.sim.seed = 4;
  c.scenes = 2;
  return c;
}

std::map<std::string, std::string> AllFiles(const fs::path& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) out[fs::relative(e.path(), root).string()] = io::ReadFileBytes(e.path().string());
  return out;
}

TEST(Dataset, ReadsBackThroughTheBopReaderAndMatchesTheSimulation) {
  const fs::path root = TempDir("readback");
  const DatasetConfig c = Small();
  const DatasetSummary s = WriteBopDataset(c, root.string());
  ASSERT_EQ(s.scenes.size(), 2u);
  const BopCamera cam = io::ReadBopCamera((root / "camera.json").string());
  EXPECT_EQ(cam.K.width, 640);
  const auto models = io::ReadModelsInfo((root / "models" / "models_info.json").string());
  ASSERT_EQ(models.size(), 2u);
  EXPECT_NEAR(models.at(2).diameter, 80, 0.5);  // the ring
  EXPECT_TRUE(ComputeMeshStats(io::ReadMesh(io::BopModelPath(root.string(), 1))).closed);
  const io::BopDatasetIndex index = io::IndexBopDataset(root.string());
  ASSERT_EQ(index.images.size(), 2u);
  // BOP19 targets (what `binpick eval` reads by default): per image and
  // object, the instances at least 10 % visible.
  const auto targets = io::ReadTargets((root / "test_targets_bop19.json").string());
  for (int scene = 0; scene < 2; ++scene) {
    const auto gt = io::ReadSceneGt(io::BopSceneDir(root.string(), "test", scene) + "/scene_gt.json").at(0);
    const auto info = io::ReadSceneGtInfo(io::BopSceneDir(root.string(), "test", scene) + "/scene_gt_info.json").at(0);
    for (int obj_id = 1; obj_id <= 2; ++obj_id) {
      int expect = 0;
      for (std::size_t i = 0; i < gt.size(); ++i) expect += gt[i].obj_id == obj_id && info[i].visib_fract >= 0.1;
      int listed = 0;
      for (const BopTarget& t : targets)
        if (t.scene_id == scene && t.im_id == 0 && t.obj_id == obj_id) listed += t.inst_count;
      EXPECT_EQ(listed, expect) << "scene " << scene << " object " << obj_id;
    }
  }
  for (int scene = 0; scene < 2; ++scene) {
    const std::string dir = io::BopSceneDir(root.string(), "test", scene);
    const auto gt = io::ReadSceneGt(dir + "/scene_gt.json").at(0);
    const auto info = io::ReadSceneGtInfo(dir + "/scene_gt_info.json").at(0);
    const auto sc = io::ReadSceneCamera(dir + "/scene_camera.json", cam.K.width, cam.K.height).at(0);
    ASSERT_EQ(int(gt.size()), s.scenes[scene].settled);
    ASSERT_EQ(info.size(), gt.size());
    ASSERT_TRUE(sc.T_camera_world.has_value());
    // The poses written are those of the simulation of this scene's seed.
    SimConfig sim = c.sim;
    sim.seed = SceneSeed(c.sim.seed, scene);
    const SimBin bin = SimulateBin(sim);
    ASSERT_EQ(bin.instances.size(), gt.size());
    for (std::size_t i = 0; i < gt.size(); ++i) {
      const Pose3d expect = *sc.T_camera_world * bin.instances[i].T_world_object;
      EXPECT_LT((gt[i].T_camera_object.translation() - expect.translation()).norm(), 1e-3);
      EXPECT_LT(RotationAngle(gt[i].T_camera_object.linear(), expect.linear()), 1e-5);
      const Mask m = io::ReadMask(io::BopMaskPath(dir, "mask", 0, int(i)));
      const Mask mv = io::ReadMask(io::BopMaskPath(dir, "mask_visib", 0, int(i)));
      int all = 0, vis = 0;
      for (auto p : m.data) all += p != 0;
      for (auto p : mv.data) vis += p != 0;
      EXPECT_EQ(all, info[i].px_count_all);
      EXPECT_EQ(vis, info[i].px_count_visib);
      EXPECT_NEAR(info[i].visib_fract, all ? double(vis) / all : 0.0, 1e-6);
    }
    const DepthImage depth = io::ReadDepthImage(io::BopImagePath(dir, "depth", 0), sc.depth_scale);
    EXPECT_EQ(depth.width, 640);
    EXPECT_EQ(io::ReadGrayImage(io::BopImagePath(dir, "gray", 0)).height, 480);
  }
  fs::remove_all(root);
}

TEST(Dataset, CleanDepthEqualsTheRenderedGroundTruth) {
  const fs::path root = TempDir("clean");
  DatasetConfig c = Small();
  c.scenes = 1;
  c.noise = false;
  c.depth_scale = 0.1;
  WriteBopDataset(c, root.string());
  const std::string dir = io::BopSceneDir(root.string(), "test", 0);
  const DepthImage depth = io::ReadDepthImage(io::BopImagePath(dir, "depth", 0), 0.1);
  SimConfig sim = c.sim;
  sim.seed = SceneSeed(c.sim.seed, 0);
  const SimBin bin = SimulateBin(sim);
  const auto sc = io::ReadSceneCamera(dir + "/scene_camera.json", 640, 480).at(0);
  const SceneImage img = RenderSceneImage(bin, *sc.T_camera_world, FindCameraPreset(c.camera).K);
  ASSERT_EQ(depth.data.size(), img.depth.data.size());
  for (std::size_t p = 0; p < depth.data.size(); ++p) ASSERT_NEAR(depth.data[p], img.depth.data[p], 0.05 + 1e-3) << p;  // PNG step 0.1 mm
  fs::remove_all(root);
}

TEST(Dataset, SameSeedGivesIdenticalBytesAndExistingDatasetIsRefused) {
  const fs::path a = TempDir("det_a"), b = TempDir("det_b");
  DatasetConfig c = Small();
  c.scenes = 1;
  WriteBopDataset(c, a.string());
  c.threads = 3;  // thread count must not matter
  WriteBopDataset(c, b.string());
  EXPECT_EQ(AllFiles(a), AllFiles(b));
  try {
    WriteBopDataset(c, a.string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--overwrite"), std::string::npos);
  }
  c.overwrite = true;
  EXPECT_NO_THROW(WriteBopDataset(c, a.string()));
  fs::remove_all(a);
  fs::remove_all(b);
}

// --cad-mismatch: each scene's parts are made at a scale within the given
// percent, waved and with a detail (DrawCadMismatch), while models/ holds the
// CAD as given. Each instance's full mask is the made part's silhouette at its
// ground-truth pose, not the CAD's.
TEST(Dataset, TheCadMismatchScalesTheRenderedPartsAndNotTheModelFiles) {
  const fs::path root = TempDir("mismatch");
  DatasetConfig c = Small();
  c.noise = false;
  c.cad_mismatch_pct = 5;
  const DatasetSummary s = WriteBopDataset(c, root.string());
  // The model files are the CAD.
  for (std::size_t k = 0; k < c.sim.parts.size(); ++k) {
    const TriangleMesh m = io::ReadMesh(io::BopModelPath(root.string(), int(k) + 1));
    ASSERT_EQ(m.vertices.size(), c.sim.parts[k].type.mesh.vertices.size());
    for (std::size_t i = 0; i < m.vertices.size(); ++i)
      ASSERT_LT((m.vertices[i] - c.sim.parts[k].type.mesh.vertices[i]).norm(), 1e-3f);
  }
  const BopCamera cam = io::ReadBopCamera((root / "camera.json").string());
  bool off = false;
  for (int scene = 0; scene < c.scenes; ++scene) {
    const std::vector<double>& scale = s.scenes[std::size_t(scene)].part_scale;
    ASSERT_EQ(scale.size(), c.sim.parts.size());
    for (double f : scale) {
      EXPECT_LE(std::abs(f - 1), 0.05);
      off |= std::abs(f - 1) > 0.005;
    }
    const std::string dir = io::BopSceneDir(root.string(), "test", scene);
    const auto gt = io::ReadSceneGt(dir + "/scene_gt.json").at(0);
    const auto info = io::ReadSceneGtInfo(dir + "/scene_gt_info.json").at(0);
    for (std::size_t i = 0; i < gt.size(); ++i) {
      const int type = gt[i].obj_id - 1;
      const TriangleMesh& cad = c.sim.parts[std::size_t(type)].type.mesh;
      const CadMismatch& how = s.scenes[std::size_t(scene)].part_mismatch.at(std::size_t(type));
      EXPECT_EQ(how.scale, scale[std::size_t(type)]);
      const SimPartType made = MismatchedSimPart(c.sim.parts[std::size_t(type)].type, how);
      int px_made = 0, px_cad = 0;
      for (std::int32_t id : RenderDepth({{&made.mesh, gt[i].T_camera_object}}, cam.K).instance.data) px_made += id == 0;
      for (std::int32_t id : RenderDepth({{&cad, gt[i].T_camera_object}}, cam.K).instance.data) px_cad += id == 0;
      EXPECT_EQ(info[i].px_count_all, px_made) << "scene " << scene << " instance " << i;
      if (std::abs(scale[std::size_t(type)] - 1) > 0.01 && px_cad > 500) {
        EXPECT_NE(info[i].px_count_all, px_cad);
      }
    }
  }
  EXPECT_TRUE(off) << "no part type was drawn off its CAD size";
  // 0 % is the CAD exactly, the same bytes as without the option.
  DatasetConfig exact = Small();
  exact.cad_mismatch_pct = 0;
  const DatasetSummary e = WriteBopDataset(exact, TempDir("mismatch0").string());
  for (const auto& sc : e.scenes)
    for (double f : sc.part_scale) EXPECT_EQ(f, 1.0);
  EXPECT_THROW(ScaledSimPart(c.sim.parts[0].type, 0.0), InputError);
}

// --vary-distance: each scene's camera stands at its own height within the
// preset's mounting range, and scene_camera.json says where (its
// translation is the camera seen from the floor centre, top-down).
TEST(Dataset, AVariedDistanceStaysInThePresetsMountingRange) {
  const fs::path root = TempDir("distance");
  DatasetConfig c = Small();
  c.noise = false;
  c.scenes = 4;
  c.vary_distance = true;
  const CameraPreset preset = FindCameraPreset(c.camera);
  const DatasetSummary s = WriteBopDataset(c, root.string());
  double lo = 1e9, hi = 0;
  for (int scene = 0; scene < c.scenes; ++scene) {
    const double d = s.scenes[std::size_t(scene)].camera_distance_mm;
    EXPECT_GE(d, preset.min_distance_mm);
    EXPECT_LE(d, preset.max_distance_mm);
    lo = std::min(lo, d), hi = std::max(hi, d);
    const auto cams = io::ReadSceneCamera(io::BopSceneDir(root.string(), "test", scene) + "/scene_camera.json",
                                          preset.K.width, preset.K.height);
    ASSERT_TRUE(cams.at(0).T_camera_world.has_value());
    EXPECT_NEAR(cams.at(0).T_camera_world->translation().z(), d, 1e-6) << "scene " << scene;
  }
  EXPECT_GT(hi - lo, 50) << "the distances hardly vary";
  // The first scene's draw does not depend on how many scenes follow; a fixed
  // distance and a varied one are not given together.
  DatasetConfig one = c;
  one.scenes = 1;
  EXPECT_EQ(WriteBopDataset(one, TempDir("distance1").string()).scenes[0].camera_distance_mm, s.scenes[0].camera_distance_mm);
  one.camera_distance_mm = 900;
  EXPECT_THROW(WriteBopDataset(one, TempDir("distance2").string()), InputError);
}

// --vary-lighting: a lamp drawn per scene lights the gray image; the depth is
// the same to the byte.
TEST(Dataset, AVariedLightChangesTheGrayImageAndNotTheDepth) {
  DatasetConfig c = Small();
  c.scenes = 2;
  const fs::path plain = TempDir("light0"), lit = TempDir("light1");
  WriteBopDataset(c, plain.string());
  c.vary_lighting = true;
  WriteBopDataset(c, lit.string());
  double mean[2] = {0, 0};
  for (int scene = 0; scene < 2; ++scene) {
    const std::string a = io::BopSceneDir(plain.string(), "test", scene), b = io::BopSceneDir(lit.string(), "test", scene);
    EXPECT_EQ(io::ReadFileBytes(a + "/depth/000000.png"), io::ReadFileBytes(b + "/depth/000000.png")) << "scene " << scene;
    EXPECT_NE(io::ReadFileBytes(a + "/gray/000000.png"), io::ReadFileBytes(b + "/gray/000000.png")) << "scene " << scene;
    const GrayImage g = io::ReadGrayImage(b + "/gray/000000.png");
    for (std::uint8_t x : g.data) mean[scene] += x;
    mean[scene] /= double(g.data.size());
  }
  EXPECT_GT(std::abs(mean[0] - mean[1]), 0.5) << "both scenes lit alike";
}

// Each preset's axial noise on a plane facing it at the distances its source
// quotes (camera_presets.cpp): the D415's RMS error z^2 * 0.08 / (f * b),
// 1.45 mm at 1 m, and the PhoXi M's 0.1 mm at its 650 mm sweet spot.
TEST(CameraPresets, NoiseOnAFacingPlaneIsTheQuotedFigure) {
  struct Quote {
    const char* preset;
    double z_mm, sigma_mm, tolerance;
  };
  for (const Quote& q : {Quote{"realsense-d415", 1000, 1.45, 0.06}, Quote{"photoneo-phoxi-m", 650, 0.10, 0.01},
                         Quote{"kinect-640x480", 1000, 1.2 + 1.9e-6 * 600 * 600, 0.1}}) {
    const CameraPreset p = FindCameraPreset(q.preset);
    EXPECT_LT(p.min_distance_mm, p.mounting_distance_mm) << q.preset;
    EXPECT_GT(p.max_distance_mm, p.mounting_distance_mm) << q.preset;
    DepthImage plane(p.K.width, p.K.height, float(q.z_mm));
    Image<Vec3f> normals(p.K.width, p.K.height, Vec3f(0, 0, -1));
    NoiseModel m = p.noise;
    m.shadow_baseline_mm = 0;  // a plane casts no shadow; keep every pixel
    m.quant_fb_mm_px = 0, m.output_step_mm = 0;
    std::mt19937_64 rng(3);
    const DepthImage noisy = ApplySensorNoise(plane, normals, p.K, m, rng);
    double sum = 0, sum2 = 0;
    int n = 0;
    for (int v = p.K.height / 4; v < 3 * p.K.height / 4; ++v)  // the centre, at incidence near 0
      for (int u = p.K.width / 4; u < 3 * p.K.width / 4; ++u) {
        const float z = noisy.at(u, v);
        if (!(z > 0)) continue;
        sum += z - q.z_mm, sum2 += (z - q.z_mm) * (z - q.z_mm), ++n;
      }
    ASSERT_GT(n, 1000) << q.preset;
    const double mean = sum / n, sigma = std::sqrt(sum2 / n - mean * mean);
    EXPECT_NEAR(sigma, q.sigma_mm, q.tolerance) << q.preset;
  }
  // The first name of the Zivid preset is an alias that keeps its name.
  const CameraPreset old = FindCameraPreset("zivid-1944x1200"), now = FindCameraPreset("zivid2-m70");
  EXPECT_EQ(old.name, "zivid-1944x1200");
  EXPECT_EQ(old.K.fx, now.K.fx);
  EXPECT_EQ(old.noise.sigma_b_per_mm, now.noise.sigma_b_per_mm);
}

// --bins 3 --surroundings: the parts' bin stands in a rack of three sharing
// their walls, on a table with a wall behind and distractors in the other
// bins and on the table. Only the parts are ground truth and models; the
// depth shows the table, the neighbours' rims and their distractors.
TEST(Dataset, SurroundingsAddNeighbourBinsATableAndDistractorsOutsideTheGroundTruth) {
  const fs::path root = TempDir("surroundings");
  DatasetConfig c = Small();
  c.noise = false;
  c.bins = 3;
  c.surroundings = true;
  const DatasetSummary s = WriteBopDataset(c, root.string());
  EXPECT_FALSE(fs::exists(io::BopModelPath(root.string(), 3))) << "a distractor was written as a model";
  const Vec3d inner = c.sim.bin.inner_size_mm;
  const double wall = c.sim.bin.wall_thickness_mm;
  for (int scene = 0; scene < c.scenes; ++scene) {
    const std::string dir = io::BopSceneDir(root.string(), "test", scene);
    const auto gt = io::ReadSceneGt(dir + "/scene_gt.json").at(0);
    const auto cams = io::ReadSceneCamera(dir + "/scene_camera.json", 640, 480);
    const BopSceneCamera& cam = cams.at(0);
    ASSERT_TRUE(cam.T_camera_world.has_value());
    const Pose3d T_world_camera = cam.T_camera_world->inverse();
    ASSERT_EQ(int(gt.size()), s.scenes[std::size_t(scene)].settled);
    for (const auto& g : gt) {
      const Vec3d p = T_world_camera * g.T_camera_object.translation();
      EXPECT_LT(std::abs(p.x()), 0.5 * inner.x()) << "a ground-truth part outside the parts' bin";
      EXPECT_LT(std::abs(p.y()), 0.5 * inner.y());
    }
    EXPECT_FALSE(fs::exists(io::BopMaskPath(dir, "mask", 0, int(gt.size()))));
    const DepthImage depth = io::ReadDepthImage(io::BopImagePath(dir, "depth", 0), c.depth_scale);
    int table = 0, neighbour_rim = 0, neighbour_content = 0;
    for (int v = 0; v < depth.height; ++v)
      for (int u = 0; u < depth.width; ++u) {
        const float z = depth.at(u, v);
        if (!(z > 0)) continue;
        const Vec3d p = T_world_camera * Vec3d((u - cam.K.cx) * z / cam.K.fx, (v - cam.K.cy) * z / cam.K.fy, z);
        const bool in_rack_y = std::abs(p.y()) < 0.5 * inner.y() + wall;
        if (!in_rack_y && p.y() < 0 && std::abs(p.z() + wall) < 1.0) ++table;
        const double bx = std::abs(p.x());
        const bool beside = bx > 0.5 * inner.x() + wall && bx < 1.5 * inner.x() + wall;  // in a neighbour's footprint
        if (std::abs(p.z() - inner.z()) < 1.0 && bx > 0.5 * inner.x() - 1 && bx < 0.5 * inner.x() + wall + 1 && in_rack_y)
          ++neighbour_rim;  // the wall shared with a neighbour
        if (beside && std::abs(p.y()) < 0.5 * inner.y() - 5 && p.z() > 5 && p.z() < inner.z() - 5) ++neighbour_content;
      }
    EXPECT_GT(table, 1000) << "scene " << scene << ": no table in front of the rack";
    EXPECT_GT(neighbour_rim, 100) << "scene " << scene << ": no shared wall";
    EXPECT_GT(neighbour_content, 100) << "scene " << scene << ": no distractors in the neighbouring bins";
  }
}

TEST(Dataset, UnknownCameraIsAUsageError) {
  DatasetConfig c = Small();
  c.camera = "realsense";
  EXPECT_THROW(WriteBopDataset(c, TempDir("cam").string()), UsageError);
}

}  // namespace
}  // namespace binpick::sim

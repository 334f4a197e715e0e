// Real scans in /work/shared/data (BINPICK_SHARED_DATA_DIR; see its README.md):
// every file there is read and checked against the counts the README states
// and against each other (model diameters against models_info, ground-truth
// poses against the depth image). A missing folder skips a test, or fails it
// under CI=true (shared_data.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <string>

#include "core/mesh.hpp"
#include "io/bop.hpp"
#include "io/image_io.hpp"
#include "io/mesh_io.hpp"
#include "shared_data.hpp"

namespace binpick::io {
namespace {
namespace fs = std::filesystem;

const std::string kShared = BINPICK_SHARED_DATA_DIR;
const std::string kLmo = kShared + "/lmo";
const std::vector<int> kLmoObjects = {1, 5, 6, 8, 9, 10, 11, 12};

TEST(SharedLmo, DatasetIndexCameraAndTargets) {
  REQUIRE_SHARED_DATA("lmo");
  const BopDatasetIndex index = IndexBopDataset(kLmo);
  EXPECT_EQ(index.split, "test");
  ASSERT_EQ(index.images.size(), 1u);
  EXPECT_EQ(index.images.at(2), std::vector<int>{3});

  const BopCamera cam = ReadBopCamera(kLmo + "/camera.json");
  EXPECT_EQ(cam.K.width, 640);
  EXPECT_EQ(cam.K.height, 480);
  EXPECT_EQ(cam.K.fx, 572.4114);
  EXPECT_EQ(cam.depth_scale, 1.0);

  const auto targets = ReadTargets(kLmo + "/test_targets_bop19.json");
  ASSERT_EQ(targets.size(), 8u);
  std::vector<int> objs;
  for (const BopTarget& t : targets) {
    EXPECT_EQ(t.scene_id, 2);
    EXPECT_EQ(t.im_id, 3);
    EXPECT_EQ(t.inst_count, 1);
    objs.push_back(t.obj_id);
  }
  EXPECT_EQ(objs, kLmoObjects);
}

TEST(SharedLmo, SceneGroundTruthAndVisibility) {
  REQUIRE_SHARED_DATA("lmo");
  const BopScene scene = ReadBopScene(BopSceneDir(kLmo, "test", 2), 640, 480);
  ASSERT_EQ(scene.cameras.size(), 1u);
  EXPECT_EQ(scene.cameras.at(3).depth_scale, 1.0);
  EXPECT_EQ(scene.cameras.at(3).K.cx, 325.2611);
  ASSERT_TRUE(scene.has_gt && scene.has_gt_info);
  ASSERT_EQ(scene.gt.at(3).size(), 8u);
  std::vector<int> objs;
  for (const BopGtInstance& g : scene.gt.at(3)) objs.push_back(g.obj_id);
  EXPECT_EQ(objs, kLmoObjects);
  EXPECT_NEAR(scene.gt.at(3)[0].T_camera_object.translation().z(), 1112.83112737, 1e-6);
  ASSERT_EQ(scene.gt_info.at(3).size(), 8u);
  EXPECT_NEAR(scene.gt_info.at(3)[0].visib_fract, 0.19964507542147295, 1e-15);
  EXPECT_EQ(scene.gt_info.at(3)[0].px_count_all, 1127);
  EXPECT_EQ(scene.gt_info.at(3)[0].bbox_obj, (std::array<int, 4>{388, 164, 34, 45}));
}

TEST(SharedLmo, ModelsInfoDiametersAndSymmetries) {
  REQUIRE_SHARED_DATA("lmo");
  const auto info = ReadModelsInfo(kLmo + "/models/models_info.json");
  ASSERT_EQ(info.size(), 8u);
  for (int id : kLmoObjects) ASSERT_TRUE(info.count(id)) << id;
  EXPECT_EQ(info.at(1).diameter, 102.099);
  EXPECT_EQ(info.at(8).diameter, 261.472);
  for (const auto& [id, m] : info) {
    const bool symmetric = id == 10 || id == 11;  // eggbox, glue
    EXPECT_EQ(m.symmetries_discrete.size(), symmetric ? 1u : 0u) << id;
    EXPECT_TRUE(m.symmetries_continuous.empty()) << id;
  }
  // Both are a half turn about the model's z axis (with a sub-mm offset).
  for (int id : {10, 11}) {
    const Pose3d& S = info.at(id).symmetries_discrete[0];
    EXPECT_NEAR(RotationAngle(Mat3d::Identity(), S.linear()), M_PI, 0.05) << id;
    EXPECT_GT(S.linear()(2, 2), 0.999) << id;
    EXPECT_LT(S.translation().norm(), 1.0) << id;
  }
  EXPECT_NEAR(info.at(10).symmetries_discrete[0].translation().y(), 0.694388, 1e-5);
  // models_eval holds the same info.
  const auto eval = ReadModelsInfo(kLmo + "/models_eval/models_info.json");
  ASSERT_EQ(eval.size(), info.size());
  for (const auto& [id, m] : info) EXPECT_EQ(eval.at(id).diameter, m.diameter);
}

// BOP computed diameter and bounding box from the model vertices, so they must agree.
TEST(SharedLmo, ModelMeshesMatchModelsInfo) {
  REQUIRE_SHARED_DATA("lmo");
  const auto info = ReadModelsInfo(kLmo + "/models/models_info.json");
  for (int id : kLmoObjects) {
    const TriangleMesh mesh = ReadMesh(BopModelPath(kLmo, id));
    ASSERT_FALSE(mesh.vertices.empty()) << id;
    EXPECT_FALSE(mesh.faces.empty()) << id;
    EXPECT_TRUE(mesh.HasNormals()) << id;
    EXPECT_TRUE(mesh.HasColors()) << id;
    const BopModelInfo& m = info.at(id);
    Vec3f lo = mesh.vertices[0], hi = mesh.vertices[0];
    for (const Vec3f& v : mesh.vertices) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    EXPECT_NEAR(lo.x(), m.min_x, 1e-3) << id;
    EXPECT_NEAR(lo.y(), m.min_y, 1e-3) << id;
    EXPECT_NEAR(lo.z(), m.min_z, 1e-3) << id;
    EXPECT_NEAR(hi.x() - lo.x(), m.size_x, 2e-3) << id;
    EXPECT_NEAR(hi.z() - lo.z(), m.size_z, 2e-3) << id;
  }
  // Diameter by brute force over all vertex pairs (the two smallest models, to stay fast).
  for (int id : {1, 11}) {
    const TriangleMesh mesh = ReadMesh(BopModelPath(kLmo, id));
    double best = 0;
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
      for (std::size_t j = i + 1; j < mesh.vertices.size(); ++j)
        best = std::max(best, double((mesh.vertices[i] - mesh.vertices[j]).squaredNorm()));
    EXPECT_NEAR(std::sqrt(best), info.at(id).diameter, 2e-3) << id;
  }
  const TriangleMesh ape = ReadMesh(BopModelPath(kLmo, 1));
  EXPECT_EQ(ape.vertices.size(), 5841u);
  EXPECT_EQ(ape.faces.size(), 11678u);
}

// The depth image agrees with the ground truth: near the projection of each
// well-visible object's origin (the model centre) the measured depth lies within
// one model radius of the object's z.
TEST(SharedLmo, DepthImageAgreesWithGroundTruth) {
  REQUIRE_SHARED_DATA("lmo");
  const std::string scene_dir = BopSceneDir(kLmo, "test", 2);
  const DepthImage depth = ReadDepthImage(BopImagePath(scene_dir, "depth", 3), 1.0);
  ASSERT_EQ(depth.width, 640);
  ASSERT_EQ(depth.height, 480);
  const ImageFileInfo file = DescribeImageFile(BopImagePath(scene_dir, "depth", 3));
  EXPECT_EQ(file.bits, 16);
  EXPECT_EQ(file.channels, 1);
  EXPECT_GT(file.valid_depth_pixels, 640u * 480u / 2);

  const BopScene scene = ReadBopScene(scene_dir, 640, 480);
  const auto info = ReadModelsInfo(kLmo + "/models/models_info.json");
  const CameraIntrinsics& K = scene.cameras.at(3).K;
  int checked = 0;
  for (std::size_t i = 0; i < scene.gt.at(3).size(); ++i) {
    if (scene.gt_info.at(3)[i].visib_fract < 0.9) continue;
    const BopGtInstance& g = scene.gt.at(3)[i];
    const auto uv = K.Project(g.T_camera_object.translation());
    ASSERT_TRUE(uv.has_value());
    const int u0 = int(std::lround(uv->x())), v0 = int(std::lround(uv->y()));
    float nearest = 0;
    for (int r = 0; r <= 3 && nearest == 0; ++r)
      for (int dv = -r; dv <= r; ++dv)
        for (int du = -r; du <= r; ++du)
          if (depth.Contains(u0 + du, v0 + dv) && depth.at(u0 + du, v0 + dv) > 0 && nearest == 0) nearest = depth.at(u0 + du, v0 + dv);
    ASSERT_GT(nearest, 0) << "obj " << g.obj_id;
    EXPECT_NEAR(nearest, g.T_camera_object.translation().z(), info.at(g.obj_id).diameter / 2) << "obj " << g.obj_id;
    ++checked;
  }
  EXPECT_EQ(checked, 5);  // obj 5, 6, 8, 9, 12 have visib_fract > 0.9

  const RgbImage rgb = ReadRgbImage(BopImagePath(scene_dir, "rgb", 3));
  EXPECT_EQ(rgb.width, 640);
  EXPECT_EQ(rgb.height, 480);
}

TEST(SharedIcbin, DepthRgbAndCupModel) {
  REQUIRE_SHARED_DATA("icbin-cups");
  const std::string dir = kShared + "/icbin-cups";
  const ImageFileInfo file = DescribeImageFile(dir + "/depth/0000.png");
  EXPECT_EQ(file.width, 640);
  EXPECT_EQ(file.height, 480);
  EXPECT_EQ(file.bits, 16);
  EXPECT_EQ(file.channels, 1);
  EXPECT_GT(file.valid_depth_pixels, 0u);
  const DepthImage depth = ReadDepthImage(dir + "/depth/0000.png");
  EXPECT_EQ(depth.width, 640);
  const RgbImage rgb = ReadRgbImage(dir + "/rgb/0000.png");
  EXPECT_EQ(rgb.width, 640);
  EXPECT_EQ(rgb.height, 480);
  // README: about 90 x 88 x 120 mm.
  const TriangleMesh cup = ReadMesh(dir + "/coffee_cup.ply");
  const MeshStats stats = ComputeMeshStats(cup);
  const Vec3f size = stats.max_corner - stats.min_corner;
  EXPECT_NEAR(size.x(), 90, 5);
  EXPECT_NEAR(size.y(), 88, 5);
  EXPECT_NEAR(size.z(), 120, 5);
}

TEST(SharedUwa, ModelCloudAndSceneMesh) {
  REQUIRE_SHARED_DATA("uwa");
  const PointCloud model = ReadPointCloud(kShared + "/uwa/parasaurolophus_6700.ply");
  EXPECT_EQ(model.size(), 6700u);
  EXPECT_TRUE(model.HasNormals());
  const TriangleMesh scene = ReadMesh(kShared + "/uwa/rs1_normals.ply");
  EXPECT_EQ(scene.vertices.size(), 114373u);
  EXPECT_EQ(scene.faces.size(), 221803u);
  EXPECT_TRUE(scene.HasNormals());
}

}  // namespace
}  // namespace binpick::io

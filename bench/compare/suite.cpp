#include "suite.hpp"

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>

#include "core/error.hpp"
#include "io/bop.hpp"
#include "io/image_io.hpp"
#include "io/mesh_io.hpp"
#include "pick/pick.hpp"

namespace binpick::bench {
namespace fs = std::filesystem;

BopSuite LoadBopSuite(const std::string& root, const Vec3d& bin_inner_mm, bool oracle_from_targets,
                      int max_scenes) {
  const std::vector<BopTarget> targets = io::ReadTargets((fs::path(root) / "test_targets_bop19.json").string());
  if (targets.empty()) throw InputError(root, "test_targets_bop19.json names no targets");
  const BopCamera camera = io::ReadBopCamera((fs::path(root) / "camera.json").string());

  BopSuite suite;
  std::set<int> obj_ids;
  for (const BopTarget& t : targets) obj_ids.insert(t.obj_id);
  const fs::path models_info = fs::path(root) / "models" / "models_info.json";
  const auto info = fs::is_regular_file(models_info) ? io::ReadModelsInfo(models_info.string())
                                                      : std::map<int, BopModelInfo>{};
  for (int obj : obj_ids) {
    MethodObject o;
    o.obj_id = obj;
    o.name = "obj_" + std::to_string(obj);
    o.mesh = io::ReadPly(io::BopModelPath(root, obj));
    if (const auto it = info.find(obj); it != info.end()) {
      o.symmetries_discrete = it->second.symmetries_discrete;
      o.symmetries_continuous = it->second.symmetries_continuous;
    }
    suite.objects.push_back(std::move(o));
  }

  std::vector<std::pair<int, int>> images;
  for (const BopTarget& t : targets)
    if (std::find(images.begin(), images.end(), std::pair{t.scene_id, t.im_id}) == images.end())
      images.emplace_back(t.scene_id, t.im_id);
  if (max_scenes > 0 && int(images.size()) > max_scenes) images.resize(std::size_t(max_scenes));

  for (const auto& [scene_id, im_id] : images) {
    const std::string dir = io::BopSceneDir(root, "test", scene_id);
    const auto cams = io::ReadSceneCamera((fs::path(dir) / "scene_camera.json").string(), camera.K.width, camera.K.height);
    const auto it = cams.find(im_id);
    if (it == cams.end()) throw InputError(dir + "/scene_camera.json", "no entry for image " + std::to_string(im_id));
    MethodScene s;
    s.scene_id = scene_id;
    s.im_id = im_id;
    s.input.K = it->second.K;
    s.input.depth = io::ReadDepthImage(io::BopImagePath(dir, "depth", im_id), it->second.depth_scale);
    if (bin_inner_mm.squaredNorm() > 0) {
      if (!it->second.T_camera_world)
        throw InputError(dir + "/scene_camera.json", "cam_R_w2c/cam_t_w2c are needed to place the bin");
      BinModel bin;
      bin.T_camera_bin = *it->second.T_camera_world;
      bin.inner_size_mm = bin_inner_mm;
      s.bin = bin;
      s.roi = BinRoi(bin, kRoiAboveRimMm);
    }
    if (oracle_from_targets) {
      for (const BopTarget& t : targets)
        if (t.scene_id == scene_id && t.im_id == im_id) s.oracle_count.emplace_back(t.obj_id, t.inst_count);
    } else {
      const auto gt = io::ReadSceneGt((fs::path(dir) / "scene_gt.json").string());
      const auto info = io::ReadSceneGtInfo((fs::path(dir) / "scene_gt_info.json").string());
      const auto& g = gt.at(im_id);
      const auto& gi = info.at(im_id);
      std::map<int, int> count;
      for (std::size_t i = 0; i < g.size() && i < gi.size(); ++i)
        if (gi[i].visib_fract >= 0.5) ++count[g[i].obj_id];
      for (int obj : obj_ids) s.oracle_count.emplace_back(obj, count[obj]);
    }
    suite.scenes.push_back(std::move(s));
  }
  return suite;
}

BopSuite LoadUwaSuite(const std::string& model_path, const std::string& scene_path) {
  BopSuite suite;
  MethodObject o;
  o.obj_id = 1;
  o.name = "parasaurolophus";
  o.cloud = RemoveInvalid(io::ReadPointCloud(model_path));
  if (!o.cloud.HasNormals()) throw InputError(model_path, "the UWA model must carry normals (nx, ny, nz)");
  suite.objects.push_back(std::move(o));
  MethodScene s;
  PointCloud scene = RemoveInvalid(io::ReadPointCloud(scene_path));
  if (!scene.HasNormals()) throw InputError(scene_path, "the UWA scene must carry normals (nx, ny, nz)");
  s.input.cloud = std::move(scene);
  s.oracle_count.emplace_back(1, 1);
  suite.scenes.push_back(std::move(s));
  return suite;
}

BopSuite LoadIcbinSuite(const std::string& dir, int peer_count) {
  BopSuite suite;
  MethodObject o;
  o.obj_id = 1;
  o.name = "coffee_cup";
  o.mesh = io::ReadPly((fs::path(dir) / "coffee_cup.ply").string());
  if (o.mesh.faces.empty()) throw InputError(dir + "/coffee_cup.ply", "the cup model must be a mesh (faces)");
  suite.objects.push_back(std::move(o));
  MethodScene s;
  CameraIntrinsics K;
  K.width = 640, K.height = 480;
  K.fx = 550, K.fy = 540, K.cx = 316, K.cy = 244;
  const std::string depth_path = (fs::path(dir) / "depth" / "0000.png").string();
  s.input.depth = io::ReadDepthImage(depth_path, 1.0);
  if (s.input.depth->width != K.width || s.input.depth->height != K.height)
    throw InputError(depth_path, "expected a 640x480 depth image (the IC-BIN intrinsics are for that size)");
  s.input.K = K;
  // The cups are piled above the low cardboard box's rim: pick planning runs
  // without a bin (with detect_bin, binpick's bin detection gave walls that
  // every cup "reached into": 9 of 9 rejected).
  s.detect_bin = false;
  // A Kinect-class structured-light sensor at the box's ~0.7 m: about 2 mm (1 sigma).
  s.depth_noise_mm = 2.0;
  s.oracle_count.emplace_back(1, peer_count);
  suite.scenes.push_back(std::move(s));
  return suite;
}

}  // namespace binpick::bench

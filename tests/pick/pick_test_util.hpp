#pragma once
// Hand-built bin scenes for the pick-planning tests: a camera 1000 mm above
// the floor of a 400 x 300 x 200 mm bin, looking straight down, box-shaped
// parts placed by hand, the depth image rendered exactly (core/render), and
// "detections" at the ground-truth poses.
#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "core/render.hpp"
#include "detect/detect.hpp"
#include "model/part_model.hpp"
#include "pick/bin.hpp"
#include "pick/pick.hpp"

namespace binpick::test {

inline TriangleMesh BoxMesh(const Vec3f& size, const Vec3f& centre = Vec3f::Zero()) {
  TriangleMesh m;
  const Vec3f lo = centre - 0.5f * size, hi = centre + 0.5f * size;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.faces.emplace_back(t[0], t[1], t[2]);
  return m;
}

// A box part centred on its origin; suction grasps at the centre of the top
// (+z) and bottom faces, a parallel grasp across y at the centre.
inline PartModel BoxPart(const Vec3f& size, const std::string& name = "box") {
  PartModel m;
  m.name = name;
  m.mesh = BoxMesh(size);
  m.diameter = size.norm();
  m.bbox_min = -0.5f * size;
  m.bbox_size = size;
  m.sampling_step = 0.04 * m.diameter;
  SuctionGrasp top;
  top.position = Vec3f(0, 0, 0.5f * size.z());
  top.approach = -Vec3f::UnitZ();
  top.quality = 1.0f;
  SuctionGrasp bottom = top;
  bottom.position = -top.position;
  bottom.approach = Vec3f::UnitZ();
  m.grasps.suction = {top, bottom};
  ParallelGrasp pg;
  pg.center = Vec3f::Zero();
  pg.closing_axis = Vec3f::UnitY();
  pg.approach = -Vec3f::UnitZ();
  pg.width_mm = size.y();
  pg.quality = 1.0f;
  m.grasps.parallel = {pg};
  return m;
}

// Surface samples of the model's mesh on a grid of about `step` mm per
// triangle, normals from the faces (what CheckGripperClearsPart tests).
inline void SampleMeshSurface(PartModel& m, double step = 2.0) {
  m.samples = PointCloud();
  for (const Vec3i& f : m.mesh.faces) {
    const Vec3f a = m.mesh.vertices[f[0]], b = m.mesh.vertices[f[1]], c = m.mesh.vertices[f[2]];
    const Vec3f n = (b - a).cross(c - a).normalized();
    const int k = std::max(1, int(std::ceil(std::max((b - a).norm(), (c - a).norm()) / step)));
    for (int i = 0; i <= k; ++i)
      for (int j = 0; i + j <= k; ++j) {
        m.samples.positions.push_back(a + (b - a) * (float(i) / k) + (c - a) * (float(j) / k));
        m.samples.normals.push_back(n);
      }
  }
}

struct TestScene {
  CameraIntrinsics K;
  BinModel bin;
  std::vector<const PartModel*> models;
  struct Placed {
    int model = 0;
    Pose3d T_bin_object = Pose3d::Identity();
    bool detected = true;
    double score = 0.9;
  };
  std::vector<Placed> parts;
  bool render_bin = true;

  TestScene() {
    K.fx = K.fy = 600;
    K.cx = 319.5;
    K.cy = 239.5;
    K.width = 640;
    K.height = 480;
    bin.inner_size_mm = Vec3d(400, 300, 200);
    bin.wall_thickness_mm = 10;
    bin.floor_thickness_mm = 10;
    // Camera 1000 mm above the floor centre, looking down: camera x = bin x, y = -bin y, z = -bin z.
    bin.T_camera_bin.setIdentity();
    bin.T_camera_bin.linear() = Eigen::AngleAxisd(M_PI, Vec3d::UnitX()).toRotationMatrix();
    bin.T_camera_bin.translation() = Vec3d(0, 0, 1000);
  }
  // Places model `m` with its origin at (x, y, z) in the bin frame, rotated by R_bin_object.
  int Add(int m, const Vec3d& p_bin, const Mat3d& R = Mat3d::Identity(), bool detected = true, double score = 0.9) {
    Placed pl;
    pl.model = m;
    pl.T_bin_object.linear() = R;
    pl.T_bin_object.translation() = p_bin;
    pl.detected = detected;
    pl.score = score;
    parts.push_back(pl);
    return int(parts.size()) - 1;
  }
  Pose3d T_camera_object(int i) const { return bin.T_camera_bin * parts[i].T_bin_object; }

  DetectScene Scene() const {
    std::vector<RenderInstance> ri;
    const TriangleMesh bin_mesh = MakeBinMesh(bin);
    if (render_bin) ri.push_back({&bin_mesh, bin.T_camera_bin});
    for (std::size_t i = 0; i < parts.size(); ++i) ri.push_back({&models[parts[i].model]->mesh, T_camera_object(int(i))});
    RenderOutput out = RenderDepth(ri, K);
    DetectScene s;
    s.depth = out.depth;
    s.K = K;
    return s;
  }
  // Detections of the detected parts, in part order; `index_of[i]` = detection index of part i (-1 if not detected).
  DetectResult Detections(std::vector<int>* index_of = nullptr) const {
    DetectResult r;
    if (index_of) index_of->assign(parts.size(), -1);
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (!parts[i].detected) continue;
      Detection d;
      d.model_index = parts[i].model;
      d.part = models[parts[i].model]->name;
      d.T_camera_object = T_camera_object(int(i));
      d.score = parts[i].score;
      if (index_of) (*index_of)[i] = int(r.instances.size());
      r.instances.push_back(d);
    }
    return r;
  }
  PickConfig Config() const {
    PickConfig c;
    c.bin = bin;
    c.depth_noise_mm = 0;  // rendered exactly: an ideal sensor
    return c;
  }
};

inline Mat3d RotY(double deg) { return Eigen::AngleAxisd(deg * M_PI / 180, Vec3d::UnitY()).toRotationMatrix(); }
inline Mat3d RotZ(double deg) { return Eigen::AngleAxisd(deg * M_PI / 180, Vec3d::UnitZ()).toRotationMatrix(); }
inline Mat3d RotX(double deg) { return Eigen::AngleAxisd(deg * M_PI / 180, Vec3d::UnitX()).toRotationMatrix(); }

inline const Rejection* FindRejection(const PickResult& r, int instance) {
  for (const Rejection& x : r.rejected)
    if (x.instance == instance) return &x;
  return nullptr;
}
inline const Pick* FindPick(const PickResult& r, int instance) {
  for (const Pick& p : r.picks)
    if (p.instance == instance) return &p;
  return nullptr;
}

}  // namespace binpick::test

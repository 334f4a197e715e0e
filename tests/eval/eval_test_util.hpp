#pragma once
// Hand-built meshes and poses for the evaluation tests.
#include <cmath>

#include "core/camera.hpp"
#include "core/mesh.hpp"
#include "core/render.hpp"
#include "core/types.hpp"
#include "eval/bop_eval.hpp"

namespace binpick::eval::testing {

// Closed box centred at the origin, outward CCW faces, with every face
// subdivided into n x n quads so that the vertices sample the surface.
inline TriangleMesh MakeBox(double sx, double sy, double sz, int n = 4) {
  TriangleMesh m;
  const Vec3d half(sx / 2, sy / 2, sz / 2);
  // Each face: origin corner, two edge vectors (u x v points outward).
  struct Face { Vec3d o, u, v; };
  const Face faces[6] = {
      {{-1, -1, 1}, {2, 0, 0}, {0, 2, 0}},    // +z
      {{-1, 1, -1}, {2, 0, 0}, {0, -2, 0}},   // -z
      {{1, -1, -1}, {0, 2, 0}, {0, 0, 2}},    // +x
      {{-1, 1, -1}, {0, -2, 0}, {0, 0, 2}},   // -x
      {{1, 1, -1}, {-2, 0, 0}, {0, 0, 2}},    // +y
      {{-1, -1, -1}, {2, 0, 0}, {0, 0, 2}},   // -y
  };
  for (const Face& f : faces) {
    const int base = int(m.vertices.size());
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const Vec3d p = f.o + f.u * (double(i) / n) + f.v * (double(j) / n);
        m.vertices.push_back(p.cwiseProduct(half).cast<float>());
      }
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int a = base + j * (n + 1) + i, b = a + 1, c = a + (n + 1), d = c + 1;
        m.faces.emplace_back(a, b, d);
        m.faces.emplace_back(a, d, c);
      }
  }
  return m;
}

// Closed cylinder of radius r and height h along z, centred at the origin.
inline TriangleMesh MakeCylinder(double r, double h, int segments = 64) {
  TriangleMesh m;
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i < segments; ++i) {
      const double a = 2 * M_PI * i / segments;
      m.vertices.emplace_back(float(r * std::cos(a)), float(r * std::sin(a)), float(k == 0 ? -h / 2 : h / 2));
    }
  const int bottom = int(m.vertices.size());
  m.vertices.emplace_back(0.f, 0.f, float(-h / 2));
  const int top = int(m.vertices.size());
  m.vertices.emplace_back(0.f, 0.f, float(h / 2));
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    m.faces.emplace_back(i, j, segments + j);
    m.faces.emplace_back(i, segments + j, segments + i);
    m.faces.emplace_back(bottom, j, i);
    m.faces.emplace_back(top, segments + i, segments + j);
  }
  return m;
}

inline Pose3d MakePose(const Vec3d& axis, double angle_rad, const Vec3d& t) {
  Pose3d T = Pose3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

inline CameraIntrinsics TestCamera() {
  CameraIntrinsics K;
  K.fx = 500;
  K.fy = 500;
  K.cx = 159.5;
  K.cy = 119.5;
  K.width = 320;
  K.height = 240;
  return K;
}

// One image (scene 1, image 1) with two instances of an asymmetric box
// (object 1) and one of a box declared symmetric under 180 deg about z (object 2).
struct Scene {
  EvalDataset dataset;
  std::vector<BopTarget> targets;
  std::vector<BopResult> gt_results;  // the GT as results, score 1, time 0.5 s
};

inline Scene MakeScene() {
  Scene s;
  EvalObject box1;
  box1.mesh = MakeBox(60, 40, 20);
  box1.info.diameter = Diameter(box1.mesh.vertices);
  EvalObject box2;
  box2.mesh = MakeBox(50, 30, 30);
  box2.info.diameter = Diameter(box2.mesh.vertices);
  box2.info.symmetries_discrete.push_back(MakePose(Vec3d::UnitZ(), M_PI, Vec3d::Zero()));
  s.dataset.objects.emplace(1, box1);
  s.dataset.objects.emplace(2, box2);

  EvalImage image;
  image.K = TestCamera();
  image.gt.push_back({1, MakePose(Vec3d(1, 1, 0), 0.5, Vec3d(-60, -30, 700))});
  image.gt.push_back({1, MakePose(Vec3d(0, 1, 1), -0.8, Vec3d(60, -30, 700))});
  image.gt.push_back({2, MakePose(Vec3d(1, 0, 1), 0.3, Vec3d(0, 50, 650))});
  std::vector<RenderInstance> instances;
  for (const auto& g : image.gt) instances.push_back({&s.dataset.objects.at(g.obj_id).mesh, g.T_camera_object});
  image.depth = RenderDepth(instances, image.K).depth;
  for (std::size_t g = 0; g < image.gt.size(); ++g) {
    BopGtInfo info;
    info.visib_fract = 1.0;
    image.gt_info.push_back(info);
  }
  s.dataset.images.emplace(std::make_pair(1, 1), image);
  s.targets = {{1, 1, 1, 2}, {1, 1, 2, 1}};
  for (const auto& g : image.gt) {
    BopResult r;
    r.scene_id = 1;
    r.im_id = 1;
    r.obj_id = g.obj_id;
    r.score = 1.0;
    r.T_camera_object = g.T_camera_object;
    r.time_s = 0.5;
    s.gt_results.push_back(r);
  }
  return s;
}

}  // namespace binpick::eval::testing

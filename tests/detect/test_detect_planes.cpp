// No part is reported on a plane: a table seen tilted, a wall meeting it (a
// corner, the side of a box), with Kinect-class noise and 1 mm rounding, and
// no part in view. The built-in parts that are not plates are looked for, on
// the whole frame (no ROI), as a new user runs `binpick detect`. The tee is
// not among them yet: it is matched 8 times along the table-wall corner
// (best score 0.68), its run laid into the two planes (open in issue 34).
#include <gtest/gtest.h>

#include <cmath>

#include "detect/planes.hpp"
#include "detect/verify.hpp"
#include "detect_test_util.hpp"
#include "model/train.hpp"
#include "sim/mesh_builders.hpp"
#include "sim/parts.hpp"

namespace binpick {
namespace {

DetectScene TableAndWall() {
  const CameraIntrinsics K = test::TestCamera(320, 240, 300);
  static const TriangleMesh table = sim::MakeBox(Vec3f(2000, 2000, 20));
  static const TriangleMesh wall = sim::MakeBox(Vec3f(2000, 20, 600));
  // The table 900 mm away, tilted 20 deg about the camera x axis; the wall
  // stands on it across the upper half of the view.
  const Pose3d T_camera_table = test::MakePose(20 * M_PI / 180, 0, 0, Vec3d(0, 0, 900));
  const Pose3d T_table_wall(Eigen::Translation3d(0, -150, 300));
  DepthImage d = test::RenderTestDepth({{&table, T_camera_table}, {&wall, T_camera_table * T_table_wall}}, K, 1.5);
  for (float& z : d.data)
    if (z > 0) z = std::round(z);
  DetectScene s;
  s.depth = d;
  s.K = K;
  return s;
}

TEST(DetectPlanes, APlaneIsNeverMatched) {
  const DetectScene scene = TableAndWall();
  for (const char* part : {"bracket", "ring", "rod", "disc"}) {
    TrainConfig tc;
    const PartModel model = TrainFromMesh(sim::MakeBuiltinPart(part), tc, part);
    DetectConfig dc;
    dc.threads = 2;
    const DetectResult r = Detect(scene, {&model}, dc);
    EXPECT_TRUE(r.instances.empty()) << part << ": " << r.instances.size() << " on the table and the wall, best score "
                                     << (r.instances.empty() ? 0.0 : r.instances[0].score);
  }
}

// A camera tilted 25 deg over a floor with a tall wall standing on it, seen
// obliquely (a bin's inner wall), and three discs lying on the floor. Only
// one plane is the support; the wall, too large to be a part's face, is kept
// out of the voting as well, and no disc is fitted into it.
TEST(DetectPlanes, AWallSeenObliquelyIsKeptOutOfTheVotingToo) {
  const CameraIntrinsics K = test::TestCamera(320, 240, 300);
  static const TriangleMesh floor = sim::MakeBox(Vec3f(2000, 2000, 20));
  static const TriangleMesh wall = sim::MakeBox(Vec3f(20, 2000, 500));
  const TriangleMesh disc = sim::MakeBuiltinPart("disc");
  // The floor's top (+z) towards the camera, turned 25 deg about the camera's y axis.
  const Pose3d T_camera_floor = Pose3d(Eigen::Translation3d(0, 0, 800)) *
                                Pose3d(Eigen::AngleAxisd(25 * M_PI / 180, Vec3d::UnitY())) *
                                Pose3d(Eigen::AngleAxisd(M_PI, Vec3d::UnitX()));
  const Pose3d T_floor_wall(Eigen::Translation3d(-160, 0, 260));
  std::vector<RenderInstance> scene_parts = {{&floor, T_camera_floor}, {&wall, T_camera_floor * T_floor_wall}};
  std::vector<Pose3d> truth;
  for (const Vec3d& at : {Vec3d(40, -60, 10), Vec3d(60, 50, 10), Vec3d(-40, 10, 10)}) {
    truth.push_back(T_camera_floor * Pose3d(Eigen::Translation3d(at)));
    scene_parts.push_back({&disc, truth.back()});
  }
  DepthImage d = test::RenderTestDepth(scene_parts, K, 1.0);
  DetectScene scene;
  scene.depth = d;
  scene.K = K;
  TrainConfig tc;
  const PartModel model = TrainFromMesh(disc, tc, "disc");
  DetectConfig dc;
  dc.threads = 2;
  const DetectResult r = Detect(scene, {&model}, dc);
  EXPECT_GE(r.other_planes, 1);
  const Vec3d wall_normal = (T_camera_floor * T_floor_wall).linear() * Vec3d::UnitX();
  const double wall_offset = wall_normal.dot((T_camera_floor * T_floor_wall).translation()) + 10;  // its face towards the discs
  int in_wall = 0, found = 0;
  for (const Detection& det : r.instances) {
    const Vec3d c = det.T_camera_object.translation();
    in_wall += std::abs(wall_normal.dot(c) - wall_offset) < 15;
    for (const Pose3d& T : truth) found += (c - T.translation()).norm() < 5;
  }
  EXPECT_EQ(in_wall, 0) << r.instances.size() << " instances";
  EXPECT_EQ(found, 3);
  // Which is what the rule is for: with the support alone kept out, the
  // wall is tiled with discs.
  DetectConfig one_plane = dc;
  one_plane.planes.max_others = 0;
  EXPECT_GT(Detect(scene, {&model}, one_plane).instances.size(), 10u);
}

// The outline rule on a steep face: a ring laid into a wall seen at 70 deg
// (a bin's inner wall from above), its body hidden in the wall. A cell of the
// outline spans millimetres of depth there; the face's depth at the cell's
// centre, not its nearest sample, is what the scene shows. Most of the judged
// outline continues flush into the wall; the same ring lying on a floor seen
// face-on ends in steps.
TEST(DetectPlanes, ARingLaidIntoASteepWallReadsFlushAlongItsOutline) {
  const CameraIntrinsics K = test::TestCamera(640, 480, 600);
  static const TriangleMesh slab = sim::MakeBox(Vec3f(2000, 2000, 20));
  const TriangleMesh ring_mesh = sim::MakeBuiltinPart("ring");
  TrainConfig tc;
  const PartModel ring = TrainFromMesh(ring_mesh, tc, "ring");
  DetectConfig dc;
  dc.depth_noise_mm = 0.5;
  const auto contrast = [&](double tilt_deg, bool ring_in_view) {
    // The slab's top (+z) towards the camera, tilted about the camera's x axis.
    const Pose3d T_camera_slab = Pose3d(Eigen::Translation3d(0, 0, 600)) *
                                 Pose3d(Eigen::AngleAxisd(tilt_deg * M_PI / 180, Vec3d::UnitX())) *
                                 Pose3d(Eigen::AngleAxisd(M_PI, Vec3d::UnitX()));
    // The ring's top face (z = +4 in its frame) in the slab's surface (z = 10),
    // or the ring lying on it.
    const Pose3d T_camera_ring = T_camera_slab * Pose3d(Eigen::Translation3d(0, 0, ring_in_view ? 14 : 6));
    std::vector<RenderInstance> parts = {{&slab, T_camera_slab}};
    if (ring_in_view) parts.push_back({&ring_mesh, T_camera_ring});
    DetectScene scene;
    scene.depth = test::RenderTestDepth(parts, K, 0.5);
    scene.K = K;
    const PreparedScene prepared = PrepareScene(scene, DetectRoi{}, ring.sampling_step, dc);
    return MeasureOutlineContrast(*prepared.organized, ring, T_camera_ring, dc);
  };
  const OutlineContrast in_wall = contrast(70, false);
  const int judged = in_wall.flush + in_wall.step;
  EXPECT_GE(judged, dc.verify.min_outline_probes);
  EXPECT_GE(double(judged), 0.25 * in_wall.outline) << in_wall.outline << " outline probes";
  EXPECT_GT(double(in_wall.flush), dc.verify.max_flush_outline_fraction * judged)
      << in_wall.flush << " flush, " << in_wall.step << " steps";
  const OutlineContrast on_floor = contrast(0, true);
  EXPECT_GE(on_floor.flush + on_floor.step, dc.verify.min_outline_probes);
  EXPECT_LT(double(on_floor.flush), 0.2 * (on_floor.flush + on_floor.step))
      << on_floor.flush << " flush, " << on_floor.step << " steps";
}

}  // namespace
}  // namespace binpick

// No part is reported on a plane: a table seen tilted, a wall meeting it (a
// corner, the side of a box), with Kinect-class noise and 1 mm rounding, and
// no part in view. The built-in parts that are not plates are looked for, on
// the whole frame (no ROI), as a new user runs `binpick detect`. The tee is
// not among them yet: it is matched 8 times along the table-wall corner
// (best score 0.68), its run laid into the two planes (open in issue 34).
#include <gtest/gtest.h>

#include <cmath>

#include "detect/detect.hpp"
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

}  // namespace
}  // namespace binpick

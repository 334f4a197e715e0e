// Bin detection from a rendered depth image against the bin it was rendered from.
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/render.hpp"
#include "pick/bin.hpp"
#include "pick/pick.hpp"
#include "pick_test_util.hpp"

namespace binpick::test {
namespace {

void ExpectBinNear(const BinModel& got, const BinModel& truth) {
  // The detected x axis may be any side of the rectangle: compare sizes in the detected frame.
  const Mat3d R = truth.T_camera_bin.linear().transpose() * got.T_camera_bin.linear();  // truth <- got
  EXPECT_GT(R(2, 2), std::cos(1.0 * M_PI / 180)) << "up axes differ";
  const Vec3d gx = R.col(0);
  const bool along_x = std::abs(gx.x()) > std::abs(gx.y());
  const double angle = std::acos(std::min(1.0, along_x ? std::abs(gx.x()) : std::abs(gx.y())));
  EXPECT_LT(angle, 1.0 * M_PI / 180);
  const Vec3d expect_size(along_x ? truth.inner_size_mm.x() : truth.inner_size_mm.y(),
                          along_x ? truth.inner_size_mm.y() : truth.inner_size_mm.x(), truth.inner_size_mm.z());
  EXPECT_LT((got.inner_size_mm - expect_size).cwiseAbs().maxCoeff(), 4.0)
      << got.inner_size_mm.transpose() << " vs " << expect_size.transpose();
  EXPECT_LT((got.T_camera_bin.translation() - truth.T_camera_bin.translation()).norm(), 4.0);
  EXPECT_NEAR(got.wall_thickness_mm, truth.wall_thickness_mm, 3.0);
}

TEST(DetectBin, FindsTheRimAndFloorOfARenderedBin) {
  PartModel box = BoxPart(Vec3f(60, 40, 20));
  TestScene ts;
  ts.models = {&box};
  // A camera yawed 12 deg and tilted 6 deg.
  ts.bin.T_camera_bin = Pose3d(Eigen::Translation3d(15, -10, 1000)) * Pose3d(Eigen::AngleAxisd(6 * M_PI / 180, Vec3d::UnitY())) *
                        Pose3d(Eigen::AngleAxisd(M_PI, Vec3d::UnitX())) * Pose3d(Eigen::AngleAxisd(12 * M_PI / 180, Vec3d::UnitZ()));
  ts.Add(0, Vec3d(0, 0, 10));
  ts.Add(0, Vec3d(-100, 60, 10), RotZ(40));
  ts.Add(0, Vec3d(90, -50, 30), RotX(20));
  const DetectScene s = ts.Scene();
  const BinDetectResult r = DetectBin(*s.depth, *s.K);
  ASSERT_TRUE(r.bin.has_value()) << r.message;
  ExpectBinNear(*r.bin, ts.bin);
  EXPECT_LT(r.rim_rms_mm, 1.5);  // the rim plane plus the top mm of the inner walls
  EXPECT_LT(r.floor_rms_mm, 1.5);
  // Read at every 3rd pixel (BinDetectConfig::max_pixels below the image's
  // 307 200, as for a 2.3 MP frame at the default): the same bin from a
  // ninth of the points.
  BinDetectConfig sparse;
  sparse.max_pixels = 50000;
  const BinDetectResult rs = DetectBin(*s.depth, *s.K, sparse);
  ASSERT_TRUE(rs.bin.has_value()) << rs.message;
  ExpectBinNear(*rs.bin, ts.bin);
  EXPECT_LT(rs.rim_inliers * 7, r.rim_inliers);
  EXPECT_GT(rs.rim_inliers * 11, r.rim_inliers);
  EXPECT_LT(rs.floor_inliers * 7, r.floor_inliers);
}

TEST(DetectBin, NothingLikeABinGivesAnEmptyResult) {
  CameraIntrinsics K;
  K.fx = K.fy = 600, K.cx = 319.5, K.cy = 239.5, K.width = 640, K.height = 480;
  DepthImage flat(640, 480, 1000.0f);
  const BinDetectResult r = DetectBin(flat, K);
  EXPECT_FALSE(r.bin.has_value());
  EXPECT_FALSE(r.message.empty());
  DepthImage empty(640, 480, 0.0f);
  EXPECT_FALSE(DetectBin(empty, K).bin.has_value());
  EXPECT_THROW(DetectBin(DepthImage(10, 10, 1.0f), K), InputError);
}

// Several bins in view (a kitting rack): three bins side by side on one
// floor, 40 mm apart, the camera above the middle one and the parts in the
// left one. Their rims share one plane whose ring is no bin; the left bin's
// own ring is, and it holds the parts. Picks are planned in it, none
// rejected for walls of a bin that does not hold them.
TEST(DetectBin, WithSeveralBinsInViewTakesTheOneHoldingTheParts) {
  PartModel box = BoxPart(Vec3f(60, 40, 20));
  TestScene ts;
  ts.models = {&box};
  ts.render_bin = false;
  ts.bin.inner_size_mm = Vec3d(180, 300, 120);
  const Pose3d T_camera_middle = ts.bin.T_camera_bin;
  std::vector<BinModel> bins(3, ts.bin);
  for (int k = 0; k < 3; ++k)
    bins[std::size_t(k)].T_camera_bin = T_camera_middle * Pose3d(Eigen::Translation3d(220.0 * (k - 1), 0, 0));
  ts.bin = bins[0];  // the parts lie in the left bin
  ts.Add(0, Vec3d(0, 40, 10));
  ts.Add(0, Vec3d(-20, -60, 10), RotZ(30));
  ts.Add(0, Vec3d(30, -10, 30), RotZ(80));
  DetectScene scene = ts.Scene();
  std::vector<TriangleMesh> meshes;
  for (const BinModel& b : bins) meshes.push_back(MakeBinMesh(b));
  std::vector<RenderInstance> ri;
  for (std::size_t k = 0; k < bins.size(); ++k) ri.push_back({&meshes[k], bins[k].T_camera_bin});
  for (std::size_t i = 0; i < ts.parts.size(); ++i) ri.push_back({&box.mesh, ts.T_camera_object(int(i))});
  scene.depth = RenderDepth(ri, ts.K).depth;

  const BinDetectResult found = DetectBin(*scene.depth, ts.K);
  ASSERT_TRUE(found.bin.has_value()) << found.message;
  ExpectBinNear(*found.bin, bins[0]);
  EXPECT_NE(found.message.find("of 3 bins in view"), std::string::npos) << found.message;
  // The parts in the middle bin instead: that one is taken.
  std::vector<RenderInstance> ri_middle(ri.begin(), ri.begin() + 3);
  std::vector<Pose3d> moved;
  for (std::size_t i = 0; i < ts.parts.size(); ++i) moved.push_back(bins[1].T_camera_bin * ts.parts[i].T_bin_object);
  for (const Pose3d& T : moved) ri_middle.push_back({&box.mesh, T});
  const BinDetectResult middle = DetectBin(RenderDepth(ri_middle, ts.K).depth, ts.K);
  ASSERT_TRUE(middle.bin.has_value()) << middle.message;
  ExpectBinNear(*middle.bin, bins[1]);

  PickConfig cfg = ts.Config();
  cfg.bin.reset();
  cfg.detect_bin = true;
  const PickResult r = PlanPicks(scene, ts.models, ts.Detections(), cfg);
  EXPECT_FALSE(r.picks.empty());
  for (const Rejection& x : r.rejected)
    EXPECT_NE(x.code, RejectCode::kHitsBinWall) << x.reason;
  for (const Rejection& x : r.rejected)
    EXPECT_NE(x.code, RejectCode::kOutsideBin) << x.reason;
}

// A kitting rack (the WRS scan in ../shared/data/wrs-pins): three bins side
// by side sharing their walls, so that their rims are one connected band, and
// each bin's front wall lower than its rim, so that no opening of the rim
// plane is closed all round. Every bin is found, the one holding the parts
// first; the front edge is where the side walls end.
TEST(DetectBin, ARackOfBinsSharingTheirWallsWithLowFrontsGivesEveryBin) {
  PartModel box = BoxPart(Vec3f(60, 40, 20));
  TestScene ts;
  ts.models = {&box};
  ts.render_bin = false;
  const double sx = 180, sy = 300, sz = 120, wall = 10, front = 40;
  ts.bin.inner_size_mm = Vec3d(sx, sy, sz);
  const Pose3d T_camera_middle = ts.bin.T_camera_bin;
  std::vector<BinModel> bins(3, ts.bin);
  TriangleMesh rack;
  for (int k = 0; k < 3; ++k) {
    bins[std::size_t(k)].T_camera_bin = T_camera_middle * Pose3d(Eigen::Translation3d((sx + wall) * (k - 1), 0, 0));
    bins[std::size_t(k)].wall_thickness_mm = wall;
    const float x0 = float((sx + wall) * (k - 1));
    const auto add = [&](const Vec3f& size, const Vec3f& centre) {
      const TriangleMesh b = BoxMesh(size, centre);
      const int base = int(rack.vertices.size());
      rack.vertices.insert(rack.vertices.end(), b.vertices.begin(), b.vertices.end());
      for (const Vec3i& f : b.faces) rack.faces.push_back(f + Vec3i::Constant(base));
    };
    const float fx = float(sx), fy = float(sy), fz = float(sz), fw = float(wall);
    add(Vec3f(fx + 2 * fw, fy + 2 * fw, fw), Vec3f(x0, 0, -0.5f * fw));                  // floor
    add(Vec3f(fw, fy + 2 * fw, fz), Vec3f(x0 - 0.5f * (fx + fw), 0, 0.5f * fz));        // side walls,
    add(Vec3f(fw, fy + 2 * fw, fz), Vec3f(x0 + 0.5f * (fx + fw), 0, 0.5f * fz));        // shared with the neighbours
    add(Vec3f(fx, fw, fz), Vec3f(x0, 0.5f * (fy + fw), 0.5f * fz));                     // back wall
    add(Vec3f(fx, fw, float(front)), Vec3f(x0, -0.5f * (fy + fw), 0.5f * float(front)));  // low front
  }
  ts.bin = bins[0];
  ts.Add(0, Vec3d(0, 40, 10));
  ts.Add(0, Vec3d(-20, -60, 10), RotZ(30));
  ts.Add(0, Vec3d(30, -10, 30), RotZ(80));
  std::vector<RenderInstance> ri{{&rack, T_camera_middle}};
  for (std::size_t i = 0; i < ts.parts.size(); ++i) ri.push_back({&box.mesh, ts.T_camera_object(int(i))});
  const DepthImage depth = RenderDepth(ri, ts.K).depth;

  const BinDetectResult found = DetectBin(depth, ts.K);
  ASSERT_TRUE(found.bin.has_value()) << found.message;
  ASSERT_EQ(found.bins_in_view.size(), 3u) << found.message;
  EXPECT_TRUE(found.bins_in_view[0].T_camera_bin.isApprox(found.bin->T_camera_bin));
  for (const BinModel& truth : bins) {
    const BinModel* got = nullptr;
    for (const BinModel& b : found.bins_in_view)
      if ((b.T_camera_bin.translation() - truth.T_camera_bin.translation()).head<2>().norm() < 0.25 * sx) got = &b;
    ASSERT_NE(got, nullptr) << "no bin found near " << truth.T_camera_bin.translation().transpose();
    const Mat3d R = truth.T_camera_bin.linear().transpose() * got->T_camera_bin.linear();
    EXPECT_GT(R(2, 2), std::cos(1.0 * M_PI / 180));
    const bool along_x = std::abs(R(0, 0)) > std::abs(R(1, 0));
    const Vec3d size(along_x ? got->inner_size_mm.x() : got->inner_size_mm.y(),
                     along_x ? got->inner_size_mm.y() : got->inner_size_mm.x(), got->inner_size_mm.z());
    // The open front: the box reaches to the side walls' ends, the front wall's thickness further.
    EXPECT_NEAR(size.x(), sx, 4.0);
    EXPECT_NEAR(size.y(), sy + 0.5 * wall, 0.5 * wall + 4.0);
    EXPECT_NEAR(size.z(), sz, 4.0);
    const Vec3d off = truth.T_camera_bin.inverse() * got->T_camera_bin.translation();
    EXPECT_LT(std::abs(off.x()), 4.0);
    EXPECT_LT(std::abs(off.y()), 0.5 * wall + 4.0);
    EXPECT_LT(std::abs(off.z()), 4.0);
  }
  // The bin holding the parts comes first.
  EXPECT_LT((found.bin->T_camera_bin.translation() - bins[0].T_camera_bin.translation()).head<2>().norm(), 0.25 * sx);
}

// A bin on a table with a wall behind it that stands 450 mm above the rim
// and fills more than a quarter of the view: the nearest quarter of the depth is mostly
// the wall, and the largest plane among it no rim. The levels of what faces
// the camera, measured up from the table, hold the rim.
TEST(DetectBin, AWallBehindTheBinNearerThanItsRimDoesNotHideIt) {
  PartModel box = BoxPart(Vec3f(60, 40, 20));
  TestScene ts;
  ts.models = {&box};
  ts.render_bin = false;
  ts.bin.inner_size_mm = Vec3d(300, 220, 150);
  ts.bin.wall_thickness_mm = 10;
  ts.Add(0, Vec3d(0, 40, 10));
  ts.Add(0, Vec3d(-60, -50, 10), RotZ(30));
  const Vec3d in = ts.bin.inner_size_mm;
  const float t = float(ts.bin.wall_thickness_mm);
  TriangleMesh scene_mesh = MakeBinMesh(ts.bin);
  const auto add = [&](const Vec3f& size, const Vec3f& centre) {
    const TriangleMesh b = BoxMesh(size, centre);
    const int base = int(scene_mesh.vertices.size());
    scene_mesh.vertices.insert(scene_mesh.vertices.end(), b.vertices.begin(), b.vertices.end());
    for (const Vec3i& f : b.faces) scene_mesh.faces.push_back(f + Vec3i::Constant(base));
  };
  add(Vec3f(3000, 3000, 20), Vec3f(0, 0, -float(ts.bin.floor_thickness_mm) - 10));            // the table
  add(Vec3f(3000, 20, float(in.z()) + 450), Vec3f(0, 0.5f * float(in.y()) + t + 20, 0.5f * (float(in.z()) + 450)));  // the wall
  std::vector<RenderInstance> ri{{&scene_mesh, ts.bin.T_camera_bin}};
  for (std::size_t i = 0; i < ts.parts.size(); ++i) ri.push_back({&box.mesh, ts.T_camera_object(int(i))});
  const DepthImage depth = RenderDepth(ri, ts.K).depth;
  int wall_px = 0, valid = 0;
  for (float z : depth.data) valid += z > 0, wall_px += z > 0 && z < 1000 - in.z() - 5;
  ASSERT_GT(wall_px * 4, valid) << "the wall should fill more than the nearest quarter";
  const BinDetectResult r = DetectBin(depth, ts.K);
  ASSERT_TRUE(r.bin.has_value()) << r.message;
  ExpectBinNear(*r.bin, ts.bin);
}

TEST(BinModel, MeshIsClosedBoxesAroundTheInnerVolume) {
  BinModel b;
  b.inner_size_mm = Vec3d(400, 300, 200);
  const TriangleMesh m = MakeBinMesh(b);
  EXPECT_EQ(m.faces.size(), 60u);
  b.inner_size_mm.y() = 0;
  EXPECT_THROW(b.Validate("bin.json"), InputError);
}

}  // namespace
}  // namespace binpick::test

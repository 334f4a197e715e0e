#pragma once
// The bin (load carrier): an open box the parts lie in. No I/O (JSON lives in
// io/pick_json.hpp).
//
// Bin frame: origin at the centre of the inner floor, +z up (out of the bin,
// towards the camera), x and y along the walls. The inner volume is
// [-sx/2, sx/2] x [-sy/2, sy/2] x [0, sz] with inner_size_mm = (sx, sy, sz);
// the walls are wall_thickness_mm thick outside it and their top (the rim) is at z = sz.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.hpp"
#include "core/image.hpp"
#include "core/mesh.hpp"
#include "core/types.hpp"

namespace binpick {

struct BinModel {
  Pose3d T_camera_bin = Pose3d::Identity();
  Vec3d inner_size_mm = Vec3d::Zero();
  double wall_thickness_mm = 10;
  double floor_thickness_mm = 10;

  // Throws InputError(source, ...) for non-positive sizes or a non-rotation pose.
  void Validate(const std::string& source = "bin") const;
  // Unit "up" direction of the bin (its +z) in the camera frame.
  Vec3d UpInCamera() const { return T_camera_bin.linear().col(2); }
};

// Closed mesh of the bin (floor slab + four walls), in the bin frame. For
// rendering test scenes and overlays.
TriangleMesh MakeBinMesh(const BinModel& bin);

// Load-carrier detection from a depth image, for when no bin file is given.
// Method (a robust stand-in for CADMatch's load-carrier detection):
//   1. the rim: RANSAC plane over the points nearest to the camera (normal
//      within max_tilt of the optical axis), its inliers = the highest ring;
//   2. the rim's rectangle: principal axes of the inlier ring in the plane,
//      inner edges from the ring's inner boundary on each side;
//   3. the floor: the farthest well-populated level below the rim inside the
//      inner rectangle, refined by a least-squares plane;
//   4. when the nearest points' plane is no rim: the levels of the surfaces
//      facing the camera, measured up from the largest of them (a table or
//      a floor), are tried as the rim instead, nearest first.
struct BinDetectConfig {
  double max_tilt_deg = 30;         // rim normal vs optical axis
  double plane_tolerance_mm = 3;    // RANSAC inlier distance
  double nearest_fraction = 0.25;   // rim candidates: this nearest fraction of valid points
  double min_ring_fraction = 0.01;  // rim inliers needed, fraction of valid points
  double min_floor_points = 50;     // points needed on the floor level
  double histogram_bin_mm = 2;      // height histogram resolution for the floor level
  int ransac_iterations = 300;
  // When the nearest points' plane is no rim (a wall or a rack behind the bins stands nearer): this many levels of the
  // camera-facing surfaces are tried as the rim, nearest first (see DetectBin); 0 = none. Higher: more candidates,
  // more time.
  int rim_levels_tried = 2;
  std::uint64_t seed = 1;
  // Pixels read: every s-th in both directions, s the smallest that keeps (W / s) x (H / s) within this (0 = every
  // pixel); min_floor_points counts the pixels read. Lower: faster; rim and floor are large planes and fit as well.
  std::size_t max_pixels = 400000;
  // Only these pixels are read (PickConfig::roi_px); none: the whole image.
  std::optional<PixelRect> pixels;
  // Of the rim band's pixels measured at the rim plane or below it, the fraction on the plane a rim needs: a bin's rim
  // is one continuous band, the tops of a heap of parts are not. Higher: fewer heaps taken for a bin, partly seen rims
  // rejected.
  double min_rim_coverage = 0.7;
  // A ring counts as a bin's rim only with walls at least this fraction of its shorter inner side high (here "_rel" is
  // of that side, not of a sampling step); less is a step (the top face of a part tilted in a pile, a tray's lip).
  // Higher: shallow bins are missed.
  double min_wall_height_rel = 0.15;
  // With several bins in view, the width of the ring of rim taken around each opening of the rim plane, mm: wide enough
  // for the rectangle's fit, narrower than the walls between bins in a rack.
  double opening_ring_mm = 8;
  // ... and the widest opening a bin has, mm (a 1200 x 800 mm pallet box), and its longest side over its shortest (a
  // gap beside a rack is longer). Higher: larger or narrower openings taken for bins.
  double max_opening_mm = 1500;
  double max_opening_aspect = 5;
};
struct BinDetectResult {
  std::optional<BinModel> bin;      // empty when no bin was found
  std::string message;              // why not, or a summary when found
  double rim_rms_mm = 0;            // plane-fit residual of the rim inliers
  double floor_rms_mm = 0;
  double rim_coverage = 0;          // BinDetectConfig::min_rim_coverage
  std::size_t rim_inliers = 0, floor_inliers = 0;
  // With several bins in view: all of them, `bin` first (then by the points
  // they hold); empty when one bin was found alone.
  std::vector<BinModel> bins_in_view;
};
// Throws InputError when the depth image size does not match K.
BinDetectResult DetectBin(const DepthImage& depth, const CameraIntrinsics& K, const BinDetectConfig& config = {});

}  // namespace binpick

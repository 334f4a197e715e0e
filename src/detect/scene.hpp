#pragma once
// Stage 1, PrepareScene: the ROI, normals and the subsampled scene samples,
// and the nearest-neighbour index of the cloud path.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "detect/detect.hpp"

namespace binpick {

// Scene after preprocessing: the subsampled points used for voting, and for
// the organized path the per-pixel data used by verification and ICP.
struct ScenePoints {
  std::vector<Vec3f> positions;    // camera frame, mm
  std::vector<Vec3f> normals;      // unit, towards the camera
  std::vector<std::uint8_t> edge;  // 1 where the sample lies on a depth discontinuity
  // Unit direction towards the sensor (camera frame). Organized input: -z at
  // the optical axis; clouds: the mean normal (scan normals face the sensor).
  Vec3f towards_sensor = -Vec3f::UnitZ();
  std::size_t size() const { return positions.size(); }
};
struct OrganizedScene {
  CameraIntrinsics K;
  DepthImage depth;            // the full input depth (mm, 0 = none); verification sees all of it
  Image<Vec3f> points;         // back-projected depth, NaN where invalid
  Image<Vec3f> normals;        // per-pixel normals towards the camera, NaN where unknown
  Mask roi;                    // 255 inside the ROI with valid depth
  // 255 inside the ROI box (depth band ignored) with valid depth. Scene
  // pixels outside it (the floor under the box, the walls) explain a model
  // point in verification with DetectConfig::verify.outside_box_weight only (ICP
  // still aligns with them: a part lying on the floor touches it); normals are
  // estimated inside it.
  Mask in_box;
  double median_depth_mm = 0;  // over the ROI
  // Pixel size of the cells verification claims (VerifyResult::claimed). One
  // size for all the models of a Detect call (their smallest sampling step),
  // so that the claims of different parts index the same cells in the
  // overlap suppression; 0 = from the verified model's own sampling step.
  int claim_cell_px = 0;
};
struct PreparedScene {
  ScenePoints samples;
  std::optional<OrganizedScene> organized;  // set for depth-image input
  std::vector<std::string> warnings;
};

// ROI mask over a depth image: valid depth inside the depth band and the box.
// Rows on up to `threads` threads (0 = all cores); the mask does not depend on it.
Mask SelectRoi(const DepthImage& depth, const CameraIntrinsics& K, const DetectRoi& roi, int threads = 1);
// ROI filter over an unorganized cloud (keeps normals aligned).
PointCloud SelectRoi(const PointCloud& cloud, const DetectRoi& roi);

// Per-pixel normals from the organized depth (4 cross products of differences
// at `radius_mm` physical radius, neighbours across depth jumps skipped),
// oriented towards the camera. `edge` is set to 255 where a neighbour within
// the radius is missing or across a jump. Rows on up to `threads` threads.
void EstimateOrganizedNormals(const Image<Vec3f>& points, const Mask& roi, const CameraIntrinsics& K,
                              double radius_mm, double jump_mm, Image<Vec3f>& normals, Mask& edge, int threads = 1);

// Normals for an unorganized cloud by PCA over the k nearest neighbours,
// oriented towards `viewpoint`.
std::vector<Vec3f> EstimateCloudNormals(const std::vector<Vec3f>& points, int k, const Vec3f& viewpoint,
                                        int threads);

// Voxel subsampling keeping one sample per (voxel, normal cluster): the mean
// position and mean normal of the points of the cluster (Vidal 2018). Points
// with a NaN normal are skipped. `edge` (may be empty) marks input points on
// discontinuities; a sample is an edge sample when most of its points are.
// Output order depends only on the input order.
ScenePoints VoxelSubsample(const std::vector<Vec3f>& points, const std::vector<Vec3f>& normals,
                           const std::vector<std::uint8_t>& edge, double voxel_mm, double normal_split_deg);

// The whole preprocessing: ROI, normals, subsampling at `step_mm`. Throws
// InputError for a scene without input, intrinsics that do not match the image
// size, or no valid depth in the ROI.
PreparedScene PrepareScene(const DetectScene& scene, const DetectRoi& roi, double step_mm, const DetectConfig& config);

// A nearest-neighbour index over scene samples (for the cloud path). Borrows
// `points`, which must outlive it; const queries are thread-safe.
class SceneKdTree {
 public:
  explicit SceneKdTree(const std::vector<Vec3f>& points);
  ~SceneKdTree();
  SceneKdTree(const SceneKdTree&) = delete;
  SceneKdTree& operator=(const SceneKdTree&) = delete;
  // Index of the nearest point and its squared distance; false when empty.
  bool Nearest(const Vec3f& q, std::uint32_t& index, float& dist2) const;

 private:
  struct Impl;
  Impl* impl_;
};

}  // namespace binpick

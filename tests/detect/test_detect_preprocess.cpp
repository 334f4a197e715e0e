// Preprocessing oracles: ROI masks against brute force, organized normals on
// planes of known orientation, voxel subsampling against a brute-force voxel
// grouping, and the input checks.
#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <random>
#include <tuple>

#include "core/error.hpp"
#include "detect/cluster.hpp"
#include "detect/conflicts.hpp"
#include "detect/planes.hpp"
#include "detect/scene.hpp"
#include "detect_test_util.hpp"
#include "sim/mesh_builders.hpp"

namespace binpick {
namespace {

using test::MakePose;
using test::TestCamera;

TEST(DetectPreprocess, OrganizedNormalsOfATiltedPlaneMatchTheAnalyticNormal) {
  const CameraIntrinsics K = TestCamera();
  const TriangleMesh slab = sim::MakeBox(Vec3f(600, 600, 10));
  const Pose3d T = MakePose(0.5, -0.3, 0.2, Vec3d(0, 0, 500));
  const DepthImage depth = test::RenderTestDepth({{&slab, T}}, K);
  const PointCloud cloud = BackProject(depth, K);
  Image<Vec3f> points(K.width, K.height, Vec3f::Zero());
  points.data = cloud.positions;
  Mask roi(K.width, K.height, 0);
  for (std::size_t i = 0; i < depth.data.size(); ++i) roi.data[i] = depth.data[i] > 0 ? 255 : 0;
  Image<Vec3f> normals;
  Mask edge;
  EstimateOrganizedNormals(points, roi, K, 3.0, 3.0, normals, edge);
  // The visible face is the +z face of the slab (facing the camera).
  Vec3f expected = (T.linear() * Vec3d::UnitZ()).cast<float>();
  if (expected.z() > 0) expected = -expected;
  int checked = 0;
  for (int v = 10; v < K.height - 10; ++v)
    for (int u = 10; u < K.width - 10; ++u) {
      if (!roi.at(u, v)) continue;
      bool near_border = false;  // the slab's silhouette is a real discontinuity
      for (int dv = -8; dv <= 8; ++dv)
        for (int du = -8; du <= 8; ++du) near_border |= !(depth.at(u + du, v + dv) > 0);
      if (near_border) continue;
      const Vec3f& n = normals.at(u, v);
      ASSERT_TRUE(std::isfinite(n.x())) << u << "," << v;
      EXPECT_GT(n.dot(expected), std::cos(1.0 * M_PI / 180)) << u << "," << v;
      EXPECT_EQ(edge.at(u, v), 0) << u << "," << v;
      ++checked;
    }
  EXPECT_GT(checked, 10000);
}

TEST(DetectPreprocess, DepthJumpsAreFlaggedAsEdges) {
  const CameraIntrinsics K = TestCamera();
  const TriangleMesh back = sim::MakeBox(Vec3f(800, 800, 10));
  const TriangleMesh front = sim::MakeBox(Vec3f(60, 60, 60));
  const Pose3d T_back = MakePose(0, 0, 0, Vec3d(0, 0, 700));
  const Pose3d T_front = MakePose(0, 0, 0, Vec3d(0, 0, 500));
  const DepthImage depth = test::RenderTestDepth({{&back, T_back}, {&front, T_front}}, K);
  const PointCloud cloud = BackProject(depth, K);
  Image<Vec3f> points(K.width, K.height, Vec3f::Zero());
  points.data = cloud.positions;
  Mask roi(K.width, K.height, 255);
  Image<Vec3f> normals;
  Mask edge;
  EstimateOrganizedNormals(points, roi, K, 3.0, 3.0, normals, edge);
  // A jump to a 4-neighbour 1 px away makes an edge (the normal radius is at
  // least 1 px); a pixel with no jump within 5 px along the axes is not one.
  auto jump_within = [&](int u, int v, int reach) {
    for (int d = 1; d <= reach; ++d)
      for (auto [du, dv] : {std::pair{d, 0}, std::pair{-d, 0}, std::pair{0, d}, std::pair{0, -d}})
        if (std::abs(depth.at(u + du, v + dv) - depth.at(u, v)) > 50) return true;
    return false;
  };
  int edges_found = 0;
  for (int v = 5; v < K.height - 5; ++v)
    for (int u = 5; u < K.width - 5; ++u) {
      if (jump_within(u, v, 1)) {
        EXPECT_EQ(edge.at(u, v), 255) << u << "," << v;
        ++edges_found;
      } else if (!jump_within(u, v, 5)) {
        EXPECT_EQ(edge.at(u, v), 0) << u << "," << v;
      }
    }
  EXPECT_GT(edges_found, 100);
  // Rows on two threads: the same normals (bit for bit) and edges.
  Image<Vec3f> normals2;
  Mask edge2;
  EstimateOrganizedNormals(points, roi, K, 3.0, 3.0, normals2, edge2, 2);
  EXPECT_EQ(edge2.data, edge.data);
  ASSERT_EQ(normals2.data.size(), normals.data.size());
  EXPECT_EQ(0, std::memcmp(normals2.data.data(), normals.data.data(), normals.data.size() * sizeof(Vec3f)));
}

// Against a brute-force grouping, at a voxel size with more voxels (~87 000)
// than the hash table starts with: the samples are the voxels' means, in the
// order each voxel first appears.
TEST(DetectPreprocess, VoxelSubsampleMatchesBruteForceGrouping) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> U(-50, 50);
  std::vector<Vec3f> pts, nrm;
  for (int i = 0; i < 150000; ++i) {
    pts.emplace_back(U(rng), U(rng), U(rng) + 300);
    nrm.push_back(Vec3f(0, 0, -1));
  }
  for (const double voxel : {8.0, 2.0}) {  // powers of two: the reciprocal is exact, so boundaries agree
    const ScenePoints s = VoxelSubsample(pts, nrm, {}, voxel, 30);
    using Key = std::tuple<int, int, int>;
    auto key_of = [&](const Vec3f& p) {
      return Key(int(std::floor(p.x() / voxel)), int(std::floor(p.y() / voxel)), int(std::floor(p.z() / voxel)));
    };
    std::map<Key, std::pair<Vec3d, int>> groups;
    std::vector<Key> first_seen;
    for (const Vec3f& p : pts) {
      const Key key = key_of(p);
      auto it = groups.find(key);
      if (it == groups.end()) {
        it = groups.emplace(key, std::make_pair(Vec3d::Zero().eval(), 0)).first;
        first_seen.push_back(key);
      }
      it->second.first += p.cast<double>();
      it->second.second += 1;
    }
    ASSERT_EQ(s.size(), groups.size());
    for (std::size_t i = 0; i < s.size(); ++i) {
      const auto& g = groups.at(first_seen[i]);
      const Vec3d mean = g.first / g.second;
      EXPECT_LT((mean - s.positions[i].cast<double>()).norm(), 1e-3) << voxel << " " << i;
      EXPECT_NEAR(s.normals[i].z(), -1.0f, 1e-6f);
    }
  }
}

TEST(DetectPreprocess, VoxelSubsampleKeepsDifferentlyOrientedSurfacesApart) {
  // Two points in one voxel on the two sides of a thin wall (Vidal 2018).
  const std::vector<Vec3f> pts{{0.1f, 0.1f, 0.1f}, {0.2f, 0.1f, 0.1f}, {0.3f, 0.2f, 0.1f}};
  const std::vector<Vec3f> nrm{{1, 0, 0}, {-1, 0, 0}, {0.99f, 0.141f, 0}};
  const ScenePoints s = VoxelSubsample(pts, nrm, {1, 0, 1}, 5.0, 30.0);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_NEAR(s.positions[0].x(), 0.2f, 1e-6f);  // points 0 and 2
  EXPECT_NEAR(s.positions[1].x(), 0.2f, 1e-6f);  // point 1
  EXPECT_EQ(s.edge[0], 1);
  EXPECT_EQ(s.edge[1], 0);
  EXPECT_GT(s.normals[0].x(), 0.99f);
  EXPECT_LT(s.normals[1].x(), -0.99f);
}

TEST(DetectPreprocess, RoiBoxAndDepthBandMatchBruteForce) {
  const CameraIntrinsics K = TestCamera(64, 48, 60);
  DepthImage depth(64, 48, 0.0f);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> Z(300, 900);
  for (float& z : depth.data) z = (rng() % 10 == 0) ? 0.0f : Z(rng);
  DetectRoi roi;
  roi.min_depth_mm = 400;
  roi.max_depth_mm = 800;
  roi.T_camera_box = MakePose(0.2, 0.1, 0.3, Vec3d(20, -10, 600));
  roi.box_size = Vec3d(300, 200, 250);
  const Mask m = SelectRoi(depth, K, roi);
  EXPECT_EQ(SelectRoi(depth, K, roi, 2).data, m.data);  // rows on two threads: the same mask
  int inside = 0;
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) {
      const float z = depth.at(u, v);
      bool in = z > 0 && z >= 400 && z <= 800;
      if (in) {
        const Vec3d p = roi.T_camera_box->inverse() * K.Unproject(u, v, z).cast<double>();
        in = std::abs(p.x()) <= 150 && std::abs(p.y()) <= 100 && std::abs(p.z()) <= 125;
      }
      EXPECT_EQ(m.at(u, v) != 0, in) << u << "," << v;
      inside += in;
    }
  EXPECT_GT(inside, 50);
  EXPECT_LT(inside, 48 * 64 / 2);
}

TEST(DetectPreprocess, BadInputIsAnInputError) {
  const CameraIntrinsics K = TestCamera(64, 48, 60);
  DetectScene scene;
  scene.depth = DepthImage(64, 48, 500.0f);
  scene.K = TestCamera(640, 480, 600);  // does not match the image
  DetectConfig config;
  EXPECT_THROW(PrepareScene(scene, {}, 2.0, config), InputError);
  scene.K = K;
  DetectRoi band;
  band.min_depth_mm = 600;
  band.max_depth_mm = 700;  // no depth in the band
  EXPECT_THROW(PrepareScene(scene, band, 2.0, config), InputError);
  DetectRoi bad;
  bad.min_depth_mm = 800;
  bad.max_depth_mm = 700;
  EXPECT_THROW(PrepareScene(scene, bad, 2.0, config), InputError);
  EXPECT_THROW(PrepareScene(DetectScene{}, {}, 2.0, config), InputError);
  const PreparedScene ok = PrepareScene(scene, {}, 2.0, config);
  EXPECT_TRUE(ok.organized.has_value());
  EXPECT_GT(ok.samples.size(), 0u);
}

Candidate ScoredCandidate(double score, std::vector<std::uint32_t> claimed) {
  Candidate c;
  c.detection.score = score;
  c.claimed = std::move(claimed);
  return c;
}

TEST(DetectPreprocess, SuppressOverlapsKeepsTheExactNonConflictingSet) {
  DetectConfig config;
  config.conflicts.max_overlap = 0.3;
  std::vector<Candidate> c;
  c.push_back(ScoredCandidate(0.9, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
  c.push_back(ScoredCandidate(0.8, {5, 6, 7, 8, 9, 10, 11, 12, 13, 14}));  // 50 % overlap: dropped
  c.push_back(ScoredCandidate(0.7, {9, 20, 21, 22, 23, 24, 25, 26, 27, 28}));  // 10 %: kept, claims 9 new
  c.push_back(ScoredCandidate(0.95, {40, 41}));
  c.push_back(ScoredCandidate(0.5, {}));  // explains nothing: dropped
  const std::vector<Detection> kept = SuppressOverlaps(c, config);
  ASSERT_EQ(kept.size(), 3u);
  EXPECT_DOUBLE_EQ(kept[0].score, 0.95);
  EXPECT_DOUBLE_EQ(kept[1].score, 0.9);
  EXPECT_DOUBLE_EQ(kept[2].score, 0.7);
  EXPECT_EQ(kept[2].inlier_count, 9);
}

// A reading straddling accepted instances must reach min_score on the points
// they leave it (score x fresh fraction), not only on all of its own: a
// bracket turned in its plane explains the true part's base plate and a
// neighbour's rim.
TEST(DetectPreprocess, SuppressOverlapsWantsTheScoreOnTheFreshPoints) {
  std::vector<Candidate> c;
  c.push_back(ScoredCandidate(0.95, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
  c.push_back(ScoredCandidate(0.9, {20, 21, 22, 23, 24, 25, 26, 27, 28, 29}));
  // 2 of its 10 points are the first instance's, 2 the second's (20 % from each:
  // under conflicts.max_overlap); 0.75 x 0.6 fresh = 0.45.
  c.push_back(ScoredCandidate(0.75, {0, 1, 20, 21, 40, 41, 42, 43, 44, 45}));
  DetectConfig config;
  config.conflicts.max_overlap = 0.3;
  config.min_score = 0.6;
  EXPECT_EQ(SuppressOverlaps(c, config).size(), 2u);
  config.min_score = 0.4;  // 0.45 on its fresh points: enough
  const std::vector<Detection> kept = SuppressOverlaps(c, config);
  ASSERT_EQ(kept.size(), 3u);
  EXPECT_EQ(kept[2].inlier_count, 6);
}

// A candidate dropped for an instance is kept as one of its alternatives when
// it is the same part, verified, within conflicts.alternative_rank_fraction of its rank
// and turned away from it (and from the alternatives already kept).
TEST(DetectPreprocess, SuppressOverlapsKeepsCloseReadingsAsAlternatives) {
  DetectConfig config;
  auto cand = [](double rank, double turn_deg, int model, double score = 0.9) {
    Candidate c;
    c.detection.model_index = model;
    c.detection.score = score;
    c.detection.T_camera_object.linear() = Eigen::AngleAxisd(turn_deg * M_PI / 180, Vec3d::UnitX()).toRotationMatrix();
    c.rank = rank;
    c.claimed = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
    return c;
  };
  std::vector<Candidate> c;
  c.push_back(cand(100, 0, 0));          // the instance
  c.push_back(cand(95, 180, 0));         // end for end: an alternative
  c.push_back(cand(90, 175, 0));         // the same as the one before: not again
  c.push_back(cand(85, 10, 0));          // a near-duplicate of the instance: no
  c.push_back(cand(85, 90, 1));          // another part: no
  c.push_back(cand(70, 90, 0));          // under 0.8 of the rank: no
  c.push_back(cand(90, 90, 0, 0.4));     // under min_score: no
  c.push_back(cand(82, 90, 0));          // a third reading: yes
  c.push_back(cand(81, 45, 0));          // 45 deg from all three: yes (Detect caps at conflicts.max_alternatives)
  const std::vector<Detection> kept = SuppressOverlaps(c, config);
  ASSERT_EQ(kept.size(), 1u);
  ASSERT_EQ(kept[0].alternatives.size(), 3u);
  EXPECT_NEAR(RotationAngle(kept[0].alternatives[0].linear(), Mat3d::Identity()), M_PI, 1e-9);
  EXPECT_NEAR(RotationAngle(kept[0].alternatives[1].linear(), Mat3d::Identity()), M_PI / 2, 1e-9);
  EXPECT_NEAR(RotationAngle(kept[0].alternatives[2].linear(), Mat3d::Identity()), M_PI / 4, 1e-9);
  config.conflicts.max_alternatives = 0;
  EXPECT_TRUE(SuppressOverlaps(c, config)[0].alternatives.empty());
}

// ScreenClusters: everything without a limit (or with no more clusters than
// it); with one, the first cluster.refined_by_votes (clusters come best votes first)
// and the cluster.refined_clusters best unrefined scores, in cluster order.
TEST(DetectPreprocess, ScreeningKeepsTheBestVotedAndTheBestScoredClusters) {
  std::vector<VerifyResult> v(8);
  const double scores[8] = {0.1, 0.9, 0.2, 0.8, 0.3, 0.95, 0.0, 0.8};
  for (std::size_t i = 0; i < v.size(); ++i) v[i].score = scores[i];
  DetectConfig config;
  EXPECT_EQ(ScreenClusters(v, config).size(), 8u);  // off by default
  config.cluster.refined_clusters = 8;
  EXPECT_EQ(ScreenClusters(v, config).size(), 8u);
  config.cluster.refined_clusters = 3;
  config.cluster.refined_by_votes = 0;
  EXPECT_EQ(ScreenClusters(v, config), (std::vector<std::uint32_t>{1, 3, 5}));  // 0.8 tie: the earlier (more votes)
  config.cluster.refined_by_votes = 2;
  EXPECT_EQ(ScreenClusters(v, config), (std::vector<std::uint32_t>{0, 1, 3, 5}));
  EXPECT_TRUE(ScreenClusters({}, config).empty());
}

}  // namespace
}  // namespace binpick

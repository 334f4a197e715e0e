// Pose clustering (Drost et al. 2010 §3.4; 000 §III-B; 001 §3.2): greedy
// agglomeration in decreasing vote order with translation and rotation
// thresholds, distances minimised over the part's symmetries, summed votes as
// the cluster score and a vote-weighted, symmetry-aligned mean pose.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "detect/cluster.hpp"

namespace binpick {
namespace {

// Rotations equivalent to the identity under the part's discrete symmetries
// (identity first).
std::vector<Pose3f> SymmetryPoses(const PartModel& model) {
  std::vector<Pose3f> s{Pose3f::Identity()};
  for (const Pose3d& T : model.symmetries.discrete) s.push_back(T.cast<float>());
  return s;
}

struct Seed {
  Pose3f T;       // seed pose (highest-vote member)
  Vec3f centre;   // model centre in the camera frame
  std::size_t cluster;
};

// Rotation distance as the cosine-like trace measure: trace(Ra^T Rb) >= thr.
inline float RotTrace(const Mat3f& Ra, const Mat3f& Rb) { return (Ra.transpose() * Rb).trace(); }

}  // namespace

std::vector<PoseCluster> ClusterPoses(const std::vector<PoseHypothesis>& hypotheses, const PartModel& model,
                                      const DetectConfig& config) {
  std::vector<PoseCluster> clusters;
  if (hypotheses.empty()) return clusters;
  std::vector<std::uint32_t> order(hypotheses.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return hypotheses[a].votes > hypotheses[b].votes; });

  const std::vector<Pose3f> syms = SymmetryPoses(model);
  const bool continuous = !model.symmetries.continuous.empty();
  const Vec3f axis = continuous ? model.symmetries.continuous[0].axis.cast<float>().normalized() : Vec3f::UnitZ();
  Vec3f centre_obj = Vec3f::Zero();
  if (!model.samples.empty()) {
    for (const Vec3f& p : model.samples.positions) centre_obj += p;
    centre_obj /= float(model.samples.size());
  }
  const float t_thr = float(config.cluster.translation_diam * model.diameter);
  const float t_thr2 = t_thr * t_thr;
  const float cos_thr = float(std::cos(config.cluster.rotation_deg * M_PI / 180.0));
  const float trace_thr = 1.0f + 2.0f * cos_thr;  // trace(R) = 1 + 2 cos(angle)
  const float inv_cell = 1.0f / std::max(t_thr, 1e-3f);

  // Seeds hashed by the grid cell of their centre; a query scans 27 cells.
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells;
  auto cell_key = [](int x, int y, int z) {
    return (std::uint64_t(std::uint32_t(x) & 0x1FFFFF) << 42) | (std::uint64_t(std::uint32_t(y) & 0x1FFFFF) << 21) |
           std::uint64_t(std::uint32_t(z) & 0x1FFFFF);
  };
  std::vector<Seed> seeds;
  // Members per cluster: hypothesis index and the symmetry aligning it to the seed.
  std::vector<std::vector<std::pair<std::uint32_t, int>>> members;

  for (std::uint32_t h : order) {
    const Pose3f& T = hypotheses[h].T_camera_object;
    const Vec3f c = T * centre_obj;
    const int gx = int(std::floor(c.x() * inv_cell)), gy = int(std::floor(c.y() * inv_cell)),
              gz = int(std::floor(c.z() * inv_cell));
    std::size_t best_seed = SIZE_MAX;
    int best_sym = 0;
    for (int dz = -1; dz <= 1 && best_seed == SIZE_MAX; ++dz)
      for (int dy = -1; dy <= 1 && best_seed == SIZE_MAX; ++dy)
        for (int dx = -1; dx <= 1 && best_seed == SIZE_MAX; ++dx) {
          auto it = cells.find(cell_key(gx + dx, gy + dy, gz + dz));
          if (it == cells.end()) continue;
          for (std::uint32_t si : it->second) {
            const Seed& s = seeds[si];
            if ((s.centre - c).squaredNorm() > t_thr2) continue;
            if (continuous) {
              // Only the axis direction is defined.
              if ((s.T.linear() * axis).dot(T.linear() * axis) >= cos_thr) {
                best_seed = si;
                best_sym = 0;
                break;
              }
              continue;
            }
            for (std::size_t k = 0; k < syms.size(); ++k) {
              if (RotTrace(s.T.linear(), T.linear() * syms[k].linear()) >= trace_thr) {
                best_seed = si;
                best_sym = int(k);
                break;
              }
            }
            if (best_seed != SIZE_MAX) break;
          }
        }
    if (best_seed == SIZE_MAX) {
      best_seed = seeds.size();
      seeds.push_back({T, c, best_seed});
      cells[cell_key(gx, gy, gz)].push_back(std::uint32_t(best_seed));
      clusters.emplace_back();
      members.emplace_back();
    }
    clusters[best_seed].votes += hypotheses[h].votes;
    clusters[best_seed].members += 1;
    members[best_seed].push_back({h, best_sym});
  }

  // Vote-weighted mean pose of each cluster, members aligned to the seed.
  for (std::size_t ci = 0; ci < clusters.size(); ++ci) {
    const Pose3f& seed = seeds[ci].T;
    if (continuous) {
      clusters[ci].T_camera_object = seed.cast<double>();
      continue;
    }
    const Eigen::Quaternionf q_seed(seed.linear());
    Eigen::Vector4d q_sum = Eigen::Vector4d::Zero();
    Vec3d t_sum = Vec3d::Zero();
    double w_sum = 0;
    for (const auto& [h, k] : members[ci]) {
      const Pose3f Tm = hypotheses[h].T_camera_object * syms[std::size_t(k)];
      Eigen::Quaternionf q(Tm.linear());
      if (q.dot(q_seed) < 0) q.coeffs() *= -1.0f;
      const double w = hypotheses[h].votes;
      q_sum += w * q.coeffs().cast<double>();
      t_sum += w * Tm.translation().cast<double>();
      w_sum += w;
    }
    Eigen::Quaterniond q_mean;
    q_mean.coeffs() = q_sum.normalized();
    Pose3d T = Pose3d::Identity();
    T.linear() = q_mean.toRotationMatrix();
    T.translation() = t_sum / w_sum;
    clusters[ci].T_camera_object = T;
  }
  std::vector<std::uint32_t> idx(clusters.size());
  std::iota(idx.begin(), idx.end(), 0u);
  std::stable_sort(idx.begin(), idx.end(), [&](std::uint32_t a, std::uint32_t b) { return clusters[a].votes > clusters[b].votes; });
  std::vector<PoseCluster> sorted;
  sorted.reserve(clusters.size());
  for (std::uint32_t i : idx) sorted.push_back(clusters[i]);
  return sorted;
}

std::vector<std::uint32_t> ScreenClusters(const std::vector<VerifyResult>& at_coarse, const DetectConfig& config) {
  const std::size_t n = at_coarse.size();
  std::vector<std::uint32_t> all(n);
  std::iota(all.begin(), all.end(), 0u);
  if (config.cluster.refined_clusters <= 0 || n <= std::size_t(config.cluster.refined_clusters)) return all;
  // Clusters arrive best votes first: the first cluster.refined_by_votes are kept,
  // then the best scores (ties: more votes) up to cluster.refined_clusters more.
  std::vector<std::uint8_t> keep(n, 0);
  const std::size_t by_votes = std::min(n, std::size_t(std::max(0, config.cluster.refined_by_votes)));
  for (std::size_t i = 0; i < by_votes; ++i) keep[i] = 1;
  std::vector<std::uint32_t> by_score = all;
  std::stable_sort(by_score.begin(), by_score.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return at_coarse[a].score > at_coarse[b].score; });
  by_score.resize(std::size_t(config.cluster.refined_clusters));
  for (std::uint32_t i : by_score) keep[i] = 1;
  std::vector<std::uint32_t> out;
  for (std::uint32_t i = 0; i < n; ++i)
    if (keep[i]) out.push_back(i);
  return out;
}

}  // namespace binpick

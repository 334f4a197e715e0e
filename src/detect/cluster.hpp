#pragma once
// Stages 3-4, Cluster and Screen: pose clustering, and the clusters refined.

#include <cstdint>
#include <optional>
#include <vector>

#include "detect/vote.hpp"
#include "detect/verify.hpp"

namespace binpick {

struct PoseCluster {
  Pose3d T_camera_object = Pose3d::Identity();  // vote-weighted mean of the members (symmetry-aligned)
  double votes = 0;                             // summed member votes
  int members = 0;
};

// Greedy clustering (Drost 2010 §3.4): hypotheses in decreasing vote order
// join the first cluster whose seed is within the translation threshold (of
// the model centre) and rotation threshold (minimised over the symmetries).
// Clusters are returned by decreasing summed votes.
std::vector<PoseCluster> ClusterPoses(const std::vector<PoseHypothesis>& hypotheses, const PartModel& model,
                                      const DetectConfig& config);

// The clusters refined (indices, ascending) given their clustered poses'
// verification, clusters ordered by votes: all of them, or with
// DetectConfig::cluster.refined_clusters the first cluster.refined_by_votes and the
// cluster.refined_clusters best scores.
std::vector<std::uint32_t> ScreenClusters(const std::vector<VerifyResult>& at_coarse, const DetectConfig& config);

}  // namespace binpick

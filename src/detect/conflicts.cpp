// Stage 7, ResolveConflicts: non-maximum suppression by the scene points
// each verified candidate claims, across models, with the alternatives kept.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "detect/conflicts.hpp"
#include "model/symmetry.hpp"

namespace binpick {
namespace {

// A candidate dropped for `winner`: kept as one of its alternatives when it
// is the same part, verified, close in rank and turned away from the winner
// and from the alternatives kept so far. Not capped here: symmetric
// equivalents are only known with the model (PruneSymmetricAlternatives).
void KeepAsAlternative(const Candidate& c, Detection& winner, double winner_rank, double rank, const DetectConfig& config) {
  const Detection& d = c.detection;
  if (config.conflicts.max_alternatives <= 0 || d.model_index != winner.model_index) return;
  if (d.score < config.min_score || rank < config.conflicts.alternative_rank_fraction * winner_rank) return;
  const double min_angle = config.cluster.rotation_deg * M_PI / 180.0;
  if (RotationAngle(d.T_camera_object.linear(), winner.T_camera_object.linear()) <= min_angle) return;
  for (const Pose3d& a : winner.alternatives)
    if (RotationAngle(d.T_camera_object.linear(), a.linear()) <= min_angle) return;
  winner.alternatives.push_back(d.T_camera_object);
}

}  // namespace

double NetExplained(const VerifyResult& v, const DetectConfig& config) {
  return double(v.explained) - config.verify.free_space_weight * v.free_space_violation * double(v.expected);
}

void PruneSymmetricAlternatives(Detection& d, const PartModel& model, const DetectConfig& config) {
  const double min_angle = config.cluster.rotation_deg * M_PI / 180.0;
  std::erase_if(d.alternatives, [&](const Pose3d& a) {
    return IsSymmetricRotation(model.symmetries, d.T_camera_object.linear().transpose() * a.linear(), min_angle);
  });
  const std::size_t keep = std::size_t(std::max(0, config.conflicts.max_alternatives));  // 0 or less: none
  if (d.alternatives.size() > keep) d.alternatives.resize(keep);
}

std::vector<Detection> SuppressOverlaps(std::vector<Candidate> candidates, const DetectConfig& config) {
  // Conflicts go to the earlier search pass (Candidate::pass), then to the
  // higher-ranked hypothesis (Candidate::rank, else the score); equal ranks
  // to the one explaining more scene points.
  auto evidence = [&](std::uint32_t i) {
    const Candidate& c = candidates[i];
    return (c.rank >= 0 ? c.rank : c.detection.score) + 1e-6 * double(c.claimed.size());
  };
  std::vector<std::uint32_t> order(candidates.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    if (candidates[a].pass != candidates[b].pass) return candidates[a].pass < candidates[b].pass;
    return evidence(a) > evidence(b);
  });
  std::uint32_t max_index = 0;
  for (const Candidate& c : candidates)
    for (std::uint32_t i : c.claimed) max_index = std::max(max_index, i);
  // owner[i]: 1 + index into `out` of the instance that claimed scene point i.
  std::vector<std::uint32_t> owner(std::size_t(max_index) + 1, 0);
  std::vector<std::uint32_t> per_owner;
  std::vector<Detection> out;
  std::vector<double> rank_of;  // conflict rank of each accepted instance
  for (std::uint32_t ci : order) {
    Candidate& c = candidates[ci];
    if (c.claimed.empty()) continue;
    // Dropped when one accepted instance already explains more than
    // conflicts.max_overlap of its points (the same part again, or a competing pose of
    // it), or when the points no accepted instance explains are under half of
    // its points or would not carry it past min_score on their own (a pose
    // straddling its neighbours).
    per_owner.assign(out.size() + 1, 0);
    std::size_t overlap = 0;
    for (std::uint32_t i : c.claimed) {
      per_owner[owner[i]]++;
      overlap += owner[i] != 0;
    }
    const double n = double(c.claimed.size());
    const double fresh_fraction = 1.0 - double(overlap) / n;
    bool conflict = fresh_fraction < 0.5 || c.detection.score * fresh_fraction < config.min_score;
    std::size_t by = 0;  // 1 + the instance that already explains too much of it
    for (std::size_t k = 1; k < per_owner.size() && !by; ++k)
      if (double(per_owner[k]) > config.conflicts.max_overlap * n) by = k;
    conflict = conflict || by != 0;
    if (conflict) {
      if (by) KeepAsAlternative(c, out[by - 1], rank_of[by - 1], evidence(ci), config);
      continue;
    }
    int fresh = 0;
    for (std::uint32_t i : c.claimed)
      if (!owner[i]) {
        ++fresh;
        owner[i] = std::uint32_t(out.size() + 1);
      }
    c.detection.inlier_count = fresh;
    out.push_back(std::move(c.detection));
    rank_of.push_back(evidence(ci));
    if (config.conflicts.max_instances > 0 && int(out.size()) >= config.conflicts.max_instances) break;
  }
  std::stable_sort(out.begin(), out.end(), [](const Detection& a, const Detection& b) { return a.score > b.score; });
  return out;
}

}  // namespace binpick

#pragma once
// Stage 7, ResolveConflicts: one instance per set of scene points, across models.

#include <cstdint>
#include <optional>
#include <vector>

#include "detect/verify.hpp"

namespace binpick {

// A verified instance and the scene points it explains (for NMS).
struct Candidate {
  Detection detection;
  std::vector<std::uint32_t> claimed;
  // Order of conflict resolution, higher first; negative = detection.score.
  // Detect() uses NetExplained at a finer tolerance, which separates a pose
  // from a near-miss (e.g. a plate-like part flipped over) that the coarse
  // score ties.
  double rank = -1;
  // Search pass that produced it (DetectConfig::second_pass.enabled). The conflicts
  // go to the earlier pass first: the second pass adds instances where the
  // first found none and does not trade one of its instances for another
  // reading of the same points (a rod end for end ranks about equal).
  int pass = 0;
};

// The conflict rank of a verified pose: the model points it explains less
// config.verify.free_space_weight times those behind which the scene is seen. Unlike
// the score, a fraction of the points expected visible, it does not favour a
// pose that hides part of the model: a disc flipped over, hub down into the
// pile, expects only its plate and explains all of it, but leaves the real
// hub's points unexplained.
double NetExplained(const VerifyResult& v, const DetectConfig& config);
// Non-maximum suppression by claimed scene points across all models: in
// decreasing rank order (Candidate::rank, else score), an instance is dropped
// when one accepted instance already claims more than config.conflicts.max_overlap of
// its points, or when its unclaimed points are under half of them or would
// score under config.min_score alone; survivors claim theirs. inlier_count
// becomes the number of points it claims first. A candidate dropped for one
// instance of its part, verified and within config.conflicts.alternative_rank_fraction
// of its rank, becomes one of its alternatives when turned more than
// cluster.rotation_deg from it and from those already kept (every such one:
// Detect() then drops the symmetric equivalents and keeps conflicts.max_alternatives;
// none when that is 0). Sorted by score, best first.
std::vector<Detection> SuppressOverlaps(std::vector<Candidate> candidates, const DetectConfig& config);

// Drops the alternatives that are the same pose under one of the model's
// symmetries (a tee's half turn, any turn of a ring about its axis), then
// keeps config.conflicts.max_alternatives.
void PruneSymmetricAlternatives(Detection& d, const PartModel& model, const DetectConfig& config);

}  // namespace binpick

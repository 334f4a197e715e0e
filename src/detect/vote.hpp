#pragma once
// Stage 2, Vote: Drost point pair voting (seed 000 and 001).

#include <cstdint>
#include <optional>
#include <vector>

#include "detect/scene.hpp"

namespace binpick {

// A pose candidate from one vote peak.
struct PoseHypothesis {
  Pose3f T_camera_object = Pose3f::Identity();
  float votes = 0;
  std::uint32_t reference = 0;  // scene sample index of the reference point
};

// Drost voting with Hinterstoisser/Vidal improvements. Pairs only within the
// model's maximum feature distance (through a uniform grid); every
// config.vote.reference_stride-th sample is a reference point. The hypothesis list
// is ordered by reference point, then peak rank: independent of the threads.
// Work counters of one VotePairs call (for benchmarks and tuning).
struct VoteStats {
  std::uint64_t references = 0;  // reference points that voted (after edge / planar skips)
  std::uint64_t pairs = 0;       // scene pairs within the model's feature distance
  std::uint64_t lookups = 0;     // non-empty, non-duplicate table keys visited
  std::uint64_t votes = 0;       // accumulator increments
};
std::vector<PoseHypothesis> VotePairs(const ScenePoints& scene, const PartModel& model, const DetectConfig& config,
                                      VoteStats* stats = nullptr);
// The step (mm) the model's PPF table was built at, and the scene is voted
// at: its sampling step (a model file of an earlier version may hold a
// coarser table).
double VotingStep(const PartModel& model);

}  // namespace binpick

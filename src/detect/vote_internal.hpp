#pragma once
// What the voting of one chunk of reference points reads (vote_chunk.cpp),
// prepared once per VotePairs call (vote.cpp). Not part of the public contract.
#include <algorithm>
#include <bit>
#include <cstdint>
#include <vector>

#include "detect/vote.hpp"

namespace binpick::detect_internal {

// Dense uniform grid over the scene samples, CSR by cell.
struct UniformGrid {
  Vec3f origin = Vec3f::Zero();
  float inv_cell = 1;
  int nx = 0, ny = 0, nz = 0;
  std::vector<std::uint32_t> offsets;  // nx*ny*nz + 1
  std::vector<std::uint32_t> indices;
  // Positions and normals of the points in cell order (indices[k] is the
  // point at k), so that a row of cells is one contiguous run.
  std::vector<float> px, py, pz, qx, qy, qz;

  int CellCoord(float v, float o, int n) const { return std::clamp(int((v - o) * inv_cell), 0, n - 1); }
};

// Alpha in accumulator bins as fixed point: the vote's bin is an integer
// difference and a shift (the argument is positive, so the shift floors),
// not a float difference and a conversion per vote. 2^-16 of a bin is far
// below the bin's 12 degrees.
constexpr int kAlphaFixedBits = 16;
constexpr float kAlphaFixed = float(1 << kAlphaFixedBits);

struct ScaledEntry {
  std::uint32_t cell_base;  // accumulator row of the model point * vote.alpha_bins
  std::int32_t alpha_fixed; // alpha_model * vote.alpha_bins / (2 pi), fixed point (kAlphaFixed)
};

// Feature quantisation shared by the feature loop and the voting loop.
struct PairQuant {
  float inv_dstep = 1, inv_astep = 1;  // feature value -> bin units
  int n_dist = 1, n_ang = 1, n_alpha = 1;
  float alpha_scale = 1, alpha_offset = 0;  // alpha -> accumulator bins (see VotePairs)
  float spread = 0;                         // DetectConfig::vote.spread_fraction, in bins
};

// The non-empty keys of the table, numbered densely (rank in the occupancy
// bitmap): a probed key is rejected with one L1-resident bitmap word, and the
// per-key arrays (offsets, duplicate-vote masks) hold only the occupied keys,
// ~10x smaller than the key space and so cache-resident.
struct OccupiedKeys {
  std::vector<std::uint64_t> bits;    // bit k: key k has entries
  std::vector<std::uint32_t> rank;    // per 64-bit word: occupied keys before it
  std::vector<std::uint32_t> offsets; // per occupied key (dense), + 1: range in the entries
  // Dense slot of `key`, or UINT32_MAX when the key is empty.
  std::uint32_t Slot(std::uint32_t key) const {
    const std::uint64_t word = bits[key >> 6], bit = std::uint64_t(1) << (key & 63);
    if (!(word & bit)) return UINT32_MAX;
    return rank[key >> 6] + std::uint32_t(std::popcount(word & (bit - 1)));
  }
};

// Everything the voting of one chunk of reference points reads: the scene,
// the table in voting units and the constants derived from the config.
struct VoteSetup {
  const ScenePoints* scene = nullptr;
  const UniformGrid* grid = nullptr;
  const std::uint32_t* refs = nullptr;
  const ScaledEntry* entries = nullptr;
  const OccupiedKeys* keys = nullptr;
  const Pose3f* T_model_align = nullptr;
  std::size_t n_cells = 0, n_slots = 0;
  PairQuant pq;
  std::uint32_t key_cap = 1;
  float max_dist2 = 0, spread = 0;
  float planar_skip = 1, cos_planar = 1, sin_planar2 = 0, peak_ratio = 0;
  int peaks_wanted = 1;
  bool suppress_duplicates = true;
  // wrap[x] = x mod n_alpha for the vote's unwrapped bin x in [0, 3 n_alpha]
  // (VotePairs): a load instead of compares whose outcome is a coin toss
  // per vote (a mispredicted branch each).
  const std::uint32_t* wrap = nullptr;
};

// The votes of references refs[b, e) of `vs` into hypotheses `hyps`, in this
// thread's scratch (reused across chunks and calls): per reference, gather
// its pairs, vote, and keep its accumulator peaks as pose hypotheses (Drost
// 2010 §3.3).
VoteStats VoteChunkOnThisThread(const VoteSetup& vs, std::size_t b, std::size_t e, std::vector<PoseHypothesis>& hyps);

}  // namespace binpick::detect_internal

// The voting of one chunk of reference points (Drost et al. 2010 §3.3, with
// the improvements listed in vote.cpp): the hot loops of the detection. Per
// reference, its pairs are gathered through the grid, their features
// computed in one vectorised pass, their keys' entries vote into the
// accumulator, and the accumulator's peaks become pose hypotheses.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "detect/vote_internal.hpp"

namespace binpick::detect_internal {
namespace {

// The voting loops (PairFeatures, VoteChunk) are cloned for x86-64-v3 (AVX2,
// FMA, POPCNT: 8-wide feature math, one-instruction key ranks) with a
// baseline fallback chosen when the library loads. The detect target is built
// with -ffp-contract=off, so both clones compute bit-identical votes.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__ELF__)
#define BINPICK_VOTE_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define BINPICK_VOTE_CLONES
#endif

// The steps of VoteChunk are inlined into each of its clones, so that they
// are compiled for the clone's target and optimised as the one loop nest
// they were written as.
#if defined(__GNUC__)
#define BINPICK_VOTE_STEP __attribute__((always_inline)) inline
#else
#define BINPICK_VOTE_STEP inline
#endif

struct Peak {
  std::uint32_t cell;
  std::uint32_t votes;
};

// acos on [-1, 1] (clamped), Abramowitz & Stegun 4.4.45: |error| <= 6.7e-5
// rad, far below the 12 deg angle bins; about 4x cheaper than std::acos.
inline float AcosFast(float c) {
  c = c > 1.0f ? 1.0f : c;
  c = c < -1.0f ? -1.0f : c;
  const float x = std::fabs(c);
  const float r = std::sqrt(1.0f - x) * (1.5707288f + x * (-0.2121144f + x * (0.0742610f + x * -0.0187293f)));
  return c >= 0 ? r : float(M_PI) - r;
}

// atan2(y, x) with |error| <= 1e-5 rad (minimax polynomial for atan on
// [0, 1] plus octant folding); atan2(0, 0) = 0. Both functions are written
// as selects, not branches, so that loops over them vectorise (the detect
// target is built with -fno-trapping-math -fno-math-errno for that).
inline float Atan2Fast(float y, float x) {
  const float ax = std::fabs(x), ay = std::fabs(y);
  const float mx = ax > ay ? ax : ay, mn = ax > ay ? ay : ax;
  const float a = mn / (mx > 1e-30f ? mx : 1e-30f), s = a * a;
  float r = ((-0.0464964749f * s + 0.15931422f) * s - 0.327622764f) * s * a + a;
  r = ay > ax ? float(M_PI_2) - r : r;
  r = x < 0 ? float(M_PI) - r : r;
  return y < 0 ? -r : r;
}

// The scene pairs of the current reference point, structure of arrays so
// that the feature loop vectorises: offset d = s_i - s_r (camera frame), its
// squared length, the second point's normal; then the features in bin units
// (distance, the three angles) and the plane angle alpha (radians).
struct PairBuffer {
  std::vector<float> dx, dy, dz, d2, nx, ny, nz;
  std::vector<float> qd, q1, q2, q3, alpha;
  // Per pair: the table key of the unspread bins, the scene alpha bin, and
  // alpha_scene in accumulator units plus alpha_offset (see VotePairs).
  std::vector<std::uint32_t> key, alpha_bin;
  std::vector<float> alpha_acc;
  // Spreading (Vidal 2018): bit d of spread_mask is set when feature d
  // (distance, then the three angles) lies within the spread of a bin
  // boundary; delta_d is then the key step to the neighbouring bin.
  std::vector<std::uint32_t> spread_mask;
  std::vector<std::int32_t> delta0, delta1, delta2, delta3;
  void Reserve(std::size_t n) {
    if (dx.size() >= n) return;
    for (std::vector<float>* v : {&dx, &dy, &dz, &d2, &nx, &ny, &nz, &qd, &q1, &q2, &q3, &alpha, &alpha_acc}) v->resize(n);
    for (std::vector<std::uint32_t>* v : {&key, &alpha_bin, &spread_mask}) v->resize(n);
    for (std::vector<std::int32_t>* v : {&delta0, &delta1, &delta2, &delta3}) v->resize(n);
  }
};

// The neighbouring bin a feature value spreads into, as a step of its key
// (0: none). `x` is the value in bin units, `b` its bin (clamped into
// [0, n)), `weight` the key step of one bin. Selects only: the loop over the
// pairs vectorises.
inline std::int32_t SpreadDelta(float x, int b, int n, float spread, std::int32_t weight) {
  const float frac = x - float(b);
  const bool down = (frac < spread) & (b > 0);
  const bool up = (frac > 1.0f - spread) & (b + 1 < n);
  return down ? -weight : (up ? weight : 0);
}

// Point pair features of n pairs with one reference point (position implied
// by the offsets, normal nr, alignment rows rs_y and rs_z: Drost 2010 §3.1,
// 3.3), straight-line code over plain arrays so that the compiler vectorises it.
// Not inlined: the vectoriser handles it as a function of its own.
BINPICK_VOTE_CLONES __attribute__((noinline)) void PairFeatures(std::size_t n, PairBuffer& b, const Vec3f& nr,
                                                                const Vec3f& rs_y, const Vec3f& rs_z,
                                                                const PairQuant& pq) {
  const float* dx = b.dx.data();
  const float* dy = b.dy.data();
  const float* dz = b.dz.data();
  const float* d2 = b.d2.data();
  const float* nx = b.nx.data();
  const float* ny = b.ny.data();
  const float* nz = b.nz.data();
  float* qd = b.qd.data();
  float* q1 = b.q1.data();
  float* q2 = b.q2.data();
  float* q3 = b.q3.data();
  float* alpha = b.alpha.data();
  std::uint32_t* key = b.key.data();
  std::uint32_t* alpha_bin = b.alpha_bin.data();
  float* alpha_acc = b.alpha_acc.data();
  std::uint32_t* spread_mask = b.spread_mask.data();
  std::int32_t* delta0 = b.delta0.data();
  std::int32_t* delta1 = b.delta1.data();
  std::int32_t* delta2 = b.delta2.data();
  std::int32_t* delta3 = b.delta3.data();
  const float inv_dstep = pq.inv_dstep, inv_astep = pq.inv_astep, alpha_scale = pq.alpha_scale,
              alpha_offset = pq.alpha_offset;
  const int n_dist = pq.n_dist, n_ang = pq.n_ang, n_alpha = pq.n_alpha;
  const float rx = nr.x(), ry = nr.y(), rz = nr.z();
  const float yx = rs_y.x(), yy = rs_y.y(), yz = rs_y.z(), zx = rs_z.x(), zy = rs_z.y(), zz = rs_z.z();
  // The arrays are distinct vectors: no iteration reads what another writes.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC ivdep
#endif
  for (std::size_t j = 0; j < n; ++j) {
    const float inv_dist = 1.0f / std::sqrt(d2[j]);
    qd[j] = d2[j] * inv_dist * inv_dstep;
    q1[j] = AcosFast((rx * dx[j] + ry * dy[j] + rz * dz[j]) * inv_dist) * inv_astep;
    q2[j] = AcosFast((nx[j] * dx[j] + ny[j] * dy[j] + nz[j] * dz[j]) * inv_dist) * inv_astep;
    q3[j] = AcosFast(rx * nx[j] + ry * ny[j] + rz * nz[j]) * inv_astep;
    alpha[j] = Atan2Fast(zx * dx[j] + zy * dy[j] + zz * dz[j], yx * dx[j] + yy * dy[j] + yz * dz[j]);
  }
  // The bins (clamped into range) and the key they make; the alpha bin and
  // offset alpha of the votes; the spread neighbours' key steps (all 0 for
  // spread 0). A loop of its own: it vectorises too.
  const float spread = pq.spread;
  const std::int32_t w3 = 1, w2 = n_ang, w1 = n_ang * n_ang, wd = n_ang * n_ang * n_ang;
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC ivdep
#endif
  for (std::size_t j = 0; j < n; ++j) {
    const int bd = std::clamp(int(qd[j]), 0, n_dist - 1), b1 = std::clamp(int(q1[j]), 0, n_ang - 1),
              b2 = std::clamp(int(q2[j]), 0, n_ang - 1), b3 = std::clamp(int(q3[j]), 0, n_ang - 1);
    key[j] = std::uint32_t(((bd * n_ang + b1) * n_ang + b2) * n_ang + b3);
    alpha_bin[j] = std::uint32_t(std::clamp(int((alpha[j] + float(M_PI)) * alpha_scale), 0, n_alpha - 1));
    alpha_acc[j] = alpha[j] * alpha_scale + alpha_offset;
    const std::int32_t e0 = SpreadDelta(qd[j], bd, n_dist, spread, wd), e1 = SpreadDelta(q1[j], b1, n_ang, spread, w1),
                       e2 = SpreadDelta(q2[j], b2, n_ang, spread, w2), e3 = SpreadDelta(q3[j], b3, n_ang, spread, w3);
    delta0[j] = e0, delta1[j] = e1, delta2[j] = e2, delta3[j] = e3;
    spread_mask[j] = std::uint32_t(e0 != 0) | std::uint32_t(e1 != 0) << 1 | std::uint32_t(e2 != 0) << 2 |
                     std::uint32_t(e3 != 0) << 3;
  }
}

// Vote counts: 32 bits, so that no count saturates (a reference casts far
// fewer than 2^32 votes). On the simulated bins 16-bit saturating counts
// (half the scratch) made voting about 12 % slower: the saturation test per
// vote costs more than the larger, still L2-resident, accumulator.
using AccCount = std::uint32_t;

// Per-thread voting state (see the invariant in VotePairs).
struct VoteScratch {
  std::vector<AccCount> acc;        // reference model points x vote.alpha_bins vote counts
  std::vector<AccCount> block_max;  // per kAccBlock cells of acc: the largest count
  std::vector<std::uint64_t> seen;  // per occupied key: bitmask over scene alpha bins
  std::vector<std::uint32_t> touched_keys;
  std::vector<Peak> peaks;
  PairBuffer pairs;
  bool clean = false;
};

// Cells of the accumulator searched per block for the peak threshold.
constexpr std::size_t kAccBlock = 64;

// The subsets of a 4-bit mask (the spread features of a pair), as indices
// of the 16 feature-subset keys (bit d: feature d in its neighbouring bin).
struct SubsetList {
  std::uint32_t count = 0;
  std::uint8_t index[16] = {};
};
constexpr std::array<SubsetList, 16> MakeSubsets() {
  std::array<SubsetList, 16> out{};
  for (std::uint32_t m = 0; m < 16; ++m)
    for (std::uint32_t c = 0; c < 16; ++c)
      if ((c & ~m) == 0) out[m].index[out[m].count++] = std::uint8_t(c);
  return out;
}
constexpr std::array<SubsetList, 16> kSubsets = MakeSubsets();

// Gathers the pairs of reference point (pr, nr) into pb (within the model's
// feature distance, through the grid) and counts in `planar` those lying in
// the reference's tangent plane with a parallel normal: a reference point
// whose whole neighbourhood is one flat patch (a bin floor, a wall) cannot
// localise anything. Each row of three cells is one contiguous run of the
// grid's arrays; every candidate is written and kept by advancing the count
// (no unpredictable branch). Returns the number of pairs.
BINPICK_VOTE_STEP std::size_t GatherPairs(const UniformGrid& grid, const VoteSetup& vs, const Vec3f& pr,
                                          const Vec3f& nr, PairBuffer& pb, std::uint32_t& planar) {
  const float max_dist2 = vs.max_dist2, cos_planar = vs.cos_planar, sin_planar2 = vs.sin_planar2;
  const float* const gpx = grid.px.data();
  const float* const gpy = grid.py.data();
  const float* const gpz = grid.pz.data();
  const float* const gqx = grid.qx.data();
  const float* const gqy = grid.qy.data();
  const float* const gqz = grid.qz.data();
  const int cx = grid.CellCoord(pr.x(), grid.origin.x(), grid.nx);
  const int cy = grid.CellCoord(pr.y(), grid.origin.y(), grid.ny);
  const int cz = grid.CellCoord(pr.z(), grid.origin.z(), grid.nz);
  std::size_t candidates = 0;
  for (int z = std::max(0, cz - 1); z <= std::min(grid.nz - 1, cz + 1); ++z)
    for (int y = std::max(0, cy - 1); y <= std::min(grid.ny - 1, cy + 1); ++y) {
      const std::size_t row = (std::size_t(z) * grid.ny + y) * grid.nx;
      candidates += grid.offsets[row + std::size_t(std::min(grid.nx - 1, cx + 1)) + 1] -
                    grid.offsets[row + std::size_t(std::max(0, cx - 1))];
    }
  pb.Reserve(candidates);
  float* const bdx = pb.dx.data();
  float* const bdy = pb.dy.data();
  float* const bdz = pb.dz.data();
  float* const bd2 = pb.d2.data();
  float* const bnx = pb.nx.data();
  float* const bny = pb.ny.data();
  float* const bnz = pb.nz.data();
  const float prx = pr.x(), pry = pr.y(), prz = pr.z(), nrx = nr.x(), nry = nr.y(), nrz = nr.z();
  std::size_t n_nb = 0;
  for (int z = std::max(0, cz - 1); z <= std::min(grid.nz - 1, cz + 1); ++z)
    for (int y = std::max(0, cy - 1); y <= std::min(grid.ny - 1, cy + 1); ++y) {
      const std::size_t row = (std::size_t(z) * grid.ny + y) * grid.nx;
      const std::size_t c0 = row + std::size_t(std::max(0, cx - 1));
      const std::size_t c1 = row + std::size_t(std::min(grid.nx - 1, cx + 1));
      const std::uint32_t k1 = grid.offsets[c1 + 1];
      for (std::uint32_t k = grid.offsets[c0]; k < k1; ++k) {
        const float dx = gpx[k] - prx, dy = gpy[k] - pry, dz = gpz[k] - prz;
        const float dist2 = dx * dx + dy * dy + dz * dz;
        const float nx = gqx[k], ny = gqy[k], nz = gqz[k];
        bdx[n_nb] = dx, bdy[n_nb] = dy, bdz[n_nb] = dz, bd2[n_nb] = dist2;
        bnx[n_nb] = nx, bny[n_nb] = ny, bnz[n_nb] = nz;
        // Within the feature distance; dist2 > 0 also skips the reference itself.
        const bool keep = (dist2 <= max_dist2) & (dist2 > 0);
        const float off_plane = nrx * dx + nry * dy + nrz * dz;
        // Bitwise & throughout: both sides are cheap, a branch would mispredict.
        const bool in_plane =
            (nrx * nx + nry * ny + nrz * nz > cos_planar) & (off_plane * off_plane < sin_planar2 * dist2);
        planar += std::uint32_t(keep & in_plane);
        n_nb += std::size_t(keep);
      }
    }
  return n_nb;
}

// Where a chunk's votes go: the accumulator, the duplicate-vote masks with
// the slots they touched, the table in voting units with its occupied keys,
// and the work counters.
struct VoteSink {
  AccCount* acc = nullptr;
  std::uint64_t* seen = nullptr;  // per occupied key; nullptr: duplicates are not suppressed
  std::vector<std::uint32_t>* touched = nullptr;
  const ScaledEntry* entries = nullptr;
  const std::uint32_t* key_offsets = nullptr;
  const std::uint64_t* key_bits = nullptr;  // OccupiedKeys::bits and rank
  const std::uint32_t* key_rank = nullptr;
  const std::uint32_t* wrap = nullptr;
  std::uint32_t key_cap = 1;
  std::uint64_t lookups = 0, votes = 0;
};

// One occupied table key (its dense slot) for the pair_count-th pair of a
// reference: duplicate suppression, then the votes of its entries.
BINPICK_VOTE_STEP void VoteSlot(VoteSink& sink, std::uint32_t slot, std::uint64_t bit, std::int32_t a_scene,
                                std::uint32_t pair_count) {
  if (sink.seen) {
    std::uint64_t& m = sink.seen[slot];
    if (m & bit) return;
    if (m == 0) sink.touched->push_back(slot);
    m |= bit;
  }
  const std::uint32_t e0 = sink.key_offsets[slot], e1 = sink.key_offsets[slot + 1];
  // Keys with very many entries (flat patches) are sampled: every s-th
  // entry votes with weight s, the phase moving with the pair so that
  // all entries get their turn.
  const std::uint32_t n_entries = e1 - e0, key_cap = sink.key_cap;
  const std::uint32_t s = n_entries > key_cap ? (n_entries + key_cap - 1) / key_cap : 1;
  ++sink.lookups;
  sink.votes += (n_entries + s - 1) / s;
  const ScaledEntry* const entries = sink.entries;
  const std::uint32_t* const wrap = sink.wrap;
  AccCount* const acc = sink.acc;
  for (std::uint32_t t = e0 + (s > 1 ? pair_count % s : 0); t < e1; t += s) {
    const ScaledEntry& en = entries[t];
    // Rotation about x from the model's aligned frame to the scene's.
    const std::uint32_t ab = wrap[(a_scene - en.alpha_fixed) >> kAlphaFixedBits];
    acc[en.cell_base + ab] += s;
  }
}

// Spreading (Vidal 2018): the slots of pair j's key and of the neighbouring
// bin of every feature whose value lies within the spread of a bin boundary,
// so the keys of every subset of the spread features. All 16 sums are formed
// (no branch), those of the subsets are tested against the occupancy bitmap
// into the list `slots`, and the list votes: two loops whose length varies
// per pair, in place of nested loops over the features and a test per key
// (branches a coin toss each). Returns the number of occupied slots.
BINPICK_VOTE_STEP std::uint32_t SpreadSlots(const PairBuffer& pb, std::size_t j, const VoteSink& sink,
                                            std::uint32_t (&slots)[16]) {
  const std::uint64_t* const key_bits = sink.key_bits;
  const std::uint32_t* const key_rank = sink.key_rank;
  std::uint32_t ks[16];
  ks[0] = pb.key[j];
  ks[1] = ks[0] + std::uint32_t(pb.delta0[j]);
  const std::uint32_t e1 = std::uint32_t(pb.delta1[j]), e2 = std::uint32_t(pb.delta2[j]),
                      e3 = std::uint32_t(pb.delta3[j]);
  ks[2] = ks[0] + e1, ks[3] = ks[1] + e1;
  for (int t = 0; t < 4; ++t) ks[4 + t] = ks[t] + e2;
  for (int t = 0; t < 8; ++t) ks[8 + t] = ks[t] + e3;
  const SubsetList& subsets = kSubsets[pb.spread_mask[j] & 15u];
  std::uint32_t n_occupied = 0;
  for (std::uint32_t t = 0; t < subsets.count; ++t) {
    // Only the subsets' keys are read: each is a valid key (in range).
    const std::uint32_t key = ks[subsets.index[t]];
    const std::uint64_t word = key_bits[key >> 6], kbit = std::uint64_t(1) << (key & 63);
    slots[n_occupied] = key_rank[key >> 6] + std::uint32_t(std::popcount(word & (kbit - 1)));
    n_occupied += std::uint32_t((word & kbit) != 0);
  }
  return n_occupied;
}

// The votes of a reference's n_nb pairs (their features in pb), then the
// duplicate-vote masks they touched cleared. Returns the number of pairs.
BINPICK_VOTE_STEP std::uint32_t VoteReferencePairs(const PairBuffer& pb, std::size_t n_nb, const VoteSetup& vs,
                                                   VoteSink& sink) {
  const OccupiedKeys& keys = *vs.keys;
  const float a_lo = float(vs.pq.n_alpha), a_hi = 2.0f * float(vs.pq.n_alpha);
  const float spread = vs.spread;
  std::uint32_t pair_count = 0;
  for (std::size_t j = 0; j < n_nb; ++j) {
    ++pair_count;
    const std::uint64_t bit = std::uint64_t(1) << pb.alpha_bin[j];
    // alpha_scene + alpha_offset lies in [n_alpha, 2 n_alpha]; the bounds
    // (written so that NaN takes the lower one) keep every vote inside wrap.
    float a_acc = pb.alpha_acc[j];
    if (!(a_acc >= a_lo)) a_acc = a_lo;
    if (!(a_acc <= a_hi)) a_acc = a_hi;
    const std::int32_t a_scene = std::int32_t(std::lround(a_acc * kAlphaFixed));
    if (spread <= 0) {
      const std::uint32_t slot = keys.Slot(pb.key[j]);
      if (slot != UINT32_MAX) VoteSlot(sink, slot, bit, a_scene, pair_count);
      continue;
    }
    std::uint32_t slots[16];
    const std::uint32_t n_occupied = SpreadSlots(pb, j, sink, slots);
    for (std::uint32_t t = 0; t < n_occupied; ++t) VoteSlot(sink, slots[t], bit, a_scene, pair_count);
  }
  if (sink.seen)
    for (std::uint32_t slot : *sink.touched) sink.seen[slot] = 0;
  sink.touched->clear();
  return pair_count;
}

// The accumulator's peaks into sc.peaks: local maxima along alpha with at
// least vote.peak_ratio of the best. The whole accumulator is searched (a
// reference casts more votes than it has cells), in blocks whose maxima skip
// the quiet ones; the order (votes, then cell) is total, so the search order
// does not matter.
BINPICK_VOTE_STEP void FindPeaks(const VoteSetup& vs, VoteScratch& sc) {
  const AccCount* const acc = sc.acc.data();
  const std::size_t n_cells = vs.n_cells;
  const std::uint32_t n_alpha_u = std::uint32_t(vs.pq.n_alpha);
  std::vector<Peak>& peaks = sc.peaks;
  AccCount* const block_max = sc.block_max.data();
  const std::size_t n_blocks = sc.block_max.size();
  AccCount best = 0;
  for (std::size_t k = 0; k < n_blocks; ++k) {
    const std::size_t c0 = k * kAccBlock, c1 = std::min(n_cells, c0 + kAccBlock);
    AccCount m = 0;
    for (std::size_t i = c0; i < c1; ++i) m = std::max(m, acc[i]);
    block_max[k] = m;
    best = std::max(best, m);
  }
  peaks.clear();
  if (best < 3) return;
  const AccCount thr = AccCount(std::max<std::uint32_t>(3, std::uint32_t(std::ceil(vs.peak_ratio * float(best)))));
  for (std::size_t k = 0; k < n_blocks; ++k) {
    if (block_max[k] < thr) continue;
    const std::size_t c0 = k * kAccBlock, c1 = std::min(n_cells, c0 + kAccBlock);
    for (std::size_t cell = c0; cell < c1; ++cell) {
      const AccCount v = acc[cell];
      if (v < thr) continue;
      const std::size_t m = cell / n_alpha_u;
      const std::size_t a = cell - m * n_alpha_u;
      const AccCount* row = acc + m * n_alpha_u;
      const AccCount left = row[(a + n_alpha_u - 1) % n_alpha_u], right = row[(a + 1) % n_alpha_u];
      if (v < left || v <= right) continue;
      peaks.push_back({std::uint32_t(cell), v});
    }
  }
}

// The best vote.peaks_per_reference peaks of reference r (scene alignment
// T_scene_align) as pose hypotheses, appended to hyps.
BINPICK_VOTE_STEP void AddHypotheses(std::vector<Peak>& peaks, const Pose3f& T_scene_align, const VoteSetup& vs,
                                     std::uint32_t r, std::vector<PoseHypothesis>& hyps) {
  const std::uint32_t n_alpha_u = std::uint32_t(vs.pq.n_alpha);
  const int n_alpha = vs.pq.n_alpha;
  const float alpha_scale = vs.pq.alpha_scale;
  const std::size_t keep = std::min<std::size_t>(peaks.size(), std::size_t(vs.peaks_wanted));
  std::partial_sort(peaks.begin(), peaks.begin() + keep, peaks.end(), [](const Peak& x, const Peak& y) {
    return x.votes != y.votes ? x.votes > y.votes : x.cell < y.cell;
  });
  const Pose3f T_align_scene = T_scene_align.inverse();
  for (std::size_t k = 0; k < keep; ++k) {
    const std::uint32_t m = peaks[k].cell / n_alpha_u;
    const int a = int(peaks[k].cell % n_alpha_u);
    const float alpha = (float(a - n_alpha / 2) + 0.5f) / alpha_scale;
    PoseHypothesis h;
    // Drost §3.3: s_i = T_s^-1 Rx(alpha) T_m m_i.
    h.T_camera_object = T_align_scene * Eigen::AngleAxisf(alpha, Vec3f::UnitX()) * vs.T_model_align[m];
    h.votes = float(peaks[k].votes);
    h.reference = r;
    hyps.push_back(h);
  }
}

// The votes of references refs[b, e): per reference, gather its pairs, vote,
// and keep its accumulator peaks as pose hypotheses (Drost 2010 §3.3).
BINPICK_VOTE_CLONES VoteStats VoteChunk(const VoteSetup& vs, VoteScratch& sc, std::size_t b, std::size_t e,
                                        std::vector<PoseHypothesis>& hyps) {
  const ScenePoints& scene = *vs.scene;
  const UniformGrid& grid = *vs.grid;
  VoteSink sink;
  sink.acc = sc.acc.data();
  sink.seen = vs.suppress_duplicates ? sc.seen.data() : nullptr;
  sink.touched = &sc.touched_keys;
  sink.entries = vs.entries;
  sink.key_offsets = vs.keys->offsets.data();
  sink.key_bits = vs.keys->bits.data();
  sink.key_rank = vs.keys->rank.data();
  sink.wrap = vs.wrap;
  sink.key_cap = vs.key_cap;
  std::uint64_t n_refs = 0, n_pairs = 0;
  for (std::size_t ri = b; ri < e; ++ri) {
    const std::uint32_t r = vs.refs[ri];
    const Vec3f& pr = scene.positions[r];
    const Vec3f& nr = scene.normals[r];
    const Pose3f T_scene_align = AlignToXAxis(pr, nr);
    const Mat3f Rs = T_scene_align.linear();
    // 1. The pairs; a reference on one flat patch is skipped.
    std::uint32_t planar = 0;
    const std::size_t n_nb = GatherPairs(grid, vs, pr, nr, sc.pairs, planar);
    if (n_nb == 0 || (vs.planar_skip < 1.0f && float(planar) >= vs.planar_skip * float(n_nb))) continue;
    ++n_refs;
    // 2. Their features and keys.
    PairFeatures(n_nb, sc.pairs, nr, Rs.row(1).transpose(), Rs.row(2).transpose(), vs.pq);
    // 3. The votes.
    n_pairs += VoteReferencePairs(sc.pairs, n_nb, vs, sink);
    // 4. The peaks as hypotheses; the accumulator cleared for the next reference.
    FindPeaks(vs, sc);
    std::fill(sink.acc, sink.acc + vs.n_cells, AccCount(0));
    if (sc.peaks.empty()) continue;
    AddHypotheses(sc.peaks, T_scene_align, vs, r, hyps);
  }
  return {n_refs, n_pairs, sink.lookups, sink.votes};
}

}  // namespace

VoteStats VoteChunkOnThisThread(const VoteSetup& vs, std::size_t b, std::size_t e, std::vector<PoseHypothesis>& hyps) {
  // Scratch reused across chunks and calls on this thread. Invariant between
  // reference points: acc and seen are all zero (seen: only touched slots
  // are reset). `clean` guards against a previous call that ended mid-reference.
  thread_local VoteScratch sc;
  if (!sc.clean) {
    sc.acc.clear();
    sc.seen.clear();
  }
  if (sc.acc.size() != vs.n_cells) sc.acc.assign(vs.n_cells, 0u);
  sc.block_max.resize((vs.n_cells + kAccBlock - 1) / kAccBlock);
  if (vs.suppress_duplicates && sc.seen.size() != vs.n_slots) sc.seen.assign(vs.n_slots, 0u);
  sc.touched_keys.clear();
  sc.clean = false;
  const VoteStats stats = VoteChunk(vs, sc, b, e, hyps);
  sc.clean = true;
  return stats;
}

}  // namespace binpick::detect_internal

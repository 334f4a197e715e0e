// PPF voting (Drost et al. 2010 §3.3) with the improvements of Hinterstoisser
// et al. 2016 ("Going further with point pair features", §3.2-3.3) and Vidal
// et al. 2018: scene pairs only within the model's largest feature distance
// (uniform grid), reference-point subsampling, spreading into the nearer
// neighbouring quantisation bin, duplicate-vote suppression with a per-key
// bitmask over scene-alpha bins, and several peaks per reference point. The
// accumulator has a row per reference point of the table: every model sample,
// or one per symmetry orbit (TrainConfig::orbit_references).
//
// Cost is the pairs (~10^6 per 30-part bin: features, keys) plus the votes
// (pair x key x entry; ~10^7-10^8), so the loops are kept lean: one grid pass
// per reference gathers its pairs and the planar-neighbourhood count, an
// occupancy bitmap (L1-sized) rejects empty keys and numbers the occupied ones
// densely so that their offsets and duplicate masks stay cache-resident,
// angles use polynomial acos/atan2 (errors < 1e-4 rad against 12 deg bins),
// the table is re-expressed once per call in accumulator units (row start,
// alpha in fixed-point bins, so that a vote's bin is an integer difference
// and a shift), the alpha bin wraps by a table lookup instead of a modulo,
// and the accumulator holds 32-bit counts (no saturation test per vote) in
// per-thread scratch, searched for peaks block by block and cleared with one
// fill.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "core/parallel.hpp"
#include "detect/vote.hpp"

namespace binpick {
namespace {

constexpr float kTwoPi = float(2.0 * M_PI);

// The voting loops (PairFeatures, VoteChunk) are cloned for x86-64-v3 (AVX2,
// FMA, POPCNT: 8-wide feature math, one-instruction key ranks) with a
// baseline fallback chosen when the library loads. The detect target is built
// with -ffp-contract=off, so both clones compute bit-identical votes.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__ELF__)
#define BINPICK_VOTE_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define BINPICK_VOTE_CLONES
#endif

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

UniformGrid BuildGrid(const std::vector<Vec3f>& pts, const std::vector<Vec3f>& normals, float cell) {
  UniformGrid g;
  Vec3f lo = Vec3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  for (const Vec3f& p : pts) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // Keep the grid small: grow the cell if the scene is huge compared with it.
  for (;;) {
    const Vec3f ext = (hi - lo) / cell;
    const double count = (double(ext.x()) + 1) * (double(ext.y()) + 1) * (double(ext.z()) + 1);
    if (count <= 4e6) break;
    cell *= 2;
  }
  g.origin = lo;
  g.inv_cell = 1.0f / cell;
  g.nx = int((hi.x() - lo.x()) * g.inv_cell) + 1;
  g.ny = int((hi.y() - lo.y()) * g.inv_cell) + 1;
  g.nz = int((hi.z() - lo.z()) * g.inv_cell) + 1;
  const std::size_t cells = std::size_t(g.nx) * g.ny * g.nz;
  std::vector<std::uint32_t> cell_of(pts.size());
  g.offsets.assign(cells + 1, 0);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Vec3f& p = pts[i];
    const std::size_t c = (std::size_t(g.CellCoord(p.z(), lo.z(), g.nz)) * g.ny + g.CellCoord(p.y(), lo.y(), g.ny)) * g.nx +
                          g.CellCoord(p.x(), lo.x(), g.nx);
    cell_of[i] = std::uint32_t(c);
    g.offsets[c + 1]++;
  }
  for (std::size_t c = 0; c < cells; ++c) g.offsets[c + 1] += g.offsets[c];
  g.indices.resize(pts.size());
  std::vector<std::uint32_t> fill(g.offsets.begin(), g.offsets.end() - 1);
  for (std::size_t i = 0; i < pts.size(); ++i) g.indices[fill[cell_of[i]]++] = std::uint32_t(i);
  for (std::vector<float>* v : {&g.px, &g.py, &g.pz, &g.qx, &g.qy, &g.qz}) v->resize(pts.size());
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const Vec3f& p = pts[g.indices[k]];
    const Vec3f& n = normals[g.indices[k]];
    g.px[k] = p.x(), g.py[k] = p.y(), g.pz[k] = p.z();
    g.qx[k] = n.x(), g.qy[k] = n.y(), g.qz[k] = n.z();
  }
  return g;
}

struct Peak {
  std::uint32_t cell;
  std::uint32_t votes;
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

// Feature quantisation shared by the feature loop and the voting loop.
struct PairQuant {
  float inv_dstep = 1, inv_astep = 1;  // feature value -> bin units
  int n_dist = 1, n_ang = 1, n_alpha = 1;
  float alpha_scale = 1, alpha_offset = 0;  // alpha -> accumulator bins (see VotePairs)
  float spread = 0;                         // DetectConfig::vote.spread_fraction, in bins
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

OccupiedKeys IndexOccupiedKeys(const PpfTable& table, std::size_t n_keys) {
  OccupiedKeys o;
  o.bits.assign((n_keys + 63) / 64, 0);
  o.rank.assign(o.bits.size(), 0);
  o.offsets.reserve(n_keys / 8 + 1);
  for (std::size_t k = 0; k < n_keys; ++k) {
    if ((k & 63) == 0) o.rank[k >> 6] = std::uint32_t(o.offsets.size());
    if (table.offsets[k + 1] != table.offsets[k]) {
      o.bits[k >> 6] |= std::uint64_t(1) << (k & 63);
      o.offsets.push_back(table.offsets[k]);
    }
  }
  // Each occupied key's range ends where the next occupied key's starts:
  // the empty keys between them hold no entries.
  o.offsets.push_back(table.offsets[n_keys]);
  return o;
}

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

// The votes of references refs[b, e): per reference, gather its pairs, vote,
// and keep its accumulator peaks as pose hypotheses (Drost 2010 §3.3).
BINPICK_VOTE_CLONES VoteStats VoteChunk(const VoteSetup& vs, VoteScratch& sc, std::size_t b, std::size_t e,
                                        std::vector<PoseHypothesis>& hyps) {
  const ScenePoints& scene = *vs.scene;
  const UniformGrid& grid = *vs.grid;
  const OccupiedKeys& keys = *vs.keys;
  const std::size_t n_cells = vs.n_cells;
  const std::uint32_t n_alpha_u = std::uint32_t(vs.pq.n_alpha), key_cap = vs.key_cap;
  const std::uint32_t* const wrap = vs.wrap;
  const float a_lo = float(vs.pq.n_alpha), a_hi = 2.0f * float(vs.pq.n_alpha);
  const int n_alpha = vs.pq.n_alpha;
  const float max_dist2 = vs.max_dist2, spread = vs.spread, alpha_scale = vs.pq.alpha_scale,
              planar_skip = vs.planar_skip, cos_planar = vs.cos_planar, sin_planar2 = vs.sin_planar2;
  AccCount* const acc = sc.acc.data();
  std::uint64_t* const seen = vs.suppress_duplicates ? sc.seen.data() : nullptr;
  std::vector<std::uint32_t>& touched = sc.touched_keys;
  std::vector<Peak>& peaks = sc.peaks;
  const ScaledEntry* const entries = vs.entries;
  const std::uint32_t* const key_offsets = keys.offsets.data();
  const std::uint64_t* const key_bits = keys.bits.data();
  const std::uint32_t* const key_rank = keys.rank.data();
  const float* const gpx = grid.px.data();
  const float* const gpy = grid.py.data();
  const float* const gpz = grid.pz.data();
  const float* const gqx = grid.qx.data();
  const float* const gqy = grid.qy.data();
  const float* const gqz = grid.qz.data();
  std::uint64_t n_refs = 0, n_pairs = 0, n_lookups = 0, n_votes = 0;
  for (std::size_t ri = b; ri < e; ++ri) {
    const std::uint32_t r = vs.refs[ri];
    const Vec3f& pr = scene.positions[r];
    const Vec3f& nr = scene.normals[r];
    const Pose3f T_scene_align = AlignToXAxis(pr, nr);
    const Mat3f Rs = T_scene_align.linear();
    const int cx = grid.CellCoord(pr.x(), grid.origin.x(), grid.nx);
    const int cy = grid.CellCoord(pr.y(), grid.origin.y(), grid.ny);
    const int cz = grid.CellCoord(pr.z(), grid.origin.z(), grid.nz);
    // Gather the pairs (within the model's feature distance, through the
    // grid) and count those lying in the reference's tangent plane with a
    // parallel normal: a reference point whose whole neighbourhood is one
    // flat patch (a bin floor, a wall) cannot localise anything. Each row of
    // three cells is one contiguous run of the grid's arrays; every candidate
    // is written and kept by advancing the count (no unpredictable branch).
    PairBuffer& pb = sc.pairs;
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
    std::uint32_t planar = 0;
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
          const bool in_plane = (nrx * nx + nry * ny + nrz * nz > cos_planar) & (off_plane * off_plane < sin_planar2 * dist2);
          planar += std::uint32_t(keep & in_plane);
          n_nb += std::size_t(keep);
        }
      }
    if (n_nb == 0 || (planar_skip < 1.0f && float(planar) >= planar_skip * float(n_nb))) continue;
    std::uint32_t pair_count = 0;
    ++n_refs;
    PairFeatures(n_nb, pb, nr, Rs.row(1).transpose(), Rs.row(2).transpose(), vs.pq);
    // One occupied table key (its dense slot): duplicate suppression, then
    // the votes of its entries.
    auto vote_slot = [&](std::uint32_t slot, std::uint64_t bit, std::int32_t a_scene) {
      if (seen) {
        std::uint64_t& m = seen[slot];
        if (m & bit) return;
        if (m == 0) touched.push_back(slot);
        m |= bit;
      }
      const std::uint32_t e0 = key_offsets[slot], e1 = key_offsets[slot + 1];
      // Keys with very many entries (flat patches) are sampled: every s-th
      // entry votes with weight s, the phase moving with the pair so that
      // all entries get their turn.
      const std::uint32_t n_entries = e1 - e0;
      const std::uint32_t s = n_entries > key_cap ? (n_entries + key_cap - 1) / key_cap : 1;
      ++n_lookups;
      n_votes += (n_entries + s - 1) / s;
      for (std::uint32_t t = e0 + (s > 1 ? pair_count % s : 0); t < e1; t += s) {
        const ScaledEntry& en = entries[t];
        // Rotation about x from the model's aligned frame to the scene's.
        const std::uint32_t ab = wrap[(a_scene - en.alpha_fixed) >> kAlphaFixedBits];
        acc[en.cell_base + ab] += s;
      }
    };
    for (std::size_t j = 0; j < n_nb; ++j) {
      ++pair_count;
      const std::uint64_t bit = std::uint64_t(1) << pb.alpha_bin[j];
      // alpha_scene + alpha_offset lies in [n_alpha, 2 n_alpha]; the bounds
      // (written so that NaN takes the lower one) keep every vote inside wrap.
      float a_acc = pb.alpha_acc[j];
      if (!(a_acc >= a_lo)) a_acc = a_lo;
      if (!(a_acc <= a_hi)) a_acc = a_hi;
      const std::int32_t a_scene = std::int32_t(std::lround(a_acc * kAlphaFixed));
      const std::uint32_t key0 = pb.key[j];
      if (spread <= 0) {
        const std::uint32_t slot = keys.Slot(key0);
        if (slot != UINT32_MAX) vote_slot(slot, bit, a_scene);
        continue;
      }
      // Spreading (Vidal 2018): also the neighbouring bin of every feature
      // whose value lies within `spread` of a bin boundary, so the keys of
      // every subset of the spread features. All 16 sums are formed (no
      // branch), those of the subsets are tested against the occupancy
      // bitmap into a list of slots, and the list votes: two loops whose
      // length varies per pair, in place of nested loops over the features
      // and a test per key (branches a coin toss each).
      std::uint32_t ks[16];
      ks[0] = key0;
      ks[1] = key0 + std::uint32_t(pb.delta0[j]);
      const std::uint32_t e1 = std::uint32_t(pb.delta1[j]), e2 = std::uint32_t(pb.delta2[j]),
                          e3 = std::uint32_t(pb.delta3[j]);
      ks[2] = ks[0] + e1, ks[3] = ks[1] + e1;
      for (int t = 0; t < 4; ++t) ks[4 + t] = ks[t] + e2;
      for (int t = 0; t < 8; ++t) ks[8 + t] = ks[t] + e3;
      const SubsetList& subsets = kSubsets[pb.spread_mask[j] & 15u];
      std::uint32_t slots[16];
      std::uint32_t n_occupied = 0;
      for (std::uint32_t t = 0; t < subsets.count; ++t) {
        // Only the subsets' keys are read: each is a valid key (in range).
        const std::uint32_t key = ks[subsets.index[t]];
        const std::uint64_t word = key_bits[key >> 6], kbit = std::uint64_t(1) << (key & 63);
        slots[n_occupied] = key_rank[key >> 6] + std::uint32_t(std::popcount(word & (kbit - 1)));
        n_occupied += std::uint32_t((word & kbit) != 0);
      }
      for (std::uint32_t t = 0; t < n_occupied; ++t) vote_slot(slots[t], bit, a_scene);
    }
    n_pairs += pair_count;
    if (seen)
      for (std::uint32_t slot : touched) seen[slot] = 0;
    touched.clear();

    // Peaks: local maxima along alpha with at least vote.peak_ratio of the best.
    // The whole accumulator is searched (a reference casts more votes than
    // it has cells), in blocks whose maxima skip the quiet ones; the order
    // (votes, then cell) is total, so the search order does not matter.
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
    if (best >= 3) {
      const AccCount thr =
          AccCount(std::max<std::uint32_t>(3, std::uint32_t(std::ceil(vs.peak_ratio * float(best)))));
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
    std::fill(acc, acc + n_cells, AccCount(0));
    if (peaks.empty()) continue;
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
  return {n_refs, n_pairs, n_lookups, n_votes};
}

}  // namespace

double VotingStep(const PartModel& model) {
  return std::max(model.sampling_step, double(model.ppf.quantizer.distance_step));
}

std::vector<PoseHypothesis> VotePairs(const ScenePoints& scene, const PartModel& model, const DetectConfig& config,
                                      VoteStats* stats) {
  std::vector<PoseHypothesis> out;
  const PpfTable& table = model.ppf;
  const PpfQuantizer& q = table.quantizer;
  const std::size_t n_model = model.samples.size();
  if (scene.size() < 2 || n_model == 0 || table.offsets.size() != std::size_t(q.KeyCount()) + 1 ||
      table.offsets.back() != table.entries.size())
    return out;
  VoteSetup vs;
  const int n_alpha = std::clamp(config.vote.alpha_bins, 4, 64);
  const float max_dist = std::min(float(model.diameter), float(q.distance_bins) * q.distance_step);
  vs.max_dist2 = max_dist * max_dist;
  vs.pq.inv_dstep = 1.0f / q.distance_step, vs.pq.inv_astep = 1.0f / q.angle_step;
  vs.spread = float(std::clamp(config.vote.spread_fraction, 0.0, 0.5));
  vs.pq.spread = vs.spread;
  vs.pq.alpha_scale = float(n_alpha) / kTwoPi;
  vs.key_cap = std::uint32_t(std::max(1, config.vote.max_key_entries));
  // A plate-like part (thinner than two sampling steps, e.g. a card) is itself
  // one flat patch: its references look like a floor's, so none are skipped.
  vs.planar_skip = model.IsPlateLike() ? 1.0f : float(config.vote.planar_reference_fraction);
  const float planar_rad = float(config.vote.planar_angle_deg * M_PI / 180.0);
  vs.cos_planar = std::cos(planar_rad), vs.sin_planar2 = std::sin(planar_rad) * std::sin(planar_rad);

  // Second points of the pairs (Drost's s_i): the scene samples, as the
  // reference points are.
  const ScenePoints* paired = &scene;
  const UniformGrid grid = BuildGrid(paired->positions, paired->normals, max_dist);

  std::vector<std::uint32_t> refs;
  std::size_t stride = std::size_t(std::max(1, config.vote.reference_stride));
  // A scene with few samples (one part, a bin nearly emptied) keeps at least
  // vote.min_references references: there the finer stride costs little.
  const std::size_t at_least = std::size_t(std::max(0, config.vote.min_references));
  if (at_least > 0 && scene.size() / stride < at_least) stride = std::max<std::size_t>(1, scene.size() / at_least);
  for (std::size_t i = 0; i < scene.size(); i += stride) {
    if (config.vote.skip_edge_references && !scene.edge.empty() && scene.edge[i]) continue;
    refs.push_back(std::uint32_t(i));
  }
  if (refs.empty()) return out;
  // A reference budget: beyond it every k-th reference is kept, so that a
  // whole frame (no bin ROI) does not vote for seconds.
  const std::size_t budget = std::size_t(std::max(0, config.vote.max_references));
  if (budget > 0 && refs.size() > budget) {
    const std::size_t k = (refs.size() + budget - 1) / budget;
    std::size_t kept = 0;
    for (std::size_t i = 0; i < refs.size(); i += k) refs[kept++] = refs[i];
    refs.resize(kept);
  }

  // The accumulator's rows: the model samples that are reference points of
  // the table (all of them, or one per symmetry orbit: SymmetryReferenceMask),
  // in index order, with their alignment (T_model_align of Drost §3.3).
  std::vector<std::uint32_t> row_of(n_model, UINT32_MAX);
  for (const PpfEntry& en : table.entries) {
    if (en.model_point >= n_model) return out;  // corrupt table: never index out of bounds
    row_of[en.model_point] = 0;
  }
  std::vector<Pose3f> T_model_align;
  for (std::size_t m = 0; m < n_model; ++m) {
    if (row_of[m] == UINT32_MAX) continue;
    row_of[m] = std::uint32_t(T_model_align.size());
    T_model_align.push_back(AlignToXAxis(model.samples.positions[m], model.samples.normals[m]));
  }
  const std::size_t n_rows = T_model_align.size();
  if (n_rows == 0) return out;

  const std::size_t chunk = std::max<std::size_t>(4, (refs.size() + 63) / 64);
  const std::size_t num_chunks = (refs.size() + chunk - 1) / chunk;
  std::vector<std::vector<PoseHypothesis>> per_chunk(num_chunks);
  std::vector<VoteStats> chunk_stats(num_chunks);
  vs.peaks_wanted = std::max(1, config.vote.peaks_per_reference);
  vs.peak_ratio = float(std::clamp(config.vote.peak_ratio, 0.0, 1.0));

  vs.n_cells = n_rows * std::size_t(n_alpha);
  const std::size_t n_keys = q.KeyCount();
  // Alpha bin of a vote: floor((alpha_scene - alpha_model) * alpha_scale) + n_alpha / 2
  // taken modulo n_alpha. Both angles lie in [-pi, pi], so the argument is in
  // [-n_alpha, n_alpha]; adding alpha_offset = 1.5 n_alpha keeps it in
  // [0.5 n_alpha, 2.5 n_alpha] (positive, so the fixed-point shift is the
  // floor), and a table (VoteSetup::wrap) wraps it into [0, n_alpha).
  vs.pq.alpha_offset = float(n_alpha + n_alpha / 2);
  std::vector<std::uint32_t> wrap(3 * std::size_t(n_alpha) + 1);
  for (std::size_t x = 0; x < wrap.size(); ++x) wrap[x] = std::uint32_t(x % std::size_t(n_alpha));
  vs.wrap = wrap.data();
  // The table in voting units: accumulator row start and alpha_model in bins
  // (one pass over the entries, saves a multiply-add per vote).
  std::vector<ScaledEntry> scaled(table.entries.size());
  for (std::size_t t = 0; t < scaled.size(); ++t) {
    const PpfEntry& en = table.entries[t];
    // Clamped to [-pi, pi] in bins (NaN to 0): a corrupt angle must not index
    // past VoteSetup::wrap.
    const float half = 0.5f * float(n_alpha), a = en.alpha_model * vs.pq.alpha_scale;
    const float a_model = std::isfinite(a) ? std::clamp(a, -half, half) : 0.0f;
    scaled[t] = {row_of[en.model_point] * std::uint32_t(n_alpha), std::int32_t(std::lround(a_model * kAlphaFixed))};
  }

  // The occupied keys, numbered densely (see OccupiedKeys).
  const OccupiedKeys keys = IndexOccupiedKeys(table, n_keys);
  vs.n_slots = keys.offsets.size() - 1;
  vs.pq.n_alpha = n_alpha;
  vs.pq.n_dist = q.distance_bins, vs.pq.n_ang = q.angle_bins;
  vs.scene = &scene, vs.grid = &grid, vs.refs = refs.data(), vs.entries = scaled.data(), vs.keys = &keys;
  vs.T_model_align = T_model_align.data();
  vs.suppress_duplicates = config.vote.suppress_duplicate_votes;

  ParallelForChunks(refs.size(), chunk, config.threads, [&](std::size_t c, std::size_t b, std::size_t e) {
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
    chunk_stats[c] = VoteChunk(vs, sc, b, e, per_chunk[c]);
    sc.clean = true;
  });
  if (stats) {
    *stats = {};
    for (const VoteStats& st : chunk_stats) {
      stats->references += st.references;
      stats->pairs += st.pairs;
      stats->lookups += st.lookups;
      stats->votes += st.votes;
    }
  }
  std::size_t total = 0;
  for (const auto& v : per_chunk) total += v.size();
  out.reserve(total);
  for (const auto& v : per_chunk) out.insert(out.end(), v.begin(), v.end());
  return out;
}

}  // namespace binpick

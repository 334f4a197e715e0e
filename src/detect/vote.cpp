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
//
// This file prepares what the voting reads, once per call; the voting loops
// themselves are in vote_chunk.cpp.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "core/parallel.hpp"
#include "detect/vote.hpp"
#include "detect/vote_internal.hpp"

namespace binpick {
namespace {

using detect_internal::OccupiedKeys;
using detect_internal::ScaledEntry;
using detect_internal::UniformGrid;
using detect_internal::VoteSetup;

constexpr float kTwoPi = float(2.0 * M_PI);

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

// The constants of the voting derived from the config and the table's
// quantiser: pair distance (max_dist, mm), quantisation, spreading, the key
// cap, the planar-reference skip, the peaks, n_alpha scene-alpha bins.
VoteSetup VoteConstants(const PartModel& model, const DetectConfig& config, int n_alpha, float max_dist) {
  const PpfQuantizer& q = model.ppf.quantizer;
  VoteSetup vs;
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
  vs.peaks_wanted = std::max(1, config.vote.peaks_per_reference);
  vs.peak_ratio = float(std::clamp(config.vote.peak_ratio, 0.0, 1.0));
  // Alpha bin of a vote: floor((alpha_scene - alpha_model) * alpha_scale) + n_alpha / 2
  // taken modulo n_alpha. Both angles lie in [-pi, pi], so the argument is in
  // [-n_alpha, n_alpha]; adding alpha_offset = 1.5 n_alpha keeps it in
  // [0.5 n_alpha, 2.5 n_alpha] (positive, so the fixed-point shift is the
  // floor), and a table (VoteSetup::wrap) wraps it into [0, n_alpha).
  vs.pq.alpha_offset = float(n_alpha + n_alpha / 2);
  vs.pq.n_alpha = n_alpha;
  vs.pq.n_dist = q.distance_bins, vs.pq.n_ang = q.angle_bins;
  vs.suppress_duplicates = config.vote.suppress_duplicate_votes;
  return vs;
}

// The reference points (scene sample indices): every vote.reference_stride-th
// sample (finer for a scene of few samples), edge samples skipped when asked,
// thinned to the vote.max_references budget.
std::vector<std::uint32_t> ReferencePoints(const ScenePoints& scene, const DetectConfig& config) {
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
  if (refs.empty()) return refs;
  // A reference budget: beyond it every k-th reference is kept, so that a
  // whole frame (no bin ROI) does not vote for seconds.
  const std::size_t budget = std::size_t(std::max(0, config.vote.max_references));
  if (budget > 0 && refs.size() > budget) {
    const std::size_t k = (refs.size() + budget - 1) / budget;
    std::size_t kept = 0;
    for (std::size_t i = 0; i < refs.size(); i += k) refs[kept++] = refs[i];
    refs.resize(kept);
  }
  return refs;
}

// The accumulator's rows: the model samples that are reference points of
// the table (all of them, or one per symmetry orbit: SymmetryReferenceMask),
// in index order, with their alignment (T_model_align of Drost §3.3);
// row_of[m] is sample m's row. False for a corrupt table (an entry past the
// samples): never index out of bounds.
bool AccumulatorRows(const PartModel& model, std::vector<std::uint32_t>& row_of, std::vector<Pose3f>& T_model_align) {
  const std::size_t n_model = model.samples.size();
  row_of.assign(n_model, UINT32_MAX);
  for (const PpfEntry& en : model.ppf.entries) {
    if (en.model_point >= n_model) return false;
    row_of[en.model_point] = 0;
  }
  for (std::size_t m = 0; m < n_model; ++m) {
    if (row_of[m] == UINT32_MAX) continue;
    row_of[m] = std::uint32_t(T_model_align.size());
    T_model_align.push_back(AlignToXAxis(model.samples.positions[m], model.samples.normals[m]));
  }
  return true;
}

// The table in voting units: accumulator row start and alpha_model in bins
// (one pass over the entries, saves a multiply-add per vote).
std::vector<ScaledEntry> ScaleEntries(const PpfTable& table, const std::vector<std::uint32_t>& row_of, int n_alpha,
                                      float alpha_scale) {
  std::vector<ScaledEntry> scaled(table.entries.size());
  for (std::size_t t = 0; t < scaled.size(); ++t) {
    const PpfEntry& en = table.entries[t];
    // Clamped to [-pi, pi] in bins (NaN to 0): a corrupt angle must not index
    // past VoteSetup::wrap.
    const float half = 0.5f * float(n_alpha), a = en.alpha_model * alpha_scale;
    const float a_model = std::isfinite(a) ? std::clamp(a, -half, half) : 0.0f;
    scaled[t] = {row_of[en.model_point] * std::uint32_t(n_alpha),
                 std::int32_t(std::lround(a_model * detect_internal::kAlphaFixed))};
  }
  return scaled;
}

// The work counters of all chunks.
VoteStats SumStats(const std::vector<VoteStats>& chunk_stats) {
  VoteStats total;
  for (const VoteStats& st : chunk_stats) {
    total.references += st.references;
    total.pairs += st.pairs;
    total.lookups += st.lookups;
    total.votes += st.votes;
  }
  return total;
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
  if (scene.size() < 2 || model.samples.size() == 0 || table.offsets.size() != std::size_t(q.KeyCount()) + 1 ||
      table.offsets.back() != table.entries.size())
    return out;
  const int n_alpha = std::clamp(config.vote.alpha_bins, 4, 64);
  const float max_dist = std::min(float(model.diameter), float(q.distance_bins) * q.distance_step);
  VoteSetup vs = VoteConstants(model, config, n_alpha, max_dist);
  // Second points of the pairs (Drost's s_i): the scene samples, as the
  // reference points are.
  const UniformGrid grid = BuildGrid(scene.positions, scene.normals, max_dist);
  const std::vector<std::uint32_t> refs = ReferencePoints(scene, config);
  if (refs.empty()) return out;
  std::vector<std::uint32_t> row_of;
  std::vector<Pose3f> T_model_align;
  if (!AccumulatorRows(model, row_of, T_model_align) || T_model_align.empty()) return out;
  vs.n_cells = T_model_align.size() * std::size_t(n_alpha);
  // wrap[x] = x mod n_alpha (VoteSetup::wrap).
  std::vector<std::uint32_t> wrap(3 * std::size_t(n_alpha) + 1);
  for (std::size_t x = 0; x < wrap.size(); ++x) wrap[x] = std::uint32_t(x % std::size_t(n_alpha));
  const std::vector<ScaledEntry> scaled = ScaleEntries(table, row_of, n_alpha, vs.pq.alpha_scale);
  // The occupied keys, numbered densely (see OccupiedKeys).
  const OccupiedKeys keys = IndexOccupiedKeys(table, q.KeyCount());
  vs.n_slots = keys.offsets.size() - 1;
  vs.scene = &scene, vs.grid = &grid, vs.refs = refs.data(), vs.entries = scaled.data(), vs.keys = &keys;
  vs.T_model_align = T_model_align.data();
  vs.wrap = wrap.data();

  // The voting, in chunks of references; the hypotheses in reference order.
  const std::size_t chunk = std::max<std::size_t>(4, (refs.size() + 63) / 64);
  const std::size_t num_chunks = (refs.size() + chunk - 1) / chunk;
  std::vector<std::vector<PoseHypothesis>> per_chunk(num_chunks);
  std::vector<VoteStats> chunk_stats(num_chunks);
  ParallelForChunks(refs.size(), chunk, config.threads, [&](std::size_t c, std::size_t b, std::size_t e) {
    chunk_stats[c] = detect_internal::VoteChunkOnThisThread(vs, b, e, per_chunk[c]);
  });
  if (stats) *stats = SumStats(chunk_stats);
  std::size_t total = 0;
  for (const auto& v : per_chunk) total += v.size();
  out.reserve(total);
  for (const auto& v : per_chunk) out.insert(out.end(), v.begin(), v.end());
  return out;
}

}  // namespace binpick

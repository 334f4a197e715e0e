// The detection orchestrator (see detect.hpp for the stage order) and the
// final multi-instance, multi-model non-maximum suppression.
#include <algorithm>
#include <array>
#include <unordered_map>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <sstream>

#include "core/depth_noise.hpp"
#include "core/error.hpp"
#include "core/parallel.hpp"
#include "detect/internal.hpp"
#include "model/symmetry.hpp"

namespace binpick {
namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

void ValidateModel(const PartModel& m, std::size_t index) {
  const std::string src = "model " + std::to_string(index) + " (" + (m.name.empty() ? "unnamed" : m.name) + ")";
  if (!(m.diameter > 0) || !std::isfinite(m.diameter)) throw InputError(src, "diameter must be a positive number of mm");
  if (!(m.sampling_step > 0) || !std::isfinite(m.sampling_step))
    throw InputError(src, "sampling step must be a positive number of mm");
  if (m.samples.empty() || !m.samples.HasNormals()) throw InputError(src, "has no surface samples with normals");
  if (m.ppf.offsets.size() != std::size_t(m.ppf.quantizer.KeyCount()) + 1)
    throw InputError(src, "PPF table offsets do not match its quantizer (corrupt or untrained model)");
  if (!m.ppf.offsets.empty() && m.ppf.offsets.back() != m.ppf.entries.size())
    throw InputError(src, "PPF table offsets do not match its entry count (corrupt model)");
}

// A model far too small or too large for the scene means the units disagree
// (a model in metres against a scene in mm, or the reverse).
void CheckUnits(const PartModel& m, std::size_t index, const PreparedScene& prepared) {
  const std::string src = "model " + std::to_string(index) + " (" + (m.name.empty() ? "unnamed" : m.name) + ")";
  std::ostringstream os;
  if (prepared.organized) {
    const OrganizedScene& o = *prepared.organized;
    const double px = m.diameter * o.K.fx / o.median_depth_mm;
    if (px < 4) {
      os << "diameter " << m.diameter << " mm would span only " << px << " pixels at the scene's median depth of "
         << o.median_depth_mm << " mm; the model and the scene units disagree (is the model in metres? models and "
         << "depth must both be in mm, see --depth-scale)";
      throw InputError(src, os.str());
    }
    if (m.diameter > 20 * o.median_depth_mm) {
      os << "diameter " << m.diameter << " mm is more than 20x the scene's median depth of " << o.median_depth_mm
         << " mm; the model and the scene units disagree";
      throw InputError(src, os.str());
    }
    return;
  }
  Vec3f lo = Vec3f::Constant(1e30f), hi = -lo;
  for (const Vec3f& p : prepared.samples.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double extent = prepared.samples.size() ? double((hi - lo).norm()) : 0.0;
  if (extent > 0 && (m.diameter < extent / 1000 || m.diameter > extent * 50)) {
    os << "diameter " << m.diameter << " mm against a scene " << extent
       << " mm across; the model and the scene units disagree (both must be in mm)";
    throw InputError(src, os.str());
  }
}

// A candidate dropped for `winner`: kept as one of its alternatives when it
// is the same part, verified, close in rank and turned away from the winner
// and from the alternatives kept so far. Not capped here: symmetric
// equivalents are only known with the model (PruneSymmetricAlternatives).
void KeepAsAlternative(const Candidate& c, Detection& winner, double winner_rank, double rank, const DetectConfig& config) {
  const Detection& d = c.detection;
  if (config.max_alternatives <= 0 || d.model_index != winner.model_index) return;
  if (d.score < config.min_score || rank < config.alternative_rank_fraction * winner_rank) return;
  const double min_angle = config.cluster_rotation_deg * M_PI / 180.0;
  if (RotationAngle(d.T_camera_object.linear(), winner.T_camera_object.linear()) <= min_angle) return;
  for (const Pose3d& a : winner.alternatives)
    if (RotationAngle(d.T_camera_object.linear(), a.linear()) <= min_angle) return;
  winner.alternatives.push_back(d.T_camera_object);
}

// Drops the alternatives that are the same pose under one of the model's
// symmetries (a tee's half turn, any turn of a ring about its axis), then
// keeps config.max_alternatives.
void PruneSymmetricAlternatives(Detection& d, const PartModel& model, const DetectConfig& config) {
  const double min_angle = config.cluster_rotation_deg * M_PI / 180.0;
  std::erase_if(d.alternatives, [&](const Pose3d& a) {
    return IsSymmetricRotation(model.symmetries, d.T_camera_object.linear().transpose() * a.linear(), min_angle);
  });
  const std::size_t keep = std::size_t(std::max(0, config.max_alternatives));  // 0 or less: none
  if (d.alternatives.size() > keep) d.alternatives.resize(keep);
}

// The most model samples one trained view sees (all samples without views).
std::size_t MostVisibleSamples(const PartModel& model) {
  std::size_t most = 0;
  for (const auto& v : model.views.visible) most = std::max(most, v.size());
  return std::max<std::size_t>(1, most ? most : model.samples.size());
}

}  // namespace

std::vector<std::uint32_t> ScreenClusters(const std::vector<VerifyResult>& at_coarse, const DetectConfig& config) {
  const std::size_t n = at_coarse.size();
  std::vector<std::uint32_t> all(n);
  std::iota(all.begin(), all.end(), 0u);
  if (config.refined_clusters <= 0 || n <= std::size_t(config.refined_clusters)) return all;
  // Clusters arrive best votes first: the first refined_by_votes are kept,
  // then the best scores (ties: more votes) up to refined_clusters more.
  std::vector<std::uint8_t> keep(n, 0);
  const std::size_t by_votes = std::min(n, std::size_t(std::max(0, config.refined_by_votes)));
  for (std::size_t i = 0; i < by_votes; ++i) keep[i] = 1;
  std::vector<std::uint32_t> by_score = all;
  std::stable_sort(by_score.begin(), by_score.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return at_coarse[a].score > at_coarse[b].score; });
  by_score.resize(std::size_t(config.refined_clusters));
  for (std::uint32_t i : by_score) keep[i] = 1;
  std::vector<std::uint32_t> out;
  for (std::uint32_t i = 0; i < n; ++i)
    if (keep[i]) out.push_back(i);
  return out;
}

double NetExplained(const VerifyResult& v, const DetectConfig& config) {
  return double(v.explained) - config.free_space_weight * v.free_space_violation * double(v.expected);
}

namespace {

// Stages 3-6 for one model: voting on `voting_base` (resampled at the
// model's own step when that is coarser), clustering, refinement and
// verification of the best max_hypotheses clusters, and the conflict rank.
std::vector<Candidate> ModelCandidates(const PreparedScene& prepared, const std::optional<SceneKdTree>& tree,
                                       const PartModel& model, std::size_t mi, const ScenePoints& voting_base,
                                       double step, int max_hypotheses, const std::optional<Floor3d>& support,
                                       const DetectConfig& config, DetectTimings& timings) {
  // 3. Voting, on the scene resampled at this model's own voting step when it
  // is coarser than the common one (a large part among small ones, or a table
  // coarser than the samples: the pairs grow with the fourth power of the
  // sampling density).
  auto t0 = Clock::now();
  ScenePoints coarser;
  const double voting_step = VotingStep(model);
  const double model_step = config.scene_sampling_rel * voting_step;
  if (voting_step > 1.25 * step || voting_step > 1.01 * model.sampling_step)
    coarser = VoxelSubsample(voting_base.positions, voting_base.normals, voting_base.edge, model_step,
                             config.voxel_normal_split_deg);
  const ScenePoints& voting_scene = coarser.size() >= 2 ? coarser : voting_base;
  const std::vector<PoseHypothesis> hyps = VotePairs(voting_scene, model, config);
  timings.voting_ms += MsSince(t0);
  // 4. Clustering.
  t0 = Clock::now();
  std::vector<PoseCluster> clusters = ClusterPoses(hyps, model, config);
  if (int(clusters.size()) > max_hypotheses) clusters.resize(std::size_t(std::max(0, max_hypotheses)));
  timings.clustering_ms += MsSince(t0);

  auto verify = [&](const Pose3d& T) {
    return prepared.organized ? VerifyOrganized(*prepared.organized, model, T, config)
                              : VerifyCloud(prepared.samples, *tree, model, T, config);
  };
  // 5-6. Every clustered pose verified as it stands; the best of them
  // refined (ScreenClusters), then verified again; an ICP result that lowers
  // the score is discarded for the clustered pose.
  t0 = Clock::now();
  std::vector<VerifyResult> at_coarse_all(clusters.size());
  ParallelFor(clusters.size(), config.threads, [&](std::size_t i) { at_coarse_all[i] = verify(clusters[i].T_camera_object); }, 8);
  // Plates are not screened: a flat plate one step off explains little of
  // itself and much of the plate under it.
  DetectConfig screen = config;
  if (model.IsPlateLike()) screen.refined_clusters = 0;
  const std::vector<std::uint32_t> chosen = ScreenClusters(at_coarse_all, screen);
  std::vector<Candidate> refined(chosen.size());
  const std::optional<Floor3d> floor = config.max_floor_penetration_rel > 0 ? support : std::nullopt;
  const double max_penetration = config.max_floor_penetration_rel * model.diameter;
  auto refine_one = [&](std::size_t k) {
    const std::size_t i = chosen[k];
    const Pose3d& T_coarse = clusters[i].T_camera_object;
    const IcpResult icp = prepared.organized ? RefineIcpOrganized(*prepared.organized, model, T_coarse, config)
                                             : RefineIcpCloud(prepared.samples, *tree, model, T_coarse, config);
    VerifyResult v = verify(icp.T_camera_object);
    Detection d;
    d.model_index = int(mi);
    d.part = model.name;
    d.vote_score = clusters[i].votes;
    d.T_camera_object = icp.T_camera_object;
    d.icp_rms_mm = icp.rms_mm;
    d.icp_improved = icp.rms_mm >= 0;
    {
      VerifyResult& at_coarse = at_coarse_all[i];
      if (icp.rms_mm < 0 || at_coarse.score > v.score + config.icp_score_tolerance) {
        v = std::move(at_coarse);
        d.T_camera_object = T_coarse;
        d.icp_improved = false;
        DetectConfig no_iter = config;
        no_iter.icp_iterations = 0;
        const IcpResult fit = prepared.organized ? RefineIcpOrganized(*prepared.organized, model, T_coarse, no_iter)
                                                 : RefineIcpCloud(prepared.samples, *tree, model, T_coarse, no_iter);
        d.icp_rms_mm = fit.rms_mm;
      }
    }
    if (floor && detect_internal::FloorPenetration(model, d.T_camera_object, *floor) > max_penetration) v.score = 0;
    d.score = v.score;
    d.visible_fraction = v.visible_fraction;
    d.free_space_violation = v.free_space_violation;
    d.occluded_fraction = v.occluded_fraction;
    d.inlier_count = v.explained;
    refined[k].detection = std::move(d);
    refined[k].claimed = std::move(v.claimed);
  };
  ParallelFor(chosen.size(), config.threads, refine_one, 1);
  timings.icp_ms += MsSince(t0);
  // Conflict order: the model points the pose explains at half the
  // tolerance and without the pixel neighbourhood, less its free-space
  // violations (NetExplained).
  DetectConfig fine = config;
  fine.verify_tolerance_rel *= 0.5;
  fine.verify_pixel_radius = 0;
  fine.verify_pixel_radius_min_mm = 0;
  ParallelFor(refined.size(), config.threads, [&](std::size_t i) {
    Candidate& c = refined[i];
    if (c.detection.score < config.min_score) return;
    const VerifyResult vf = prepared.organized ? VerifyOrganized(*prepared.organized, model, c.detection.T_camera_object, fine)
                                               : VerifyCloud(prepared.samples, *tree, model, c.detection.T_camera_object, fine);
    c.rank = NetExplained(vf, fine);
  }, 4);
  std::vector<Candidate> out;
  for (Candidate& c : refined)
    if (c.detection.score >= config.min_score) out.push_back(std::move(c));
  return out;
}

// The samples flagged in `on` that form the largest piece connected at
// `link_mm` (grid cells of that size, 26 neighbours).
std::vector<std::uint32_t> LargestConnectedPiece(const ScenePoints& samples, const std::vector<std::uint8_t>& on,
                                                 double link_mm) {
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> grid;
  const auto key = [](std::int64_t x, std::int64_t y, std::int64_t z) { return (x * 73856093) ^ (y * 19349663) ^ (z * 83492791); };
  const auto cell_of = [&](const Vec3f& p) {
    return std::array<std::int64_t, 3>{std::int64_t(std::floor(p.x() / link_mm)), std::int64_t(std::floor(p.y() / link_mm)),
                                       std::int64_t(std::floor(p.z() / link_mm))};
  };
  for (std::uint32_t i = 0; i < samples.size(); ++i)
    if (on[i]) {
      const auto c = cell_of(samples.positions[i]);
      grid[key(c[0], c[1], c[2])].push_back(i);
    }
  std::vector<std::uint8_t> seen(samples.size(), 0);
  std::vector<std::uint32_t> best, piece, stack;
  const float link2 = float(link_mm * link_mm);
  for (std::uint32_t s = 0; s < samples.size(); ++s) {
    if (!on[s] || seen[s]) continue;
    piece.clear();
    stack.assign(1, s);
    seen[s] = 1;
    while (!stack.empty()) {
      const std::uint32_t i = stack.back();
      stack.pop_back();
      piece.push_back(i);
      const auto c = cell_of(samples.positions[i]);
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const auto it = grid.find(key(c[0] + dx, c[1] + dy, c[2] + dz));
            if (it == grid.end()) continue;
            for (const std::uint32_t j : it->second)
              if (!seen[j] && (samples.positions[j] - samples.positions[i]).squaredNorm() <= link2)
                seen[j] = 1, stack.push_back(j);
          }
    }
    if (piece.size() > best.size()) best = piece;
  }
  std::sort(best.begin(), best.end());
  return best;
}

// The scene samples that no instance explains, the support plane's left out
// as for the voting: on depth images those outside the cells the instances
// claim (VerifyOrganized), grown by second_pass_grow_cells (a part's rim
// explains less than its faces); on clouds those the instances do not claim.
ScenePoints UnexplainedSamples(const PreparedScene& prepared, const std::optional<SceneKdTree>& tree,
                               const std::optional<SupportPlane>& plane, const std::vector<Detection>& instances,
                               const std::vector<const PartModel*>& models, const DetectConfig& config) {
  const ScenePoints& samples = prepared.samples;
  std::vector<std::uint8_t> drop(samples.size(), 0);
  if (plane)
    for (std::size_t i = 0; i < samples.size() && i < plane->on_plane.size(); ++i) drop[i] = plane->on_plane[i];
  if (prepared.organized) {
    const OrganizedScene& o = *prepared.organized;
    const int cell = o.claim_cell_px > 0 ? o.claim_cell_px : 1;
    const int cells_w = (o.depth.width + cell - 1) / cell, cells_h = (o.depth.height + cell - 1) / cell;
    std::vector<std::uint8_t> taken(std::size_t(cells_w) * std::size_t(cells_h), 0);
    for (const Detection& d : instances)
      for (std::uint32_t c : VerifyOrganized(o, *models[std::size_t(d.model_index)], d.T_camera_object, config).claimed)
        if (c < taken.size()) taken[c] = 1;
    const int grow = std::clamp(config.second_pass_grow_cells, 0, 8);
    std::vector<std::uint8_t> grown(taken.size(), 0);
    for (int gy = 0; gy < cells_h; ++gy)
      for (int gx = 0; gx < cells_w; ++gx) {
        if (!taken[std::size_t(gy) * std::size_t(cells_w) + std::size_t(gx)]) continue;
        for (int y = std::max(0, gy - grow); y <= std::min(cells_h - 1, gy + grow); ++y)
          for (int x = std::max(0, gx - grow); x <= std::min(cells_w - 1, gx + grow); ++x)
            grown[std::size_t(y) * std::size_t(cells_w) + std::size_t(x)] = 1;
      }
    const float fx = float(o.K.fx), fy = float(o.K.fy), cx = float(o.K.cx), cy = float(o.K.cy);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const Vec3f& p = samples.positions[i];
      if (!(p.z() > 0)) continue;
      const long u = std::lround(fx * p.x() / p.z() + cx), v = std::lround(fy * p.y() / p.z() + cy);
      if (u < 0 || v < 0 || u >= o.depth.width || v >= o.depth.height) continue;
      drop[i] |= grown[std::size_t(v / cell) * std::size_t(cells_w) + std::size_t(u / cell)];
    }
  } else if (tree) {
    for (const Detection& d : instances)
      for (std::uint32_t j : VerifyCloud(samples, *tree, *models[std::size_t(d.model_index)], d.T_camera_object, config).claimed)
        if (j < drop.size()) drop[j] = 1;
  }
  ScenePoints rest;
  rest.towards_sensor = samples.towards_sensor;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (drop[i]) continue;
    rest.positions.push_back(samples.positions[i]);
    rest.normals.push_back(samples.normals[i]);
    if (!samples.edge.empty()) rest.edge.push_back(samples.edge[i]);
  }
  return rest;
}

// The support plate-like parts lie on: the ROI box's floor, lowered by
// DetectRoi::support_below_box_mm, with the box's extents; else the support
// plane found without a box, unbounded.
std::optional<PlateSupport> SupportOf(const DetectRoi& roi, const std::optional<SupportPlane>& plane,
                                      const ScenePoints& samples) {
  PlateSupport s;
  Vec3d up, x_axis, origin;
  if (const std::optional<Floor3d> f = RoiSupport(roi)) {
    up = f->up;
    const double offset = f->offset - std::max(0.0, roi.support_below_box_mm);
    const Vec3d c = roi.T_camera_box->translation();
    origin = c - up * (up.dot(c) - offset);
    const int ax = (f->axis + 1) % 3, ay = (f->axis + 2) % 3;
    x_axis = roi.T_camera_box->linear().col(ax);
    s.half_extent_mm = Eigen::Vector2d(0.5 * roi.box_size[ax], 0.5 * roi.box_size[ay]);
  } else if (plane && plane->points > 0) {
    up = plane->normal.normalized();
    Vec3d mean = Vec3d::Zero();
    std::size_t n = 0;
    for (std::size_t i = 0; i < samples.size() && i < plane->on_plane.size(); ++i)
      if (plane->on_plane[i]) mean += samples.positions[i].cast<double>(), ++n;
    if (n == 0) return std::nullopt;
    mean /= double(n);
    origin = mean - up * (up.dot(mean) - plane->offset);
    x_axis = Vec3d::UnitX() - up * up.x();
    if (x_axis.norm() < 1e-6) x_axis = Vec3d::UnitY() - up * up.y();
  } else {
    return std::nullopt;
  }
  x_axis = (x_axis - up * up.dot(x_axis)).normalized();
  s.T_camera_support.linear().col(0) = x_axis;
  s.T_camera_support.linear().col(1) = up.cross(x_axis);
  s.T_camera_support.linear().col(2) = up;
  s.T_camera_support.translation() = origin;
  return s;
}

}  // namespace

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
    // max_overlap of its points (the same part again, or a competing pose of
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
      if (double(per_owner[k]) > config.max_overlap * n) by = k;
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
    if (config.max_instances > 0 && int(out.size()) >= config.max_instances) break;
  }
  std::stable_sort(out.begin(), out.end(), [](const Detection& a, const Detection& b) { return a.score > b.score; });
  return out;
}

DetectConfig WithFastSearch(DetectConfig base) {
  base.fast_search = DetectConfig::FastSearch{};
  return base;
}

namespace {

// The search settings for a scene of `voting_samples` samples: the fast
// search's in place of the configured ones when it is asked for and the
// reference budget leaves its coarse pass something to save.
DetectConfig ResolveSearch(DetectConfig config, std::size_t voting_samples, bool& fast) {
  fast = false;
  if (!config.fast_search) return config;
  const DetectConfig::FastSearch f = *config.fast_search;
  config.fast_search.reset();
  const std::size_t coarse_refs = voting_samples / std::size_t(std::max(1, f.reference_stride));
  if (config.max_references > 0 && coarse_refs > std::size_t(config.max_references)) return config;
  config.reference_stride = f.reference_stride;
  config.max_hypotheses = f.max_hypotheses;
  config.refined_clusters = f.refined_clusters;
  config.refined_by_votes = f.refined_by_votes;
  config.second_pass = true;
  config.second_pass_reference_stride = f.second_pass_reference_stride;
  config.second_pass_max_hypotheses = f.second_pass_max_hypotheses;
  config.min_references = f.min_references;
  fast = true;
  return config;
}

}  // namespace

DetectResult Detect(const DetectScene& scene, const std::vector<const PartModel*>& models,
                    const DetectConfig& requested, const DetectRoi& roi) {
  DetectConfig config = requested;
  const auto t_total = Clock::now();
  DetectResult result;
  if (models.empty()) throw InputError("models", "no model given to detect");
  double step = 0;
  for (std::size_t i = 0; i < models.size(); ++i) {
    if (!models[i]) throw InputError("models", "model " + std::to_string(i) + " is null");
    ValidateModel(*models[i], i);
    step = i == 0 ? models[i]->sampling_step : std::min(step, models[i]->sampling_step);
  }

  // 1-2. Scene input, ROI, normals, subsampling.
  auto t0 = Clock::now();
  PreparedScene prepared = PrepareScene(scene, roi, step, config);
  for (std::size_t i = 0; i < models.size(); ++i) CheckUnits(*models[i], i, prepared);
  // The sensor's noise, which the noise-aware tolerances follow.
  if (config.depth_noise_mm < 0) {
    const DepthNoiseEstimate est = prepared.organized ? EstimateDepthNoise(*scene.depth, prepared.organized->roi) : DepthNoiseEstimate{};
    config.depth_noise_mm = est.valid() ? est.sigma_mm : 0.0;
  }
  result.depth_noise_mm = config.depth_noise_mm;
  // Claims of all models in cells of one size (the smallest step's): a
  // larger part's cells would otherwise number other pixels than a smaller
  // one's, and overlaps across part types would be counted between
  // unrelated cells.
  if (prepared.organized) prepared.organized->claim_cell_px = detect_internal::ClaimCellPixels(*prepared.organized, step);
  result.warnings = prepared.warnings;
  result.scene_points = prepared.samples.size();
  std::optional<SceneKdTree> tree;
  if (!prepared.organized) tree.emplace(prepared.samples.positions);
  // Without an ROI box, the scene's supporting plane votes no more.
  ScenePoints off_plane;
  SupportPlane excluded;  // the samples of every plane kept out of the voting
  // Those planes (normal, offset), for the second pass's gate.
  std::vector<std::pair<Vec3f, float>> kept_planes;
  double rest_gate_band = 0;
  if (!roi.T_camera_box) {
    double largest = 0;
    for (const PartModel* m : models) largest = std::max(largest, m->diameter);
    // A noisy floor's samples spread past the band that keeps them out of
    // the voting; the second pass's gate (below) counts those within the
    // sensor's noise of a plane as the plane's.
    rest_gate_band = std::max(SupportPlaneMargin(step, config), 2.5 * config.depth_noise_mm);
    const double min_area = config.support_plane_min_area_rel * largest * largest;
    result.support_plane = FindSupportPlane(prepared.samples, step, min_area, config);
    // Then the other planes too large to be a part's face (a bin's inner
    // walls seen by a tilted camera, a wall behind a table): a flat face
    // matches them as it matches the floor.
    excluded.on_plane.assign(prepared.samples.size(), 0);
    if (result.support_plane) excluded.on_plane = result.support_plane->on_plane;
    DetectConfig any_share = config;
    any_share.support_plane_min_fraction = 1e-9;
    // Off with the support plane (support_plane_min_fraction 0).
    const int other_planes = config.support_plane_min_fraction > 0 ? config.max_other_planes : 0;
    // The samples of every plane found so far, kept out or not, are not
    // searched again: the search goes on past a plane of level part tops to
    // the walls behind it, and a plane kept out is not found twice.
    SupportPlane searched = excluded;
    // A plane parallel to one kept out and within the sensor's noise of it
    // is that plane's noise tail (a Kinect floor's samples beyond the margin):
    // kept out as any plane is, but not counted among the max_other_planes,
    // so that the search goes on to the walls.
    const double cos_parallel = std::cos(SupportPlaneNormalDeg(step, config) * M_PI / 180.0);
    const double tail_band = SupportPlaneMargin(step, config) + 2.5 * config.depth_noise_mm;
    const auto noise_tail = [&](const SupportPlane& p) {
      const auto near = [&](const Vec3d& n, double offset) {
        return p.normal.dot(n) >= cos_parallel && std::abs(p.offset - offset) <= tail_band;
      };
      if (result.support_plane && near(result.support_plane->normal, result.support_plane->offset)) return true;
      for (const auto& [n, offset] : kept_planes)
        if (near(n.cast<double>(), offset)) return true;
      return false;
    };
    constexpr int kMaxNoiseTails = 4;
    for (int k = 0, tries = 0, tails = 0; k < other_planes && tries < 2 * other_planes; ++tries) {
      std::vector<std::uint32_t> index;
      for (std::size_t i = 0; i < prepared.samples.size(); ++i)
        if (!searched.on_plane[i]) index.push_back(std::uint32_t(i));
      const ScenePoints left = WithoutPlane(prepared.samples, searched);  // in the order of `index`
      std::optional<SupportPlane> wall = FindSupportPlane(left, step, min_area, any_share);
      if (!wall) break;
      for (std::size_t j = 0; j < left.size(); ++j)
        if (wall->on_plane[j]) searched.on_plane[index[j]] = 1;
      const bool tail = noise_tail(*wall) && tails < kMaxNoiseTails;
      if (tail) ++tails, --tries;
      // Its largest connected piece only: the top faces of parts lying level
      // side by side (discs on a floor) are one plane too, but apart.
      const std::vector<std::uint32_t> piece = LargestConnectedPiece(left, wall->on_plane, 1.5 * step);
      if (double(piece.size()) * step * step * config.scene_sampling_rel * config.scene_sampling_rel < min_area) continue;
      for (const std::uint32_t j : piece) excluded.on_plane[index[j]] = 1, ++excluded.points;
      if (prepared.organized) ExcludePlaneFromBox(*prepared.organized, *wall, SupportPlaneMargin(step, config));
      kept_planes.emplace_back(wall->normal.cast<float>(), float(wall->offset));
      if (!tail) ++result.other_planes, ++k;
    }
    if (result.support_plane || result.other_planes > 0) {
      excluded.points += result.support_plane ? result.support_plane->points : 0;
      off_plane = WithoutPlane(prepared.samples, excluded);
      if (prepared.organized && result.support_plane)
        ExcludePlaneFromBox(*prepared.organized, *result.support_plane, SupportPlaneMargin(step, config));
      if (result.support_plane)
        kept_planes.emplace_back(result.support_plane->normal.cast<float>(), float(result.support_plane->offset));
    }
  }
  const bool planes_out = result.support_plane || result.other_planes > 0;
  const ScenePoints& voting_base = planes_out ? off_plane : prepared.samples;
  config = ResolveSearch(config, voting_base.size(), result.fast_search);
  result.timings.preprocess_ms = MsSince(t0);

  // What the parts lie on: the ROI box's floor, else the scene's support
  // plane. No part reaches through it (a tee fitted sunk into a noisy floor,
  // its top faces level with it, the rest hidden "behind" the floor).
  std::optional<Floor3d> support = RoiSupport(roi);
  if (!support && result.support_plane) support = Floor3d{result.support_plane->normal, result.support_plane->offset, 2};

  std::vector<Candidate> candidates;
  ScenePoints rest;
  bool search_rest = false;
  for (;;) {
    candidates.clear();
    for (std::size_t mi = 0; mi < models.size(); ++mi) {
      std::vector<Candidate> found = ModelCandidates(prepared, tree, *models[mi], mi, voting_base, step,
                                                     config.max_hypotheses, support, config, result.timings);
      std::move(found.begin(), found.end(), std::back_inserter(candidates));
    }
    // 6b. Second pass: the scene samples the instances found so far explain
    // are removed and the rest is searched again, when the first pass
    // explained most of the scene (a bin, not one part found in a cluttered
    // scan: searching that again repeats the first pass at its full cost), and
    // not for plate-like parts (a plate fits any flat patch the first pass left).
    search_rest = false;
    if (config.second_pass && !candidates.empty()) {
      const std::vector<Detection> first = SuppressOverlaps(candidates, config);
      rest = UnexplainedSamples(prepared, tree, planes_out ? std::optional<SupportPlane>(excluded) : std::nullopt, first,
                                models, config);
      // Judged on the samples off every plane kept out by more than its
      // noise band: a noisy floor's samples beyond one step of it are no
      // part left unexplained.
      const auto off_planes = [&](const ScenePoints& pts) {
        std::size_t n = 0;
        for (const Vec3f& p : pts.positions) {
          bool on = false;
          for (const auto& [normal, offset] : kept_planes) on = on || std::abs(normal.dot(p) - offset) <= rest_gate_band;
          n += !on;
        }
        return n;
      };
      // Or, in a depth image without an ROI box, when the first pass found a
      // pile: two instances of one part or more (a bin seen whole, its walls
      // and rim left unexplained; a box leaves them out). Not in a cloud: the
      // UWA scan's one parasaurolophus among clutter, two false instances
      // beside it, ran the second pass for nothing (81 -> 149 ms).
      std::vector<int> per_model(models.size(), 0);
      bool pile = false;
      if (!roi.T_camera_box && prepared.organized)
        for (const Detection& d : first) pile = pile || ++per_model[d.model_index] >= 2;
      search_rest = rest.size() >= 2 && (pile || double(off_planes(rest)) <= config.second_pass_max_rest_fraction *
                                                                                 double(off_planes(voting_base)));
    }
    // The fast search's coarse first pass leaves parts to the dense second
    // one; where that does not run (nothing found, or most of the scene left
    // unexplained: one part in a cluttered scan) the configured search
    // runs instead.
    if (!result.fast_search || search_rest) break;
    config = requested;
    config.fast_search.reset();
    result.fast_search = false;
  }
  if (search_rest) {
    DetectConfig second = config;
    if (config.second_pass_reference_stride > 0) second.reference_stride = config.second_pass_reference_stride;
    for (std::size_t mi = 0; mi < models.size(); ++mi) {
      if (models[mi]->IsPlateLike()) continue;
      std::vector<Candidate> found = ModelCandidates(prepared, tree, *models[mi], mi, rest, step,
                                                     config.second_pass_max_hypotheses, support, second, result.timings);
      for (Candidate& c : found) c.pass = 1;
      std::move(found.begin(), found.end(), std::back_inserter(candidates));
    }
  }

  // 7. Multiple instances and part types: NMS by claimed scene points.
  t0 = Clock::now();
  result.instances = SuppressOverlaps(std::move(candidates), config);
  for (Detection& d : result.instances) {
    PruneSymmetricAlternatives(d, *models[std::size_t(d.model_index)], config);
  }
  result.timings.verification_ms += MsSince(t0);
  // 8. Near-symmetric readings, judged by the rendered depth.
  if (prepared.organized && config.resolve_near_symmetries) {
    t0 = Clock::now();
    ParallelFor(result.instances.size(), config.threads, [&](std::size_t i) {
      Detection& d = result.instances[i];
      const PartModel& model = *models[std::size_t(d.model_index)];
      if (!ResolveNearSymmetries(*prepared.organized, model, d, config, support)) return;
      PruneSymmetricAlternatives(d, model, config);
    }, 1);
    std::stable_sort(result.instances.begin(), result.instances.end(),
                     [](const Detection& a, const Detection& b) { return a.score > b.score; });
    result.timings.near_symmetry_ms = MsSince(t0);
  }
  // 8b. Parts resting on the support under the box: their height from every
  // pixel of their top faces, not only those that noise lifted into the box.
  if (prepared.organized && config.support_height_refine && roi.support_below_box_mm > 0) {
    if (std::optional<Floor3d> support = RoiSupport(roi)) {
      t0 = Clock::now();
      support->offset -= roi.support_below_box_mm;
      ParallelFor(result.instances.size(), config.threads, [&](std::size_t i) {
        Detection& d = result.instances[i];
        RefineHeightOnSupport(*prepared.organized, *models[std::size_t(d.model_index)], *support,
                              roi.support_below_box_mm, d, config);
      }, 1);
      std::stable_sort(result.instances.begin(), result.instances.end(),
                       [](const Detection& a, const Detection& b) { return a.score > b.score; });
      result.timings.icp_ms += MsSince(t0);
    }
  }
  // 9. Plate-like parts lying flat on the support, where the voting cannot
  // tell them from it.
  if (prepared.organized && config.plates_on_support) {
    t0 = Clock::now();
    const std::optional<PlateSupport> support = SupportOf(roi, result.support_plane, prepared.samples);
    for (std::size_t mi = 0; support && mi < models.size(); ++mi) {
      if (!models[mi]->IsPlateLike()) continue;
      const PartModel& model = *models[mi];
      // The voting's well-verified plates are not searched again.
      std::vector<Vec3d> verified;
      for (const Detection& e : result.instances)
        if (e.model_index == int(mi) && e.score >= config.plate_known_score) verified.push_back(e.T_camera_object.translation());
      // A plate the voting found too (a corner of it above the box's floor)
      // is one instance: the reading with the better score stays.
      for (Detection& d : SearchPlatesOnSupport(*prepared.organized, model, int(mi), *support, roi, config, verified)) {
        const auto same = std::find_if(result.instances.begin(), result.instances.end(), [&](const Detection& e) {
          return e.model_index == int(mi) &&
                 (e.T_camera_object.translation() - d.T_camera_object.translation()).norm() < 0.25 * model.diameter;
        });
        if (same == result.instances.end()) result.instances.push_back(std::move(d));
        else if (d.score > same->score) *same = std::move(d);
      }
    }
    std::stable_sort(result.instances.begin(), result.instances.end(),
                     [](const Detection& a, const Detection& b) { return a.score > b.score; });
    if (config.max_instances > 0 && int(result.instances.size()) > config.max_instances)
      result.instances.resize(std::size_t(config.max_instances));
    result.timings.plates_ms = MsSince(t0);
  }
  // 10. Confidence: the model samples the scene explains at each final pose,
  // over the most any trained view of the part sees.
  ParallelFor(result.instances.size(), config.threads, [&](std::size_t i) {
    Detection& d = result.instances[i];
    const PartModel& model = *models[std::size_t(d.model_index)];
    const VerifyResult v = prepared.organized ? VerifyOrganized(*prepared.organized, model, d.T_camera_object, config)
                                              : VerifyCloud(prepared.samples, *tree, model, d.T_camera_object, config);
    d.confidence = std::min(1.0, double(v.explained) / double(MostVisibleSamples(model)));
  }, 1);
  result.timings.total_ms = MsSince(t_total);
  return result;
}

}  // namespace binpick

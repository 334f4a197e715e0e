// Stages 2-6 of detection for one model (see search.hpp), each a small step
// with its own timing, and the second pass's input.
#include <algorithm>
#include <chrono>
#include <numeric>

#include "core/parallel.hpp"
#include "detect/internal.hpp"
#include "detect/search.hpp"

namespace binpick {
namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// Stage 2, Vote: on the scene resampled at this model's own voting step when
// it is coarser than the common one (a large part among small ones, or a
// table coarser than the samples: the pairs grow with the fourth power of
// the sampling density).
std::vector<PoseHypothesis> Vote(const ScenePoints& samples, const PartModel& model, double step,
                                 const DetectConfig& config) {
  ScenePoints coarser;
  const double voting_step = VotingStep(model);
  const double model_step = config.scene.sampling_rel * voting_step;
  if (voting_step > 1.25 * step || voting_step > 1.01 * model.sampling_step)
    coarser = VoxelSubsample(samples.positions, samples.normals, samples.edge, model_step, config.scene.voxel_normal_split_deg);
  return VotePairs(coarser.size() >= 2 ? coarser : samples, model, config);
}

// Stage 3, Cluster: the best cluster.max_hypotheses clusters by votes.
std::vector<PoseCluster> Cluster(const std::vector<PoseHypothesis>& hypotheses, const PartModel& model,
                                 int max_hypotheses, const DetectConfig& config) {
  std::vector<PoseCluster> clusters = ClusterPoses(hypotheses, model, config);
  if (int(clusters.size()) > max_hypotheses) clusters.resize(std::size_t(std::max(0, max_hypotheses)));
  return clusters;
}

// Stage 4, Screen: the clusters refined. Plates are not screened: a flat
// plate one step off explains little of itself and much of the plate under it.
std::vector<std::uint32_t> Screen(const std::vector<VerifyResult>& at_coarse, const PartModel& model,
                                  const DetectConfig& config) {
  if (!model.IsPlateLike()) return ScreenClusters(at_coarse, config);
  std::vector<std::uint32_t> all(at_coarse.size());
  std::iota(all.begin(), all.end(), 0u);
  return all;
}

// The candidate of one refined cluster: the ICP pose, or the clustered one
// when ICP failed or lowered the score beyond config.refine.score_tolerance
// (its fit error measured as it stands).
Candidate ReadCandidate(const SceneView& scene, const PartModel& model, int model_index, const PoseCluster& cluster,
                        const IcpResult& icp, VerifyResult at_refined, VerifyResult& at_coarse,
                        const DetectConfig& config) {
  Detection d;
  d.model_index = model_index;
  d.part = model.name;
  d.vote_score = cluster.votes;
  d.T_camera_object = icp.T_camera_object;
  d.icp_rms_mm = icp.rms_mm;
  d.icp_improved = icp.rms_mm >= 0;
  VerifyResult v = std::move(at_refined);
  if (icp.rms_mm < 0 || at_coarse.score > v.score + config.refine.score_tolerance) {
    v = std::move(at_coarse);
    d.T_camera_object = cluster.T_camera_object;
    d.icp_improved = false;
    d.icp_rms_mm = scene.MeasureFit(model, cluster.T_camera_object, config).rms_mm;
  }
  d.score = v.score;
  d.visible_fraction = v.visible_fraction;
  d.free_space_violation = v.free_space_violation;
  d.occluded_fraction = v.occluded_fraction;
  d.inlier_count = v.explained;
  Candidate c;
  c.detection = std::move(d);
  c.claimed = std::move(v.claimed);
  return c;
}

// The conflict order: the model points the pose explains at half the
// tolerance and without the pixel neighbourhood, less its free-space
// violations (NetExplained).
void RankForConflicts(const SceneView& scene, const PartModel& model, std::vector<Candidate>& candidates,
                      const DetectConfig& config) {
  DetectConfig fine = config;
  fine.verify.tolerance_rel *= 0.5;
  fine.verify.pixel_radius = 0;
  fine.verify.pixel_radius_min_mm = 0;
  ParallelFor(candidates.size(), config.threads, [&](std::size_t i) {
    Candidate& c = candidates[i];
    if (c.detection.score < config.min_score) return;
    c.rank = NetExplained(scene.Verify(model, c.detection.T_camera_object, fine), fine);
  }, 4);
}

}  // namespace

std::vector<Candidate> SearchModel(const SceneView& scene, const PartModel& model, int model_index,
                                   const ScenePoints& samples, double step_mm, const std::optional<Floor3d>& support,
                                   const DetectConfig& config,
                                   DetectTimings& timings) {
  auto t0 = Clock::now();
  const std::vector<PoseHypothesis> hypotheses = Vote(samples, model, step_mm, config);
  timings.voting_ms += MsSince(t0);

  t0 = Clock::now();
  const std::vector<PoseCluster> clusters = Cluster(hypotheses, model, config.cluster.max_hypotheses, config);
  timings.clustering_ms += MsSince(t0);

  t0 = Clock::now();
  std::vector<VerifyResult> at_coarse(clusters.size());
  ParallelFor(clusters.size(), config.threads,
              [&](std::size_t i) { at_coarse[i] = scene.Verify(model, clusters[i].T_camera_object, config); }, 8);
  const std::vector<std::uint32_t> chosen = Screen(at_coarse, model, config);
  timings.verification_ms += MsSince(t0);

  t0 = Clock::now();
  std::vector<IcpResult> icp(chosen.size());
  ParallelFor(chosen.size(), config.threads,
              [&](std::size_t k) { icp[k] = scene.Refine(model, clusters[chosen[k]].T_camera_object, config); }, 1);
  timings.icp_ms += MsSince(t0);

  t0 = Clock::now();
  std::vector<VerifyResult> at_refined(chosen.size());
  ParallelFor(chosen.size(), config.threads,
              [&](std::size_t k) { at_refined[k] = scene.Verify(model, icp[k].T_camera_object, config); }, 1);
  std::vector<Candidate> refined(chosen.size());
  const std::optional<Floor3d> floor = config.refine.max_floor_penetration_diam > 0 ? support : std::nullopt;
  const double max_penetration = config.refine.max_floor_penetration_diam * model.diameter;
  ParallelFor(chosen.size(), config.threads, [&](std::size_t k) {
    const std::size_t i = chosen[k];
    refined[k] = ReadCandidate(scene, model, model_index, clusters[i], icp[k], std::move(at_refined[k]), at_coarse[i],
                               config);
    Detection& d = refined[k].detection;
    if (floor && detect_internal::FloorPenetration(model, d.T_camera_object, *floor) > max_penetration) d.score = 0;
  }, 1);
  RankForConflicts(scene, model, refined, config);
  timings.verification_ms += MsSince(t0);

  std::vector<Candidate> out;
  for (Candidate& c : refined)
    if (c.detection.score >= config.min_score) out.push_back(std::move(c));
  return out;
}

ScenePoints UnexplainedSamples(const SceneView& scene, const std::optional<SupportPlane>& plane,
                               const std::vector<Detection>& instances, const std::vector<const PartModel*>& models,
                               const DetectConfig& config) {
  const ScenePoints& samples = scene.samples();
  std::vector<std::uint8_t> drop(samples.size(), 0);
  if (plane)
    for (std::size_t i = 0; i < samples.size() && i < plane->on_plane.size(); ++i) drop[i] = plane->on_plane[i];
  if (const OrganizedScene* organized = scene.organized()) {
    const OrganizedScene& o = *organized;
    const int cell = o.claim_cell_px > 0 ? o.claim_cell_px : 1;
    const int cells_w = (o.depth.width + cell - 1) / cell, cells_h = (o.depth.height + cell - 1) / cell;
    std::vector<std::uint8_t> taken(std::size_t(cells_w) * std::size_t(cells_h), 0);
    for (const Detection& d : instances)
      for (std::uint32_t c : scene.Verify(*models[std::size_t(d.model_index)], d.T_camera_object, config).claimed)
        if (c < taken.size()) taken[c] = 1;
    const int grow = std::clamp(config.second_pass.grow_cells, 0, 8);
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
  } else {
    for (const Detection& d : instances)
      for (std::uint32_t j : scene.Verify(*models[std::size_t(d.model_index)], d.T_camera_object, config).claimed)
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

}  // namespace binpick

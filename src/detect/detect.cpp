// The detection orchestrator (see detect.hpp for the stage order) and the
// final multi-instance, multi-model non-maximum suppression.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <sstream>

#include "core/error.hpp"
#include "core/parallel.hpp"
#include "detect/internal.hpp"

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

}  // namespace

std::vector<Detection> SuppressOverlaps(std::vector<Candidate> candidates, const DetectConfig& config) {
  std::vector<std::uint32_t> order(candidates.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return candidates[a].detection.score > candidates[b].detection.score;
  });
  std::uint32_t max_index = 0;
  for (const Candidate& c : candidates)
    for (std::uint32_t i : c.claimed) max_index = std::max(max_index, i);
  std::vector<std::uint8_t> taken(std::size_t(max_index) + 1, 0);
  std::vector<Detection> out;
  for (std::uint32_t ci : order) {
    Candidate& c = candidates[ci];
    if (c.claimed.empty()) continue;
    std::size_t overlap = 0;
    for (std::uint32_t i : c.claimed) overlap += taken[i];
    if (double(overlap) > config.max_overlap * double(c.claimed.size())) continue;
    int fresh = 0;
    for (std::uint32_t i : c.claimed) {
      if (!taken[i]) ++fresh;
      taken[i] = 1;
    }
    c.detection.inlier_count = fresh;
    out.push_back(std::move(c.detection));
    if (config.max_instances > 0 && int(out.size()) >= config.max_instances) break;
  }
  return out;
}

DetectResult Detect(const DetectScene& scene, const std::vector<const PartModel*>& models, const DetectConfig& config,
                    const DetectRoi& roi) {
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
  result.warnings = prepared.warnings;
  result.scene_points = prepared.samples.size();
  std::optional<SceneKdTree> tree;
  if (!prepared.organized) tree.emplace(prepared.samples.positions);
  result.timings.preprocess_ms = MsSince(t0);

  std::vector<Candidate> candidates;
  for (std::size_t mi = 0; mi < models.size(); ++mi) {
    const PartModel& model = *models[mi];
    // 3. Voting.
    t0 = Clock::now();
    const std::vector<PoseHypothesis> hyps = VotePairs(prepared.samples, model, config);
    result.timings.voting_ms += MsSince(t0);
    // 4. Clustering.
    t0 = Clock::now();
    std::vector<PoseCluster> clusters = ClusterPoses(hyps, model, config);
    if (int(clusters.size()) > config.max_hypotheses) clusters.resize(std::size_t(std::max(0, config.max_hypotheses)));
    result.timings.clustering_ms += MsSince(t0);

    auto verify = [&](const Pose3d& T) {
      return prepared.organized ? VerifyOrganized(*prepared.organized, model, T, config)
                                : VerifyCloud(prepared.samples, *tree, model, T, config);
    };
    // 5. Verification of the clustered poses (coarse: gated at a fraction of min_score).
    t0 = Clock::now();
    std::vector<VerifyResult> coarse(clusters.size());
    ParallelFor(clusters.size(), config.threads, [&](std::size_t i) { coarse[i] = verify(clusters[i].T_camera_object); }, 4);
    std::vector<std::uint32_t> survivors;
    for (std::uint32_t i = 0; i < clusters.size(); ++i)
      if (coarse[i].score >= config.min_score * config.coarse_score_ratio) survivors.push_back(i);
    std::stable_sort(survivors.begin(), survivors.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return coarse[a].score > coarse[b].score; });
    if (int(survivors.size()) > config.icp_max_hypotheses) survivors.resize(std::size_t(std::max(0, config.icp_max_hypotheses)));
    result.timings.verification_ms += MsSince(t0);

    // 6. Refinement, re-verification; ICP results that lower the score are discarded.
    t0 = Clock::now();
    std::vector<Candidate> refined(survivors.size());
    ParallelFor(survivors.size(), config.threads, [&](std::size_t k) {
      const std::uint32_t i = survivors[k];
      const Pose3d& T_coarse = clusters[i].T_camera_object;
      const IcpResult icp = prepared.organized ? RefineIcpOrganized(*prepared.organized, model, T_coarse, config)
                                               : RefineIcpCloud(prepared.samples, *tree, model, T_coarse, config);
      VerifyResult v = verify(icp.T_camera_object);
      Detection d;
      d.model_index = int(mi);
      d.part = model.name;
      d.vote_score = clusters[i].votes;
      if (icp.rms_mm >= 0 && v.score + config.icp_score_tolerance >= coarse[i].score) {
        d.T_camera_object = icp.T_camera_object;
        d.icp_rms_mm = icp.rms_mm;
        d.icp_improved = true;
      } else {
        v = verify(T_coarse);
        d.T_camera_object = T_coarse;
        d.icp_improved = false;
        DetectConfig no_iter = config;
        no_iter.icp_iterations = 0;
        const IcpResult at_coarse = prepared.organized
                                        ? RefineIcpOrganized(*prepared.organized, model, T_coarse, no_iter)
                                        : RefineIcpCloud(prepared.samples, *tree, model, T_coarse, no_iter);
        d.icp_rms_mm = at_coarse.rms_mm;
      }
      d.score = v.score;
      d.visible_fraction = v.visible_fraction;
      d.free_space_violation = v.free_space_violation;
      d.inlier_count = v.explained;
      refined[k].detection = std::move(d);
      refined[k].claimed = std::move(v.claimed);
    }, 1);
    for (Candidate& c : refined)
      if (c.detection.score >= config.min_score) candidates.push_back(std::move(c));
    result.timings.icp_ms += MsSince(t0);
  }

  // 7. Multiple instances and part types: NMS by claimed scene points.
  t0 = Clock::now();
  result.instances = SuppressOverlaps(std::move(candidates), config);
  result.timings.verification_ms += MsSince(t0);
  result.timings.total_ms = MsSince(t_total);
  return result;
}

}  // namespace binpick

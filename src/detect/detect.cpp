// The detection orchestrator: the stages of detect.hpp in order, each a call
// into its own header, with its own timing.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <optional>
#include <sstream>

#include "core/depth_noise.hpp"
#include "core/error.hpp"
#include "core/parallel.hpp"
#include "detect/internal.hpp"
#include "detect/near_symmetry.hpp"
#include "detect/planes.hpp"
#include "detect/plate.hpp"
#include "detect/search.hpp"
#include "detect/support_height.hpp"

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

// The most model samples one trained view sees (all samples without views).
std::size_t MostVisibleSamples(const PartModel& model) {
  std::size_t most = 0;
  for (const auto& v : model.views.visible) most = std::max(most, v.size());
  return std::max<std::size_t>(1, most ? most : model.samples.size());
}


// The models' finest sampling step, which the scene is sampled at. Throws
// InputError for no model, a null one or one that is not a trained model.
double CheckModels(const std::vector<const PartModel*>& models) {
  if (models.empty()) throw InputError("models", "no model given to detect");
  double step = 0;
  for (std::size_t i = 0; i < models.size(); ++i) {
    if (!models[i]) throw InputError("models", "model " + std::to_string(i) + " is null");
    ValidateModel(*models[i], i);
    step = i == 0 ? models[i]->sampling_step : std::min(step, models[i]->sampling_step);
  }
  return step;
}

double LargestDiameter(const std::vector<const PartModel*>& models) {
  double largest = 0;
  for (const PartModel* m : models) largest = std::max(largest, m->diameter);
  return largest;
}

// The sensor's noise, which the noise-aware tolerances follow: as given, or
// measured on the depth image's ROI (0 for a cloud or where it cannot be).
double ResolveDepthNoise(const DetectScene& scene, const PreparedScene& prepared, const DetectConfig& config) {
  if (config.depth_noise_mm >= 0) return config.depth_noise_mm;
  const DepthNoiseEstimate est = prepared.organized ? EstimateDepthNoise(*scene.depth, prepared.organized->roi) : DepthNoiseEstimate{};
  return est.valid() ? est.sigma_mm : 0.0;
}

// What the parts lie on: the ROI box's floor, else the scene's support
// plane. No part reaches through it (a tee fitted sunk into a noisy floor,
// its top faces level with it, the rest hidden "behind" the floor).
std::optional<Floor3d> PartsSupport(const DetectRoi& roi, const std::optional<SupportPlane>& plane) {
  if (std::optional<Floor3d> floor = RoiSupport(roi)) return floor;
  if (plane) return Floor3d{plane->normal, plane->offset, 2};
  return std::nullopt;
}

// Stages 2-6 for every model over `samples` (pass 0: the first pass).
std::vector<Candidate> SearchModels(const SceneView& scene, const std::vector<const PartModel*>& models,
                                    const ScenePoints& samples, double step, const std::optional<Floor3d>& support,
                                    const DetectConfig& config,
                                    DetectTimings& timings, bool plates_too = true, int pass = 0) {
  std::vector<Candidate> out;
  for (std::size_t mi = 0; mi < models.size(); ++mi) {
    if (!plates_too && models[mi]->IsPlateLike()) continue;
    std::vector<Candidate> found =
        SearchModel(scene, *models[mi], int(mi), samples, step, support, config, timings);
    for (Candidate& c : found) c.pass = pass;
    std::move(found.begin(), found.end(), std::back_inserter(out));
  }
  return out;
}

// The scene samples the second pass searches, or nullopt where it does not
// run: the samples the first pass's instances leave unexplained, when that
// pass explained most of the scene (a bin, not one part found in a
// cluttered scan: searching that again repeats the first pass at its full
// cost), or found a pile in a depth image without an ROI box: two instances
// of one part or more (a bin seen whole, its walls and rim left unexplained;
// a box leaves them out). Not a pile in a cloud: the UWA scan's one
// parasaurolophus among clutter, two false instances beside it, ran the
// second pass for nothing (81 -> 149 ms). "Most" is judged on the samples
// off every plane kept out by more than `plane_band`: a noisy floor's
// samples beyond one step of it are no part left unexplained.
std::optional<ScenePoints> RestToSearch(const SceneView& scene, const std::vector<const PartModel*>& models,
                                        const std::vector<Candidate>& candidates, const PlanesKeptOut& planes,
                                        bool roi_box, const ScenePoints& voting_samples, double plane_band,
                                        const DetectConfig& config) {
  if (!config.second_pass.enabled || candidates.empty()) return std::nullopt;
  const std::vector<Detection> first = SuppressOverlaps(candidates, config);
  ScenePoints rest = UnexplainedSamples(scene, planes.any() ? std::optional<SupportPlane>(planes.excluded) : std::nullopt,
                                        first, models, config);
  const auto off_planes = [&](const ScenePoints& pts) {
    std::size_t n = 0;
    for (const Vec3f& p : pts.positions) {
      bool on = false;
      for (const auto& [normal, offset] : planes.planes) on = on || std::abs(normal.dot(p) - offset) <= plane_band;
      n += !on;
    }
    return n;
  };
  std::vector<int> per_model(models.size(), 0);
  bool pile = false;
  if (!roi_box && scene.organized())
    for (const Detection& d : first) pile = pile || ++per_model[d.model_index] >= 2;
  const bool search = rest.size() >= 2 && (pile || double(off_planes(rest)) <= config.second_pass.max_rest_fraction *
                                                                                double(off_planes(voting_samples)));
  if (!search) return std::nullopt;
  return rest;
}

// Stage 10, Rank: the model samples the scene explains at each final pose,
// over the most any trained view of the part sees.
void MeasureConfidence(const SceneView& scene, const std::vector<const PartModel*>& models, const DetectConfig& config,
                       std::vector<Detection>& instances) {
  ParallelFor(instances.size(), config.threads, [&](std::size_t i) {
    Detection& d = instances[i];
    const PartModel& model = *models[std::size_t(d.model_index)];
    const VerifyResult v = scene.Verify(model, d.T_camera_object, config);
    d.confidence = std::min(1.0, double(v.explained) / double(MostVisibleSamples(model)));
  }, 1);
}

}  // namespace

DetectConfig WithFastSearch(DetectConfig base) {
  base.fast_search = DetectConfig::FastSearch{};
  return base;
}

namespace {

// The passes of one search, decided before it runs.
struct SearchPlan {
  bool fast = false;    // the fast search: its coarse pass, then always its dense one
  DetectConfig first;   // the first pass's settings, and the later stages'
  DetectConfig second;  // the second pass's
};

// The configured search, or the fast search's passes (DetectConfig::
// fast_search) when it is asked for and the reference budget leaves its
// coarse pass something to save on a scene of `voting_samples` samples.
SearchPlan PlanSearch(const DetectConfig& config, std::size_t voting_samples) {
  SearchPlan plan{false, config, config};
  plan.first.fast_search.reset();
  plan.second = plan.first;
  plan.second.cluster.max_hypotheses = config.second_pass.max_hypotheses;
  if (!config.fast_search) return plan;
  const DetectConfig::FastSearch& f = *config.fast_search;
  const std::size_t coarse_refs = voting_samples / std::size_t(std::max(1, f.reference_stride));
  if (config.vote.max_references > 0 && coarse_refs > std::size_t(config.vote.max_references)) return plan;
  plan.fast = true;
  plan.first.vote.reference_stride = f.reference_stride;
  plan.first.cluster.max_hypotheses = f.max_hypotheses;
  plan.first.cluster.refined_clusters = f.refined_clusters;
  plan.first.cluster.refined_by_votes = f.refined_by_votes;
  plan.first.vote.min_references = f.min_references;
  plan.first.second_pass.enabled = true;
  plan.second = plan.first;
  plan.second.vote.reference_stride = f.second_pass_reference_stride;
  plan.second.cluster.max_hypotheses = f.second_pass_max_hypotheses;
  return plan;
}

}  // namespace

DetectResult Detect(const DetectScene& scene, const std::vector<const PartModel*>& models,
                    const DetectConfig& requested, const DetectRoi& roi) {
  const auto t_total = Clock::now();
  const double step = CheckModels(models);
  DetectResult result;
  DetectConfig config = requested;

  // 1. PrepareScene: ROI, normals, subsampling; the sensor's noise; without
  // an ROI box, the planes kept out of the voting (KeepPlanesOut).
  auto t0 = Clock::now();
  PreparedScene prepared = PrepareScene(scene, roi, step, config);
  for (std::size_t i = 0; i < models.size(); ++i) CheckUnits(*models[i], i, prepared);
  config.depth_noise_mm = result.depth_noise_mm = ResolveDepthNoise(scene, prepared, config);
  // Claims of all models in cells of one size (the smallest step's): a
  // larger part's cells would otherwise number other pixels than a smaller
  // one's, and overlaps across part types would be counted between
  // unrelated cells.
  if (prepared.organized) prepared.organized->claim_cell_px = detect_internal::ClaimCellPixels(*prepared.organized, step);
  result.warnings = prepared.warnings;
  result.scene_points = prepared.samples.size();
  const PlanesKeptOut planes =
      roi.T_camera_box ? PlanesKeptOut{} : KeepPlanesOut(prepared, LargestDiameter(models), step, config);
  result.support_plane = planes.support;
  result.other_planes = planes.other_planes;
  const ScenePoints& voting_samples = planes.any() ? planes.off_plane : prepared.samples;
  const SceneView view(prepared);
  // A noisy floor's samples spread past the band that keeps them out of the
  // voting; the second pass's gate counts those within the sensor's noise of
  // a plane as the plane's.
  const double plane_band = std::max(SupportPlaneMargin(step, config), 2.5 * config.depth_noise_mm);
  const std::optional<Floor3d> support = PartsSupport(roi, planes.support);
  result.timings.preprocess_ms = MsSince(t0);

  // 2-6. Vote -> Cluster -> Screen -> Refine -> Verify, per model
  // (SearchModel), by a plan decided up front (PlanSearch): the fast search's
  // coarse first pass always leaves what it does not explain to its dense
  // second pass; the configured search runs a second pass where RestToSearch
  // finds one worth it.
  const SearchPlan plan = PlanSearch(config, voting_samples.size());
  result.fast_search = plan.fast;
  config = plan.first;
  std::vector<Candidate> candidates = SearchModels(view, models, voting_samples, step, support, config, result.timings);
  const std::optional<ScenePoints> rest =
      plan.fast ? UnexplainedSamples(view, planes.any() ? std::optional<SupportPlane>(planes.excluded) : std::nullopt,
                                     SuppressOverlaps(candidates, config), models, config)
                : RestToSearch(view, models, candidates, planes, bool(roi.T_camera_box), voting_samples, plane_band, config);
  // 6b. The second pass, not for plate-like parts (a plate fits any flat
  // patch the first pass left).
  if (rest && rest->size() >= 2) {
    std::vector<Candidate> found = SearchModels(view, models, *rest, step, support, plan.second, result.timings,
                                                /*plates_too=*/false, /*pass=*/1);
    std::move(found.begin(), found.end(), std::back_inserter(candidates));
  }

  // 7. ResolveConflicts: one instance per set of scene points, across models.
  t0 = Clock::now();
  result.instances = SuppressOverlaps(std::move(candidates), config);
  for (Detection& d : result.instances) PruneSymmetricAlternatives(d, *models[std::size_t(d.model_index)], config);
  result.timings.conflicts_ms = MsSince(t0);

  if (const OrganizedScene* organized = view.organized()) {
    // 8. Near-symmetric readings, judged by the rendered depth.
    if (config.near_symmetry.enabled) {
      t0 = Clock::now();
      ResolveAllNearSymmetries(*organized, models, support, config, result.instances);
      result.timings.near_symmetry_ms = MsSince(t0);
    }
    // 8b. Parts resting on the support under the box: their height from every
    // pixel of their top faces, not only those that noise lifted into the box.
    if (config.support_height.enabled) {
      t0 = Clock::now();
      RefineHeightsOnSupport(*organized, models, roi, config, result.instances);
      result.timings.support_height_ms = MsSince(t0);
    }
    // 9. Plate-like parts lying flat on the support, where the voting cannot
    // tell them from it.
    if (config.plates.enabled) {
      t0 = Clock::now();
      if (const std::optional<PlateSupport> plate_support = PlateSupportOf(roi, result.support_plane, prepared.samples))
        AddPlatesOnSupport(*organized, models, *plate_support, roi, config, result.instances);
      result.timings.plates_ms = MsSince(t0);
    }
  }
  // 10. Rank: each instance's confidence.
  MeasureConfidence(view, models, config, result.instances);
  result.timings.total_ms = MsSince(t_total);
  return result;
}

}  // namespace binpick

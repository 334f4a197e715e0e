// BOP19 evaluation (see bop_eval.hpp). The functions follow the toolkit's
// scripts in order: SelectEstimates (eval_calc_errors.py, n_top), CalcErrors
// (eval_calc_errors.py), ValidGtMask (eval_calc_scores.py), MatchPoses
// (pose_matching.match_poses) and the recall counting of
// score.calc_localization_scores.
#include "eval/bop_eval.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <set>
#include <sstream>
#include <tuple>

#include "core/error.hpp"
#include "core/parallel.hpp"
#include "eval/pose_error.hpp"

namespace binpick::eval {
namespace {

using ImageKey = std::pair<int, int>;  // (scene_id, im_id)

std::string ImageName(const ImageKey& k) {
  return "scene " + std::to_string(k.first) + " image " + std::to_string(k.second);
}

// targets_org of eval_calc_errors.py: (scene, image) -> obj_id -> target (a
// later duplicate replaces an earlier one, as the toolkit's dict does).
std::map<ImageKey, std::map<int, BopTarget>> OrganizeTargets(const std::vector<BopTarget>& targets) {
  std::map<ImageKey, std::map<int, BopTarget>> org;
  for (const BopTarget& t : targets) org[{t.scene_id, t.im_id}][t.obj_id] = t;
  return org;
}

// Step 1 (eval_calc_errors.py): per target, the estimates of its object in its
// image sorted by decreasing score (stable: ties keep file order), the first
// n_top of them (inst_count for n_top = -1, all for 0).
std::vector<EstimateEval> SelectEstimates(const EvalDataset& dataset, const std::vector<BopResult>& results,
                                          const std::map<ImageKey, std::map<int, BopTarget>>& targets_org,
                                          int n_top) {
  std::map<std::tuple<int, int, int>, std::vector<std::size_t>> ests_org;
  for (std::size_t i = 0; i < results.size(); ++i) {
    // A non-finite pose would slip through the error thresholds (NaN compares false).
    if (!results[i].T_camera_object.matrix().allFinite() || !std::isfinite(results[i].score))
      throw InputError("results", "row " + std::to_string(i + 1) + " has a non-finite pose or score");
    ests_org[{results[i].scene_id, results[i].im_id, results[i].obj_id}].push_back(i);
  }

  std::vector<EstimateEval> out;
  for (const auto& [image_key, im_targets] : targets_org) {
    const auto image_it = dataset.images.find(image_key);
    if (image_it == dataset.images.end())
      throw InputError("targets", ImageName(image_key) + " is a target but the dataset has no such image");
    const EvalImage& image = image_it->second;
    for (const auto& [obj_id, target] : im_targets) {
      const auto est_it = ests_org.find({image_key.first, image_key.second, obj_id});
      if (est_it == ests_org.end()) continue;
      const auto obj_it = dataset.objects.find(obj_id);
      if (obj_it == dataset.objects.end())
        throw InputError("models_info.json", "object " + std::to_string(obj_id) + " is a target but has no model");
      if (!(obj_it->second.info.diameter > 0) || obj_it->second.mesh.vertices.empty())
        throw InputError("models_info.json", "object " + std::to_string(obj_id) +
                                                 " needs a positive diameter and a model with vertices");
      std::vector<std::size_t> sorted = est_it->second;
      std::stable_sort(sorted.begin(), sorted.end(),
                       [&](std::size_t a, std::size_t b) { return results[a].score > results[b].score; });
      const std::size_t keep = n_top == 0    ? sorted.size()
                               : n_top < 0   ? std::size_t(std::max(0, target.inst_count))
                                             : std::size_t(n_top);
      sorted.resize(std::min(sorted.size(), keep));
      for (std::size_t r : sorted) {
        EstimateEval e;
        e.scene_id = image_key.first;
        e.im_id = image_key.second;
        e.obj_id = obj_id;
        e.result_index = r;
        e.score = results[r].score;
        e.time_s = results[r].time_s;
        for (std::size_t g = 0; g < image.gt.size(); ++g) {
          if (image.gt[g].obj_id != obj_id) continue;
          GtErrors ge;
          ge.gt_id = int(g);
          ge.visib_fract = g < image.gt_info.size() ? image.gt_info[g].visib_fract : 0.0;
          e.errors.push_back(ge);
        }
        out.push_back(std::move(e));
      }
    }
  }
  return out;
}

// What the error functions need per object, computed once.
struct ObjectPrecomputed {
  std::vector<Pose3d> symmetries;           // misc.get_symmetry_transformations
  std::unique_ptr<ModelPointIndex> points;  // for ADI
};

// Step 2 for one (estimate, GT) pair, with the bounding-sphere shortcuts of
// eval_calc_errors.py. depth_est / depth_gt are the renders (VSD only).
void CalcPairErrors(const Pose3d& T_est, const Pose3d& T_gt, const EvalObject& object, const EvalImage& image,
                    const DepthImage* depth_est, const DepthImage* depth_gt, const ObjectPrecomputed& pre,
                    const EvalConfig& config, GtErrors& out) {
  const std::vector<Pose3d>& symmetries = pre.symmetries;
  const double diameter = object.info.diameter;
  const std::vector<Vec3f>& pts = object.mesh.vertices;
  const double inf = std::numeric_limits<double>::infinity();
  const bool spheres_overlap = (T_est.translation() - T_gt.translation()).norm() < diameter;
  const bool projections_overlap = SphereProjectionsOverlap(0.5 * diameter, T_est.translation(), T_gt.translation());

  if (config.vsd) {
    if (!projections_overlap) {
      out.vsd.assign(config.vsd_taus.size(), 1.0);
    } else {
      VsdParams p;
      p.delta_mm = config.vsd_delta_mm;
      p.taus = config.vsd_taus;
      p.normalized_by_diameter = config.vsd_normalized_by_diameter;
      p.diameter_mm = diameter;
      out.vsd = VsdFromRenders(image.depth, *depth_est, *depth_gt, image.K, p);
    }
  }
  if (config.vsd_fixed) {
    out.vsd_fixed = 1.0;
    if (projections_overlap) {
      VsdParams p;
      p.delta_mm = config.vsd_fixed_delta_mm;
      p.taus = {config.vsd_fixed_tau_mm};
      p.normalized_by_diameter = false;
      p.diameter_mm = diameter;
      out.vsd_fixed = VsdFromRenders(image.depth, *depth_est, *depth_gt, image.K, p)[0];
    }
  }
  if (config.mssd) out.mssd = spheres_overlap ? Mssd(T_est, T_gt, pts, symmetries) : inf;
  if (config.mspd) out.mspd = Mspd(T_est, T_gt, image.K, pts, symmetries);
  if (config.add) out.add = spheres_overlap ? Add(T_est, T_gt, pts) : inf;
  if (config.adi) out.adi = spheres_overlap ? pre.points->Adi(T_est, T_gt) : inf;
}

// Step 2 (eval_calc_errors.py): errors of every selected estimate w.r.t. every
// GT of its object. Image by image, so that at most one image's renders are
// held; within an image the GT renders and the estimates run in parallel.
void CalcErrors(const EvalDataset& dataset, const std::vector<BopResult>& results, const EvalConfig& config,
                std::vector<EstimateEval>& estimates, const ProgressFn& progress) {
  std::map<int, ObjectPrecomputed> precomputed;
  for (const EstimateEval& e : estimates) {
    if (precomputed.count(e.obj_id)) continue;
    const EvalObject& object = dataset.objects.at(e.obj_id);
    ObjectPrecomputed& pre = precomputed[e.obj_id];
    pre.symmetries = SymmetryTransformations(object.info, config.max_sym_disc_step);
    if (config.adi) pre.points = std::make_unique<ModelPointIndex>(object.mesh.vertices);
  }

  const bool need_renders = config.vsd || config.vsd_fixed;
  std::size_t begin = 0;
  while (begin < estimates.size()) {
    const ImageKey key{estimates[begin].scene_id, estimates[begin].im_id};
    std::size_t end = begin;
    while (end < estimates.size() && estimates[end].scene_id == key.first && estimates[end].im_id == key.second) ++end;
    const EvalImage& image = dataset.images.at(key);
    if (need_renders && (image.depth.width != image.K.width || image.depth.height != image.K.height))
      throw InputError("depth", ImageName(key) + ": VSD needs the depth image (" + std::to_string(image.K.width) + "x" +
                                    std::to_string(image.K.height) + "), got " + std::to_string(image.depth.width) +
                                    "x" + std::to_string(image.depth.height));

    // GT renders of the objects that have estimates in this image.
    std::vector<DepthImage> gt_depth(image.gt.size());
    if (need_renders) {
      std::set<int> objs;
      for (std::size_t i = begin; i < end; ++i) objs.insert(estimates[i].obj_id);
      ParallelFor(image.gt.size(), config.threads, [&](std::size_t g) {
        if (!objs.count(image.gt[g].obj_id)) return;
        gt_depth[g] = RenderModelDepth(dataset.objects.at(image.gt[g].obj_id).mesh, image.gt[g].T_camera_object,
                                       image.K, config.render_z_near_mm);
      }, 1);
    }
    ParallelFor(end - begin, config.threads, [&](std::size_t k) {
      EstimateEval& e = estimates[begin + k];
      const EvalObject& object = dataset.objects.at(e.obj_id);
      const Pose3d& T_est = results[e.result_index].T_camera_object;
      // VSD needs the render only when the bounding spheres of some GT overlap in the image.
      bool any_overlap = false;
      for (const GtErrors& ge : e.errors)
        any_overlap = any_overlap || SphereProjectionsOverlap(0.5 * object.info.diameter, T_est.translation(),
                                                              image.gt[ge.gt_id].T_camera_object.translation());
      DepthImage depth_est;
      if (need_renders && any_overlap)
        depth_est = RenderModelDepth(object.mesh, T_est, image.K, config.render_z_near_mm);
      for (GtErrors& ge : e.errors)
        CalcPairErrors(T_est, image.gt[ge.gt_id].T_camera_object, object, image, &depth_est, &gt_depth[ge.gt_id],
                       precomputed.at(e.obj_id), config, ge);
    }, 1);
    begin = end;
    if (progress) progress(double(begin) / double(estimates.size()), "pose errors");
  }
}

// eval_calc_scores.py: which GT instances are valid targets, per image.
std::map<ImageKey, std::vector<bool>> ValidGtMask(const EvalDataset& dataset,
                                                  const std::map<ImageKey, std::map<int, BopTarget>>& targets_org,
                                                  double visib_gt_min) {
  std::map<ImageKey, std::vector<bool>> valid;
  for (const auto& [key, im_targets] : targets_org) {
    const EvalImage& image = dataset.images.at(key);
    const std::size_t n = image.gt.size();
    if (image.gt_info.size() != n)
      throw InputError("scene_gt_info.json", ImageName(key) + " has " + std::to_string(image.gt_info.size()) +
                                                 " entries but scene_gt.json has " + std::to_string(n));
    std::vector<bool>& v = valid[key];
    v.assign(n, false);
    if (visib_gt_min >= 0) {
      for (std::size_t g = 0; g < n; ++g)
        v[g] = im_targets.count(image.gt[g].obj_id) && image.gt_info[g].visib_fract >= visib_gt_min;
    } else {
      // The inst_count most visible instances per target object.
      std::vector<std::size_t> order(n);
      std::iota(order.begin(), order.end(), 0);
      std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        return image.gt_info[a].visib_fract > image.gt_info[b].visib_fract;
      });
      std::map<int, int> to_add;
      for (const auto& [obj_id, t] : im_targets) to_add[obj_id] = t.inst_count;
      for (std::size_t g : order) {
        auto it = to_add.find(image.gt[g].obj_id);
        if (it != to_add.end() && it->second > 0) {
          v[g] = true;
          --it->second;
        }
      }
    }
  }
  return valid;
}

// One threshold setting of one metric: maps an estimate's errors to the value
// compared with `threshold` (normalised as eval_calc_scores.py does).
struct Setting {
  Metric metric;
  int tau_index = 0;  // VSD only
  double threshold = 0;
};

double SettingError(const Setting& s, const GtErrors& ge, double diameter, int image_width) {
  switch (s.metric) {
    case Metric::kVsd: return ge.vsd[s.tau_index];
    case Metric::kVsdFixed: return ge.vsd_fixed;
    case Metric::kMssd: return ge.mssd / diameter;
    case Metric::kMspd: return ge.mspd * 640.0 / double(image_width);
    case Metric::kAdd: return ge.add / diameter;
    case Metric::kAdi: return ge.adi / diameter;
  }
  return std::numeric_limits<double>::infinity();
}

std::vector<Setting> Settings(Metric m, const EvalConfig& c) {
  std::vector<Setting> out;
  switch (m) {
    case Metric::kVsd:
      for (std::size_t t = 0; t < c.vsd_taus.size(); ++t)
        for (double th : c.vsd_correct_th) out.push_back({m, int(t), th});
      break;
    case Metric::kVsdFixed: out.push_back({m, 0, c.vsd_fixed_correct_th}); break;
    case Metric::kMssd:
      for (double th : c.mssd_correct_th) out.push_back({m, 0, th});
      break;
    case Metric::kMspd:
      for (double th : c.mspd_correct_th_px) out.push_back({m, 0, th});
      break;
    case Metric::kAdd:
    case Metric::kAdi: out.push_back({m, 0, c.add_k}); break;
  }
  return out;
}

bool MetricEnabled(Metric m, const EvalConfig& c) {
  switch (m) {
    case Metric::kVsd: return c.vsd;
    case Metric::kMssd: return c.mssd;
    case Metric::kMspd: return c.mspd;
    case Metric::kAdd: return c.add;
    case Metric::kAdi: return c.adi;
    case Metric::kVsdFixed: return c.vsd_fixed;
  }
  return false;
}

// Counts of one threshold setting, overall and per object.
struct SettingCounts {
  int tp = 0, estimates = 0;  // estimates: those judged (matched, or matching no GT instance at all)
  std::map<int, int> obj_tp, obj_estimates;
};

// pose_matching.match_poses for every (image, object) group: estimates by
// decreasing score (they already are, stably) take the valid, unmatched GT
// with the lowest error below the threshold (first such GT on ties). An
// estimate left unmatched that lies within the threshold of a GT instance of
// its object that is not a valid target (too little of it visible) is not
// judged: it found a real part that recall does not ask for, so it is not
// counted in the precision either (a crowd/ignore region).
SettingCounts MatchPoses(const Setting& s, const EvalDataset& dataset,
                         const std::map<ImageKey, std::vector<bool>>& valid, std::vector<EstimateEval>& estimates,
                         std::vector<int>& matched_count) {
  SettingCounts counts;
  std::size_t begin = 0;
  while (begin < estimates.size()) {
    std::size_t end = begin;
    const EstimateEval& first = estimates[begin];
    while (end < estimates.size() && estimates[end].scene_id == first.scene_id && estimates[end].im_id == first.im_id &&
           estimates[end].obj_id == first.obj_id)
      ++end;
    const ImageKey key{first.scene_id, first.im_id};
    const std::vector<bool>& im_valid = valid.at(key);
    const int width = dataset.images.at(key).K.width;
    const double diameter = dataset.objects.at(first.obj_id).info.diameter;
    std::set<int> gt_matched;
    for (std::size_t i = begin; i < end; ++i) {
      int best_gt = -1;
      double best_error = s.threshold;
      bool on_ignored = false;
      for (const GtErrors& ge : estimates[i].errors) {
        if (!im_valid[ge.gt_id]) {
          on_ignored = on_ignored || SettingError(s, ge, diameter, width) < s.threshold;
          continue;
        }
        if (gt_matched.count(ge.gt_id)) continue;
        const double err = SettingError(s, ge, diameter, width);
        if (err < best_error) {
          best_gt = ge.gt_id;
          best_error = err;
        }
      }
      if (best_gt < 0 && on_ignored) continue;
      ++counts.estimates;
      ++counts.obj_estimates[first.obj_id];
      if (best_gt >= 0) {
        gt_matched.insert(best_gt);
        ++counts.tp;
        ++counts.obj_tp[first.obj_id];
        ++matched_count[i];
      }
    }
    begin = end;
  }
  return counts;
}

double Ratio(int num, int den) { return den == 0 ? 0.0 : double(num) / double(den); }

double Mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
}

}  // namespace

std::vector<double> ThresholdRange(double start, double last, double step) {
  if (!(step > 0) || !std::isfinite(start) || !std::isfinite(last) || !std::isfinite(step))
    throw InputError("ThresholdRange", "needs finite bounds and a positive step");
  std::vector<double> out;
  // numpy.arange(start, last + step / 5, step): start + i * step.
  for (int i = 0; start + i * step <= last + step * 0.2; ++i) out.push_back(start + i * step);
  return out;
}

const char* MetricName(Metric m) {
  switch (m) {
    case Metric::kVsd: return "vsd";
    case Metric::kMssd: return "mssd";
    case Metric::kMspd: return "mspd";
    case Metric::kAdd: return "add";
    case Metric::kAdi: return "adi";
    case Metric::kVsdFixed: return "vsd_fixed";
  }
  return "?";
}

void CheckConsistentTimings(const std::vector<BopResult>& results) {
  std::map<ImageKey, double> times;
  for (const BopResult& r : results) {
    if (r.time_s < 0) return;  // times not available (the toolkit stops checking here)
    const auto [it, inserted] = times.emplace(ImageKey{r.scene_id, r.im_id}, r.time_s);
    if (!inserted && std::abs(it->second - r.time_s) > 0.001) {
      std::ostringstream os;
      os << ImageName(it->first) << " has estimates with different times (" << it->second << " s and " << r.time_s
         << " s); BOP requires the same time for all estimates of one image";
      throw InputError("results", os.str());
    }
  }
}

EvalResult EvaluateBop(const EvalDataset& dataset, const std::vector<BopResult>& results,
                       const std::vector<BopTarget>& targets, const EvalConfig& config,
                       const ProgressFn& progress) {
  CheckConsistentTimings(results);
  const auto targets_org = OrganizeTargets(targets);

  EvalResult out;
  out.estimates = SelectEstimates(dataset, results, targets_org, config.n_top);
  CalcErrors(dataset, results, config, out.estimates, progress);
  const auto valid = ValidGtMask(dataset, targets_org, config.visib_gt_min);

  // Targets: valid GT instances, at most n_top per (image, object) when n_top > 0.
  std::map<int, int> obj_targets;
  for (const auto& [key, v] : valid) {
    const EvalImage& image = dataset.images.at(key);
    out.gt_count += int(image.gt.size());
    std::map<int, int> per_obj;
    for (std::size_t g = 0; g < v.size(); ++g)
      if (v[g]) ++per_obj[image.gt[g].obj_id];
    for (auto& [obj_id, count] : per_obj) obj_targets[obj_id] += config.n_top > 0 ? std::min(config.n_top, count) : count;
  }
  for (const auto& [obj_id, count] : obj_targets) out.targets += count;

  std::set<int> obj_ids;
  for (const auto& [key, im_targets] : targets_org)
    for (const auto& [obj_id, t] : im_targets) obj_ids.insert(obj_id);
  for (int obj_id : obj_ids) {
    ObjectScore os;
    os.obj_id = obj_id;
    os.targets = obj_targets.count(obj_id) ? obj_targets.at(obj_id) : 0;
    out.objects.push_back(os);
  }

  for (int mi = 0; mi < kMetricCount; ++mi) {
    const Metric m = Metric(mi);
    if (!MetricEnabled(m, config)) continue;
    const std::vector<Setting> settings = Settings(m, config);
    std::vector<int> matched_count(out.estimates.size(), 0);
    MetricScore& total = out.metrics[mi];
    total.computed = true;
    std::vector<double> precisions, judged;
    std::map<int, std::vector<double>> obj_recalls, obj_precisions, obj_judged;
    for (const Setting& s : settings) {
      const SettingCounts c = MatchPoses(s, dataset, valid, out.estimates, matched_count);
      total.recalls.push_back(Ratio(c.tp, out.targets));
      precisions.push_back(Ratio(c.tp, c.estimates));
      judged.push_back(double(c.estimates));
      for (const ObjectScore& os : out.objects) {
        const auto tp = c.obj_tp.find(os.obj_id);
        const auto ne = c.obj_estimates.find(os.obj_id);
        const int tp_n = tp == c.obj_tp.end() ? 0 : tp->second;
        const int ne_n = ne == c.obj_estimates.end() ? 0 : ne->second;
        obj_recalls[os.obj_id].push_back(Ratio(tp_n, os.targets));
        obj_precisions[os.obj_id].push_back(Ratio(tp_n, ne_n));
        obj_judged[os.obj_id].push_back(double(ne_n));
      }
    }
    total.average_recall = Mean(total.recalls);
    total.average_precision = Mean(precisions);
    total.judged_estimates = Mean(judged);
    for (ObjectScore& os : out.objects) {
      MetricScore& ms = os.metrics[mi];
      ms.computed = true;
      ms.recalls = obj_recalls[os.obj_id];
      ms.average_recall = Mean(ms.recalls);
      ms.average_precision = Mean(obj_precisions[os.obj_id]);
      ms.judged_estimates = Mean(obj_judged[os.obj_id]);
    }
    for (std::size_t i = 0; i < out.estimates.size(); ++i)
      out.estimates[i].matched_fraction[mi] = Ratio(matched_count[i], int(settings.size()));
  }
  out.ar = (out.Score(Metric::kVsd).average_recall + out.Score(Metric::kMssd).average_recall +
            out.Score(Metric::kMspd).average_recall) / 3.0;
  for (ObjectScore& os : out.objects) {
    os.ar = (os.metrics[int(Metric::kVsd)].average_recall + os.metrics[int(Metric::kMssd)].average_recall +
             os.metrics[int(Metric::kMspd)].average_recall) / 3.0;
    for (const EstimateEval& e : out.estimates)
      if (e.obj_id == os.obj_id) ++os.estimates;
  }

  // Times: mean over images (eval_bop19_pose.py), and per object over the images with its estimates.
  std::map<ImageKey, double> image_time;
  bool times_available = !results.empty();
  for (const BopResult& r : results) {
    if (r.time_s < 0) times_available = false;
    image_time.emplace(ImageKey{r.scene_id, r.im_id}, r.time_s);
  }
  if (times_available) {
    double sum = 0;
    for (const auto& [key, t] : image_time) sum += t;
    out.average_time_per_image_s = sum / double(image_time.size());
    for (ObjectScore& os : out.objects) {
      std::set<ImageKey> images;
      for (const BopResult& r : results)
        if (r.obj_id == os.obj_id) images.insert({r.scene_id, r.im_id});
      if (images.empty()) continue;
      double s = 0;
      for (const ImageKey& k : images) s += image_time.at(k);
      os.mean_time_s = s / double(images.size());
    }
  }
  if (progress) progress(1.0, "scores");
  return out;
}

}  // namespace binpick::eval

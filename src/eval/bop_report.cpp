// BuildBopReport: the tables, plots and overlays of a BOP evaluation. Pure
// except LoadBopPhotos at the end (the dataset layer for the photos).
#include "eval/bop_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/error.hpp"
#include "core/render.hpp"
#include "io/bop.hpp"
#include "io/image_io.hpp"

namespace binpick::eval {
namespace {

using ImageKey = std::pair<int, int>;
constexpr double kInf = std::numeric_limits<double>::infinity();
// Fractions (recall, CDF) are plotted up to 1.05 so that a curve at 1 stays clear of the frame.
constexpr double kFractionAxisMax = 1.05;

std::string Fmt(double v, const char* format = "%.3f") {
  if (!std::isfinite(v)) return "-";
  char buf[48];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string ImageName(int scene_id, int im_id) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%06d_%06d", scene_id, im_id);
  return buf;
}

// ---- Errors in the units the BOP thresholds use ----

// Raw error of `ge` for metric m, normalised as eval_calc_scores.py does
// (MSSD, ADD, ADI / diameter; MSPD at a width of 640 px). VSD: the first tau.
double NormalisedError(Metric m, const GtErrors& ge, double diameter, int width) {
  switch (m) {
    case Metric::kVsd: return ge.vsd.empty() ? kInf : ge.vsd.front();
    case Metric::kVsdFixed: return ge.vsd_fixed;
    case Metric::kMssd: return ge.mssd / diameter;
    case Metric::kMspd: return ge.mspd * 640.0 / double(width);
    case Metric::kAdd: return ge.add / diameter;
    case Metric::kAdi: return ge.adi / diameter;
  }
  return kInf;
}

// The lowest normalised error of an estimate over the GT of its object.
double BestError(Metric m, const EstimateEval& e, const EvalDataset& dataset) {
  const double diameter = dataset.objects.at(e.obj_id).info.diameter;
  const int width = dataset.images.at({e.scene_id, e.im_id}).K.width;
  double best = kInf;
  for (const GtErrors& ge : e.errors) best = std::min(best, NormalisedError(m, ge, diameter, width));
  return best;
}

// The metric that decides which GT an estimate lies nearest to.
Metric NearestMetric(const EvalResult& r) {
  for (Metric m : {Metric::kMssd, Metric::kAdd, Metric::kAdi, Metric::kMspd, Metric::kVsdFixed})
    if (r.Score(m).computed) return m;
  return Metric::kVsd;
}

int NearestGt(const EstimateEval& e, Metric m, const EvalDataset& dataset) {
  const double diameter = dataset.objects.at(e.obj_id).info.diameter;
  const int width = dataset.images.at({e.scene_id, e.im_id}).K.width;
  int best = -1;
  double best_error = kInf;
  for (const GtErrors& ge : e.errors) {
    const double err = NormalisedError(m, ge, diameter, width);
    if (best < 0 || err < best_error) {
      best = ge.gt_id;
      best_error = err;
    }
  }
  return best;
}

// Mean matched fraction over the BOP19 metrics (else over ADD, ADI, fixed VSD).
double MatchedFraction(const EvalResult& r, const EstimateEval& e) {
  for (const auto& group : {std::vector<Metric>{Metric::kVsd, Metric::kMssd, Metric::kMspd},
                            std::vector<Metric>{Metric::kAdd, Metric::kAdi, Metric::kVsdFixed}}) {
    double sum = 0;
    int n = 0;
    for (Metric m : group)
      if (r.Score(m).computed) {
        sum += e.matched_fraction[int(m)];
        ++n;
      }
    if (n > 0) return sum / n;
  }
  return 0;
}

// ---- Tables ----

std::string Recall(const std::array<MetricScore, kMetricCount>& metrics, Metric m) {
  return metrics[int(m)].computed ? Fmt(metrics[int(m)].average_recall) : "-";
}

// Precision of the BOP19 metrics: mean over VSD, MSSD, MSPD and their thresholds.
std::string Precision(const std::array<MetricScore, kMetricCount>& metrics) {
  double sum = 0;
  int n = 0;
  for (Metric m : {Metric::kVsd, Metric::kMssd, Metric::kMspd})
    if (metrics[int(m)].computed) {
      sum += metrics[int(m)].average_precision;
      ++n;
    }
  return n == 0 ? "-" : Fmt(sum / n);
}

std::string Time(double t) { return t < 0 ? "-" : Fmt(t); }

void AddTables(Report& report, const EvalResult& r, const BopReportConfig& c) {
  const EvalConfig& e = c.eval;
  report.Heading("Overall");
  std::vector<std::vector<std::string>> rows;
  auto row = [&](const std::string& name, Metric m, const std::string& thresholds) {
    const MetricScore& s = r.Score(m);
    rows.push_back({name, s.computed ? Fmt(s.average_recall) : "-", s.computed ? Fmt(s.average_precision) : "-",
                    thresholds});
  };
  const bool ar = r.Score(Metric::kVsd).computed && r.Score(Metric::kMssd).computed && r.Score(Metric::kMspd).computed;
  rows.push_back({"AR (BOP19)", ar ? Fmt(r.ar) : "-", Precision(r.metrics), "mean of AR_VSD, AR_MSSD, AR_MSPD"});
  row("AR_VSD", Metric::kVsd,
      "delta " + Fmt(e.vsd_delta_mm, "%g") + " mm, tau " + Fmt(e.vsd_taus.empty() ? 0 : e.vsd_taus.front(), "%g") +
          ".." + Fmt(e.vsd_taus.empty() ? 0 : e.vsd_taus.back(), "%g") + (e.vsd_normalized_by_diameter ? " d" : " mm") +
          ", theta " + Fmt(e.vsd_correct_th.empty() ? 0 : e.vsd_correct_th.front(), "%g") + ".." +
          Fmt(e.vsd_correct_th.empty() ? 0 : e.vsd_correct_th.back(), "%g"));
  row("AR_MSSD", Metric::kMssd,
      Fmt(e.mssd_correct_th.empty() ? 0 : e.mssd_correct_th.front(), "%g") + ".." +
          Fmt(e.mssd_correct_th.empty() ? 0 : e.mssd_correct_th.back(), "%g") + " d");
  row("AR_MSPD", Metric::kMspd,
      Fmt(e.mspd_correct_th_px.empty() ? 0 : e.mspd_correct_th_px.front(), "%g") + ".." +
          Fmt(e.mspd_correct_th_px.empty() ? 0 : e.mspd_correct_th_px.back(), "%g") + " px (at 640 px width)");
  row("ADD recall", Metric::kAdd, "k = " + Fmt(e.add_k, "%g") + " d");
  row("ADI recall", Metric::kAdi, "k = " + Fmt(e.add_k, "%g") + " d");
  row("VSD recall (seed 002)", Metric::kVsdFixed,
      "delta = tau = " + Fmt(e.vsd_fixed_delta_mm, "%g") + " mm, theta = " + Fmt(e.vsd_fixed_correct_th, "%g"));
  report.Table({"metric", "recall", "precision", "thresholds"}, rows);

  report.Heading("Per object");
  rows.clear();
  auto object_row = [&](const std::string& name, int targets, std::size_t estimates, double object_ar,
                        const std::array<MetricScore, kMetricCount>& m, double time_s) {
    rows.push_back({name, std::to_string(targets), std::to_string(estimates), ar ? Fmt(object_ar) : "-",
                    Recall(m, Metric::kVsd), Recall(m, Metric::kMssd), Recall(m, Metric::kMspd),
                    Recall(m, Metric::kAdd), Recall(m, Metric::kAdi), Recall(m, Metric::kVsdFixed), Precision(m),
                    Time(time_s)});
  };
  for (const ObjectScore& o : r.objects)
    object_row(std::to_string(o.obj_id), o.targets, std::size_t(o.estimates), o.ar, o.metrics, o.mean_time_s);
  object_row("all", r.targets, r.estimates.size(), r.ar, r.metrics, r.average_time_per_image_s);
  report.Table({"object", "targets", "estimates", "AR", "AR_VSD", "AR_MSSD", "AR_MSPD", "ADD", "ADI", "VSD 002",
                "precision", "mean time (s)"},
               rows);
  report.Paragraph("Targets: ground-truth instances with a visible fraction of at least " +
                   Fmt(e.visib_gt_min, "%g") +
                   " (BOP19). Precision: matched estimates / evaluated estimates, averaged over the BOP19 "
                   "thresholds of VSD, MSSD and MSPD. Time: per image for 'all' (BOP's average time per image), "
                   "per object over the images with estimates of that object. '-': not computed or unknown.");
}

// ---- Plots ----

// The series of one plot: "all" first, then one per object, by obj_id.
std::vector<int> PlotObjects(const EvalResult& r) {
  std::vector<int> ids;
  for (const ObjectScore& o : r.objects) ids.push_back(o.obj_id);
  return ids;
}

// Empirical CDF of the errors: x sorted finite errors, y = rank / n (n counts
// infinite errors too, so the curve stays below 1 when some are infinite).
// No errors: an empty series.
PlotSeries Ecdf(const std::string& label, std::vector<double> errors) {
  PlotSeries s;
  s.label = label;
  if (errors.empty()) return s;  // no curve, but the legend keeps the series' colour
  const double n = double(errors.size());
  std::sort(errors.begin(), errors.end());
  s.x.push_back(0);
  s.y.push_back(0);
  for (std::size_t i = 0; i < errors.size() && std::isfinite(errors[i]); ++i) {
    s.x.push_back(errors[i]);
    s.y.push_back(double(i + 1) / n);
  }
  return s;
}

struct MetricPlot {
  Metric metric;
  const char* name;   // in titles
  const char* unit;   // x axis
  double x_max;       // axis limit of the error CDF
};

constexpr MetricPlot kErrorPlots[] = {
    {Metric::kMssd, "MSSD", "MSSD / object diameter", 0.6},
    {Metric::kMspd, "MSPD", "MSPD (px at 640 px width)", 60.0},
    {Metric::kAdi, "ADI", "ADI / object diameter", 0.5},
    {Metric::kAdd, "ADD", "ADD / object diameter", 0.5},
    {Metric::kVsdFixed, "VSD (delta = tau = 30 mm)", "VSD error", 1.0},
};

void AddErrorPlots(Report& report, const EvalResult& r, const EvalDataset& dataset, const BopReportConfig& c) {
  report.Heading("Error distributions");
  report.Paragraph(
      "Empirical cumulative distributions of the pose errors (as seed 002's Figs. 6 and 8): for each evaluated "
      "estimate, its lowest error over the ground-truth instances of its object in the image; the curve gives the "
      "fraction of estimates with an error at most x. Estimates whose error is infinite (no overlap, or no "
      "instance of the object in the image) keep the curve below 1.");
  for (const MetricPlot& mp : kErrorPlots) {
    if (!r.Score(mp.metric).computed) continue;
    PlotSpec spec;
    spec.kind = PlotSpec::Kind::kSteps;
    spec.title = std::string("Cumulative ") + mp.name + " error";
    spec.x_label = mp.unit;
    spec.y_label = "fraction of estimates";
    spec.x_min = 0;
    spec.x_max = mp.x_max;
    spec.y_min = 0;
    spec.y_max = kFractionAxisMax;
    std::vector<double> all;
    for (const EstimateEval& e : r.estimates) all.push_back(BestError(mp.metric, e, dataset));
    spec.series.push_back(Ecdf("all (" + std::to_string(all.size()) + ")", all));
    for (int obj_id : PlotObjects(r)) {
      std::vector<double> errors;
      for (const EstimateEval& e : r.estimates)
        if (e.obj_id == obj_id) errors.push_back(BestError(mp.metric, e, dataset));
      spec.series.push_back(Ecdf("obj " + std::to_string(obj_id) + " (" + std::to_string(errors.size()) + ")", errors));
    }
    if (mp.metric == Metric::kAdd || mp.metric == Metric::kAdi)
      spec.references.push_back({PlotReference::Axis::kX, c.eval.add_k, "k = " + Fmt(c.eval.add_k, "%g")});
    if (mp.metric == Metric::kVsdFixed)
      spec.references.push_back(
          {PlotReference::Axis::kX, c.eval.vsd_fixed_correct_th, "theta = " + Fmt(c.eval.vsd_fixed_correct_th, "%g")});
    report.Plot(std::string("error_cdf_") + MetricName(mp.metric) + ".png", spec,
                std::string("Cumulative distribution of the ") + mp.name + " error, all estimates and per object");
  }
}

PlotSpec RecallSpec(const std::string& title, const std::string& x_label) {
  PlotSpec spec;
  spec.kind = PlotSpec::Kind::kLines;
  spec.title = title;
  spec.x_label = x_label;
  spec.y_label = "recall";
  spec.y_min = 0;
  spec.y_max = kFractionAxisMax;
  return spec;
}

// VSD recalls are tau-major: the mean over tau for each theta.
std::vector<double> VsdRecallByTheta(const MetricScore& s, std::size_t n_theta) {
  std::vector<double> out(n_theta, 0.0);
  if (n_theta == 0 || s.recalls.size() % n_theta != 0) return {};
  const std::size_t n_tau = s.recalls.size() / n_theta;
  for (std::size_t t = 0; t < n_tau; ++t)
    for (std::size_t j = 0; j < n_theta; ++j) out[j] += s.recalls[t * n_theta + j] / double(n_tau);
  return out;
}

// Recall against threshold for one metric, from per-setting recalls.
void AddRecallPlot(Report& report, const EvalResult& r, Metric m, const std::vector<double>& thresholds,
                   const std::string& title, const std::string& x_label, const std::string& caption) {
  PlotSpec spec = RecallSpec(title, x_label);
  const std::size_t n_theta = thresholds.size();
  auto recalls = [&](const MetricScore& s) {
    return m == Metric::kVsd ? VsdRecallByTheta(s, n_theta) : s.recalls;
  };
  const std::vector<double> all = recalls(r.Score(m));
  if (all.size() != thresholds.size()) return;
  spec.series.push_back({"all", thresholds, all});
  for (const ObjectScore& o : r.objects) {
    const std::vector<double> y = recalls(o.metrics[int(m)]);
    if (y.size() == thresholds.size()) spec.series.push_back({"obj " + std::to_string(o.obj_id), thresholds, y});
  }
  report.Plot(std::string("recall_") + MetricName(m) + ".png", spec, caption);
}

// ADD / ADI at every k of the grid: the same estimates and matching, re-scored
// by EvaluateBop with only ADD and ADI enabled.
void AddAddRecallPlots(Report& report, const EvalResult& r, const EvalDataset& dataset,
                       const std::vector<BopResult>& results, const std::vector<BopTarget>& targets,
                       const BopReportConfig& c) {
  const bool add = r.Score(Metric::kAdd).computed, adi = r.Score(Metric::kAdi).computed;
  if ((!add && !adi) || c.add_k_grid.empty()) return;
  EvalConfig ec = c.eval;
  ec.vsd = ec.vsd_fixed = ec.mssd = ec.mspd = false;
  ec.add = add;
  ec.adi = adi;
  ec.threads = c.threads;
  std::vector<EvalResult> per_k;
  for (double k : c.add_k_grid) {
    ec.add_k = k;
    per_k.push_back(EvaluateBop(dataset, results, targets, ec));
  }
  for (Metric m : {Metric::kAdd, Metric::kAdi}) {
    if (!r.Score(m).computed) continue;
    PlotSpec spec = RecallSpec(std::string("Recall against the ") + (m == Metric::kAdd ? "ADD" : "ADI") + " threshold",
                               "k (threshold = k * object diameter)");
    PlotSeries all{"all", c.add_k_grid, {}};
    for (const EvalResult& pr : per_k) all.y.push_back(pr.Score(m).average_recall);
    spec.series.push_back(all);
    for (std::size_t o = 0; o < r.objects.size(); ++o) {
      PlotSeries s{"obj " + std::to_string(r.objects[o].obj_id), c.add_k_grid, {}};
      for (const EvalResult& pr : per_k)
        s.y.push_back(o < pr.objects.size() ? pr.objects[o].metrics[int(m)].average_recall : 0.0);
      spec.series.push_back(s);
    }
    spec.references.push_back({PlotReference::Axis::kX, c.eval.add_k, "k = " + Fmt(c.eval.add_k, "%g")});
    report.Plot(std::string("recall_") + MetricName(m) + ".png", spec,
                std::string("Recall of ") + (m == Metric::kAdd ? "ADD" : "ADI") +
                    " against k, all targets and per object");
  }
}

void AddRecallPlots(Report& report, const EvalResult& r, const EvalDataset& dataset,
                    const std::vector<BopResult>& results, const std::vector<BopTarget>& targets,
                    const BopReportConfig& c) {
  report.Heading("Recall against threshold");
  report.Paragraph("BOP19 recall (greedy matching of estimates by decreasing score to valid ground truth) at each "
                   "threshold of each metric; the AR of a metric is the mean of its curve over the BOP19 range.");
  const EvalConfig& e = c.eval;
  if (r.Score(Metric::kVsd).computed)
    AddRecallPlot(report, r, Metric::kVsd, e.vsd_correct_th, "Recall against the VSD threshold",
                  "theta (VSD correct below)", "VSD recall against theta, averaged over tau");
  if (r.Score(Metric::kMssd).computed)
    AddRecallPlot(report, r, Metric::kMssd, e.mssd_correct_th, "Recall against the MSSD threshold",
                  "threshold / object diameter", "MSSD recall against the threshold");
  if (r.Score(Metric::kMspd).computed)
    AddRecallPlot(report, r, Metric::kMspd, e.mspd_correct_th_px, "Recall against the MSPD threshold",
                  "threshold (px at 640 px width)", "MSPD recall against the threshold");
  AddAddRecallPlots(report, r, dataset, results, targets, c);
}

void AddTimePlot(Report& report, const std::vector<BopResult>& results) {
  std::map<ImageKey, double> image_time;
  for (const BopResult& res : results) image_time.emplace(ImageKey{res.scene_id, res.im_id}, res.time_s);
  report.Heading("Time");
  const bool known = !image_time.empty() &&
                     std::all_of(image_time.begin(), image_time.end(), [](const auto& kv) { return kv.second >= 0; });
  if (!known) {
    report.Paragraph("The results carry no run times (time = -1), so there is no time plot.");
    return;
  }
  constexpr std::size_t kMaxBars = 30;
  PlotSpec spec;
  spec.title = "Time per image";
  if (image_time.size() <= kMaxBars) {
    spec.kind = PlotSpec::Kind::kBars;
    spec.y_label = "seconds";
    spec.x_label = "scene_image";
    PlotSeries s{"", {}, {}};
    for (const auto& [key, t] : image_time) {
      spec.categories.push_back(ImageName(key.first, key.second));
      s.y.push_back(t);
    }
    spec.series.push_back(s);
  } else {
    spec.kind = PlotSpec::Kind::kSteps;
    spec.x_label = "seconds per image";
    spec.y_label = "fraction of images";
    spec.y_min = 0;
    spec.y_max = kFractionAxisMax;
    std::vector<double> times;
    for (const auto& [key, t] : image_time) times.push_back(t);
    spec.series.push_back(Ecdf("", times));
  }
  report.Plot("time_per_image.png", spec, "Run time per image, as reported in the results file");
}

// ---- Overlays ----

cv::Mat AsMat(RgbImage& image) { return cv::Mat(image.height, image.width, CV_8UC3, image.data.data()); }

struct OverlayItem {
  const Detection* detection;
  const TriangleMesh* mesh;
};

std::string DetectionCaption(const Detection& d, const EvalResult& r, const EvalDataset& dataset) {
  std::string s = std::string(DetectionKindName(d.kind)) + ": obj " + std::to_string(d.obj_id) + ", image " +
                  std::to_string(d.scene_id) + "/" + std::to_string(d.im_id);
  if (d.kind == DetectionKind::kMissed)
    return s + ", GT " + std::to_string(d.gt_id) + ", visible " + Fmt(100 * d.visib_fract, "%.0f") + " %";
  const EstimateEval& e = r.estimates[std::size_t(d.estimate)];
  s += ", score " + Fmt(d.score, "%.3g");
  const double diameter = dataset.objects.at(e.obj_id).info.diameter;
  if (r.Score(Metric::kMssd).computed) s += ", MSSD " + Fmt(BestError(Metric::kMssd, e, dataset) * diameter, "%.1f") + " mm";
  if (r.Score(Metric::kMspd).computed) s += ", MSPD " + Fmt(BestError(Metric::kMspd, e, dataset), "%.1f") + " px";
  if (r.Score(Metric::kAdd).computed) s += ", ADD " + Fmt(BestError(Metric::kAdd, e, dataset) * diameter, "%.1f") + " mm";
  s += ", matched at " + Fmt(100 * MatchedFraction(r, e), "%.0f") + " % of the BOP19 thresholds";
  if (d.gt_id >= 0) s += " (nearest GT " + std::to_string(d.gt_id) + ", visible " + Fmt(100 * d.visib_fract, "%.0f") + " %)";
  return s;
}

// Draws the contours of `items` (missed first, then wrong, then correct on
// top) and the object id next to each silhouette.
void DrawDetections(RgbImage& canvas, const EvalImage& image, const std::vector<OverlayItem>& items, int threads) {
  cv::Mat m = AsMat(canvas);
  for (DetectionKind kind : {DetectionKind::kMissed, DetectionKind::kWrong, DetectionKind::kCorrect})
    for (const OverlayItem& it : items) {
      if (it.detection->kind != kind) continue;
      const Mask mask = RenderSilhouette(*it.mesh, it.detection->T_camera_object, image.K, threads);
      DrawMaskContour(canvas, mask, DetectionColor(kind));
      const cv::Mat mm(mask.height, mask.width, CV_8U, const_cast<std::uint8_t*>(mask.data.data()));
      const cv::Rect box = cv::boundingRect(mm);
      if (box.area() == 0) continue;
      const auto c = DetectionColor(kind);
      const std::string label = std::to_string(it.detection->obj_id);
      const cv::Point at(std::clamp(box.x, 2, std::max(2, canvas.width - 24)), std::clamp(box.y - 4, 14, canvas.height - 2));
      cv::putText(m, label, at, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
      cv::putText(m, label, at, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(c[0], c[1], c[2]), 1, cv::LINE_AA);
    }
}

// The crop around `mask`'s bounding box, magnified by the smallest whole
// factor (at most 4) that makes its longer side at least 200 px (nearest
// neighbour: pixels stay pixels).
RgbImage CropAround(const RgbImage& canvas, const Mask& mask, int margin) {
  const cv::Mat mm(mask.height, mask.width, CV_8U, const_cast<std::uint8_t*>(mask.data.data()));
  cv::Rect box = cv::boundingRect(mm);
  if (box.area() == 0) box = cv::Rect(0, 0, canvas.width, canvas.height);
  box = cv::Rect(box.x - margin, box.y - margin, box.width + 2 * margin, box.height + 2 * margin) &
        cv::Rect(0, 0, canvas.width, canvas.height);
  const cv::Mat src(canvas.height, canvas.width, CV_8UC3, const_cast<unsigned char*>(canvas.data.data()));
  const int factor = std::clamp(int(std::ceil(200.0 / std::max(box.width, box.height))), 1, 4);
  cv::Mat crop;
  cv::resize(src(box), crop, cv::Size(box.width * factor, box.height * factor), 0, 0, cv::INTER_NEAREST);
  RgbImage out;
  out.width = crop.cols;
  out.height = crop.rows;
  out.data.assign(crop.data, crop.data + std::size_t(crop.cols) * std::size_t(crop.rows) * 3);
  return out;
}

const RgbImage* FindPhoto(const PhotoMap& photos, const ImageKey& key) {
  const auto it = photos.find(key);
  return it == photos.end() ? nullptr : &it->second;
}

void AddOverlays(Report& report, const EvalResult& r, const EvalDataset& dataset,
                 const std::vector<Detection>& detections, const PhotoMap& photos, const BopReportConfig& c) {
  report.Heading("Detections");
  report.Paragraph("Model silhouettes rendered at the estimated pose: green = correct (matched at least " +
                   Fmt(100 * c.correct_min_matched_fraction, "%.0f") +
                   " % of the BOP19 thresholds), red = wrong; orange = a ground-truth target no correct estimate "
                   "lies nearest to (missed), at its ground-truth pose. In the examples of wrong estimates the "
                   "nearest ground truth is drawn thin in white. Numbers are object ids.");
  std::map<ImageKey, std::vector<const Detection*>> by_image;
  for (const Detection& d : detections) by_image[{d.scene_id, d.im_id}].push_back(&d);
  int shown = 0;
  for (const auto& [key, list] : by_image) {
    if (shown >= c.overview_images) break;
    ++shown;
    const EvalImage& image = dataset.images.at(key);
    RgbImage canvas = OverlayBackground(image, FindPhoto(photos, key));
    std::vector<OverlayItem> items;
    int counts[3] = {0, 0, 0};
    for (const Detection* d : list) {
      items.push_back({d, &dataset.objects.at(d->obj_id).mesh});
      ++counts[int(d->kind)];
    }
    DrawDetections(canvas, image, items, c.threads);
    report.Figure("overlay_" + ImageName(key.first, key.second) + ".png", canvas,
                  "Image " + std::to_string(key.first) + "/" + std::to_string(key.second) + ": " +
                      std::to_string(counts[0]) + " correct, " + std::to_string(counts[1]) + " wrong, " +
                      std::to_string(counts[2]) + " missed");
  }
  if (by_image.size() > std::size_t(std::max(0, c.overview_images)))
    report.Paragraph(std::to_string(by_image.size() - std::size_t(std::max(0, c.overview_images))) +
                     " more images are not shown.");

  const std::vector<Detection> examples = SelectExamples(detections, c.examples_per_kind);
  if (examples.empty()) return;
  report.Heading("Examples", 3);
  int index[3] = {0, 0, 0};
  for (const Detection& d : examples) {
    const ImageKey key{d.scene_id, d.im_id};
    const EvalImage& image = dataset.images.at(key);
    const TriangleMesh& mesh = dataset.objects.at(d.obj_id).mesh;
    RgbImage canvas = OverlayBackground(image, FindPhoto(photos, key));
    std::vector<OverlayItem> items{{&d, &mesh}};
    DrawDetections(canvas, image, items, c.threads);
    Mask region = RenderSilhouette(mesh, d.T_camera_object, image.K, c.threads);
    if (d.kind == DetectionKind::kWrong && d.gt_id >= 0) {
      const Mask gt = RenderSilhouette(mesh, image.gt[std::size_t(d.gt_id)].T_camera_object, image.K, c.threads);
      DrawMaskContour(canvas, gt, {255, 255, 255}, 1);
      for (std::size_t i = 0; i < region.data.size(); ++i) region.data[i] = std::max(region.data[i], gt.data[i]);
    }
    const int k = int(d.kind);
    report.Figure(std::string("example_") + DetectionKindName(d.kind) + "_" + std::to_string(++index[k]) + ".png",
                  CropAround(canvas, region, c.crop_margin_px), DetectionCaption(d, r, dataset));
  }
}

}  // namespace

const char* DetectionKindName(DetectionKind k) {
  switch (k) {
    case DetectionKind::kCorrect: return "correct";
    case DetectionKind::kWrong: return "wrong";
    case DetectionKind::kMissed: return "missed";
  }
  return "?";
}

std::array<unsigned char, 3> DetectionColor(DetectionKind k) {
  switch (k) {
    case DetectionKind::kCorrect: return kCorrectColor;
    case DetectionKind::kWrong: return kWrongColor;
    case DetectionKind::kMissed: return kMissedColor;
  }
  return kWrongColor;
}

std::vector<Detection> ClassifyDetections(const EvalResult& result, const EvalDataset& dataset,
                                          const std::vector<BopResult>& results,
                                          const std::vector<BopTarget>& targets, const BopReportConfig& config) {
  std::map<ImageKey, std::set<int>> target_objects;
  for (const BopTarget& t : targets) target_objects[{t.scene_id, t.im_id}].insert(t.obj_id);
  const Metric nearest_metric = NearestMetric(result);

  std::map<ImageKey, std::vector<Detection>> by_image;
  std::map<ImageKey, std::set<int>> found;  // GT ids a correct estimate lies nearest to
  for (std::size_t i = 0; i < result.estimates.size(); ++i) {
    const EstimateEval& e = result.estimates[i];
    const ImageKey key{e.scene_id, e.im_id};
    const auto im = dataset.images.find(key);
    if (im == dataset.images.end() || e.result_index >= results.size() || !dataset.objects.count(e.obj_id))
      throw InputError("report", "estimate " + std::to_string(i) + " (image " + std::to_string(e.scene_id) + "/" +
                                     std::to_string(e.im_id) + ", obj " + std::to_string(e.obj_id) +
                                     ") does not belong to the dataset or results it was evaluated on");
    Detection d;
    d.kind = MatchedFraction(result, e) >= config.correct_min_matched_fraction ? DetectionKind::kCorrect
                                                                               : DetectionKind::kWrong;
    d.scene_id = e.scene_id;
    d.im_id = e.im_id;
    d.obj_id = e.obj_id;
    d.estimate = long(i);
    d.gt_id = NearestGt(e, nearest_metric, dataset);
    d.score = e.score;
    if (d.gt_id >= 0 && std::size_t(d.gt_id) < im->second.gt_info.size())
      d.visib_fract = im->second.gt_info[std::size_t(d.gt_id)].visib_fract;
    d.T_camera_object = results[e.result_index].T_camera_object;
    if (d.kind == DetectionKind::kCorrect && d.gt_id >= 0) found[key].insert(d.gt_id);
    by_image[key].push_back(d);
  }
  const double visib_min = std::max(0.0, config.eval.visib_gt_min);
  for (const auto& [key, objects] : target_objects) {
    const auto im = dataset.images.find(key);
    if (im == dataset.images.end()) continue;
    const EvalImage& image = im->second;
    for (std::size_t g = 0; g < image.gt.size(); ++g) {
      const double visib = g < image.gt_info.size() ? image.gt_info[g].visib_fract : 0.0;
      if (!objects.count(image.gt[g].obj_id) || visib < visib_min || found[key].count(int(g))) continue;
      if (!dataset.objects.count(image.gt[g].obj_id)) continue;
      Detection d;
      d.kind = DetectionKind::kMissed;
      d.scene_id = key.first;
      d.im_id = key.second;
      d.obj_id = image.gt[g].obj_id;
      d.gt_id = int(g);
      d.visib_fract = visib;
      d.T_camera_object = image.gt[g].T_camera_object;
      by_image[key].push_back(d);
    }
  }
  std::vector<Detection> out;
  for (auto& [key, list] : by_image) out.insert(out.end(), list.begin(), list.end());
  return out;
}

std::vector<Detection> SelectExamples(const std::vector<Detection>& detections, int per_kind) {
  std::vector<Detection> out;
  for (DetectionKind kind : {DetectionKind::kCorrect, DetectionKind::kWrong, DetectionKind::kMissed}) {
    std::vector<std::size_t> idx;
    for (std::size_t i = 0; i < detections.size(); ++i)
      if (detections[i].kind == kind) idx.push_back(i);
    std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
      const Detection &da = detections[a], &db = detections[b];
      return kind == DetectionKind::kMissed ? da.visib_fract > db.visib_fract : da.score > db.score;
    });
    for (std::size_t i = 0; i < idx.size() && int(i) < per_kind; ++i) out.push_back(detections[idx[i]]);
  }
  return out;
}

RgbImage ColorizeDepth(const DepthImage& depth) {
  RgbImage out;
  out.width = depth.width;
  out.height = depth.height;
  out.data.assign(std::size_t(depth.width) * std::size_t(depth.height) * 3, 0);
  std::vector<float> valid;
  for (float z : depth.data)
    if (std::isfinite(z) && z > 0) valid.push_back(z);
  if (valid.empty()) return out;
  auto percentile = [&](double p) {
    std::vector<float> v = valid;
    const std::size_t k = std::min(v.size() - 1, std::size_t(p * double(v.size() - 1)));
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
    return double(v[k]);
  };
  const double lo = percentile(0.02), hi = std::max(percentile(0.98), lo + 1.0);
  cv::Mat gray(depth.height, depth.width, CV_8U, cv::Scalar(0));
  for (int v = 0; v < depth.height; ++v)
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      if (!(std::isfinite(z) && z > 0)) continue;
      // Near = bright; 40..255 so that the nearest valid pixels never read as "no data".
      const double t = std::clamp((hi - double(z)) / (hi - lo), 0.0, 1.0);
      gray.at<std::uint8_t>(v, u) = std::uint8_t(std::lround(40 + 215 * t));
    }
  cv::Mat colour;
  cv::applyColorMap(gray, colour, cv::COLORMAP_BONE);  // BGR
  for (int v = 0; v < depth.height; ++v)
    for (int u = 0; u < depth.width; ++u) {
      if (gray.at<std::uint8_t>(v, u) == 0) continue;
      const cv::Vec3b bgr = colour.at<cv::Vec3b>(v, u);
      unsigned char* p = &out.data[(std::size_t(v) * std::size_t(depth.width) + std::size_t(u)) * 3];
      p[0] = bgr[2];
      p[1] = bgr[1];
      p[2] = bgr[0];
    }
  return out;
}

Mask RenderSilhouette(const TriangleMesh& mesh, const Pose3d& T_camera_object, const CameraIntrinsics& K,
                      int threads) {
  RenderInstance inst;
  inst.mesh = &mesh;
  inst.T_camera_object = T_camera_object;
  const RenderOutput r = RenderDepth({inst}, K, {}, std::max(1, threads));
  Mask mask(K.width, K.height, 0);
  for (std::size_t i = 0; i < mask.data.size(); ++i) mask.data[i] = r.depth.data[i] > 0 ? 255 : 0;
  return mask;
}

void DrawMaskContour(RgbImage& image, const Mask& mask, const std::array<unsigned char, 3>& color,
                     int thickness) {
  if (mask.width != image.width || mask.height != image.height)
    throw InputError("overlay", "mask is " + std::to_string(mask.width) + "x" + std::to_string(mask.height) +
                                    " but the image is " + std::to_string(image.width) + "x" +
                                    std::to_string(image.height));
  if (mask.empty()) return;
  cv::Mat m = cv::Mat(mask.height, mask.width, CV_8U, const_cast<std::uint8_t*>(mask.data.data())).clone();
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(m, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  cv::Mat canvas = AsMat(image);
  cv::drawContours(canvas, contours, -1, cv::Scalar(0, 0, 0), thickness + 2, cv::LINE_8);
  cv::drawContours(canvas, contours, -1, cv::Scalar(color[0], color[1], color[2]), thickness, cv::LINE_8);
}

RgbImage OverlayBackground(const EvalImage& image, const RgbImage* photo) {
  if (photo) {
    if (photo->width != image.K.width || photo->height != image.K.height)
      throw InputError("overlay", "photo is " + std::to_string(photo->width) + "x" + std::to_string(photo->height) +
                                      " but the camera is " + std::to_string(image.K.width) + "x" +
                                      std::to_string(image.K.height));
    return *photo;
  }
  if (image.depth.width == image.K.width && image.depth.height == image.K.height && !image.depth.empty())
    return ColorizeDepth(image.depth);
  RgbImage gray;
  gray.width = image.K.width;
  gray.height = image.K.height;
  gray.data.assign(std::size_t(gray.width) * std::size_t(gray.height) * 3, 96);
  return gray;
}

Report BuildBopReport(const EvalResult& result, const EvalDataset& dataset,
                      const std::vector<BopResult>& results, const std::vector<BopTarget>& targets,
                      const PhotoMap& photos, const BopReportConfig& config) {
  Report report(config.title);
  std::set<ImageKey> images;
  for (const BopTarget& t : targets) images.insert({t.scene_id, t.im_id});
  std::string summary = (config.dataset_label.empty() ? std::string() : config.dataset_label + ": ") +
                        std::to_string(images.size()) + " target images, " + std::to_string(result.targets) +
                        " ground-truth targets (of " + std::to_string(result.gt_count) + " instances), " +
                        std::to_string(result.estimates.size()) + " estimates evaluated (of " +
                        std::to_string(results.size()) + " in the results).";
  if (result.Score(Metric::kVsd).computed && result.Score(Metric::kMssd).computed &&
      result.Score(Metric::kMspd).computed)
    summary += " BOP19 AR = " + Fmt(result.ar) + ".";
  if (result.average_time_per_image_s >= 0)
    summary += " Mean time per image: " + Fmt(result.average_time_per_image_s) + " s.";
  report.Paragraph(summary);
  AddTables(report, result, config);
  const std::vector<Detection> detections = ClassifyDetections(result, dataset, results, targets, config);
  AddOverlays(report, result, dataset, detections, photos, config);
  AddErrorPlots(report, result, dataset, config);
  AddRecallPlots(report, result, dataset, results, targets, config);
  AddTimePlot(report, results);
  return report;
}

PhotoMap LoadBopPhotos(const std::string& dataset_root, const std::string& split,
                       const std::vector<std::pair<int, int>>& images) {
  namespace fs = std::filesystem;
  const BopCamera camera = io::ReadBopCamera((fs::path(dataset_root) / "camera.json").string());
  PhotoMap photos;
  for (const auto& [scene_id, im_id] : images) {
    const std::string scene_dir = io::BopSceneDir(dataset_root, split, scene_id);
    for (const char* kind : {"rgb", "gray"}) {
      const std::string path = io::BopImagePath(scene_dir, kind, im_id);
      std::error_code ec;
      if (!fs::is_regular_file(path, ec)) continue;
      RgbImage photo = io::ReadRgbImage(path);
      if (photo.width != camera.K.width || photo.height != camera.K.height)
        throw InputError(path, "is " + std::to_string(photo.width) + "x" + std::to_string(photo.height) +
                                   " but camera.json says " + std::to_string(camera.K.width) + "x" +
                                   std::to_string(camera.K.height));
      photos.emplace(std::make_pair(scene_id, im_id), std::move(photo));
      break;
    }
  }
  return photos;
}

}  // namespace binpick::eval

// Peer: OpenCV contrib's cv::ppf_match_3d (Drost et al. 2010 as implemented in
// opencv_contrib/modules/surface_matching), built behind BINPICK_WITH_OPENCV_CONTRIB.
//
// Settings (see README.md, "Peers", for the measurements behind them):
//  - "sample": the parameters of OpenCV's samples/cpp/ppf_load_match.cpp:
//      PPF3DDetector detector(0.025, 0.05); detector.trainModel(pc);
//      detector.match(pcTest, results, 1.0/40.0, 0.05);
//      ICP icp(100, 0.005f, 2.5f, 8); icp.registerModelToScene(pc, pcTest, top N results)
//    and the detector's default clustering (setSearchParams not called).
//  - "tuned": the model sampling is the finest relativeSamplingStep of
//    {0.025, 0.04, 0.05, 0.07, 0.1} whose predicted training cost
//    (PredictInsertVisits: OpenCV's training is quadratic in the pairs that
//    share a feature key) fits a budget; clustering thresholds of binpick's
//    DetectConfig (0.1 x diagonal, 30 deg) through setSearchParams; the scene
//    sampling of the detector's documentation example (match(pcTest, results,
//    1.0/5.0, 0.05): every 5th sampled scene point is a reference point, as in
//    Drost 2010). Documentation and binpick's defaults plus one rule for the
//    sampling, not a parameter search.
//
// Input preparation, the same for both settings (not a detector parameter):
// ICP registers the model as trained (samplePCByQuantization at the
// detector's step, a few hundred to a few thousand points) instead of the
// dense model cloud. The scene is passed as the sample passes it, every ROI
// point: match() quantizes it itself (1/relativeSceneDistance cells per axis of
// the scene's bounding box). A voxel filter at the model's sampling distance
// was measured and dropped: it broke ICP on UWA (its pyramid subsamples the
// scene by the model's point count; the pose found on the full scene was lost)
// and saved only 0.3 s on a 640x480 bin (README.md, "Peers").
// Multiple instances: match() returns pose clusters ranked by votes; we take
// the top K (K = the oracle count of the scene, see MethodScene), refine them
// with ICP and return them in vote order.
#include <chrono>

#include "methods.hpp"

#ifdef BINPICK_HAVE_OPENCV_PPF
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <opencv2/surface_matching.hpp>
#include <opencv2/surface_matching/ppf_helpers.hpp>
#include <unordered_map>

#include "core/error.hpp"
#include "detect/scene.hpp"
#include "model/sampling.hpp"
#endif

namespace binpick::bench {

#ifdef BINPICK_HAVE_OPENCV_PPF
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

struct PpfSetting {
  double model_sampling = 0.025, model_distance = 0.05;  // PPF3DDetector(relativeSamplingStep, relativeDistanceStep)
  double scene_sample_step = 1.0 / 40.0, scene_distance = 0.05;  // match(..., relativeSceneSampleStep, relativeSceneDistance)
  // setSearchParams(positionThreshold, rotationThreshold); < 0 keeps OpenCV's
  // defaults (position = relativeSamplingStep taken as an absolute length,
  // i.e. 0.025 mm here; rotation = 360/angle_step degrees read as radians, i.e.
  // no rotation test: the poses are in effect not clustered).
  double cluster_position_rel = -1;  // x the model's bounding-box diagonal
  double cluster_rotation_deg = -1;
  int icp_iterations = 100;
  float icp_tolerance = 0.005f, icp_rejection = 2.5f;
  int icp_levels = 8;
  int normal_neighbours = 6;  // computeNormalsPC3d, as the surface_matching samples
  // "tuned": model_sampling is the finest of these whose predicted training
  // cost (PredictInsertVisits) fits the budget, split evenly over the objects.
  std::vector<double> model_sampling_candidates;
  double train_budget_visits = 1.0e9;  // ~100 s of one core here (measured: UWA model, 0.32e9 visits, 35 s)
  double max_candidate_pairs = 3e6;    // candidates with more pairs are not even counted (prediction time; none fitted on our parts)
};

// N x 6 CV_32F (x, y, z, nx, ny, nz), the layout ppf_match_3d expects.
cv::Mat ToMat(const std::vector<Vec3f>& p, const std::vector<Vec3f>& n) {
  cv::Mat m(int(p.size()), 6, CV_32F);
  for (int i = 0; i < m.rows; ++i) {
    float* r = m.ptr<float>(i);
    for (int k = 0; k < 3; ++k) r[k] = p[std::size_t(i)][k], r[3 + k] = n.empty() ? 0.f : n[std::size_t(i)][k];
  }
  return m;
}

// The model cloud: a dense area-uniform surface sampling (spacing = diameter / 200)
// of the CAD mesh, or the scanned cloud as given (UWA: the file the sample loads).
cv::Mat ModelCloud(const MethodObject& o) {
  if (o.mesh.faces.empty()) {
    if (!o.cloud.HasNormals()) throw InputError(o.name, "the OpenCV peer needs a model cloud with normals");
    return ToMat(o.cloud.positions, o.cloud.normals);
  }
  Vec3f lo = o.mesh.vertices[0], hi = lo;
  for (const Vec3f& v : o.mesh.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  const DenseSurface d = SampleSurfaceDense(o.mesh, (hi - lo).norm() / 200.0, 1, 200'000);
  return ToMat(d.positions, d.normals);
}

// Bounding box of the first three columns, as trainModel's computeBboxStd (min, max).
void BoxOf(const cv::Mat& pc, cv::Vec2f& x, cv::Vec2f& y, cv::Vec2f& z) {
  cv::Vec2f* r[3] = {&x, &y, &z};
  for (int k = 0; k < 3; ++k) *r[k] = {INFINITY, -INFINITY};
  for (int i = 0; i < pc.rows; ++i)
    for (int k = 0; k < 3; ++k) {
      const float v = pc.at<float>(i, k);
      (*r[k])[0] = std::min((*r[k])[0], v), (*r[k])[1] = std::max((*r[k])[1], v);
    }
}

// OpenCV's trainModel inserts every model pair into its hash table with
// hashtableInsertHashed, which walks the bucket's chain of entries with the
// same key before it adds one: a key with c pairs costs c^2 / 2 node visits.
// Flat faces give many identical features (a 6000-point bracket at 0.025 has a
// key with 365k pairs), so the training time is set by sum(c^2) / 2, not by the
// pair count. This counts the quantized features (the detector's angle step
// 2 pi / 30 and distance step relativeSamplingStep x diagonal) of the points
// trainModel would pair and returns that sum (node visits; ~100 ns each).
double PredictInsertVisits(const cv::Mat& sampled, double distance_step_mm) {
  const double angle_step = 2 * M_PI / 30;
  auto angle = [](const Vec3d& a, const Vec3d& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); };
  std::unordered_map<std::int64_t, std::int64_t> count;
  std::vector<Vec3d> p(std::size_t(sampled.rows)), n(std::size_t(sampled.rows));
  for (int i = 0; i < sampled.rows; ++i) {
    const float* r = sampled.ptr<float>(i);
    p[std::size_t(i)] = Vec3d(r[0], r[1], r[2]), n[std::size_t(i)] = Vec3d(r[3], r[4], r[5]);
  }
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = 0; j < p.size(); ++j) {
      if (i == j) continue;
      const Vec3d d = p[j] - p[i];
      const double len = d.norm();
      std::int64_t key = 0;
      if (len > 0) {
        const Vec3d u = d / len;
        key = 1 + ((std::int64_t(angle(n[i], u) / angle_step) * 64 + std::int64_t(angle(n[j], u) / angle_step)) * 64 +
                   std::int64_t(angle(n[i], n[j]) / angle_step)) * 65536 + std::int64_t(len / distance_step_mm);
      }
      ++count[key];
    }
  double visits = 0;
  for (const auto& [key, c] : count) visits += 0.5 * double(c) * double(c);
  return visits;
}

bool InsideRoi(const Vec3f& p, const DetectRoi& roi) {
  if (roi.min_depth_mm > 0 && p.z() < roi.min_depth_mm) return false;
  if (roi.max_depth_mm > 0 && p.z() > roi.max_depth_mm) return false;
  if (!roi.T_camera_box) return true;
  const Vec3d q = roi.T_camera_box->inverse() * p.cast<double>();
  return (q.cwiseAbs().array() <= 0.5 * roi.box_size.array()).all();
}

class OpenCvPpfMethod final : public Method {
 public:
  explicit OpenCvPpfMethod(const PpfSetting& s) : s_(s) {}

  double Train(const std::vector<MethodObject>& objects) override {
    const auto t0 = std::chrono::steady_clock::now();
    for (const MethodObject& o : objects) {
      Entry e;
      e.obj_id = o.obj_id;
      const cv::Mat model = ModelCloud(o);
      cv::Vec2f x, y, z;
      BoxOf(model, x, y, z);
      e.diagonal_mm = std::sqrt(double((x[1] - x[0]) * (x[1] - x[0]) + (y[1] - y[0]) * (y[1] - y[0]) + (z[1] - z[0]) * (z[1] - z[0])));
      // The points trainModel pairs (its own samplePCByQuantization call), also the model ICP registers.
      e.sampling = s_.model_sampling;
      e.icp_model = cv::ppf_match_3d::samplePCByQuantization(model, x, y, z, float(e.sampling), 0);
      e.predicted_visits = -1;
      const double budget = s_.train_budget_visits / double(objects.size());
      for (const double rel : s_.model_sampling_candidates) {
        cv::Mat sampled = cv::ppf_match_3d::samplePCByQuantization(model, x, y, z, float(rel), 0);
        if (double(sampled.rows) * sampled.rows > s_.max_candidate_pairs) continue;
        const double visits = PredictInsertVisits(sampled, rel * e.diagonal_mm);
        e.sampling = rel, e.icp_model = sampled, e.predicted_visits = visits;
        if (visits <= budget) break;
      }
      if (e.predicted_visits < 0 && double(e.icp_model.rows) * e.icp_model.rows <= s_.max_candidate_pairs)
        e.predicted_visits = PredictInsertVisits(e.icp_model, e.sampling * e.diagonal_mm);
      e.detector = std::make_unique<cv::ppf_match_3d::PPF3DDetector>(e.sampling, s_.model_distance);
      if (s_.cluster_position_rel > 0)
        e.detector->setSearchParams(s_.cluster_position_rel * e.diagonal_mm, s_.cluster_rotation_deg * M_PI / 180.0);
      std::cerr << "ppf: training " << o.name << ": " << model.rows << " model points, relativeSamplingStep " << e.sampling
                << ": " << e.icp_model.rows << " points, " << double(e.icp_model.rows) * e.icp_model.rows / 1e6
                << " M pairs, predicted insert visits " << (e.predicted_visits < 0 ? std::string("not counted (too many pairs)") : std::to_string(e.predicted_visits / 1e9) + " G") << "\n";
      const auto t1 = std::chrono::steady_clock::now();
      e.detector->trainModel(model);
      std::cerr << "ppf: trained " << o.name << " in " << MsSince(t1) << " ms\n";
      entries_.push_back(std::move(e));
    }
    return MsSince(t0);
  }

  std::string TrainInfo() const override {
    std::string info;
    for (const Entry& e : entries_) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "%sobj %d: relativeSamplingStep %.3g, %d points%s", info.empty() ? "" : "; ", e.obj_id,
                    e.sampling, e.icp_model.rows,
                    e.predicted_visits >= 0 ? (", " + std::to_string(int(std::lround(e.predicted_visits / 1e6))) + " M insert visits").c_str() : "");
      info += buf;
    }
    return info;
  }

  SceneOutput Run(const MethodScene& scene) override {
    SceneOutput out;
    const auto t0 = std::chrono::steady_clock::now();
    double match_ms = 0, icp_ms = 0, scene_ms = 0;
    cv::Mat pc = SceneCloud(scene, scene_ms, out.normals_ms);
    out.scene_points = pc.rows;
    for (Entry& e : entries_) {
      int k = 0;
      for (const auto& [obj, count] : scene.oracle_count)
        if (obj == e.obj_id) k = count;
      if (k <= 0 || pc.rows < 10) continue;
      std::vector<cv::ppf_match_3d::Pose3DPtr> results;
      auto t1 = std::chrono::steady_clock::now();
      e.detector->match(pc, results, s_.scene_sample_step, s_.scene_distance);
      match_ms += MsSince(t1);
      std::vector<cv::ppf_match_3d::Pose3DPtr> top(results.begin(), results.begin() + std::min<std::size_t>(results.size(), std::size_t(k)));
      if (top.empty()) continue;
      t1 = std::chrono::steady_clock::now();
      cv::ppf_match_3d::ICP icp(s_.icp_iterations, s_.icp_tolerance, s_.icp_rejection, s_.icp_levels);
      icp.registerModelToScene(e.icp_model, pc, top);
      icp_ms += MsSince(t1);
      for (const auto& r : top) {
        Estimate est;
        est.obj_id = e.obj_id;
        est.score = double(r->numVotes);
        Eigen::Matrix4d m;
        for (int i = 0; i < 4; ++i)
          for (int j = 0; j < 4; ++j) m(i, j) = r->pose(i, j);
        est.T_camera_object = OrthonormalizePose(Pose3d(m));
        out.estimates.push_back(est);
      }
    }
    out.detect_ms = MsSince(t0);
    out.stage_ms = {{"scene", scene_ms}, {"normals", out.normals_ms}, {"match", match_ms}, {"icp", icp_ms}, {"total", out.detect_ms}};
    std::cerr << "ppf: scene " << scene.scene_id << "/" << scene.im_id << ": " << pc.rows << " points, match " << match_ms
              << " ms, icp " << icp_ms << " ms, total " << out.detect_ms << " ms\n";
    return out;
  }

 private:
  struct Entry {
    int obj_id = 0;
    double diagonal_mm = 0;
    double sampling = 0;           // relativeSamplingStep used
    double predicted_visits = -1;  // PredictInsertVisits; -1 = not counted
    cv::Mat icp_model;
    std::unique_ptr<cv::ppf_match_3d::PPF3DDetector> detector;
  };

  // The ROI's points, as the sample loads its scene: from a depth image they
  // get normals from computeNormalsPC3d (6 neighbours, flipped towards the
  // camera at the origin); a cloud with normals is used as it is.
  cv::Mat SceneCloud(const MethodScene& scene, double& scene_ms, double& normals_ms) const {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<Vec3f> p, n;
    if (scene.input.cloud) {
      const PointCloud& c = *scene.input.cloud;
      for (std::size_t i = 0; i < c.size(); ++i)
        if (PointCloud::IsValid(c.positions[i]) && InsideRoi(c.positions[i], scene.roi) && c.HasNormals()) {
          p.push_back(c.positions[i]);
          n.push_back(c.normals[i]);
        }
      normals_ms = 0;
      scene_ms = MsSince(t0);
      return ToMat(p, n);
    }
    const DepthImage& depth = *scene.input.depth;
    const Mask roi = SelectRoi(depth, *scene.input.K, scene.roi);
    for (int v = 0; v < depth.height; ++v)
      for (int u = 0; u < depth.width; ++u)
        if (roi.at(u, v)) p.push_back(scene.input.K->Unproject(u, v, depth.at(u, v)));
    cv::Mat xyz(int(p.size()), 3, CV_32F);
    for (int i = 0; i < xyz.rows; ++i)
      for (int k = 0; k < 3; ++k) xyz.at<float>(i, k) = p[std::size_t(i)][k];
    scene_ms = MsSince(t0);
    const auto t1 = std::chrono::steady_clock::now();
    cv::Mat withNormals;
    if (xyz.rows > s_.normal_neighbours)
      cv::ppf_match_3d::computeNormalsPC3d(xyz, withNormals, s_.normal_neighbours, true, cv::Vec3f(0, 0, 0));
    else
      withNormals = cv::Mat(0, 6, CV_32F);
    normals_ms = MsSince(t1);
    return withNormals;
  }

  PpfSetting s_;
  std::vector<Entry> entries_;
};

}  // namespace

std::unique_ptr<Method> MakeOpenCvPpfMethod(const std::string& setting) {
  PpfSetting s;
  if (setting == "tuned" || setting == "0.05") {
    s.model_sampling = 0.04;       // TrainConfig::sampling_rel, when no candidate is counted
    s.model_sampling_candidates = {0.025, 0.04, 0.05, 0.07, 0.1};
    s.scene_sample_step = 1.0 / 5.0;
    s.cluster_position_rel = 0.1;  // DetectConfig::cluster.translation_diam
    s.cluster_rotation_deg = 30;   // DetectConfig::cluster.rotation_deg
    if (setting == "0.05") {
      // The model sampling fixed at OpenCV's default (PPF3DDetector()'s
      // relativeSamplingStep) instead of the one the training budget allows:
      // trainModel then takes minutes on a CAD part.
      s.model_sampling = 0.05;
      s.model_sampling_candidates.clear();
    }
  } else if (setting != "sample") {
    throw UsageError("unknown OpenCV PPF setting '" + setting + "' (use sample, tuned or 0.05)");
  }
  return std::make_unique<OpenCvPpfMethod>(s);
}
bool OpenCvPpfAvailable() { return true; }
#else
std::unique_ptr<Method> MakeOpenCvPpfMethod(const std::string&) { return nullptr; }
bool OpenCvPpfAvailable() { return false; }
#endif

}  // namespace binpick::bench

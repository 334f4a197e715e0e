// Peer: OpenCV contrib's cv::ppf_match_3d (Drost et al. 2010 as implemented in
// opencv_contrib/modules/surface_matching), built behind BINPICK_WITH_OPENCV_CONTRIB.
//
// Settings:
//  - "sample": exactly OpenCV's samples/cpp/ppf_load_match.cpp:
//      PPF3DDetector detector(0.025, 0.05); detector.trainModel(pc);
//      detector.match(pcTest, results, 1.0/40.0, 0.05);
//      ICP icp(100, 0.005f, 2.5f, 8); icp.registerModelToScene(pc, pcTest, top N results)
//  - "tuned": the scene sampled as densely as the detector's documentation
//    example (ppf_match_3d.hpp: match(pcTest, results, 1.0/5.0, 0.05)), i.e. 8x
//    more reference points than the sample (Drost 2010 also uses every 5th
//    point), with the same model sampling and ICP. This is one setting chosen
//    for recall from the documentation, not the result of a parameter search.
// Multiple instances: match() returns pose clusters ranked by votes; we take
// the top K (K = the oracle count of the scene, see MethodScene), refine them
// with ICP and return them in vote order.
#include <chrono>

#include "methods.hpp"

#ifdef BINPICK_HAVE_OPENCV_PPF
#include <opencv2/surface_matching.hpp>
#include <opencv2/surface_matching/ppf_helpers.hpp>

#include "core/error.hpp"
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
  int icp_iterations = 100;
  float icp_tolerance = 0.005f, icp_rejection = 2.5f;
  int icp_levels = 8;
  int normal_neighbours = 6;  // computeNormalsPC3d, as the surface_matching samples
};

// N x 6 CV_32F (x, y, z, nx, ny, nz), the layout ppf_match_3d expects.
cv::Mat ToMat(const std::vector<Vec3f>& p, const std::vector<Vec3f>& n) {
  cv::Mat m(int(p.size()), 6, CV_32F);
  for (int i = 0; i < m.rows; ++i) {
    float* r = m.ptr<float>(i);
    for (int k = 0; k < 3; ++k) r[k] = p[std::size_t(i)][k], r[3 + k] = n[std::size_t(i)][k];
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
      e.model = ModelCloud(o);
      e.detector = std::make_unique<cv::ppf_match_3d::PPF3DDetector>(s_.model_sampling, s_.model_distance);
      e.detector->trainModel(e.model);
      entries_.push_back(std::move(e));
    }
    return MsSince(t0);
  }

  SceneOutput Run(const MethodScene& scene) override {
    SceneOutput out;
    const auto t0 = std::chrono::steady_clock::now();
    cv::Mat pc = SceneCloud(scene, out.normals_ms);
    out.scene_points = pc.rows;
    for (Entry& e : entries_) {
      int k = 0;
      for (const auto& [obj, count] : scene.oracle_count)
        if (obj == e.obj_id) k = count;
      if (k <= 0 || pc.rows < 10) continue;
      std::vector<cv::ppf_match_3d::Pose3DPtr> results;
      e.detector->match(pc, results, s_.scene_sample_step, s_.scene_distance);
      std::vector<cv::ppf_match_3d::Pose3DPtr> top(results.begin(), results.begin() + std::min<std::size_t>(results.size(), std::size_t(k)));
      if (top.empty()) continue;
      cv::ppf_match_3d::ICP icp(s_.icp_iterations, s_.icp_tolerance, s_.icp_rejection, s_.icp_levels);
      icp.registerModelToScene(e.model, pc, top);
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
    return out;
  }

 private:
  struct Entry {
    int obj_id = 0;
    cv::Mat model;
    std::unique_ptr<cv::ppf_match_3d::PPF3DDetector> detector;
  };

  // The scene the sample would load: the ROI's points; from a depth image
  // they get normals from computeNormalsPC3d (6 neighbours, flipped towards
  // the camera at the origin), a cloud with normals is used as it is.
  cv::Mat SceneCloud(const MethodScene& scene, double& normals_ms) const {
    std::vector<Vec3f> p, n;
    if (scene.input.cloud) {
      const PointCloud& c = *scene.input.cloud;
      for (std::size_t i = 0; i < c.size(); ++i)
        if (PointCloud::IsValid(c.positions[i]) && InsideRoi(c.positions[i], scene.roi) && c.HasNormals()) {
          p.push_back(c.positions[i]);
          n.push_back(c.normals[i]);
        }
      normals_ms = 0;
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
    const auto t0 = std::chrono::steady_clock::now();
    cv::Mat withNormals;
    cv::ppf_match_3d::computeNormalsPC3d(xyz, withNormals, s_.normal_neighbours, true, cv::Vec3f(0, 0, 0));
    normals_ms = MsSince(t0);
    return withNormals;
  }

  PpfSetting s_;
  std::vector<Entry> entries_;
};

}  // namespace

std::unique_ptr<Method> MakeOpenCvPpfMethod(const std::string& setting) {
  PpfSetting s;
  if (setting == "tuned") {
    s.scene_sample_step = 1.0 / 5.0;
  } else if (setting != "sample") {
    throw UsageError("unknown OpenCV PPF setting '" + setting + "' (use sample or tuned)");
  }
  return std::make_unique<OpenCvPpfMethod>(s);
}
bool OpenCvPpfAvailable() { return true; }
#else
std::unique_ptr<Method> MakeOpenCvPpfMethod(const std::string&) { return nullptr; }
bool OpenCvPpfAvailable() { return false; }
#endif

}  // namespace binpick::bench

#pragma once
// The methods compared by binpick_compare, behind one small interface so that
// the worker process runs any of them the same way: Train once, then Run per
// scene. Latency is measured inside Run around the online work only (file
// loading and training excluded; training is timed separately).
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.hpp"
#include "core/image.hpp"
#include "core/mesh.hpp"
#include "core/point_cloud.hpp"
#include "core/types.hpp"
#include "detect/detect.hpp"
#include "io/bop.hpp"
#include "pick/bin.hpp"

namespace binpick::bench {

// One object to find: a CAD mesh (object frame, mm) or, for scanned models
// (UWA), a cloud with normals.
struct MethodObject {
  int obj_id = 0;
  std::string name;
  TriangleMesh mesh;
  PointCloud cloud;  // used when mesh has no faces
  // Symmetries the dataset's models_info.json lists for the object (BOP
  // convention); both empty = none stated. The simulated bins' built-in parts
  // list their exact ones.
  std::vector<Pose3d> symmetries_discrete;
  std::vector<BopContinuousSymmetry> symmetries_continuous;
};

// One scene as every method sees it: the same depth (or cloud), the same ROI.
struct MethodScene {
  int scene_id = 0, im_id = 0;
  DetectScene input;                 // depth + K, or a cloud with normals
  DetectRoi roi;                     // the bin box (sim) or none
  std::optional<BinModel> bin;       // known bin (sim) for pick planning
  bool detect_bin = false;           // no known bin: pick planning finds it in the depth
  double depth_noise_mm = 0;         // PickConfig::depth_noise_mm for this sensor (0 = PickConfig's default)
  // Instances to return per obj_id for peers that return a ranked list of
  // poses (the "oracle count": GT instances with visib_fract >= 0.5).
  std::vector<std::pair<int, int>> oracle_count;
};

struct Estimate {
  int obj_id = 0;
  double score = 0;
  Pose3d T_camera_object = Pose3d::Identity();
};

struct PlannedPick {
  Pose3d T_camera_object = Pose3d::Identity();  // the instance picked
  Pose3d T_camera_grasp = Pose3d::Identity();
};

struct SceneOutput {
  std::vector<Estimate> estimates;  // best first
  double detect_ms = 0;             // detection (normals + voting + ... + refinement)
  double pick_ms = 0;               // pick planning (binpick only; 0 for peers)
  double normals_ms = 0;            // part of detect_ms spent on scene normals (peers), -1 unknown
  int picks = -1;                   // feasible picks (binpick); -1 = not planned
  std::vector<PlannedPick> pick_list;  // the feasible picks, best first
  long scene_points = -1;           // points the method searched (after its ROI and sampling); -1 unknown
  std::vector<std::string> warnings;  // the method's own warnings, for the raw output
  std::vector<std::pair<std::string, double>> stage_ms;  // the method's own stage timings, when it reports them
};

class Method {
 public:
  virtual ~Method() = default;
  // Offline phase; returns the wall time in ms.
  virtual double Train(const std::vector<MethodObject>& objects) = 0;
  virtual SceneOutput Run(const MethodScene& scene) = 0;
  // Symmetries found in training, as BOP models_info entries (binpick only),
  // so that the evaluation of simulated parts can use them. JSON text per obj_id.
  virtual std::vector<std::pair<int, std::string>> SymmetriesJson() const { return {}; }
  // What training chose, for the report (e.g. OpenCV's sampling per object); empty when nothing to say.
  virtual std::string TrainInfo() const { return {}; }
};

// binpick: TrainFromMesh/TrainFromCloud, Detect, then PlanPicks (when a bin is known).
std::unique_ptr<Method> MakeBinpickMethod(int threads, bool fast = false);  // fast: WithFastSearch

// OpenCV contrib ppf_match_3d. "sample": the parameters of OpenCV's own
// samples/cpp/ppf_load_match.cpp; "tuned": see opencv_method.cpp.
// Returns nullptr when binpick_compare was built without BINPICK_WITH_OPENCV_CONTRIB.
std::unique_ptr<Method> MakeOpenCvPpfMethod(const std::string& setting);
bool OpenCvPpfAvailable();

}  // namespace binpick::bench

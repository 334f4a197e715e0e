#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>

#include "methods.hpp"
#include "model/symmetry.hpp"
#include "model/train.hpp"
#include "pick/pick.hpp"

namespace binpick::bench {
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

class BinpickMethod final : public Method {
 public:
  BinpickMethod(int threads, bool fast) : threads_(threads), fast_(fast) {}

  double Train(const std::vector<MethodObject>& objects) override {
    const auto t0 = std::chrono::steady_clock::now();
    TrainConfig tc;
    tc.threads = threads_;
    for (const MethodObject& o : objects) {
      // Listed symmetries are used as the CLI's --bop mode uses them.
      std::optional<Symmetries> declared;
      if (!o.symmetries_discrete.empty() || !o.symmetries_continuous.empty())
        declared = DeclaredSymmetries(o.symmetries_discrete, o.symmetries_continuous);
      models_.push_back(o.mesh.faces.empty() ? TrainFromCloud(o.cloud, tc, o.name, {}, declared)
                                             : TrainFromMesh(o.mesh, tc, o.name, {}, declared));
      obj_ids_.push_back(o.obj_id);
    }
    return MsSince(t0);
  }

  SceneOutput Run(const MethodScene& scene) override {
    std::vector<const PartModel*> models;
    for (const PartModel& m : models_) models.push_back(&m);
    DetectConfig dc;
    dc.threads = threads_;
    if (fast_) dc = WithFastSearch(dc);
    SceneOutput out;
    out.normals_ms = -1;
    auto t0 = std::chrono::steady_clock::now();
    const DetectResult found = Detect(scene.input, models, dc, scene.roi);
    out.detect_ms = MsSince(t0);
    out.scene_points = long(found.scene_points);
    out.warnings = found.warnings;
    const DetectTimings& t = found.timings;
    out.stage_ms = {{"preprocess", t.preprocess_ms}, {"voting", t.voting_ms},     {"clustering", t.clustering_ms},
                    {"verification", t.verification_ms}, {"icp", t.icp_ms}, {"conflicts", t.conflicts_ms},
                    {"near_symmetry", t.near_symmetry_ms}, {"support_height", t.support_height_ms},
                    {"plates", t.plates_ms}, {"total", t.total_ms}};
    if (scene.input.depth) {
      PickConfig pc;
      pc.bin = scene.bin;
      pc.detect_bin = scene.detect_bin;
      if (scene.depth_noise_mm > 0) pc.depth_noise_mm = scene.depth_noise_mm;
      pc.threads = threads_;
      t0 = std::chrono::steady_clock::now();
      const PickResult picks = PlanPicks(scene.input, models, found, pc);
      out.pick_ms = MsSince(t0);
      out.picks = int(picks.picks.size());
      for (const Pick& p : picks.picks) out.pick_list.push_back({p.T_camera_object, p.T_camera_grasp});
      for (const Rejection& x : picks.rejected)
        out.warnings.push_back("pick: instance " + std::to_string(x.instance) + " rejected: " + x.reason);
      out.warnings.insert(out.warnings.end(), picks.warnings.begin(), picks.warnings.end());
    }
    // Ranked as the BOP results of `binpick detect --bop`: by confidence.
    for (const Detection& d : found.instances)
      out.estimates.push_back({obj_ids_[std::size_t(d.model_index)], d.confidence, d.T_camera_object});
    std::stable_sort(out.estimates.begin(), out.estimates.end(),
                     [](const Estimate& a, const Estimate& b) { return a.score > b.score; });
    return out;
  }

  std::vector<std::pair<int, std::string>> SymmetriesJson() const override {
    std::vector<std::pair<int, std::string>> out;
    for (std::size_t i = 0; i < models_.size(); ++i) {
      nlohmann::json j;
      j["discrete"] = nlohmann::json::array();
      for (const Pose3d& T : models_[i].symmetries.discrete) {
        std::vector<double> m;
        for (int r = 0; r < 4; ++r)
          for (int c = 0; c < 4; ++c) m.push_back(T.matrix()(r, c));
        j["discrete"].push_back(m);
      }
      j["continuous"] = nlohmann::json::array();
      for (const ContinuousSymmetry& s : models_[i].symmetries.continuous)
        j["continuous"].push_back({{"axis", {s.axis.x(), s.axis.y(), s.axis.z()}},
                                   {"offset", {s.offset.x(), s.offset.y(), s.offset.z()}}});
      out.emplace_back(obj_ids_[i], j.dump());
    }
    return out;
  }

 private:
  int threads_;
  bool fast_;  // WithFastSearch (binpick-fast)
  std::vector<PartModel> models_;
  std::vector<int> obj_ids_;
};

}  // namespace

std::unique_ptr<Method> MakeBinpickMethod(int threads, bool fast) {
  return std::make_unique<BinpickMethod>(threads, fast);
}

}  // namespace binpick::bench

#pragma once
// The prepared scene as verification and refinement see it, whichever its
// kind: an organized depth image (projective association) or a cloud (a
// kd-tree over its samples). The stages after PrepareScene call these and
// never branch on the kind.
#include <optional>

#include "detect/refine.hpp"
#include "detect/verify.hpp"

namespace binpick {

class SceneView {
 public:
  // Borrows `prepared`, which must outlive the view; builds the cloud's
  // kd-tree. Const calls are thread-safe.
  explicit SceneView(const PreparedScene& prepared);
  SceneView(const SceneView&) = delete;
  SceneView& operator=(const SceneView&) = delete;

  VerifyResult Verify(const PartModel& model, const Pose3d& T_camera_object, const DetectConfig& config) const;
  IcpResult Refine(const PartModel& model, const Pose3d& T_camera_object, const DetectConfig& config) const;
  // The fit error of the pose as it stands (MeasureFit*).
  IcpResult MeasureFit(const PartModel& model, const Pose3d& T_camera_object, const DetectConfig& config) const;

  const PreparedScene& prepared() const { return prepared_; }
  const ScenePoints& samples() const { return prepared_.samples; }
  // The organized scene; nullptr for a cloud.
  const OrganizedScene* organized() const { return prepared_.organized ? &*prepared_.organized : nullptr; }
  // The kd-tree over the samples; nullptr for an organized scene.
  const SceneKdTree* tree() const { return tree_ ? &*tree_ : nullptr; }

 private:
  const PreparedScene& prepared_;
  std::optional<SceneKdTree> tree_;
};

}  // namespace binpick

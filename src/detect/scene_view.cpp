#include "detect/scene_view.hpp"

namespace binpick {

SceneView::SceneView(const PreparedScene& prepared) : prepared_(prepared) {
  if (!prepared_.organized) tree_.emplace(prepared_.samples.positions);
}

VerifyResult SceneView::Verify(const PartModel& model, const Pose3d& T_camera_object, const DetectConfig& config) const {
  return prepared_.organized ? VerifyOrganized(*prepared_.organized, model, T_camera_object, config)
                             : VerifyCloud(prepared_.samples, *tree_, model, T_camera_object, config);
}

IcpResult SceneView::Refine(const PartModel& model, const Pose3d& T_camera_object, const DetectConfig& config) const {
  return prepared_.organized ? RefineIcpOrganized(*prepared_.organized, model, T_camera_object, config)
                             : RefineIcpCloud(prepared_.samples, *tree_, model, T_camera_object, config);
}

IcpResult SceneView::MeasureFit(const PartModel& model, const Pose3d& T_camera_object, const DetectConfig& config) const {
  return prepared_.organized ? MeasureFitOrganized(*prepared_.organized, model, T_camera_object, config)
                             : MeasureFitCloud(prepared_.samples, *tree_, model, T_camera_object, config);
}

}  // namespace binpick

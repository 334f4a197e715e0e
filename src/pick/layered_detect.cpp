// The layered and whole-bin searches wired to the detector (detect/detect.hpp).
#include "detect/detect.hpp"
#include "pick/pick.hpp"

namespace binpick {

PickResult LayeredSearch(const DetectScene& scene, const std::vector<const PartModel*>& models,
                         const DetectConfig& detect_config, const PickConfig& pick_config) {
  return LayeredSearch(scene, models, DetectFn([&](const DetectRoi& roi) { return Detect(scene, models, detect_config, roi); }),
                       pick_config);
}

PickResult FullSearch(const DetectScene& scene, const std::vector<const PartModel*>& models,
                      const DetectConfig& detect_config, const PickConfig& pick_config) {
  return FullSearch(scene, models, DetectFn([&](const DetectRoi& roi) { return Detect(scene, models, detect_config, roi); }),
                    pick_config);
}

int ChooseBinHoldingTheParts(const DetectScene& scene, const std::vector<const PartModel*>& models,
                             const DetectConfig& detect_config, const PickConfig& pick_config,
                             const std::vector<BinModel>& bins, std::vector<double>* explained) {
  return ChooseBinHoldingTheParts(scene, models,
                                  DetectFn([&](const DetectRoi& roi) { return Detect(scene, models, detect_config, roi); }),
                                  pick_config, bins, explained);
}

}  // namespace binpick

// The layered and whole-bin searches wired to the detector (detect/detect.hpp).
#include <algorithm>

#include "detect/detect.hpp"
#include "pick/pick.hpp"

namespace binpick {
namespace {

// Detect in a region, with the noise the search measured (or was given).
DetectFn DetectWith(const DetectScene& scene, const std::vector<const PartModel*>& models, const DetectConfig& config) {
  return [&scene, &models, &config](const DetectRoi& roi, double depth_noise_mm) {
    DetectConfig c = config;
    if (c.depth_noise_mm < 0) c.depth_noise_mm = std::max(0.0, depth_noise_mm);
    return Detect(scene, models, c, roi);
  };
}

}  // namespace

PickResult LayeredSearch(const DetectScene& scene, const std::vector<const PartModel*>& models,
                         const DetectConfig& detect_config, const PickConfig& pick_config) {
  return LayeredSearch(scene, models, DetectWith(scene, models, detect_config),
                       pick_config);
}

PickResult FullSearch(const DetectScene& scene, const std::vector<const PartModel*>& models,
                      const DetectConfig& detect_config, const PickConfig& pick_config) {
  return FullSearch(scene, models, DetectWith(scene, models, detect_config),
                    pick_config);
}

BinSearchResult DetectInBin(const DetectScene& scene, const std::vector<const PartModel*>& models,
                            const DetectConfig& detect_config, const PickConfig& pick_config) {
  return DetectInBin(scene, models, DetectWith(scene, models, detect_config), pick_config);
}

int ChooseBinHoldingTheParts(const DetectScene& scene, const std::vector<const PartModel*>& models,
                             const DetectConfig& detect_config, const PickConfig& pick_config,
                             const std::vector<BinModel>& bins, std::vector<double>* explained) {
  return ChooseBinHoldingTheParts(scene, models,
                                  DetectWith(scene, models, detect_config),
                                  pick_config, bins, explained);
}

}  // namespace binpick

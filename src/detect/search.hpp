#pragma once
// Stages 2-6 of detection for one model over a set of scene samples:
//   Vote -> Cluster -> Screen -> Refine -> Verify -> conflict rank,
// and the input of the second pass: the samples no instance explains.
#include <optional>
#include <vector>

#include "detect/conflicts.hpp"
#include "detect/planes.hpp"
#include "detect/scene_view.hpp"
#include "detect/support_height.hpp"

namespace binpick {

// The verified candidates of one model (model_index into Detect's models)
// found on `samples`: voted on them (resampled at the model's own voting
// step when that is coarser than step_mm), the best config.cluster.max_hypotheses clusters
// verified as they stand, those ScreenClusters keeps refined and verified
// again (the ICP result is discarded for the clustered pose when it lowers the
// score), a pose reaching below `support` by more than
// config.refine.max_floor_penetration_diam x the diameter scored 0, and each one at
// config.min_score ranked for the conflicts (NetExplained at half the
// tolerance, without the pixel neighbourhood). Timings are added per stage.
std::vector<Candidate> SearchModel(const SceneView& scene, const PartModel& model, int model_index,
                                   const ScenePoints& samples, double step_mm, const std::optional<Floor3d>& support,
                                   const DetectConfig& config,
                                   DetectTimings& timings);

// The scene samples that no instance explains, those of `kept_out` (the
// planes kept out of the voting) left out as for the voting: on depth images
// those outside the cells the instances claim (VerifyOrganized), grown by
// second_pass.grow_cells (a part's rim explains less than its faces); on
// clouds those the instances do not claim.
ScenePoints UnexplainedSamples(const SceneView& scene, const std::optional<SupportPlane>& kept_out,
                               const std::vector<Detection>& instances, const std::vector<const PartModel*>& models,
                               const DetectConfig& config);

}  // namespace binpick

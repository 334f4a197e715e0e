#pragma once
// The summary of a trained part model, shared by `binpick train` and `binpick info`.
#include <string>

#include <nlohmann/json.hpp>

#include "model/part_model.hpp"

namespace binpick::cli {

// Points, pairs and memory; symmetries; grasps; warnings; training time when
// known. Text on stdout, or one JSON object when `json`. Returns kExitOk.
int PrintModelSummary(const PartModel& model, const std::string& path, bool json);

// The same summary as a JSON object (also used for `--json`).
nlohmann::json ModelSummaryJson(const PartModel& model, const std::string& path);

}  // namespace binpick::cli

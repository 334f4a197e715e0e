#pragma once
// The models of a BOP dataset's objects for `detect --bop` and `pick --bop`:
// trained from DIR/models/obj_NNNNNN.ply with the symmetries DIR/models/
// models_info.json declares, cached as .bpm files beside the output.
#include <filesystem>
#include <map>
#include <string>

#include "io/bop.hpp"
#include "model/part_model.hpp"

namespace binpick::cli {

// Loads `cache_dir`/obj_NNNNNN.bpm when it holds a readable model with the
// declared symmetries (`info` may lack the object: nothing declared, any cached
// model is taken); else trains (progress bar on stderr) and writes the cache.
PartModel BopObjectModel(const std::string& bop_dir, int obj_id, const std::map<int, BopModelInfo>& info,
                         const std::filesystem::path& cache_dir, int threads);

// DIR/models/models_info.json when it exists, else an empty map.
std::map<int, BopModelInfo> ReadModelsInfoIfPresent(const std::string& bop_dir);

}  // namespace binpick::cli

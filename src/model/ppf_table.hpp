#pragma once
// The global model description of Drost et al. 2010 §3.2: every ordered sample
// pair (m_r, m_i), r != i, hashed by its quantised point pair feature, stored
// as a flat CSR table (model/part_model.hpp: PpfTable).
#include <cstdint>
#include <vector>

#include "core/point_cloud.hpp"
#include "model/part_model.hpp"

namespace binpick {

struct PpfBuildConfig {
  PpfQuantizer quantizer;
  // When non-empty: per-sample view bitsets (model/views.hpp VisibilityBits);
  // a pair is kept only if both points are visible in at least one common view
  // (Hinterstoisser et al. 2016 §3.1: pairs never seen together cannot vote).
  const std::vector<std::uint64_t>* visibility = nullptr;
  std::size_t visibility_words = 0;
  // When non-empty (one flag per sample): only the flagged samples are
  // reference points m_r; every sample is still a second point m_i
  // (SymmetryReferenceMask: one reference per orbit of a symmetric part).
  const std::vector<std::uint8_t>* references = nullptr;
  int threads = 0;
};

// samples: positions (mm) and unit outward normals. Entries are ordered by key,
// then model_point, then alpha_model, so the table is identical for any thread count.
PpfTable BuildPpfTable(const PointCloud& samples, const PpfBuildConfig& config);

}  // namespace binpick

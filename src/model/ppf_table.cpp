#include "model/ppf_table.hpp"

#include <algorithm>

#include "core/parallel.hpp"

namespace binpick {
namespace {

bool CoVisible(const PpfBuildConfig& c, std::size_t r, std::size_t i) {
  const std::uint64_t* a = c.visibility->data() + r * c.visibility_words;
  const std::uint64_t* b = c.visibility->data() + i * c.visibility_words;
  for (std::size_t w = 0; w < c.visibility_words; ++w)
    if (a[w] & b[w]) return true;
  return false;
}

struct KeyedAlpha {
  std::uint32_t key;
  float alpha;
};

}  // namespace

PpfTable BuildPpfTable(const PointCloud& samples, const PpfBuildConfig& config) {
  PpfTable table;
  table.quantizer = config.quantizer;
  const std::uint32_t key_count = config.quantizer.KeyCount();
  table.offsets.assign(std::size_t(key_count) + 1, 0);
  const std::size_t n = samples.size();
  if (n < 2 || !samples.HasNormals()) return table;
  const bool all_references = config.references == nullptr || config.references->size() != n;
  const bool filter = config.visibility != nullptr && config.visibility_words > 0 &&
                      config.visibility->size() >= n * config.visibility_words;

  // Pass 1, parallel over reference points: the (key, alpha) of every kept pair,
  // grouped by reference point. Each r writes only its own list.
  std::vector<std::vector<KeyedAlpha>> per_reference(n);
  ParallelFor(n, config.threads, [&](std::size_t r) {
    const Vec3f& pr = samples.positions[r];
    const Vec3f& nr = samples.normals[r];
    const Pose3f T_align = AlignToXAxis(pr, nr);
    std::vector<KeyedAlpha>& out = per_reference[r];
    if (!all_references && !(*config.references)[r]) return;
    for (std::size_t i = 0; i < n; ++i) {
      if (i == r) continue;
      if (filter && !CoVisible(config, r, i)) continue;
      const std::uint32_t key = config.quantizer.Key(ComputePpf(pr, nr, samples.positions[i], samples.normals[i]));
      if (key == UINT32_MAX) continue;
      out.push_back({key, PlaneAngle(T_align, samples.positions[i])});
    }
  }, 8);

  // Pass 2: counting sort by key, visiting reference points in index order, so
  // each key's run is ordered by model_point; then alpha within each (key, r).
  for (const auto& list : per_reference)
    for (const KeyedAlpha& e : list) ++table.offsets[std::size_t(e.key) + 1];
  for (std::size_t k = 0; k < key_count; ++k) table.offsets[k + 1] += table.offsets[k];
  table.entries.resize(table.offsets.back());
  std::vector<std::uint32_t> cursor(table.offsets.begin(), table.offsets.end() - 1);
  for (std::size_t r = 0; r < n; ++r) {
    for (const KeyedAlpha& e : per_reference[r]) table.entries[cursor[e.key]++] = {std::uint32_t(r), e.alpha};
    std::vector<KeyedAlpha>().swap(per_reference[r]);
  }
  ParallelFor(key_count, config.threads, [&](std::size_t k) {
    std::sort(table.entries.begin() + table.offsets[k], table.entries.begin() + table.offsets[k + 1],
              [](const PpfEntry& a, const PpfEntry& b) {
                return a.model_point != b.model_point ? a.model_point < b.model_point : a.alpha_model < b.alpha_model;
              });
  }, 4096);
  return table;
}

}  // namespace binpick

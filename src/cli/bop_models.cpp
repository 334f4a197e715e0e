#include "cli/bop_models.hpp"

#include <cstdint>
#include <cstdio>
#include <optional>

#include "cli/common.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/mesh_io.hpp"
#include "io/model_file.hpp"
#include "model/symmetry.hpp"
#include "model/train.hpp"

namespace binpick::cli {
namespace {

namespace fs = std::filesystem;

bool SamePoses(const std::vector<Pose3d>& a, const std::vector<Pose3d>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!a[i].matrix().isApprox(b[i].matrix(), 1e-6)) return false;
  return true;
}

bool SameSymmetries(const Symmetries& a, const Symmetries& b) {
  if (!SamePoses(a.discrete, b.discrete) || a.continuous.size() != b.continuous.size()) return false;
  for (std::size_t i = 0; i < a.continuous.size(); ++i)
    if (!a.continuous[i].axis.isApprox(b.continuous[i].axis, 1e-6) ||
        (a.continuous[i].offset - b.continuous[i].offset).norm() > 1e-6)
      return false;
  return true;
}

}  // namespace

std::map<int, BopModelInfo> ReadModelsInfoIfPresent(const std::string& bop_dir) {
  const fs::path path = fs::path(bop_dir) / "models" / "models_info.json";
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return {};
  return io::ReadModelsInfo(path.string());
}

PartModel BopObjectModel(const std::string& bop_dir, int obj_id, const std::map<int, BopModelInfo>& info,
                         const fs::path& cache_dir, int threads) {
  char name[32];
  std::snprintf(name, sizeof(name), "obj_%06d", obj_id);
  std::optional<Symmetries> declared;
  // Only an entry that lists symmetries declares them. One without lists means
  // "asymmetric" in BOP's own datasets but "not stated" in the simulator's
  // files for user meshes and in hand-written ones: training detects then.
  if (const auto it = info.find(obj_id);
      it != info.end() && (!it->second.symmetries_discrete.empty() || !it->second.symmetries_continuous.empty()))
    declared = DeclaredSymmetries(it->second.symmetries_discrete, it->second.symmetries_continuous);
  // Keyed by the mesh's bytes too: a cache folder reused for another dataset
  // must not hand back another part's model under the same object id.
  const std::string mesh_path = io::BopModelPath(bop_dir, obj_id);
  std::uint64_t h = 1469598103934665603ULL;  // FNV-1a
  for (const unsigned char c : io::ReadFileBytes(mesh_path)) h = (h ^ c) * 1099511628211ULL;
  char key[24];
  std::snprintf(key, sizeof key, "-%016llx", static_cast<unsigned long long>(h));
  const fs::path bpm = cache_dir / (std::string(name) + key + ".bpm");
  if (fs::exists(bpm)) {
    try {
      PartModel cached = io::ReadModel(bpm.string());
      if (!declared || SameSymmetries(cached.symmetries, *declared)) {
        LogInfo("loaded cached model " + bpm.string());
        return cached;
      }
      LogInfo("retraining " + bpm.string() + ": its symmetries differ from models_info.json's");
    } catch (const InputError& e) {
      LogWarn(std::string("retraining: ") + e.what());
    }
  }
  TrainConfig tc;
  tc.threads = threads;
  ProgressBar bar(std::string("train ") + name);
  PartModel model = TrainFromMesh(io::ReadMesh(mesh_path), tc, name, bar.AsCallback(), declared);
  for (const std::string& w : model.warnings) LogWarn(mesh_path + ": " + w);
  io::WriteModel(bpm.string(), model);
  return model;
}

}  // namespace binpick::cli

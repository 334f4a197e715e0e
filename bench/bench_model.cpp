// Training time per part: the built-in parts (when binpick::sim is built) and
// the LM-O models under /work/shared/data/lmo/models when present.
//   cmake -S . -B build-bench -DBINPICK_BUILD_BENCH=ON && cmake --build build-bench --target bench_model
//   build-bench/bin/bench_model --benchmark_min_time=1x   (peak memory: /usr/bin/time -v binpick train ...)
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include "io/mesh_io.hpp"
#include "io/model_file.hpp"
#include "model/train.hpp"
#if __has_include("sim/parts.hpp")
#include "sim/parts.hpp"
#define BENCH_HAS_SIM 1
#endif

namespace {

using namespace binpick;

void RunTraining(benchmark::State& state, const TriangleMesh& mesh, const std::string& name) {
  TrainConfig config;
  config.threads = int(state.range(0));
  PartModel model;
  for (auto _ : state) {
    model = TrainFromMesh(mesh, config, name);
    benchmark::DoNotOptimize(model.ppf.entries.data());
  }
  state.counters["points"] = double(model.samples.size());
  state.counters["pairs"] = double(model.ppf.entries.size());
  state.counters["ppf_MiB"] = double(model.ppf.MemoryBytes()) / (1024.0 * 1024.0);
  state.counters["file_MiB"] = double(io::SerializeModel(model).size()) / (1024.0 * 1024.0);
  state.counters["sym_discrete"] = double(model.symmetries.discrete.size());
  state.counters["sym_continuous"] = double(model.symmetries.continuous.size());
  state.counters["suction"] = double(model.grasps.suction.size());
  state.counters["parallel"] = double(model.grasps.parallel.size());
}

void RegisterAll() {
#ifdef BENCH_HAS_SIM
  for (const auto& part : sim::BuiltinParts()) {
    const std::string name = part.name;
    benchmark::RegisterBenchmark(("train/builtin/" + name).c_str(), [name](benchmark::State& s) {
      RunTraining(s, sim::MakeBuiltinPart(name), name);
    })->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();
  }
#endif
  const std::filesystem::path lmo = "/work/shared/data/lmo/models";
  if (!std::filesystem::is_directory(lmo)) return;
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(lmo))
    if (e.path().extension() == ".ply") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    const std::string path = f.string(), name = f.stem().string();
    benchmark::RegisterBenchmark(("train/lmo/" + name).c_str(), [path, name](benchmark::State& s) {
      RunTraining(s, io::ReadMesh(path), name);
    })->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
  }
}

}  // namespace

int main(int argc, char** argv) {
  RegisterAll();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

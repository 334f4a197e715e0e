// Simulator throughput: physics (drop and settle 30 parts) and rendering
// (depth only, and the full per-scene ground truth: depth, gray, full and
// visible masks of every instance) at 640x480 and 1944x1200, plus the noise model.
// Run: build with -DBINPICK_BUILD_BENCH=ON, then bin/bench_sim.
#include <benchmark/benchmark.h>

#include "core/render.hpp"
#include "sim/simulate.hpp"

namespace {
using namespace binpick;
using namespace binpick::sim;

SimConfig Thirty(const std::string& part, std::uint64_t seed) {
  SimConfig c;
  c.parts.push_back({BuiltinSimPart(part), 30});
  c.seed = seed;
  return c;
}

const SimBin& SettledBin() {
  static const SimBin bin = SimulateBin(Thirty("bracket", 1));
  return bin;
}

void BM_Physics30(benchmark::State& state, const std::string& part) {
  std::uint64_t seed = 1;
  for (auto _ : state) {
    SimBin b = SimulateBin(Thirty(part, seed++));
    benchmark::DoNotOptimize(b.instances.data());
  }
  state.counters["scenes/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_Physics30, bracket, std::string("bracket"))->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK_CAPTURE(BM_Physics30, ring, std::string("ring"))->Unit(benchmark::kMillisecond)->Iterations(5);

Pose3d CameraFor(const CameraPreset& p) {
  std::mt19937_64 rng(1);
  return TopDownCameraPose(p.mounting_distance_mm, 0, rng).inverse();
}

void BM_RenderDepth(benchmark::State& state, const std::string& preset) {
  const SimBin& bin = SettledBin();
  const CameraPreset p = FindCameraPreset(preset);
  const Pose3d T = CameraFor(p);
  std::vector<RenderInstance> inst;
  for (const auto& s : bin.instances) inst.push_back({&bin.types[s.type].mesh, T * s.T_world_object});
  inst.push_back({&bin.bin_mesh, T});
  for (auto _ : state) {
    RenderOutput r = RenderDepth(inst, p.K, {}, int(state.range(0)));
    benchmark::DoNotOptimize(r.depth.data.data());
  }
  state.counters["scenes/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_RenderDepth, kinect_640x480, std::string("kinect-640x480"))->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderDepth, zivid_1944x1200, std::string("zivid-1944x1200"))->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_RenderSceneGt(benchmark::State& state, const std::string& preset) {
  const SimBin& bin = SettledBin();
  const CameraPreset p = FindCameraPreset(preset);
  const Pose3d T = CameraFor(p);
  SceneImageConfig cfg;
  cfg.threads = int(state.range(0));
  for (auto _ : state) {
    SceneImage s = RenderSceneImage(bin, T, p.K, cfg);
    benchmark::DoNotOptimize(s.depth.data.data());
  }
  state.counters["scenes/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_RenderSceneGt, kinect_640x480, std::string("kinect-640x480"))->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderSceneGt, zivid_1944x1200, std::string("zivid-1944x1200"))->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_Noise(benchmark::State& state, const std::string& preset) {
  const CameraPreset p = FindCameraPreset(preset);
  const SceneImage s = RenderSceneImage(SettledBin(), CameraFor(p), p.K);
  std::mt19937_64 rng(1);
  for (auto _ : state) {
    DepthImage d = ApplySensorNoise(s.depth, s.normals, p.K, p.noise, rng);
    benchmark::DoNotOptimize(d.data.data());
  }
}
BENCHMARK_CAPTURE(BM_Noise, kinect_640x480, std::string("kinect-640x480"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Noise, zivid_1944x1200, std::string("zivid-1944x1200"))->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

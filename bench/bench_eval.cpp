// Cost of the BOP pose errors per estimate (one GT), on a 640x480 camera and a
// subdivided box of 2,646 vertices / 4,800 triangles seen at 700 mm.
// Run: bench_eval --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include "../tests/eval/eval_test_util.hpp"
#include "eval/bop_eval.hpp"
#include "eval/pose_error.hpp"

namespace {

using namespace binpick;
using namespace binpick::eval;

struct Fixture {
  TriangleMesh mesh = testing::MakeBox(120, 80, 60, 20);
  CameraIntrinsics K;
  Pose3d T_gt = testing::MakePose(Vec3d(1, 2, 3), 0.6, Vec3d(20, -10, 700));
  Pose3d T_est = T_gt * testing::MakePose(Vec3d(0, 1, 1), 0.08, Vec3d(4, -3, 6));
  DepthImage scene;
  double diameter = Diameter(mesh.vertices);
  Fixture() {
    K.fx = 572.4;
    K.fy = 573.6;
    K.cx = 325.3;
    K.cy = 242.0;
    K.width = 640;
    K.height = 480;
    scene = RenderModelDepth(mesh, T_gt, K);
  }
};

const Fixture& F() {
  static const Fixture f;
  return f;
}

// What EvaluateBop does per estimate for VSD: one render of the estimate (the
// GT render is shared by all estimates) and the VSD over 10 taus.
void BM_VsdPerEstimate(benchmark::State& state) {
  const Fixture& f = F();
  const DepthImage depth_gt = RenderModelDepth(f.mesh, f.T_gt, f.K);
  VsdParams p;
  p.taus = ThresholdRange(0.05, 0.5, 0.05);
  p.diameter_mm = f.diameter;
  for (auto _ : state) {
    const DepthImage depth_est = RenderModelDepth(f.mesh, f.T_est, f.K);
    benchmark::DoNotOptimize(VsdFromRenders(f.scene, depth_est, depth_gt, f.K, p));
  }
}

void BM_MssdContinuousSymmetry(benchmark::State& state) {
  const Fixture& f = F();
  BopModelInfo info;
  info.diameter = f.diameter;
  info.symmetries_continuous.push_back({Vec3d::UnitZ(), Vec3d::Zero()});
  const auto syms = SymmetryTransformations(info);  // 315 rotations
  for (auto _ : state) benchmark::DoNotOptimize(Mssd(f.T_est, f.T_gt, f.mesh.vertices, syms));
}

void BM_Mspd(benchmark::State& state) {
  const Fixture& f = F();
  const auto syms = SymmetryTransformations(BopModelInfo{});
  for (auto _ : state) benchmark::DoNotOptimize(Mspd(f.T_est, f.T_gt, f.K, f.mesh.vertices, syms));
}

void BM_Adi(benchmark::State& state) {
  const Fixture& f = F();
  for (auto _ : state) benchmark::DoNotOptimize(Adi(f.T_est, f.T_gt, f.mesh.vertices));
}

// What EvaluateBop does: the object-frame tree is built once per object.
void BM_AdiIndexed(benchmark::State& state) {
  const Fixture& f = F();
  const ModelPointIndex index(f.mesh.vertices);
  for (auto _ : state) benchmark::DoNotOptimize(index.Adi(f.T_est, f.T_gt));
}

}  // namespace

BENCHMARK(BM_VsdPerEstimate)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MssdContinuousSymmetry)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Mspd)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Adi)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_AdiIndexed)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();

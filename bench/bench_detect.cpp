// Detection on simulated bins: latency (Google Benchmark timing) and the
// accuracy counters recall / precision for one part type; and each stage on
// its own (BM_Stage*: preprocessing, normals, voxel subsampling, voting,
// clustering, one verification, one ICP) on a 30-bracket bin.
//
//   bench_detect [--benchmark_filter=bracket]   (env BINPICK_BENCH_PARTS=30 sets the parts per bin,
//                                                BINPICK_BENCH_ITERS=6 the timed calls per part;
//                                                BINPICK_BENCH_STRIDE, _KEY_CAP override
//                                                DetectConfig::vote.reference_stride / vote.max_key_entries)
// CPU time is the whole process's (all detection threads); voting_ms is the
// mean voting stage wall time per timed call.
//
// Scene: sim::SimulateBin (Bullet-settled pile, seed fixed), Kinect-640x480
// preset with its sensor noise, camera 1000 mm above the floor, top-down.
// ROI: the bin's inside, from 3 mm above the floor. Recall: instances with
// visib_fract >= 0.5 matched by a detection with ADI <= 0.1 * diameter
// (ADI over the model samples: symmetry-aware). Precision: detections
// within ADI 0.1 d of any ground-truth instance / all detections.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>

#include "core/memory.hpp"
#include "detect/cluster.hpp"
#include "detect/detect.hpp"
#include "detect/refine.hpp"
#include "detect/verify.hpp"
#include "detect/vote.hpp"
#include "sim_bin_scene.hpp"
#include "model/train.hpp"
#include "sim/camera_presets.hpp"
#include "sim/noise.hpp"
#include "sim/parts.hpp"
#include "sim/simulate.hpp"
#include "model/symmetry.hpp"

namespace binpick {
namespace {

struct BenchScene {
  PartModel model;
  DetectScene scene;
  DetectRoi roi;
  std::vector<Pose3d> gt;
  std::vector<double> visib;
};

double Adi(const PartModel& m, const Pose3d& A, const Pose3d& B) {
  double sum = 0;
  std::vector<Vec3d> b;
  for (const Vec3f& p : m.samples.positions) b.push_back(B * p.cast<double>());
  for (const Vec3f& p : m.samples.positions) {
    const Vec3d a = A * p.cast<double>();
    double best = 1e30;
    for (const Vec3d& q : b) best = std::min(best, (a - q).squaredNorm());
    sum += std::sqrt(best);
  }
  return sum / double(m.samples.size());
}

const BenchScene& Scene(const std::string& part, int scene_seed) {
  static std::map<std::pair<std::string, int>, std::unique_ptr<BenchScene>> cache;
  auto& s = cache[{part, scene_seed}];
  if (s) return *s;
  s = std::make_unique<BenchScene>();
  const char* env = std::getenv("BINPICK_BENCH_PARTS");
  const int count = env ? std::atoi(env) : 30;
  TrainConfig tc;
  tc.threads = 2;
  const sim::PartSymmetries known = sim::BuiltinSymmetries(part);
  s->model = TrainFromMesh(sim::MakeBuiltinPart(part), tc, part, {}, DeclaredSymmetries(known.discrete, known.continuous));
  bench::SimBinScene b = bench::MakeSimBinScene(part, count, std::uint64_t(scene_seed));
  s->scene = std::move(b.scene);
  s->roi = b.roi;
  s->gt = std::move(b.T_camera_gt);
  s->visib = std::move(b.visib_fract);
  return *s;
}

int TimedIterations() {
  const char* env = std::getenv("BINPICK_BENCH_ITERS");
  return env ? std::max(1, std::atoi(env)) : 6;
}

void BM_DetectBin(benchmark::State& state, const std::string& part) {
  const int seeds = 3;
  double recall_hit = 0, recall_total = 0, prec_hit = 0, prec_total = 0;
  for (int seed = 1; seed <= seeds; ++seed) Scene(part, seed);  // build outside timing
  int k = 0;
  double voting_ms = 0;
  DetectConfig config;
  config.threads = 2;
  // Experiment overrides (defaults: DetectConfig's).
  if (const char* e = std::getenv("BINPICK_BENCH_STRIDE")) config.vote.reference_stride = std::atoi(e);
  if (const char* e = std::getenv("BINPICK_BENCH_KEY_CAP")) config.vote.max_key_entries = std::atoi(e);
  for (auto _ : state) {
    const BenchScene& s = Scene(part, 1 + (k++ % seeds));
    DetectResult r = Detect(s.scene, {&s.model}, config, s.roi);
    voting_ms += r.timings.voting_ms;
    benchmark::DoNotOptimize(r);
  }
  for (int seed = 1; seed <= seeds; ++seed) {
    const BenchScene& s = Scene(part, seed);
    const DetectResult r = Detect(s.scene, {&s.model}, config, s.roi);
    const double thr = 0.1 * s.model.diameter;
    for (std::size_t g = 0; g < s.gt.size(); ++g) {
      if (s.visib[g] < 0.5) continue;
      recall_total += 1;
      for (const Detection& d : r.instances)
        if (Adi(s.model, d.T_camera_object, s.gt[g]) <= thr) {
          recall_hit += 1;
          break;
        }
    }
    for (const Detection& d : r.instances) {
      prec_total += 1;
      for (const Pose3d& T : s.gt)
        if (Adi(s.model, d.T_camera_object, T) <= thr) {
          prec_hit += 1;
          break;
        }
    }
  }
  state.counters["recall_visib50"] = recall_total > 0 ? recall_hit / recall_total : 0;
  state.counters["precision"] = prec_total > 0 ? prec_hit / prec_total : 0;
  state.counters["gt_visib50"] = recall_total / seeds;
  state.counters["detections"] = prec_total / seeds;
  state.counters["voting_ms"] = state.iterations() > 0 ? voting_ms / double(state.iterations()) : 0;
}

// ---- The stages on their own (bracket, 30 parts, seed 1; default config, 2 threads) ----

struct StageInputs {
  DetectConfig config;
  PreparedScene prepared;
  std::vector<PoseHypothesis> hyps;
  std::vector<PoseCluster> clusters;
  std::vector<Vec3f> roi_points, roi_normals;
};

const StageInputs& Stages() {
  static std::unique_ptr<StageInputs> in;
  if (in) return *in;
  in = std::make_unique<StageInputs>();
  const BenchScene& s = Scene("bracket", 1);
  in->config.threads = 2;
  in->prepared = PrepareScene(s.scene, s.roi, s.model.sampling_step, in->config);
  in->hyps = VotePairs(in->prepared.samples, s.model, in->config);
  in->clusters = ClusterPoses(in->hyps, s.model, in->config);
  if (int(in->clusters.size()) > in->config.cluster.max_hypotheses) in->clusters.resize(std::size_t(in->config.cluster.max_hypotheses));
  const OrganizedScene& o = *in->prepared.organized;
  for (std::size_t i = 0; i < o.roi.data.size(); ++i)
    if (o.roi.data[i] && std::isfinite(o.normals.data[i].x())) {
      in->roi_points.push_back(o.points.data[i]);
      in->roi_normals.push_back(o.normals.data[i]);
    }
  return *in;
}

// Back-projection, organized normals and voxel subsampling of the ROI (PrepareScene).
void BM_StagePreprocess(benchmark::State& state) {
  const BenchScene& s = Scene("bracket", 1);
  const StageInputs& in = Stages();
  for (auto _ : state) benchmark::DoNotOptimize(PrepareScene(s.scene, s.roi, s.model.sampling_step, in.config));
}
// Per-pixel normals alone (4 cross products at one sampling step, jump test).
void BM_StageNormals(benchmark::State& state) {
  const BenchScene& s = Scene("bracket", 1);
  const StageInputs& in = Stages();
  const OrganizedScene& o = *in.prepared.organized;
  Image<Vec3f> normals;
  Mask edge;
  for (auto _ : state) {
    EstimateOrganizedNormals(o.points, o.roi, o.K, in.config.scene.normal_radius_rel * s.model.sampling_step,
                             in.config.scene.depth_jump_rel, normals, edge);
    benchmark::DoNotOptimize(normals.data.data());
  }
}
void BM_StageVoxelSubsample(benchmark::State& state) {
  const BenchScene& s = Scene("bracket", 1);
  const StageInputs& in = Stages();
  for (auto _ : state)
    benchmark::DoNotOptimize(VoxelSubsample(in.roi_points, in.roi_normals, {}, s.model.sampling_step,
                                            in.config.scene.voxel_normal_split_deg));
  state.counters["points"] = double(in.roi_points.size());
}
void BM_StageVoting(benchmark::State& state) {
  const BenchScene& s = Scene("bracket", 1);
  const StageInputs& in = Stages();
  VoteStats st;
  for (auto _ : state) benchmark::DoNotOptimize(VotePairs(in.prepared.samples, s.model, in.config, &st));
  state.counters["pairs_M"] = double(st.pairs) * 1e-6;
  state.counters["votes_M"] = double(st.votes) * 1e-6;
}
void BM_StageClustering(benchmark::State& state) {
  const BenchScene& s = Scene("bracket", 1);
  const StageInputs& in = Stages();
  for (auto _ : state) benchmark::DoNotOptimize(ClusterPoses(in.hyps, s.model, in.config));
  state.counters["hypotheses"] = double(in.hyps.size());
}
// One verification (per clustered pose), cycling over the refined top clusters.
void BM_StageVerification(benchmark::State& state) {
  const BenchScene& s = Scene("bracket", 1);
  const StageInputs& in = Stages();
  std::size_t k = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(VerifyOrganized(*in.prepared.organized, s.model,
                                             in.clusters[k++ % in.clusters.size()].T_camera_object, in.config));
}
// One point-to-plane ICP (config.refine.iterations), cycling over the top clusters.
void BM_StageIcp(benchmark::State& state) {
  const BenchScene& s = Scene("bracket", 1);
  const StageInputs& in = Stages();
  std::size_t k = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(RefineIcpOrganized(*in.prepared.organized, s.model,
                                                in.clusters[k++ % in.clusters.size()].T_camera_object, in.config));
}
BENCHMARK(BM_StagePreprocess)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StageNormals)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StageVoxelSubsample)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StageVoting)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK(BM_StageClustering)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StageVerification)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StageIcp)->Unit(benchmark::kMicrosecond);

BENCHMARK_CAPTURE(BM_DetectBin, bracket, std::string("bracket"))->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime()->Iterations(TimedIterations());
BENCHMARK_CAPTURE(BM_DetectBin, tee, std::string("tee"))->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime()->Iterations(TimedIterations());
BENCHMARK_CAPTURE(BM_DetectBin, ring, std::string("ring"))->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime()->Iterations(TimedIterations());
BENCHMARK_CAPTURE(BM_DetectBin, disc, std::string("disc"))->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime()->Iterations(TimedIterations());
BENCHMARK_CAPTURE(BM_DetectBin, rod, std::string("rod"))->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime()->Iterations(TimedIterations());
BENCHMARK_CAPTURE(BM_DetectBin, card, std::string("card"))->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime()->Iterations(TimedIterations());

}  // namespace
}  // namespace binpick

int main(int argc, char** argv) {
  binpick::RetainFreedMemory();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

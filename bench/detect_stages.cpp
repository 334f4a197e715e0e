// Where detection recall is lost, stage by stage, on simulated bins: for every
// ground-truth instance with visib_fract >= 0.5, the first stage at which no
// candidate within ADI <= 0.1 d survives (voting, clustering rank, coarse
// verification, ICP + final score, overlap suppression), plus stage timings.
//
//   detect_stages [part ...]   env: BINPICK_BENCH_PARTS (30), BINPICK_BENCH_SEEDS (2),
//   BINPICK_BENCH_FIRST_SEED (1)
//
// A real frame instead: BINPICK_BENCH_BOP_SCENE=<BOP scene folder>,
// _BOP_IM=<image id>, _BOP_OBJ=<object id>, the parts given as trained .bpm
// files (e.g. those `binpick detect --bop` caches), _SEEDS=1; no ROI.
//
// Overrides of DetectConfig / TrainConfig defaults for experiments:
// BINPICK_BENCH_STRIDE, _SPREAD, _ALPHA (vote.alpha_bins), _SCENE_REL, _TOL, _HYPS, _KEYCAP, _PEAKS,
// _COVERAGE, _FSW (verify.free_space_weight), _MIN_SCORE, _TRAIN_REL,
// _SYMREF=0|1 (TrainConfig::orbit_references: every sample a PPF reference / one per orbit of a continuous
// symmetry, the default); _DETECTED_SYM (the
// symmetries detected from the mesh, not the part's declared ones); _SECOND=0
// (second_pass.enabled off); _NEARSYM=0
// (near_symmetry.enabled off), _AGREE_FACTOR, _AGREE_MARGIN, _AGREE_MAXTOL, _AGREE_FSW, _AGREE_SIGMAS
// (depth_agreement_*), _NEAR_SCORE (near_symmetry.min_score_fraction), _ICP_ITERS,
// _ICP_MAXD, _ICP_FINALD, _ICP_TUKEY (refine.iterations, icp_*_rel), _REFINED, _REFINED_VOTES
// (cluster.refined_clusters, cluster.refined_by_votes), _CLUSTER_T, _CLUSTER_R (cluster.translation_diam,
// cluster.rotation_deg), _MAX_REFS (vote.max_references), _MIN_REFS (vote.min_references), _HYPS2 (second_pass.max_hypotheses), _REST_FRAC
// (second_pass.max_rest_fraction), _GROW (second_pass.grow_cells), _ANGLE_STEP (TrainConfig::angle_step_deg),
// _THREADS (2), _FAST=1 (WithFastSearch, whose settings replace _STRIDE, _HYPS, _REFINED, _REFINED_VOTES, _HYPS2
// and _MIN_REFS on a bin). _FLIPS also prints the rendered-depth agreement. _NO_RETAIN=1: freed memory goes back to the
// system between bins (RetainFreedMemory not called), for an A/B of its cost.
// Diagnostics: BINPICK_BENCH_DEBUG (per-instance scores before/after ICP),
// _NMS (instances lost in overlap suppression and who took their points),
// _FP (false detections against the nearest ground truth), _ALL (every detection),
// _HYPSTAT (per instance: the correct hypotheses, the clusters holding them, the best one's rank),
// _REFSTAT (references by their distance to the nearest depth-edge sample: kept, correct, instances covered).
// Columns: gt = instances with visib_fract >= 0.5; vote = a hypothesis within
// ADI 0.1 d exists; clus = a cluster within the refined top cluster.max_hypotheses;
// coars = its unrefined pose passes min_score; final = after ICP; nms = in the
// result; det / false = detections / those matching no instance. ACCURACY
// lines: the symmetry-aware ADD of each found instance's best detection
// (median, p75, p90); with BINPICK_BENCH_ICPGT also that of ICP started at the
// ground truth.
#include <map>
#include <numeric>
#include <set>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <utility>

#include "core/memory.hpp"
#include "detect/cluster.hpp"
#include "detect/detect.hpp"
#include "detect/near_symmetry.hpp"
#include "detect/refine.hpp"
#include "detect/verify.hpp"
#include "detect/vote.hpp"
#include "eval/pose_error.hpp"
#include "io/bop.hpp"
#include "io/image_io.hpp"
#include "io/model_file.hpp"
#include "model/symmetry.hpp"
#include "model/train.hpp"
#include "sim/camera_presets.hpp"
#include "sim/noise.hpp"
#include "sim/parts.hpp"
#include "sim/simulate.hpp"
#include "sim_bin_scene.hpp"

using namespace binpick;

namespace {

double Adi(const std::vector<Vec3f>& pts, const Pose3d& A, const Pose3d& B) { return eval::Adi(A, B, pts); }

// Symmetry-aware ADD: the mean point distance between the estimate and the
// ground truth under the model's nearest symmetry (discrete ones, and a
// continuous one sampled at 0.5 deg). Unlike ADI over sparse points it has no
// floor of half the point spacing for a part turned about its axis.
double SymAdd(const PartModel& model, const std::vector<Vec3f>& pts, const Pose3d& est, const Pose3d& gt) {
  std::vector<Pose3d> syms = {Pose3d::Identity()};
  for (const Pose3d& S : model.symmetries.discrete) syms.push_back(S);
  if (!model.symmetries.continuous.empty()) {
    const ContinuousSymmetry& c = model.symmetries.continuous.front();
    std::vector<Pose3d> turned;
    for (int k = 0; k < 720; ++k) {
      Pose3d R = Pose3d::Identity();
      R.linear() = Eigen::AngleAxisd(k * M_PI / 360, c.axis).toRotationMatrix();
      R.translation() = c.offset - R.linear() * c.offset;
      for (const Pose3d& S : syms) turned.push_back(R * S);
    }
    syms = std::move(turned);
  }
  double best = 1e9;
  for (const Pose3d& S : syms) best = std::min(best, eval::Add(est, gt * S, pts));
  return best;
}

double Ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// One BOP frame (BINPICK_BENCH_BOP_SCENE = the scene folder, _BOP_IM the
// image id, _BOP_OBJ the object id): its depth, intrinsics and the ground
// truth of that object; no ROI.
bench::SimBinScene BopFrame(const std::string& dir) {
  const int im = std::getenv("BINPICK_BENCH_BOP_IM") ? std::atoi(std::getenv("BINPICK_BENCH_BOP_IM")) : 0;
  const int obj = std::getenv("BINPICK_BENCH_BOP_OBJ") ? std::atoi(std::getenv("BINPICK_BENCH_BOP_OBJ")) : 1;
  bench::SimBinScene s;
  char name[32];
  std::snprintf(name, sizeof name, "%06d.png", im);
  DepthImage depth = io::ReadDepthImage(dir + "/depth/" + name);
  const auto cams = io::ReadSceneCamera(dir + "/scene_camera.json", depth.width, depth.height);
  const BopSceneCamera& cam = cams.at(im);
  for (float& z : depth.data) z *= float(cam.depth_scale);
  s.scene.depth = std::move(depth);
  s.scene.K = cam.K;
  const auto gt = io::ReadSceneGt(dir + "/scene_gt.json").at(im);
  const auto info = io::ReadSceneGtInfo(dir + "/scene_gt_info.json").at(im);
  for (std::size_t i = 0; i < gt.size(); ++i)
    if (gt[i].obj_id == obj) {
      s.T_camera_gt.push_back(gt[i].T_camera_object);
      s.visib_fract.push_back(i < info.size() ? info[i].visib_fract : 1.0);
    }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (!std::getenv("BINPICK_BENCH_NO_RETAIN")) RetainFreedMemory();
  std::vector<std::string> parts;
  for (int i = 1; i < argc; ++i) parts.push_back(argv[i]);  // built-in parts (or .bpm files with _BOP_SCENE)
  if (parts.empty()) parts = {"bracket", "tee", "ring", "disc", "rod", "card"};
  const int count = std::getenv("BINPICK_BENCH_PARTS") ? std::atoi(std::getenv("BINPICK_BENCH_PARTS")) : 30;
  const int seeds = std::getenv("BINPICK_BENCH_SEEDS") ? std::atoi(std::getenv("BINPICK_BENCH_SEEDS")) : 2;
  // BINPICK_BENCH_FIRST_SEED: the first bin's seed (held-out bins for a check of what seeds 1.. were tuned on).
  const int first_seed = std::getenv("BINPICK_BENCH_FIRST_SEED") ? std::atoi(std::getenv("BINPICK_BENCH_FIRST_SEED")) : 1;
  // BINPICK_BENCH_CAMERA: the simulated camera preset (default kinect-640x480).
  const std::string camera = std::getenv("BINPICK_BENCH_CAMERA") ? std::getenv("BINPICK_BENCH_CAMERA") : "kinect-640x480";
  DetectConfig config;
  config.threads = 2;
  if (const char* e = std::getenv("BINPICK_BENCH_THREADS")) config.threads = std::atoi(e);
  if (std::getenv("BINPICK_BENCH_FAST")) config = WithFastSearch(config);
  if (const char* e = std::getenv("BINPICK_BENCH_STRIDE")) config.vote.reference_stride = std::atoi(e);
  if (const char* e = std::getenv("BINPICK_BENCH_SPREAD")) config.vote.spread_fraction = std::atof(e);
  if (const char* e = std::getenv("BINPICK_BENCH_ALPHA")) config.vote.alpha_bins = std::atoi(e);
  if (const char* e = std::getenv("BINPICK_BENCH_SCENE_REL")) config.scene.sampling_rel = std::atof(e);
  if (const char* e = std::getenv("BINPICK_BENCH_TOL")) config.verify.tolerance_rel = std::atof(e);
  if (const char* e = std::getenv("BINPICK_BENCH_HYPS")) config.cluster.max_hypotheses = std::atoi(e);
  if (const char* e = std::getenv("BINPICK_BENCH_HYPS2")) config.second_pass.max_hypotheses = std::atoi(e);
  if (const char* e = std::getenv("BINPICK_BENCH_REST_FRAC")) config.second_pass.max_rest_fraction = std::atof(e);
  if (const char* e = std::getenv("BINPICK_BENCH_GROW")) config.second_pass.grow_cells = std::atoi(e);
  if (const char* e = std::getenv("BINPICK_BENCH_MAX_REFS")) config.vote.max_references = std::atoi(e);
  if (const char* e = std::getenv("BINPICK_BENCH_MIN_REFS")) config.vote.min_references = std::atoi(e);
  if (const char* e = std::getenv("BINPICK_BENCH_REFINED")) config.cluster.refined_clusters = std::atoi(e);
  if (const char* e = std::getenv("BINPICK_BENCH_REFINED_VOTES")) config.cluster.refined_by_votes = std::atoi(e);
  if (const char* e = std::getenv("BINPICK_BENCH_CLUSTER_T")) config.cluster.translation_diam = std::atof(e);
  if (const char* e = std::getenv("BINPICK_BENCH_CLUSTER_R")) config.cluster.rotation_deg = std::atof(e);
  if (const char* e = std::getenv("BINPICK_BENCH_KEYCAP")) config.vote.max_key_entries = std::atoi(e);
  if (const char* e = std::getenv("BINPICK_BENCH_PEAKS")) config.vote.peaks_per_reference = std::atoi(e);
  if (const char* e = std::getenv("BINPICK_BENCH_COVERAGE")) config.verify.full_coverage_fraction = std::atof(e);
  if (const char* e = std::getenv("BINPICK_BENCH_FSW")) config.verify.free_space_weight = std::atof(e);
  if (const char* e = std::getenv("BINPICK_BENCH_MIN_SCORE")) config.min_score = std::atof(e);
  if (const char* e = std::getenv("BINPICK_BENCH_NEARSYM")) config.near_symmetry.enabled = std::atoi(e) != 0;
  if (const char* e = std::getenv("BINPICK_BENCH_SECOND")) config.second_pass.enabled = std::atoi(e) != 0;
  if (const char* e = std::getenv("BINPICK_BENCH_PLATES")) config.plates.enabled = std::atoi(e) != 0;
  if (const char* e = std::getenv("BINPICK_BENCH_AGREE_FACTOR")) config.near_symmetry.rms_factor = std::atof(e);
  if (const char* e = std::getenv("BINPICK_BENCH_AGREE_MARGIN")) config.near_symmetry.margin = std::atof(e);
  if (const char* e = std::getenv("BINPICK_BENCH_AGREE_MAXTOL")) config.near_symmetry.max_tolerance_rel = std::atof(e);
  if (const char* e = std::getenv("BINPICK_BENCH_AGREE_FSW")) config.near_symmetry.free_space_weight = std::atof(e);
  if (const char* e = std::getenv("BINPICK_BENCH_AGREE_SIGMAS")) config.near_symmetry.violation_sigmas = std::atof(e);
  if (const char* e = std::getenv("BINPICK_BENCH_NEAR_SCORE")) config.near_symmetry.min_score_fraction = std::atof(e);
  if (const char* e = std::getenv("BINPICK_BENCH_ICP_ITERS")) config.refine.iterations = std::atoi(e);
  if (const char* e = std::getenv("BINPICK_BENCH_ICP_MAXD")) config.refine.max_distance_rel = std::atof(e);
  if (const char* e = std::getenv("BINPICK_BENCH_ICP_FINALD")) config.refine.final_distance_rel = std::atof(e);
  if (const char* e = std::getenv("BINPICK_BENCH_ICP_TUKEY")) config.refine.tukey_rel = std::atof(e);
  // Totals over every part and seed: recall (found / gt), precision, voting CPU.
  std::size_t total_gt = 0, total_found = 0, total_det = 0, total_false = 0;
  double total_vote_cpu = 0, total_ms = 0;
  std::vector<double> all_adi_rel;
  std::printf("%-8s %4s | %5s %5s %5s %5s %5s %5s | %5s %5s | %6s %6s %6s %6s %6s %7s | refs pairs(k) votes(M)\n", "part",
              "seed", "gt", "vote", "clus", "coars", "final", "nms", "det", "false", "prep", "vote", "clust", "verif",
              "icp", "total");
  for (const std::string& part : parts) {
    TrainConfig tc;
    tc.threads = 2;
    if (const char* e = std::getenv("BINPICK_BENCH_TRAIN_REL")) tc.sampling_rel = std::atof(e);
    if (const char* e = std::getenv("BINPICK_BENCH_ANGLE_STEP")) tc.angle_step_deg = std::atof(e);
    if (const char* e = std::getenv("BINPICK_BENCH_SYMREF"))
      tc.orbit_references = TrainConfig::OrbitReferences(std::clamp(std::atoi(e), 0, 1));
    // A real frame instead (BINPICK_BENCH_BOP_SCENE): the part is a trained
    // .bpm, its ground truth the BOP scene's instances of BINPICK_BENCH_BOP_OBJ.
    const char* bop_scene = std::getenv("BINPICK_BENCH_BOP_SCENE");
    // The part's exact symmetries, as `binpick train <part>` declares them;
    // BINPICK_BENCH_DETECTED_SYM=1 detects them from the mesh instead.
    std::optional<Symmetries> declared;
    if (!bop_scene) {
      const sim::PartSymmetries known = sim::BuiltinSymmetries(part);
      declared = DeclaredSymmetries(known.discrete, known.continuous);
    }
    if (std::getenv("BINPICK_BENCH_DETECTED_SYM")) declared.reset();
    const PartModel model = bop_scene ? io::ReadModel(part) : TrainFromMesh(sim::MakeBuiltinPart(part), tc, part, {}, declared);
    std::vector<Vec3f> pts;
    for (std::size_t i = 0; i < model.samples.size(); i += std::max<std::size_t>(1, model.samples.size() / 150))
      pts.push_back(model.samples.positions[i]);
    const double thr = 0.1 * model.diameter;
    std::vector<double> part_adi;  // symmetric ADD of the found instances, mm (pose accuracy)
    std::vector<double> part_adi_from_gt;  // BINPICK_BENCH_ICPGT: symmetric ADD after ICP started at the ground truth
    for (int seed = first_seed; seed < first_seed + seeds; ++seed) {
      const bench::SimBinScene bin = bop_scene ? BopFrame(bop_scene) : bench::MakeSimBinScene(part, count, std::uint64_t(seed), camera);
      const DetectScene& scene = bin.scene;
      const DetectRoi& roi = bin.roi;
      const std::vector<Pose3d>& gt = bin.T_camera_gt;
      std::vector<int> wanted;
      for (std::size_t i = 0; i < gt.size(); ++i)
        if (bin.visib_fract[i] >= 0.5) wanted.push_back(int(i));
      // The ground-truth instance nearest to a pose (ADI) and that ADI.
      auto nearest_gt = [&](const Pose3d& T, double& best) {
        int match = -1;
        best = 1e9;
        for (std::size_t j = 0; j < gt.size(); ++j) {
          const double a = (T.translation() - gt[j].translation()).norm() < model.diameter ? Adi(pts, T, gt[j]) : 1e9;
          if (a < best) best = a, match = int(j);
        }
        return match;
      };
      // Stages, as Detect() chains them.
      auto t0 = std::chrono::steady_clock::now();
      const PreparedScene prep = PrepareScene(scene, roi, model.sampling_step, config);
      const double t_prep = Ms(t0);
      t0 = std::chrono::steady_clock::now();
      VoteStats vs;
      const std::clock_t c0 = std::clock();
      // Detect() votes on the scene resampled at a coarser voting step.
      ScenePoints voting_scene;
      if (VotingStep(model) > 1.01 * model.sampling_step)
        voting_scene = VoxelSubsample(prep.samples.positions, prep.samples.normals, prep.samples.edge,
                                      config.scene.sampling_rel * VotingStep(model), config.scene.voxel_normal_split_deg);
      const auto hyps = VotePairs(voting_scene.size() >= 2 ? voting_scene : prep.samples, model, config, &vs);
      const double t_vote = Ms(t0), cpu_vote = 1000.0 * double(std::clock() - c0) / CLOCKS_PER_SEC;
      t0 = std::chrono::steady_clock::now();
      auto clusters = ClusterPoses(hyps, model, config);
      const double t_clust = Ms(t0);
      const std::size_t n_all_clusters = clusters.size();
      (void)n_all_clusters;
      t0 = std::chrono::steady_clock::now();
      const DetectResult full = Detect(scene, {&model}, config, roi);
      const double t_total = Ms(t0);
      if (std::getenv("BINPICK_BENCH_GATE")) {
        // Coarse verification scores of the refined clusters (how many an ICP gate would skip).
        int below[5] = {0, 0, 0, 0, 0}, n = 0;
        for (std::size_t c = 0; c < clusters.size() && int(c) < config.cluster.max_hypotheses; ++c, ++n) {
          const double sc = VerifyOrganized(*prep.organized, model, clusters[c].T_camera_object, config).score;
          for (int k = 0; k < 5; ++k) below[k] += sc < 0.1 * (k + 1);
        }
        std::printf("  GATE clusters %d, coarse score < 0.1 .. 0.5: %d %d %d %d %d\n", n, below[0], below[1], below[2],
                    below[3], below[4]);
      }
      if (std::getenv("BINPICK_BENCH_REFSTAT") && !hyps.empty() && voting_scene.size() < 2) {  // references index prep.samples
        // Reference quality against the distance to the nearest depth-edge sample (in sampling steps).
        const ScenePoints& smp = prep.samples;
        std::vector<Vec3f> edges;
        for (std::size_t i = 0; i < smp.size(); ++i)
          if (!smp.edge.empty() && smp.edge[i]) edges.push_back(smp.positions[i]);
        std::map<std::uint32_t, int> ref_ok;  // ref -> gt index it found (or -1)
        for (const auto& h : hyps) {
          double a = 0;
          const int j = nearest_gt(h.T_camera_object.cast<double>(), a);
          auto it = ref_ok.try_emplace(h.reference, -1).first;
          if (a <= thr && j >= 0 && bin.visib_fract[std::size_t(j)] >= 0.5) it->second = j;
        }
        const double thresholds[] = {0, 1, 1.5, 2, 3, 4};
        for (double t : thresholds) {
          int kept = 0, kept_ok = 0, dropped = 0, dropped_ok = 0;
          std::set<int> covered;
          for (const auto& [r, j] : ref_ok) {
            float best = 1e9f;
            for (const Vec3f& e : edges) best = std::min(best, (e - smp.positions[r]).squaredNorm());
            const double dist = std::sqrt(best) / model.sampling_step;
            if (dist >= t) {
              ++kept;
              kept_ok += j >= 0;
              if (j >= 0) covered.insert(j);
            } else {
              ++dropped;
              dropped_ok += j >= 0;
            }
          }
          std::printf("  REF t %.1f kept %d (ok %d) dropped %d (ok %d) instances covered %zu of %zu\n", t, kept, kept_ok,
                      dropped, dropped_ok, covered.size(), wanted.size());
        }
      }
      int n_vote = 0, n_clus = 0, n_coarse = 0, n_final = 0, n_nms = 0;
      for (int g : wanted) {
        const Pose3d& T = gt[std::size_t(g)];
        bool v = false;
        for (const auto& h : hyps)
          if ((h.T_camera_object.translation().cast<double>() - T.translation()).norm() < model.diameter &&
              Adi(pts, h.T_camera_object.cast<double>(), T) <= thr) {
            v = true;
            break;
          }
        n_vote += v;
        if (std::getenv("BINPICK_BENCH_HYPSTAT")) {
          int n_ok = 0, n_near = 0, n_ok_clusters = 0, first = -1;
          double ok_votes = 0, best_votes = 0;
          for (const auto& h : hyps) {
            const bool near = (h.T_camera_object.translation().cast<double>() - T.translation()).norm() < 0.5 * model.diameter;
            n_near += near;
            if (near && Adi(pts, h.T_camera_object.cast<double>(), T) <= thr) ++n_ok, ok_votes += h.votes;
          }
          for (std::size_t c = 0; c < clusters.size(); ++c)
            if ((clusters[c].T_camera_object.translation() - T.translation()).norm() < model.diameter &&
                Adi(pts, clusters[c].T_camera_object, T) <= thr) {
              ++n_ok_clusters;
              if (first < 0) first = int(c), best_votes = clusters[c].votes;
            }
          std::printf("  HS gt %d visib %.2f hyps near %d ok %d (votes %.0f) in %d clusters, first rank %d votes %.0f\n", g,
                      bin.visib_fract[std::size_t(g)], n_near, n_ok, ok_votes, n_ok_clusters, first, best_votes);
        }
        int rank = -1;
        for (std::size_t c = 0; c < clusters.size(); ++c)
          if ((clusters[c].T_camera_object.translation() - T.translation()).norm() < model.diameter &&
              Adi(pts, clusters[c].T_camera_object, T) <= thr) {
            rank = int(c);
            break;
          }
        const bool in_top = rank >= 0 && rank < config.cluster.max_hypotheses;
        n_clus += in_top;
        if (in_top) {
          const VerifyResult vr = VerifyOrganized(*prep.organized, model, clusters[std::size_t(rank)].T_camera_object, config);
          n_coarse += vr.score >= config.min_score;
          const IcpResult icp = RefineIcpOrganized(*prep.organized, model, clusters[std::size_t(rank)].T_camera_object, config);
          const VerifyResult vf = VerifyOrganized(*prep.organized, model, icp.T_camera_object, config);
          n_final += std::max(vf.score, vr.score) >= config.min_score;
          if (std::getenv("BINPICK_BENCH_DEBUG"))
            std::printf("  gt %d visib %.2f rank %d votes %.0f | coarse %.2f (vis %.2f occ %.2f fs %.2f exp %d) adi %.1f | icp %.2f (vis %.2f occ %.2f fs %.2f) adi %.1f rms %.2f it %d\n",
                        g, bin.visib_fract[std::size_t(g)], rank, clusters[std::size_t(rank)].votes, vr.score,
                        vr.visible_fraction, vr.occluded_fraction, vr.free_space_violation, vr.expected,
                        Adi(pts, clusters[std::size_t(rank)].T_camera_object, T), vf.score, vf.visible_fraction,
                        vf.occluded_fraction, vf.free_space_violation, Adi(pts, icp.T_camera_object, T), icp.rms_mm,
                        icp.iterations);
        }
        bool found = false;
        double best_adi = 1e9;
        const Detection* best_det = nullptr;
        for (const Detection& d : full.instances) {
          const double a = Adi(pts, d.T_camera_object, T);
          if (a <= thr) found = true;
          if (a < best_adi) best_adi = a, best_det = &d;
        }
        n_nms += found;
        if (found) part_adi.push_back(SymAdd(model, pts, best_det->T_camera_object, T));
        if (found && std::getenv("BINPICK_BENCH_FLIPS") && SymAdd(model, pts, best_det->T_camera_object, T) > 0.2 * model.diameter) {
          // A found instance whose pose is wrong under the part's symmetries
          // (ADI cannot tell): the clusters that are right, refined and scored.
          DetectConfig fine = config;
          fine.verify.tolerance_rel *= 0.5;
          fine.verify.pixel_radius = 0;
          const double det_fine = VerifyOrganized(*prep.organized, model, best_det->T_camera_object, fine).score;
          int shown = 0, right = 0;
          for (std::size_t c = 0; c < clusters.size() && int(c) < config.cluster.max_hypotheses; ++c) {
            if ((clusters[c].T_camera_object.translation() - T.translation()).norm() > 0.3 * model.diameter) continue;
            if (SymAdd(model, pts, clusters[c].T_camera_object, T) > 0.2 * model.diameter) continue;
            ++right;
            if (shown >= 3) continue;
            ++shown;
            const IcpResult icp = RefineIcpOrganized(*prep.organized, model, clusters[c].T_camera_object, config);
            const VerifyResult v = VerifyOrganized(*prep.organized, model, icp.T_camera_object, config);
            const double f = VerifyOrganized(*prep.organized, model, icp.T_camera_object, fine).score;
            const double f0 = VerifyOrganized(*prep.organized, model, clusters[c].T_camera_object, fine).score;
            std::printf("  flip gt %d: det %.3f fine %.3f | right cluster rank %zu votes %.0f: fine %.3f -> icp %.3f fine %.3f symADD %.1f\n", g,
                        best_det->score, det_fine, c, clusters[c].votes, f0, v.score, f, SymAdd(model, pts, icp.T_camera_object, T));
          }
          std::printf("  flip gt %d: %d right clusters in the top %d (det rank by votes: %.0f)\n", g, right, config.cluster.max_hypotheses, best_det->vote_score);
          {
            // The rendered-depth agreement (ResolveNearSymmetries) of the
            // detection, the ground truth and ICP from the ground truth.
            const double fine_tol = config.near_symmetry.max_tolerance_rel * model.sampling_step;
            const double tol = best_det->icp_rms_mm > 0 ? std::clamp(config.near_symmetry.rms_factor * best_det->icp_rms_mm, 0.5, fine_tol) : fine_tol;
            const IcpResult gicp = RefineIcpOrganized(*prep.organized, model, T, config);
            const auto ag = MeasureDepthAgreement(*prep.organized, model, {best_det->T_camera_object, T, gicp.T_camera_object}, tol,
                                                  config.near_symmetry.violation_sigmas);
            const double fsw = config.near_symmetry.free_space_weight;
            std::printf("  flip gt %d at (%.0f %.0f %.0f), det at (%.0f %.0f %.0f)\n", g, T.translation().x(), T.translation().y(), T.translation().z(),
                        best_det->T_camera_object.translation().x(), best_det->T_camera_object.translation().y(),
                        best_det->T_camera_object.translation().z());
            std::printf("  flip gt %d visib %.2f: depth agreement at %.2f mm (icp rms %.2f): det %d/%d (%d behind, net %.0f) | gt %d/%d (%d, net %.0f) | gt+icp %d/%d (%d, net %.0f), %zu alternatives\n", g,
                        bin.visib_fract[std::size_t(g)], tol, best_det->icp_rms_mm, ag[0].explained, ag[0].silhouette, ag[0].violated, ag[0].Net(fsw),
                        ag[1].explained, ag[1].silhouette, ag[1].violated, ag[1].Net(fsw), ag[2].explained, ag[2].silhouette, ag[2].violated,
                        ag[2].Net(fsw), best_det->alternatives.size());
            for (const Pose3d& S : model.near_symmetries) {
              const IcpResult ni = RefineIcpOrganized(*prep.organized, model, best_det->T_camera_object * S, config);
              // Measured beside the detection, as ResolveNearSymmetries measures
              // its readings: the noise (and so the violation depth) is the detection's.
              const DepthAgreement an = MeasureDepthAgreement(*prep.organized, model, {best_det->T_camera_object, ni.T_camera_object},
                                                              tol, config.near_symmetry.violation_sigmas)[1];
              const Eigen::AngleAxisd aa(S.linear());
              const Pose3d D = T.inverse() * ni.T_camera_object;
              const Eigen::AngleAxisd da(D.linear());
              std::printf("    near-symmetry about (%.2f %.2f %.2f): symADD %.1f, agreement %d/%d (%d behind, net %.0f), rms %.2f; in the GT frame %.0f deg about (%.2f %.2f %.2f), t (%.1f %.1f %.1f)\n", aa.axis().x(),
                          aa.axis().y(), aa.axis().z(), SymAdd(model, pts, ni.T_camera_object, T), an.explained, an.silhouette,
                          an.violated, an.Net(config.near_symmetry.free_space_weight), ni.rms_mm, da.angle() * 180 / M_PI, da.axis().x(), da.axis().y(), da.axis().z(),
                          D.translation().x(), D.translation().y(), D.translation().z());
            }
            for (const Pose3d& a : best_det->alternatives) {
              const DepthAgreement an = MeasureDepthAgreement(*prep.organized, model, {best_det->T_camera_object, a}, tol,
                                                              config.near_symmetry.violation_sigmas)[1];
              std::printf("    alternative: symADD %.1f, agreement %d/%d (%d behind)\n", SymAdd(model, pts, a, T), an.explained,
                          an.silhouette, an.violated);
            }
          }
        }
        if (found && std::getenv("BINPICK_BENCH_RELPOSE")) {
          const Pose3d D = T.inverse() * best_det->T_camera_object;
          const Eigen::AngleAxisd aa(D.linear());
          DetectConfig fine = config;
          fine.verify.tolerance_rel *= 0.5;
          fine.verify.pixel_radius = 0;
          const VerifyResult vg = VerifyOrganized(*prep.organized, model, T, config);
          const VerifyResult vgf = VerifyOrganized(*prep.organized, model, T, fine);
          const VerifyResult vdf = VerifyOrganized(*prep.organized, model, best_det->T_camera_object, fine);
          const IcpResult gicp = RefineIcpOrganized(*prep.organized, model, T, config);
          const VerifyResult vgi = VerifyOrganized(*prep.organized, model, gicp.T_camera_object, config);
          const VerifyResult vgif = VerifyOrganized(*prep.organized, model, gicp.T_camera_object, fine);
          std::printf("  relpose gt %d visib %.2f: rot %.1f deg about (%.2f %.2f %.2f) t (%.1f %.1f %.1f) symADD %.1f | det %.3f fine %.3f (fs %.3f) | gt %.3f fine %.3f (fs %.3f) | gt+icp %.3f fine %.3f\n",
                      g, bin.visib_fract[std::size_t(g)], aa.angle() * 180 / M_PI,
                      aa.axis().x(), aa.axis().y(), aa.axis().z(), D.translation().x(), D.translation().y(), D.translation().z(),
                      SymAdd(model, pts, best_det->T_camera_object, T), best_det->score, vdf.score, vdf.free_space_violation,
                      vg.score, vgf.score, vgf.free_space_violation, vgi.score, vgif.score);
        }
        if (found && std::getenv("BINPICK_BENCH_ICPGT")) {
          // ICP started at the ground truth: how far refinement alone drifts.
          const IcpResult from_gt = RefineIcpOrganized(*prep.organized, model, T, config);
          part_adi_from_gt.push_back(SymAdd(model, pts, from_gt.T_camera_object, T));
          if (std::getenv("BINPICK_BENCH_RELPOSE")) {
            const Pose3d D = T.inverse() * from_gt.T_camera_object;
            const Eigen::AngleAxisd aa(D.linear());
            std::printf("  icp from gt %d: rot %.2f deg about (%.2f %.2f %.2f) t (%.2f %.2f %.2f) rms %.2f inl %d\n", g,
                        aa.angle() * 180 / M_PI, aa.axis().x(), aa.axis().y(), aa.axis().z(), D.translation().x(),
                        D.translation().y(), D.translation().z(), from_gt.rms_mm, from_gt.inliers);
          }
        }
        if (!found && in_top && std::getenv("BINPICK_BENCH_NMS")) {
          const IcpResult icp = RefineIcpOrganized(*prep.organized, model, clusters[std::size_t(rank)].T_camera_object, config);
          const VerifyResult vf = VerifyOrganized(*prep.organized, model, icp.T_camera_object, config);
          DetectConfig fine = config;
          fine.verify.tolerance_rel *= 0.5;
          fine.verify.pixel_radius = 0;
          const VerifyResult vfine = VerifyOrganized(*prep.organized, model, icp.T_camera_object, fine);
          const VerifyResult vgfine = VerifyOrganized(*prep.organized, model, T, fine);
          std::printf("  fine: candidate %.2f gt pose %.2f; candidate adi %.1f\n", vfine.score, vgfine.score, Adi(pts, icp.T_camera_object, T));
          std::printf("  lost gt %d visib %.2f: candidate score %.2f (vis %.2f occ %.2f fs %.2f) claimed %zu\n", g,
                      bin.visib_fract[std::size_t(g)], vf.score, vf.visible_fraction, vf.occluded_fraction,
                      vf.free_space_violation, vf.claimed.size());
          for (std::size_t k = 0; k < full.instances.size(); ++k) {
            const Detection& d = full.instances[k];
            const VerifyResult vd = VerifyOrganized(*prep.organized, model, d.T_camera_object, config);
            std::size_t common = 0;
            for (std::uint32_t c : vf.claimed) common += std::binary_search(vd.claimed.begin(), vd.claimed.end(), c);
            if (common == 0) continue;
            double best = 1e9;
            const int match = nearest_gt(d.T_camera_object, best);
            if (match >= 0) {
              const Pose3d D = gt[std::size_t(match)].inverse() * d.T_camera_object;
              std::printf("     (det in gt frame: rot %.1f deg about (%.2f %.2f %.2f), t (%.1f %.1f %.1f))\n",
                          Eigen::AngleAxisd(D.linear()).angle() * 180 / M_PI, Eigen::AngleAxisd(D.linear()).axis().x(),
                          Eigen::AngleAxisd(D.linear()).axis().y(), Eigen::AngleAxisd(D.linear()).axis().z(),
                          D.translation().x(), D.translation().y(), D.translation().z());
            }
            std::printf("     det fine %.2f\n", VerifyOrganized(*prep.organized, model, d.T_camera_object, fine).score);
            std::printf("     overlaps det %zu score %.2f (vis %.2f occ %.2f fs %.2f) by %zu/%zu; det matches gt %d adi %.1f%s\n", k,
                        d.score, d.visible_fraction, d.occluded_fraction, d.free_space_violation, common,
                        vf.claimed.size(), match, best, best <= thr ? "" : " WRONG");
          }
        }
      }
      int false_pos = 0;
      for (const Detection& d : full.instances) {
        bool ok = false;
        for (const Pose3d& T : gt)
          if ((d.T_camera_object.translation() - T.translation()).norm() < model.diameter && Adi(pts, d.T_camera_object, T) <= thr)
            ok = true;
        false_pos += !ok;
        if (std::getenv("BINPICK_BENCH_ALL"))
          std::printf("  det %s %s score %.2f vis %.2f occ %.2f fs %.2f inl %d votes %.0f exp %d rms %.2f\n", ok ? "ok " : "BAD",
                      part.c_str(), d.score, d.visible_fraction, d.occluded_fraction, d.free_space_violation,
                      d.inlier_count, d.vote_score, VerifyOrganized(*prep.organized, model, d.T_camera_object, config).expected, d.icp_rms_mm);
        if (!ok && std::getenv("BINPICK_BENCH_FP")) {
          double best = 1e9;
          const int match = nearest_gt(d.T_camera_object, best);
          std::printf("  FP score %.2f vis %.2f occ %.2f fs %.2f inl %d icp %.2f votes %.0f | nearest gt %d (visib %.2f) adi %.1f", d.score,
                      d.visible_fraction, d.occluded_fraction, d.free_space_violation, d.inlier_count, d.icp_rms_mm,
                      d.vote_score, match, match >= 0 ? bin.visib_fract[std::size_t(match)] : -1.0, best);
          if (match >= 0) {
            const Pose3d D = gt[std::size_t(match)].inverse() * d.T_camera_object;
            const Eigen::AngleAxisd aa(D.linear());
            std::printf(" rot %.0f about (%.2f %.2f %.2f) t (%.1f %.1f %.1f)", aa.angle() * 180 / M_PI, aa.axis().x(),
                        aa.axis().y(), aa.axis().z(), D.translation().x(), D.translation().y(), D.translation().z());
            // A duplicate of a found instance, or a wrong reading in its place?
            bool found = false;
            for (const Detection& o : full.instances) found |= Adi(pts, o.T_camera_object, gt[std::size_t(match)]) <= thr;
            std::printf(" | that gt %s", found ? "found by another detection" : "not found");
          }
          if (match >= 0) {
            const VerifyResult vg = VerifyOrganized(*prep.organized, model, gt[std::size_t(match)], config);
            const VerifyResult vd = VerifyOrganized(*prep.organized, model, d.T_camera_object, config);
            std::printf("\n     gt pose: score %.2f exp %d expl %d occ %.2f fs %.2f claimed %zu | det: exp %d expl %d claimed %zu",
                        vg.score, vg.expected, vg.explained, vg.occluded_fraction, vg.free_space_violation,
                        vg.claimed.size(), vd.expected, vd.explained, vd.claimed.size());
          }
          std::printf("\n");
        }
      }
      const DetectTimings& tm = full.timings;
      std::printf("%-8s %4d | %5zu %5d %5d %5d %5d %5d | %5zu %5d | %6.0f %6.0f %6.0f %6.0f %6.0f %7.0f | %zu hyps %zu clus %zu smp | ref %llu pairs %.2fM look %.1fM votes %.1fM cpu %.0f ms | d %.0f step %.1f ms %zu tab %.2fM\n",
                  part.c_str(), seed, wanted.size(), n_vote, n_clus, n_coarse, n_final, n_nms, full.instances.size(),
                  false_pos, tm.preprocess_ms, tm.voting_ms, tm.clustering_ms, tm.verification_ms, tm.icp_ms, t_total,
                  hyps.size(), clusters.size(), prep.samples.size(), (unsigned long long)vs.references, vs.pairs * 1e-6,
                  vs.lookups * 1e-6, vs.votes * 1e-6, cpu_vote, model.diameter, model.sampling_step, model.samples.size(),
                  model.ppf.entries.size() * 1e-6);
      (void)t_prep, (void)t_vote, (void)t_clust;
      total_gt += wanted.size(), total_found += std::size_t(n_nms), total_det += full.instances.size();
      total_false += std::size_t(false_pos), total_vote_cpu += cpu_vote, total_ms += t_total;
      std::fflush(stdout);
    }
    if (!part_adi.empty()) {
      std::sort(part_adi.begin(), part_adi.end());
      auto q = [&](double f) { return part_adi[std::min(part_adi.size() - 1, std::size_t(f * double(part_adi.size())))]; };
      std::printf("ACCURACY %-8s found %zu | symmetric ADD median %.2f mm p75 %.2f p90 %.2f max %.2f | d %.0f mm\n", part.c_str(),
                  part_adi.size(), q(0.5), q(0.75), q(0.9), part_adi.back(), model.diameter);
      for (double a : part_adi) all_adi_rel.push_back(a / model.diameter);
      if (!part_adi_from_gt.empty()) {
        std::sort(part_adi_from_gt.begin(), part_adi_from_gt.end());
        std::printf("ACCURACY %-8s ICP from the ground truth: symmetric ADD median %.2f mm p90 %.2f\n", part.c_str(),
                    part_adi_from_gt[part_adi_from_gt.size() / 2], part_adi_from_gt[part_adi_from_gt.size() * 9 / 10]);
      }
    }
  }
  std::sort(all_adi_rel.begin(), all_adi_rel.end());
  if (!all_adi_rel.empty())
    std::printf("ACCURACY all | symmetric ADD / d median %.4f p90 %.4f\n", all_adi_rel[all_adi_rel.size() / 2],
                all_adi_rel[std::min(all_adi_rel.size() - 1, all_adi_rel.size() * 9 / 10)]);
  const double recall = total_gt ? double(total_found) / double(total_gt) : 0;
  const double precision = total_det ? double(total_det - total_false) / double(total_det) : 1;
  std::printf("TOTAL | gt %zu found %zu recall %.3f | det %zu false %zu precision %.3f | voting cpu %.0f ms, detect wall %.0f ms\n",
              total_gt, total_found, recall, total_det, total_false, precision, total_vote_cpu, total_ms);
  return 0;
}

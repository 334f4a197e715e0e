// Pick-planning targets over simulated bins (not a unit test):
//   top-1 pick correctness (ADI <= 0.1 d, GT visib_fract >= 0.95, no GT part in
//   the gripper sweep or above the contact within its footprint, the picked part itself not in a parallel
//   gripper's sweep, no bin contact), and the latency of the
//   layer search (seed 000 Algorithm 1) against the whole-bin search.
// Usage: bench_pick [bins_per_part=50] [parts_per_bin=12] [part ...]
// Reproduce: cmake -DBINPICK_BUILD_BENCH=ON ... && build/bin/bench_pick 50 12
// Debugging (environment): BINPICK_BENCH_VERBOSE=1 explains every wrong top-1
// pick against the ground truth (BINPICK_BENCH_PIXELS=1: pixel by pixel;
// BINPICK_BENCH_VERIFY=1: the estimate and the GT pose scored on the whole bin);
// BINPICK_BENCH_SEEDS=1003,1017 runs only those bins; BINPICK_BENCH_LAYERS=1
// prints the layer search's bands; BINPICK_BENCH_BEHIND=1 the occlusion
// estimate's "behind" fraction of each top pick. PickConfig overrides:
// BINPICK_BENCH_MIN_POINTS (min_collision_points), BINPICK_BENCH_DEPTH_SIGMAS
// (clearance_depth_sigmas), BINPICK_BENCH_FOOTPRINT (clearance_footprint_fraction),
// BINPICK_BENCH_HOLE_WINDOW (clearance_hole_window_px), BINPICK_BENCH_OCCLUDER_SIGMAS
// (occluder_in_front_sigmas), BINPICK_BENCH_REAIM=0
// (reaim_parallel_grasps off), BINPICK_BENCH_SELF_CLEARANCE (self_clearance_mm),
// BINPICK_BENCH_JAW_SHIFT (max_jaw_shift_mm), BINPICK_BENCH_NEIGHBOUR_SAMPLES
// (min_neighbour_samples; a large number turns CheckGripperClearsNeighbours off),
// BINPICK_BENCH_MAX_CONFLICT (max_pose_conflict), BINPICK_BENCH_OWN_HALO (own_point_halo_mm), BINPICK_BENCH_FLOOR_MARGIN
// (layers.floor_margin_steps); DetectConfig: BINPICK_BENCH_NEARSYM=0
// (near_symmetry.enabled off), BINPICK_BENCH_SECOND=0 (second_pass.enabled off), BINPICK_BENCH_STRIDE
// (vote.reference_stride);
// BINPICK_BENCH_AGREE_SIGMAS (near_symmetry.violation_sigmas).
// BINPICK_BENCH_DOWNSCALE=1 renders the bins at the camera's full 640x480
// instead of half of it (the default 2, as in the unit tests).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <map>
#include <string>
#include <vector>

#include "../tests/pick/pick_sim_util.hpp"
#include "core/memory.hpp"
#include "detect/near_symmetry.hpp"
#include "detect/verify.hpp"
#include "sim/parts.hpp"

using namespace binpick;
using namespace binpick::test;

namespace {

// BINPICK_BENCH_VERBOSE=1: why a wrong top-1 pick is wrong, point by point
// against the ground truth (which primitive meets which GT part, and whether
// the camera could see that surface).
void ExplainWrongPick(const SimCase& c, const PartModel& model, const PickResult& r, const PickConfig& cfg, int gt,
                      double adi, int seed) {
  const Pick& top = r.picks[0];
  std::fprintf(stderr, "  seed %d: instance %d (GT %d, visib %.3f, ADI %.1f mm, layer %d, tilt %.0f deg, width %.0f mm%s, %zu alternative poses)\n", seed,
               top.instance, gt, c.image.gt[gt].visib_fract, adi, top.layer, top.grasp.tilt_rad * 180 / M_PI,
               top.grasp.width_mm, top.tight_clearance ? ", tight" : "",
               std::size_t(top.instance) < r.detections.size() ? r.detections[std::size_t(top.instance)].alternatives.size() : 0);
  {
    // The estimate in the ground-truth part's frame.
    const Pose3d D = (c.T_camera_world * c.bin.instances[std::size_t(gt)].T_world_object).inverse() * top.T_camera_object;
    const Eigen::AngleAxisd aa(D.linear());
    std::fprintf(stderr, "    estimate in the GT frame: turned %.1f deg about (%.2f %.2f %.2f), moved (%.1f %.1f %.1f) mm\n",
                 aa.angle() * 180 / M_PI, aa.axis().x(), aa.axis().y(), aa.axis().z(), D.translation().x(),
                 D.translation().y(), D.translation().z());
    if (std::getenv("BINPICK_BENCH_GT_POSES"))
      for (std::size_t i = 0; i < c.bin.instances.size(); ++i) {
        const Pose3d& T = c.bin.instances[i].T_world_object;
        std::fprintf(stderr, "    GT %zu: world (%.1f %.1f %.2f), z axis (%.3f %.3f %.3f), visib %.3f\n", i, T.translation().x(),
                     T.translation().y(), T.translation().z(), T.linear()(0, 2), T.linear()(1, 2), T.linear()(2, 2),
                     c.image.gt[i].visib_fract);
      }
    if (std::getenv("BINPICK_BENCH_GT_POSES"))
      for (std::size_t i = 0; i < r.detections.size(); ++i) {
        const Pose3d T = c.T_camera_world.inverse() * r.detections[i].T_camera_object;
        std::fprintf(stderr, "    detection %zu: world (%.1f %.1f %.2f), z axis (%.3f %.3f %.3f), score %.3f\n", i, T.translation().x(),
                     T.translation().y(), T.translation().z(), T.linear()(0, 2), T.linear()(1, 2), T.linear()(2, 2),
                     r.detections[i].score);
      }
  }
  if (std::getenv("BINPICK_BENCH_VERIFY")) {
    DetectConfig dc;
    const PreparedScene ps = PrepareScene(c.Scene(), BinRoi(c.bin_model, 50, 0), model.sampling_step, dc);
    const Pose3d T_gt = c.T_camera_world * c.bin.instances[std::size_t(gt)].T_world_object;
    for (const Pose3d& T : {top.T_camera_object, T_gt}) {
      const VerifyResult v = VerifyOrganized(*ps.organized, model, T, dc);
      const auto a = MeasureDepthAgreement(*ps.organized, model, {T, T_gt}, model.sampling_step, 3);
      std::fprintf(stderr, "    verify: score %.3f vis %.3f fsv %.3f occ %.3f exp %d expl %d | agree sil %d expl %d viol %d fit %.1f noise %.2f\n", v.score, v.visible_fraction,
                   v.free_space_violation, v.occluded_fraction, v.expected, v.explained, a[0].silhouette, a[0].explained, a[0].violated, a[0].fit, a[0].noise_mm);
    }
    double zmin = 1e9, zmax = -1e9;
    for (const Vec3f& v : model.mesh.vertices) {
      const double z = (T_gt * v.cast<double>()).z();
      zmin = std::min(zmin, z), zmax = std::max(zmax, z);
    }
    std::fprintf(stderr, "    the GT part spans camera depths %.0f-%.0f mm\n", zmin, zmax);
    const Detection& dd = r.detections[std::size_t(top.instance)];
    std::fprintf(stderr, "    the detection: score %.3f vis %.3f fsv %.3f icp %.2f\n", dd.score, dd.visible_fraction, dd.free_space_violation, dd.icp_rms_mm);
  }
  const double opening = top.grasp.kind == GripperType::kParallel ? JawOpening(cfg.gripper, top.grasp.width_mm) : 0;
  const Pose3d T_grasp_camera = top.T_camera_grasp.inverse();
  for (std::size_t i = 0; i < c.bin.instances.size(); ++i) {
    if (int(i) == gt) continue;
    const auto& inst = c.bin.instances[i];
    const Pose3d T_camera_obj = c.T_camera_world * inst.T_world_object;
    std::map<std::string, int> hits;  // primitive / seen-or-hidden -> count
    const PickScene ps = MakePickScene(c.Scene());
    std::vector<InstanceRender> renders;
    for (const Detection& d : r.detections) renders.push_back(RenderDetection(model, d.T_camera_object, c.K));
    const Image<std::int32_t> owner = AssignPixels(ps, renders, cfg);
    int detected = -1;
    for (std::size_t d = 0; d < r.detections.size(); ++d)
      if ((r.detections[d].T_camera_object.translation() - T_camera_obj.translation()).norm() < 0.1 * model.diameter)
        detected = int(d);
    {
      // Above the grasp centre inside the gripper's footprint (the GT check's "a part above it").
      const double footprint = cfg.gripper.type == GripperType::kSuction ? cfg.gripper.cup_radius_mm : 0.5 * opening;
      const GripperFootprint fp = FootprintOf(cfg.gripper, opening);
      int above = 0, in_jaws = 0;
      double top_z = 0, nearest = 1e9;
      for (const Vec3d& p : SurfacePoints(c.bin.types[inst.type].mesh)) {
        const Vec3d q = T_grasp_camera * (T_camera_obj * p);
        if (q.z() < -1.0 && q.head<2>().norm() <= footprint) {
          ++above, top_z = std::min(top_z, q.z());
          nearest = std::min(nearest, q.head<2>().norm());
          const bool jaws = fp.Contains(q);
          in_jaws += jaws;
          if (jaws && std::getenv("BINPICK_BENCH_PIXELS")) {
            const Vec3d pc = T_camera_obj * p;
            const int u = int(std::lround(c.K.fx * pc.x() / pc.z() + c.K.cx)), v = int(std::lround(c.K.fy * pc.y() / pc.z() + c.K.cy));
            if (u >= 0 && v >= 0 && u < c.K.width && v < c.K.height)
              std::fprintf(stderr, "      jaw px (%d,%d) q (%.1f %.1f %.1f) GT z %.1f clean %.1f noisy %.1f who %d\n", u, v, q.x(), q.y(), q.z(), pc.z(),
                           c.image.depth.at(u, v), c.depth.at(u, v), c.image.instance.at(u, v));
          }
        }
      }
      int det_near = -1;
      for (std::size_t d = 0; d < r.detections.size(); ++d)
        if ((r.detections[d].T_camera_object.translation() - T_camera_obj.translation()).norm() < 0.1 * model.diameter) det_near = int(d);
      if (above)
        std::fprintf(stderr, "    GT %zu (visib %.2f, detection %d): %d surface points above the grasp centre within the %.0f mm footprint, up to %.1f mm above, nearest %.1f mm off the axis, %d between the jaws\n",
                     i, c.image.gt[i].visib_fract, det_near, above, footprint, -top_z, nearest, in_jaws);
    }
    for (const Vec3d& p : SurfacePoints(c.bin.types[inst.type].mesh)) {
      const Vec3d pc = T_camera_obj * p;
      const Vec3d q = T_grasp_camera * pc;
      for (const GripperPrimitive& gp : cfg.gripper.primitives) {
        const auto sp = detail::PrepareSwept(gp, opening, 0, cfg.gripper.approach_distance_mm);
        if (!detail::SweptHits(sp, q)) continue;
        const int u = int(std::lround(c.K.fx * pc.x() / pc.z() + c.K.cx)), v = int(std::lround(c.K.fy * pc.y() / pc.z() + c.K.cy));
        std::string how = "outside image";
        if (u >= 0 && v >= 0 && u < c.K.width && v < c.K.height) {
          const float z = c.image.depth.at(u, v), zn = c.depth.at(u, v);
          const int who = c.image.instance.at(u, v);
          if (z > 0 && pc.z() <= z + 2) how = zn > 0 ? "seen" : "in a hole";
          else how = "hidden behind " + (who == gt ? std::string("the target") : who == -2 ? "the bin" : who < 0 ? "nothing" : "GT " + std::to_string(who));
          if (zn > 0 && how == "seen") {
            const Vec3d pn = c.K.Unproject(u, v, zn).cast<double>();
            how += detail::IsBinPoint(pn, c.bin_model.T_camera_bin.inverse(), c.bin_model, cfg.bin_point_margin_mm) ? " (bin point)" : "";
            bool in_sweep = false;
            for (const GripperPrimitive& gq : cfg.gripper.primitives)
              in_sweep |= detail::SweptHits(detail::PrepareSwept(gq, opening, cfg.sweep_margin_mm, cfg.gripper.approach_distance_mm), T_grasp_camera * pn);
            how += in_sweep ? " (measured in sweep)" : " (measured outside)";
            const int o = owner.at(u, v);
            if (in_sweep) how += o == top.instance ? (renders[std::size_t(top.instance)].At(u, v) > 0 ? " (owned by the target, on its render)" : " (owned by the target, beside its render)") : o >= 0 ? " (owned by " + std::to_string(o) + ")" : "";
          }
        }
        ++hits[gp.name + " " + how];
        if (std::getenv("BINPICK_BENCH_PIXELS")) {
          const Vec3d qp = sp.T_primitive_grasp * q;
          std::fprintf(stderr, "      px (%d,%d) GT z %.1f clean z %.1f noisy z %.1f who %d; in %s at (%.1f %.1f %.1f) half (%.1f %.1f %.1f)\n", u, v, pc.z(),
                       (u >= 0 && v >= 0 && u < c.K.width && v < c.K.height) ? c.image.depth.at(u, v) : -1.f,
                       (u >= 0 && v >= 0 && u < c.K.width && v < c.K.height) ? c.depth.at(u, v) : -1.f,
                       (u >= 0 && v >= 0 && u < c.K.width && v < c.K.height) ? c.image.instance.at(u, v) : -9, gp.name.c_str(),
                       qp.x(), qp.y(), qp.z(), sp.half.x(), sp.half.y(), sp.half.z());
        }
        break;
      }
    }
    if (hits.empty()) continue;
    std::string s;
    for (const auto& [k, n] : hits) s += (s.empty() ? "" : ", ") + k + " " + std::to_string(n);
    std::string as = "not detected";
    if (detected >= 0) {
      const Detection& dd = r.detections[std::size_t(detected)];
      const Pose3d D = T_camera_obj.inverse() * dd.T_camera_object;
      char buf[160];
      std::snprintf(buf, sizeof buf, "detected as %d, score %.2f, turned %.1f deg, moved %.1f mm, %zu alternative poses", detected, dd.score,
                    Eigen::AngleAxisd(D.linear()).angle() * 180 / M_PI, D.translation().norm(), dd.alternatives.size());
      as = buf;
    }
    std::fprintf(stderr, "    GT %zu (visib %.2f, %s): %s\n", i, c.image.gt[i].visib_fract, as.c_str(), s.c_str());
  }
  if (top.grasp.kind == GripperType::kParallel) {
    // The picked part itself: its GT surface in the sweep, against what the
    // planner's own check saw (the model samples at the estimated pose).
    const Pose3d T_camera_gt = c.T_camera_world * c.bin.instances[std::size_t(gt)].T_world_object;
    std::string s;
    for (const GripperPrimitive& gp : cfg.gripper.primitives) {
      const auto sp = detail::PrepareSwept(gp, opening, 0, cfg.gripper.approach_distance_mm);
      const auto sp_self = detail::PrepareSwept(gp, opening, cfg.self_clearance_mm, cfg.gripper.approach_distance_mm);
      int n_gt = 0, n_est = 0;
      for (const Vec3d& p : SurfacePoints(c.bin.types[c.bin.instances[std::size_t(gt)].type].mesh))
        n_gt += detail::SweptHits(sp, T_grasp_camera * T_camera_gt * p);
      int n_gt_samples = 0;
      for (const Vec3f& p : model.samples.positions) {
        n_est += detail::SweptHits(sp_self, T_grasp_camera * top.T_camera_object * p.cast<double>());
        n_gt_samples += detail::SweptHits(sp, T_grasp_camera * T_camera_gt * p.cast<double>());
      }
      if (n_gt || n_est)
        s += " " + gp.name + " GT " + std::to_string(n_gt) + " (model samples at the GT pose " + std::to_string(n_gt_samples) +
             ") / planned " + std::to_string(n_est);
    }
    std::fprintf(stderr, "    the part itself (%s approach, lift %.1f mm, jaw shift %.1f mm):%s\n",
                 top.grasp.reaimed ? "turned" : "model", top.grasp.lift_mm, top.grasp.jaw_shift_mm, s.empty() ? " clear" : s.c_str());
  }
  {
    const PickScene ps = MakePickScene(c.Scene());
    std::vector<InstanceRender> renders;
    for (const Detection& d : r.detections) renders.push_back(RenderDetection(model, d.T_camera_object, c.K));
    const Image<std::int32_t> owner = AssignPixels(ps, renders, cfg);
    const CheckOutcome jaw = top.grasp.kind == GripperType::kParallel
                                 ? CheckJawClearance(ps, top.grasp, owner, top.instance, r.bin, cfg)
                                 : CheckOutcome{};
    const CheckOutcome col = CheckCollisions(ps, owner, top.instance, top.T_camera_grasp, opening, r.bin, cfg);
    std::fprintf(stderr, "    replan: jaw %d (%s, %.0f), collisions %d (%s, %.0f)\n", jaw.ok, jaw.reason.c_str(), jaw.value,
                 col.ok, col.reason.c_str(), col.value);
    if (c.image.gt[gt].visib_fract < 0.95) {
      const OcclusionEstimate occ = EstimateOcclusion(ps, renders, top.instance, cfg);
      std::fprintf(stderr, "    occlusion estimate: silhouette %d visible %d occluded %d behind %d missing %d unexplained %d (%s)\n",
                   occ.silhouette_pixels, occ.visible_pixels, occ.occluded_pixels, occ.behind_pixels, occ.missing_pixels,
                   occ.unexplained_pixels, DescribeOcclusion(occ).c_str());
      // GT: who covers the target's silhouette, and what the sensor saw there.
      std::map<int, int> cover, cover_rendered, cover_missing;
      const InstanceRender& rt = renders[top.instance];
      const InstanceRender rgt = RenderDetection(model, c.T_camera_world * c.bin.instances[gt].T_world_object, c.K);
      for (std::size_t k = 0; k < c.image.gt[gt].mask.data.size(); ++k) {
        if (!c.image.gt[gt].mask.data[k] || c.image.gt[gt].mask_visib.data[k]) continue;
        const int who = c.image.instance.data[k];
        ++cover[who];
        const int u = int(k % std::size_t(c.K.width)), v = int(k / std::size_t(c.K.width));
        const float d = rt.At(u, v), z = c.depth.data[k];
        if (d > 0) ++cover_rendered[who];
        if (d > 0 && !(z > 0)) ++cover_missing[who];
        if (d > 0 && z > 0 && std::getenv("BINPICK_BENCH_PIXELS")) {
          std::string others;
          for (std::size_t j = 0; j < renders.size(); ++j)
            if (int(j) != top.instance && renders[j].At(u, v) > 0)
              others += " " + std::to_string(j) + ":" + std::to_string(int(std::lround(10 * renders[j].At(u, v))) / 10.0).substr(0, 5);
          std::fprintf(stderr, "      covered px (%d,%d) by GT %d: rendered target %.1f, measured %.1f, clean %.1f, GT target %.1f; other renders%s\n", u, v, who, d, z, c.image.depth.data[k], rgt.At(u, v), others.empty() ? " none" : others.c_str());
        }
      }
      if (std::getenv("BINPICK_BENCH_RESID")) {
        // Residual of the target's render against the scene, on the uncovered and the covered silhouette.
        double su = 0, sc = 0, sg = 0; int nu = 0, nc = 0, ng = 0;
        for (std::size_t k = 0; k < c.image.gt[gt].mask.data.size(); ++k) {
          const int u = int(k % std::size_t(c.K.width)), v = int(k / std::size_t(c.K.width));
          const float d = rt.At(u, v), z = c.depth.data[k];
          if (!(d > 0 && z > 0) || !c.image.gt[gt].mask.data[k]) continue;
          if (c.image.gt[gt].mask_visib.data[k]) su += z - d, ++nu; else sc += z - d, ++nc;
          if (rgt.At(u, v) > 0) sg += d - rgt.At(u, v), ++ng;
        }
        std::fprintf(stderr, "    residual scene - render: uncovered %.2f (%d px), covered %.2f (%d px); render - GT %.2f\n", su / std::max(1, nu), nu, sc / std::max(1, nc), nc, sg / std::max(1, ng));
      }
      for (const auto& [who, n] : cover) {
        int det = -1;
        double best = 1e30;
        if (who >= 0)
          for (std::size_t d = 0; d < r.detections.size(); ++d) {
            double a = 0;
            if (MatchGt(c, model, r.detections[d].T_camera_object, &a) == who && a < best) best = a, det = int(d);
          }
        std::fprintf(stderr, "    GT %d (visib %.2f) covers %d px of the target (%d inside the detected silhouette, %d of them without depth); %s\n", who,
                     who >= 0 ? c.image.gt[who].visib_fract : 0.0, n, cover_rendered[who], cover_missing[who],
                     det >= 0 ? ("detected as " + std::to_string(det) + ", ADI " + std::to_string(best) + ", score " + std::to_string(r.detections[det].score)).c_str() : "not detected");
      }
    }
  }
  for (const Pick& p : r.picks)
    std::fprintf(stderr, "    pick %d (score %.2f, height %.1f mm, occluded %.3f, rank %.3f%s%s)\n", p.instance, p.score, p.height_mm,
                 p.occluded_fraction, p.rank_value, p.tight_clearance ? ", tight" : "",
                 p.conflicting_instance >= 0 ? (", pose conflict with " + std::to_string(p.conflicting_instance)).c_str() : "");
  for (const Rejection& rej : r.rejected)
    std::fprintf(stderr, "    rejected %d (score %.2f): %s\n", rej.instance, rej.score, rej.reason.c_str());
}

}  // namespace

int Run(int argc, char** argv) {
  const bool verbose = std::getenv("BINPICK_BENCH_VERBOSE") != nullptr;
  // BINPICK_BENCH_SEEDS="1003,1017": only these bins (debugging).
  std::vector<int> only;
  if (const char* s = std::getenv("BINPICK_BENCH_SEEDS"))
    for (const char* p = s; *p;) {
      char* end = nullptr;
      const long v = std::strtol(p, &end, 10);
      if (end == p) break;
      only.push_back(int(v));
      p = *end ? end + 1 : end;
    }
  const int bins = argc > 1 ? std::atoi(argv[1]) : 50;
  const int count = argc > 2 ? std::atoi(argv[2]) : 12;
  const char* ds = std::getenv("BINPICK_BENCH_DOWNSCALE");
  const int downscale = ds ? std::max(1, std::atoi(ds)) : 2;
  std::vector<std::string> parts;
  for (int i = 3; i < argc; ++i) parts.push_back(argv[i]);
  if (parts.empty())
    for (const auto& p : sim::BuiltinParts()) parts.push_back(p.name);
  std::printf("| part | bins | with a pick | top-1 correct | full ms (median) | layered ms (median) | speedup |\n|---|---|---|---|---|---|---|\n");
  for (const std::string& part : parts) {
    const PartModel& model = TrainedModel(part);
    int picked = 0, correct = 0, correct_disc = 0, no_pick_bins = 0, tight = 0, tight_correct = 0;
    std::size_t detections_without_pick = 0;
    std::map<std::string, int> reasons;  // rejection codes in the bins without a pick
    std::map<std::string, int> wrong;    // failed criteria of the wrong top-1 picks
    std::vector<double> full_ms, layered_ms, full_detect_ms, layered_detect_ms;
    int detect_calls = 0, layers_searched = 0;
    for (int b = 0; b < bins; ++b) {
      if (!only.empty() && std::find(only.begin(), only.end(), 1000 + b) == only.end()) continue;
      const SimCase c = MakeSimCase(part, count, std::uint64_t(1000 + b), downscale);
      PickConfig cfg;
      cfg.bin = c.bin_model;
      cfg.depth_noise_mm = c.noise_sigma_mm;
      // Parts without a flat patch for the suction cup (ring rim, rod, tee
      // tubes) are picked with the two-finger preset.
      if (model.grasps.suction.empty()) cfg.gripper = TwoFingerGripperPreset();
      if (const char* e = std::getenv("BINPICK_BENCH_MIN_POINTS")) cfg.min_collision_points = std::atoi(e);
      if (const char* e = std::getenv("BINPICK_BENCH_REAIM")) cfg.reaim_parallel_grasps = std::atoi(e) != 0;
      if (const char* e = std::getenv("BINPICK_BENCH_SELF_CLEARANCE")) cfg.self_clearance_mm = std::atof(e);
      if (const char* e = std::getenv("BINPICK_BENCH_JAW_SHIFT")) cfg.max_jaw_shift_mm = std::atof(e);
      if (const char* e = std::getenv("BINPICK_BENCH_DEPTH_SIGMAS")) cfg.clearance_depth_sigmas = std::atof(e);
      if (const char* e = std::getenv("BINPICK_BENCH_FOOTPRINT")) cfg.clearance_footprint_fraction = std::atof(e);
      if (const char* e = std::getenv("BINPICK_BENCH_HOLE_WINDOW")) cfg.clearance_hole_window_px = std::atoi(e);
      if (const char* e = std::getenv("BINPICK_BENCH_OCCLUDER_SIGMAS")) cfg.occluder_in_front_sigmas = std::atof(e);
      if (const char* e = std::getenv("BINPICK_BENCH_NEIGHBOUR_SAMPLES")) cfg.min_neighbour_samples = std::atoi(e);
      if (const char* e = std::getenv("BINPICK_BENCH_MAX_CONFLICT")) cfg.max_pose_conflict = std::atof(e);
      if (const char* e = std::getenv("BINPICK_BENCH_OWN_HALO")) cfg.own_point_halo_mm = std::atof(e);
      if (const char* e = std::getenv("BINPICK_BENCH_FLOOR_MARGIN")) cfg.layers.floor_margin_steps = std::atof(e);
      DetectConfig dc;
      if (const char* e = std::getenv("BINPICK_BENCH_NEARSYM")) dc.near_symmetry.enabled = std::atoi(e) != 0;
      if (const char* e = std::getenv("BINPICK_BENCH_SECOND")) dc.second_pass.enabled = std::atoi(e) != 0;
      if (const char* e = std::getenv("BINPICK_BENCH_STRIDE")) dc.vote.reference_stride = std::atoi(e);
      if (const char* e = std::getenv("BINPICK_BENCH_AGREE_SIGMAS")) dc.near_symmetry.violation_sigmas = std::atof(e);
      const PickResult full = FullSearch(c.Scene(), {&model}, dc, cfg);
      const PickResult r = LayeredSearch(c.Scene(), {&model}, dc, cfg);
      full_ms.push_back(full.timings.total_ms);
      layered_ms.push_back(r.timings.total_ms);
      full_detect_ms.push_back(full.timings.detect_ms);
      layered_detect_ms.push_back(r.timings.detect_ms);
      for (const LayerStats& st : r.layers) detect_calls += 1 + st.widenings;
      layers_searched += int(r.layers.size());
      if (std::getenv("BINPICK_BENCH_LAYERS"))
        for (const LayerStats& st : r.layers)
          std::fprintf(stderr, "  bin %d layer %d band [%.0f, %.0f] widenings %d detections %zu best %.2f picks %zu detect %.0f ms plan %.0f ms\n",
                       1000 + b, st.layer, st.min_depth_mm, st.max_depth_mm, st.widenings, st.detections, st.best_score,
                       st.feasible_picks, st.detect_ms, st.plan_ms);
      if (r.picks.empty()) {
        ++no_pick_bins;
        detections_without_pick += r.detections.size();
        for (const Rejection& rej : r.rejected) {
          ++reasons[ToString(rej.code)];
          if (verbose)
            std::fprintf(stderr, "  seed %d: no pick; rejected %d (score %.2f, %d grasps tried): %s\n", 1000 + b, rej.instance,
                         rej.score, rej.grasps_tried, rej.reason.c_str());
        }
        continue;
      }
      ++picked;
      const Pick& top = r.picks[0];
      double adi = 0;
      const int gt = MatchGt(c, model, top.T_camera_object, &adi);
      if (gt < 0) {
        ++wrong["no GT part at the pose"];
        continue;
      }
      const double opening = top.grasp.kind == GripperType::kParallel ? JawOpening(cfg.gripper, top.grasp.width_mm) : 0;
      const GtGraspCheck g = CheckGraspAgainstGt(c, gt, top.T_camera_grasp, cfg, opening);
      const bool pose_ok = adi <= 0.1 * model.diameter, free = c.image.gt[gt].visib_fract >= 0.95,
                 clear = g.points_in_sweep == 0 && g.points_above_cup == 0, no_bin = g.bin == detail::BinContact::kNone,
                 self_clear = g.target_points_in_sweep == 0 && g.Holds();
      correct += pose_ok && free && clear && no_bin && self_clear;
      {
        // The footprint before FootprintOf: a disc of half the jaw opening.
        int disc_above = 0;
        if (top.grasp.kind == GripperType::kParallel)
          for (std::size_t k = 0; k < c.bin.instances.size(); ++k) {
            if (int(k) == gt) continue;
            const Pose3d T = top.T_camera_grasp.inverse() * c.T_camera_world * c.bin.instances[k].T_world_object;
            for (const Vec3d& p : SurfacePoints(c.bin.types[c.bin.instances[k].type].mesh)) {
              const Vec3d q = T * p;
              disc_above += q.z() < -1.0 && q.head<2>().norm() <= 0.5 * opening;
            }
          }
        correct_disc += pose_ok && free && g.points_in_sweep == 0 && (top.grasp.kind == GripperType::kParallel ? disc_above == 0 : g.points_above_cup == 0) &&
                        no_bin && self_clear;
      }
      tight += top.tight_clearance;
      if (std::getenv("BINPICK_BENCH_BEHIND")) {
        const PickScene ps = MakePickScene(c.Scene());
        std::vector<InstanceRender> renders;
        for (const Detection& d : r.detections) renders.push_back(RenderDetection(model, d.T_camera_object, c.K));
        const OcclusionEstimate occ = EstimateOcclusion(ps, renders, top.instance, cfg);
        std::fprintf(stderr, "BEHIND %s %d %s %.3f %d\n", part.c_str(), 1000 + b, (pose_ok && free && clear && no_bin && self_clear) ? "ok" : "wrong",
                     occ.silhouette_pixels ? double(occ.behind_pixels) / occ.silhouette_pixels : 0.0, occ.silhouette_pixels);
      }
      tight_correct += top.tight_clearance && pose_ok && free && clear && no_bin && self_clear;
      if (verbose && !(pose_ok && free && clear && no_bin && self_clear))
        ExplainWrongPick(c, model, r, cfg, gt, adi, 1000 + b);
      // Why a top-1 pick is wrong (every failed criterion counts).
      if (!pose_ok) ++wrong["wrong pose"];
      if (!free) ++wrong["GT visib < 0.95"];
      if (!clear) ++wrong["GT part in the gripper"];
      if (!no_bin) ++wrong["bin contact"];
      if (g.target_points_in_sweep != 0) ++wrong["gripper in the GT part itself"];
      if (!g.Holds()) ++wrong["the jaws hold under 2 mm of the part"];
    }
    auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v.empty() ? 0.0 : v[v.size() / 2];
    };
    const double fm = median(full_ms), lm = median(layered_ms);
    std::printf("| %s | %d | %d | %.1f %% | %.0f | %.0f | %.2fx |\n", part.c_str(), bins, picked,
                picked ? 100.0 * correct / picked : 0.0, fm, lm, lm > 0 ? fm / lm : 0.0);
    if (no_pick_bins > 0) {
      std::string why;
      for (const auto& [code, n] : reasons) why += (why.empty() ? "" : ", ") + code + " " + std::to_string(n);
      std::fprintf(stderr, "%s: %d bins without a pick (%zu detections; rejected: %s)\n", part.c_str(), no_pick_bins,
                   detections_without_pick, why.empty() ? "none" : why.c_str());
    }
    if (!layered_ms.empty())
      std::fprintf(stderr, "%s: detect ms (median) full %.0f, layered %.0f over %.2f layers and %.2f detect calls per bin\n",
                   part.c_str(), median(full_detect_ms), median(layered_detect_ms), double(layers_searched) / layered_ms.size(),
                   double(detect_calls) / layered_ms.size());
    if (correct_disc != correct)
      std::fprintf(stderr, "%s: top-1 correct %.1f %% with a disc of half the opening as the jaws' footprint\n", part.c_str(),
                   picked ? 100.0 * correct_disc / picked : 0.0);
    if (tight > 0) std::fprintf(stderr, "%s: %d top picks with tight clearance, %d of them correct\n", part.c_str(), tight, tight_correct);
    if (!wrong.empty()) {
      std::string why;
      for (const auto& [what, n] : wrong) why += (why.empty() ? "" : ", ") + what + " " + std::to_string(n);
      std::fprintf(stderr, "%s: wrong top-1 picks: %s\n", part.c_str(), why.c_str());
    }
    std::fflush(stdout);
  }
  return 0;
}

int main(int argc, char** argv) {
  binpick::RetainFreedMemory();
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_pick: %s\nusage: bench_pick [bins_per_part=50] [parts_per_bin=12] [part ...]\n", e.what());
    return 2;
  }
}

// Near-symmetric readings of a found instance: a rod with its collar at the
// other end, a disc face down, a tee with its branch into the pile. Their
// samples explain almost as many scene points as the true pose at the
// verification tolerance, so the voting, the score and the conflict rank
// cannot tell them apart. The rendered depth can: the collar is a 4 mm step
// over a hundred pixels. Each instance is compared, pixel by pixel, with its
// refined readings under the model's near-symmetries, at a tolerance taken
// from its own fit error (ResolveNearSymmetries). Not with its alternatives:
// a card's alternatives are other cards' readings of the same plane, which
// the depth cannot judge. The turned readings of an elongated part are first
// slid along its long axis (SlideAlongAxis).
#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "core/render.hpp"
#include "core/parallel.hpp"
#include "detect/internal.hpp"

namespace binpick {
namespace {

constexpr int kNeighbours[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};

// Pixel rectangle [u0, u1] x [v0, v1] covering the mesh at T, clipped to the
// image; false when it is empty or the mesh reaches behind the camera.
bool ProjectedBox(const TriangleMesh& mesh, const Pose3d& T, const CameraIntrinsics& K, int& u0, int& v0, int& u1,
                  int& v1) {
  double umin = std::numeric_limits<double>::infinity(), vmin = umin, umax = -umin, vmax = -umin;
  for (const Vec3f& p : mesh.vertices) {
    const Vec3d c = T * p.cast<double>();
    if (c.z() < 1.0) return false;
    const double u = K.fx * c.x() / c.z() + K.cx, v = K.fy * c.y() / c.z() + K.cy;
    umin = std::min(umin, u), umax = std::max(umax, u), vmin = std::min(vmin, v), vmax = std::max(vmax, v);
  }
  u0 = std::max(0, int(std::floor(umin))), v0 = std::max(0, int(std::floor(vmin)));
  u1 = std::min(K.width - 1, int(std::ceil(umax))), v1 = std::min(K.height - 1, int(std::ceil(vmax)));
  return u0 <= u1 && v0 <= v1;
}

// The long axis of an elongated part (object frame; a rod's): the samples'
// principal axis of largest spread, with their extent along it. Zero extent
// when the part is not elongated (that spread under 4x the next one).
struct LongAxis {
  Vec3d axis = Vec3d::UnitZ();
  double extent = 0;
};

LongAxis LongAxisOf(const PartModel& model) {
  LongAxis out;
  const auto& pts = model.samples.positions;
  if (pts.size() < 3) return out;
  Vec3d mean = Vec3d::Zero();
  for (const Vec3f& p : pts) mean += p.cast<double>();
  mean /= double(pts.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const Vec3f& p : pts) {
    const Vec3d q = p.cast<double>() - mean;
    C += q * q.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  if (!(es.eigenvalues()(2) >= 4.0 * es.eigenvalues()(1))) return out;
  out.axis = es.eigenvectors().col(2);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Vec3f& p : pts) {
    const double t = out.axis.dot(p.cast<double>());
    lo = std::min(lo, t), hi = std::max(hi, t);
  }
  out.extent = hi - lo;
  return out;
}

// A turned reading of an elongated part, slid along its axis to where its
// samples verify best: a rod read end for end is often also displaced along
// the axis, which ICP cannot undo (a shaft slides freely along itself).
Pose3d SlideAlongAxis(const OrganizedScene& scene, const PartModel& model, const Pose3d& T, const LongAxis& a,
                      const DetectConfig& config) {
  // Ranked by the samples alone: the outline test of the verification
  // (OutlineContinuesFlush) is for the refined pose, and doubles the cost.
  DetectConfig ranking = config;
  ranking.verify.max_flush_outline_fraction = 1;
  Pose3d best = T;
  double best_score = -1;
  for (int k = -8; k <= 8; ++k) {
    Pose3d Tk = T;
    Tk.translation() += T.linear() * (a.axis * (0.05 * double(k) * a.extent));
    const double score = VerifyOrganized(scene, model, Tk, ranking).score;
    if (score > best_score) best_score = score, best = Tk;
  }
  return best;
}

}  // namespace

std::vector<DepthAgreement> MeasureDepthAgreement(const OrganizedScene& scene, const PartModel& model,
                                                  const std::vector<Pose3d>& poses, double tolerance_mm,
                                                  double violation_sigmas) {
  std::vector<DepthAgreement> out(poses.size());
  if (model.mesh.vertices.empty() || model.mesh.faces.empty()) return out;
  const CameraIntrinsics& K = scene.K;
  int u0 = K.width, v0 = K.height, u1 = -1, v1 = -1;
  for (const Pose3d& T : poses) {
    int a0, b0, a1, b1;
    if (!ProjectedBox(model.mesh, T, K, a0, b0, a1, b1)) continue;
    u0 = std::min(u0, a0), v0 = std::min(v0, b0), u1 = std::max(u1, a1), v1 = std::max(v1, b1);
  }
  if (u1 < u0 || v1 < v0) return out;
  RenderConfig rc;
  rc.window = {u0, v0, u1 - u0 + 1, v1 - v0 + 1};
  double violation_mm = tolerance_mm;
  std::vector<double> residuals;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    // A closed, outward-wound mesh renders the same with its back faces
    // culled, in about half the time (the tee: 0.8 ms a reading).
    const RenderOutput r = RenderDepth({RenderInstance{&model.mesh, poses[k], model.mesh_closed_outward}}, K, rc);
    DepthAgreement& a = out[k];
    const int W = r.depth.width, H = r.depth.height;
    // Scene minus rendered depth at the counted pixels that have a measurement.
    residuals.clear();
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const float zm = r.depth.at(u, v);
        if (!(zm > 0)) continue;
        // Only pixels inside the rendered surface: at its outline and at its
        // own depth steps the sensor mixes or shadows the depths on both sides.
        const double jump = tolerance_mm + 3.0 * double(zm) / K.fx;
        bool inner = u > 0 && v > 0 && u + 1 < W && v + 1 < H;
        for (int n = 0; n < 4 && inner; ++n) {
          const float zn = r.depth.at(u + kNeighbours[n][0], v + kNeighbours[n][1]);
          inner = zn > 0 && std::abs(double(zn) - double(zm)) <= jump;
        }
        if (!inner) continue;
        ++a.silhouette;
        const float zs = scene.depth.at(u + u0, v + v0);
        if (zs > 0) residuals.push_back(double(zs) - double(zm));
      }
    if (k == 0) {
      // The sensor's per-pixel noise at this instance: the robust spread of
      // the first pose's residuals near its surface (occluders and the
      // background farther than 3 tolerances left out).
      std::vector<double> near;
      for (const double d : residuals)
        if (std::abs(d) <= 3.0 * tolerance_mm) near.push_back(d);
      if (near.size() >= 10) {
        auto mid = near.begin() + std::ptrdiff_t(near.size() / 2);
        std::nth_element(near.begin(), mid, near.end());
        const double median = *mid;
        for (double& d : near) d = std::abs(d - median);
        std::nth_element(near.begin(), mid, near.end());
        a.noise_mm = 1.4826 * *mid;
      }
      if (violation_sigmas > 0) violation_mm = std::max(tolerance_mm, violation_sigmas * a.noise_mm);
    }
    for (const double d : residuals) {
      if (std::abs(d) <= tolerance_mm) {
        ++a.explained;
        a.fit += 1.0 - (d / tolerance_mm) * (d / tolerance_mm);
      } else if (d > violation_mm) {
        ++a.violated;
      }
    }
  }
  return out;
}

double DepthAgreement::Net(double free_space_weight) const { return fit - free_space_weight * double(violated); }

bool ResolveNearSymmetries(const OrganizedScene& scene, const PartModel& model, Detection& d, const DetectConfig& config,
                           const std::optional<Floor3d>& support) {
  const std::vector<Pose3d>& near = model.near_symmetries;
  if (near.empty()) return false;
  // The readings: the pose, and the pose turned by each near-symmetry and
  // refined. A reading whose samples verify clearly worse than the pose's (a
  // tee's branch turned into empty space) is not rendered.
  std::vector<Pose3d> poses = {d.T_camera_object};
  std::vector<double> rms = {d.icp_rms_mm};
  std::vector<VerifyResult> verified(1);
  const LongAxis long_axis = LongAxisOf(model);
  // Readings that reach through the support (a bracket's upright pushed into
  // the floor) cannot be: they are neither verified nor rendered.
  const double max_penetration = config.refine.max_floor_penetration_diam * model.diameter;
  const auto possible = [&](const Pose3d& T) {
    return !support || !(max_penetration > 0) || detect_internal::FloorPenetration(model, T, *support) <= max_penetration;
  };
  for (const Pose3d& S : near) {
    Pose3d turned = d.T_camera_object * S;
    if (long_axis.extent > 0) turned = SlideAlongAxis(scene, model, turned, long_axis, config);
    const IcpResult icp = RefineIcpOrganized(scene, model, turned, config);
    if (icp.rms_mm < 0 || !possible(icp.T_camera_object)) continue;
    VerifyResult v = VerifyOrganized(scene, model, icp.T_camera_object, config);
    if (v.score < std::max(config.min_score, config.near_symmetry.min_score_fraction * d.score)) continue;
    poses.push_back(icp.T_camera_object);
    rms.push_back(icp.rms_mm);
    verified.push_back(std::move(v));
  }
  if (poses.size() == 1) return false;
  const double fine = config.near_symmetry.max_tolerance_rel * model.sampling_step;
  const double tol = d.icp_rms_mm > 0 ? std::clamp(config.near_symmetry.rms_factor * d.icp_rms_mm, 0.5, fine) : fine;
  const std::vector<DepthAgreement> agree =
      MeasureDepthAgreement(scene, model, poses, tol, config.near_symmetry.violation_sigmas);
  const double fsw = config.near_symmetry.free_space_weight;
  // The pose itself through the support: the best possible reading replaces
  // it, by any lead.
  const bool pose_possible = possible(d.T_camera_object);
  std::size_t best = pose_possible ? 0 : 1;
  for (std::size_t k = best + 1; k < poses.size(); ++k)
    if (agree[k].Net(fsw) > agree[best].Net(fsw)) best = k;
  const double margin = std::max(3.0, config.near_symmetry.margin * double(agree[0].silhouette));
  if (pose_possible && (best == 0 || agree[best].Net(fsw) < agree[0].Net(fsw) + margin))
    return false;
  const VerifyResult& v = verified[best];
  const Pose3d previous = d.T_camera_object;
  d.T_camera_object = poses[best];
  d.icp_rms_mm = rms[best];
  d.score = v.score;
  d.visible_fraction = v.visible_fraction;
  d.free_space_violation = v.free_space_violation;
  d.occluded_fraction = v.occluded_fraction;
  // The reading it replaces stays an alternative (pick planning clears both).
  std::erase_if(d.alternatives, [&](const Pose3d& a) {
    return RotationAngle(a.linear(), d.T_camera_object.linear()) <= config.cluster.rotation_deg * M_PI / 180.0;
  });
  if (config.conflicts.max_alternatives > 0 &&
      RotationAngle(previous.linear(), d.T_camera_object.linear()) > config.cluster.rotation_deg * M_PI / 180.0)
    d.alternatives.insert(d.alternatives.begin(), previous);
  if (int(d.alternatives.size()) > std::max(0, config.conflicts.max_alternatives))
    d.alternatives.resize(std::size_t(std::max(0, config.conflicts.max_alternatives)));
  return true;
}

void ResolveAllNearSymmetries(const OrganizedScene& scene, const std::vector<const PartModel*>& models,
                              const std::optional<Floor3d>& support, const DetectConfig& config,
                              std::vector<Detection>& instances) {
  ParallelFor(instances.size(), config.threads, [&](std::size_t i) {
    Detection& d = instances[i];
    const PartModel& model = *models[std::size_t(d.model_index)];
    if (!ResolveNearSymmetries(scene, model, d, config, support)) return;
    PruneSymmetricAlternatives(d, model, config);
  }, 1);
  std::stable_sort(instances.begin(), instances.end(), [](const Detection& a, const Detection& b) { return a.score > b.score; });
}

}  // namespace binpick

// Refinement: point-to-plane ICP (Chen & Medioni 1992; Low 2004 linearisation)
// with a Tukey biweight kernel. Organized scenes use projective association
// (the model point's pixel), clouds a kd-tree over the scene samples. The
// association distance shrinks linearly over the iterations.
#include <algorithm>
#include <cmath>

#include "detect/internal.hpp"

namespace binpick {
namespace {

using Vec6d = Eigen::Matrix<double, 6, 1>;
using Mat6d = Eigen::Matrix<double, 6, 6>;

// One correspondence: model point p (camera frame, current pose), scene point
// q with normal nq.
struct Match {
  Vec3f p, q, nq;
};

// Finds correspondences for the current pose; returns how many.
template <typename Associate>
void Collect(const PartModel& model, const Pose3f& T, const Vec3f& to_camera, float max_dist, float cos_normal,
             Associate&& associate, std::vector<Match>& matches) {
  matches.clear();
  std::vector<std::uint32_t> all;
  const auto& visible = detect_internal::VisibleSamples(model, T.linear(), to_camera, all);
  const Mat3f R = T.linear();
  for (std::uint32_t i : visible) {
    if (i >= model.samples.size()) continue;
    const Vec3f p = T * model.samples.positions[i];
    const Vec3f n = R * model.samples.normals[i];
    Vec3f q, nq;
    if (!associate(p, n, q, nq)) continue;
    if ((p - q).squaredNorm() > max_dist * max_dist) continue;
    if (nq.dot(n) < cos_normal) continue;
    matches.push_back({p, q, nq});
  }
}

// Point-to-plane RMS over matches with |r| < c.
double Rms(const std::vector<Match>& matches, float c, int& inliers) {
  double s = 0;
  inliers = 0;
  for (const Match& m : matches) {
    const double r = m.nq.dot(m.p - m.q);
    if (std::abs(r) >= c) continue;
    s += r * r;
    ++inliers;
  }
  return inliers ? std::sqrt(s / inliers) : -1;
}

template <typename Associate, typename ToCamera>
IcpResult RunIcp(const PartModel& model, const Pose3d& T0, const DetectConfig& config, int iterations,
                 Associate&& associate, ToCamera&& to_camera) {
  IcpResult out;
  out.T_camera_object = T0;
  const double step = model.sampling_step;
  const float c = float(config.refine.tukey_rel * step);
  const float cos_normal = float(std::cos(60.0 * M_PI / 180.0));
  const Vec3f centre_obj = detect_internal::ModelCentre(model);
  std::vector<Match> matches;
  Pose3d T = T0;
  const int iters = std::max(0, iterations);
  for (int it = 0; it < iters; ++it) {
    const double f = iters > 1 ? double(it) / (iters - 1) : 1.0;
    const float max_dist =
        float(step * (config.refine.max_distance_rel + f * (config.refine.final_distance_rel - config.refine.max_distance_rel)));
    const Pose3f Tf = T.cast<float>();
    Collect(model, Tf, to_camera(Tf, centre_obj), max_dist, cos_normal, associate, matches);
    if (matches.size() < 6) break;
    // Linearised about the part centre for conditioning:
    // r(x) = nq . (p + w x (p - c) + v - q),  x = (w, v).
    const Vec3d centre = (T * centre_obj.cast<double>());
    Mat6d A = Mat6d::Zero();
    Vec6d b = Vec6d::Zero();
    int used = 0;
    for (const Match& m : matches) {
      const Vec3d p = m.p.cast<double>(), q = m.q.cast<double>(), n = m.nq.cast<double>();
      const double r = n.dot(p - q);
      if (std::abs(r) >= c) continue;
      const double u = r / c;
      const double w = (1 - u * u) * (1 - u * u);  // Tukey biweight
      Vec6d J;
      J.head<3>() = (p - centre).cross(n);
      J.tail<3>() = n;
      A += w * J * J.transpose();
      b -= w * J * r;
      ++used;
    }
    if (used < 6) break;
    const Vec6d x = A.ldlt().solve(b);
    if (!x.allFinite()) break;
    const Vec3d omega = x.head<3>();
    Pose3d dT = Pose3d::Identity();
    const double angle = omega.norm();
    if (angle > 1e-12) dT.linear() = Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix();
    // Rotation about the centre, then translation.
    dT.translation() = centre - dT.linear() * centre + x.tail<3>();
    T = dT * T;
    T = OrthonormalizePose(T);
    out.iterations = it + 1;
    if (angle < 1e-5 && x.tail<3>().norm() < 1e-3) break;
  }
  // Final fit error at the final pose with the final association distance.
  const Pose3f Tf = T.cast<float>();
  Collect(model, Tf, to_camera(Tf, centre_obj), float(step * config.refine.final_distance_rel), cos_normal, associate,
          matches);
  out.rms_mm = Rms(matches, c, out.inliers);
  out.T_camera_object = T;
  return out;
}

IcpResult IcpOrganized(const OrganizedScene& scene, const PartModel& model, const Pose3d& T_camera_object,
                       const DetectConfig& config, int iterations) {
  const float fx = float(scene.K.fx), fy = float(scene.K.fy), cx = float(scene.K.cx), cy = float(scene.K.cy);
  const int W = scene.points.width, H = scene.points.height;
  auto associate = [&](const Vec3f& p, const Vec3f& n, Vec3f& q, Vec3f& nq) {
    if (!(p.z() > 0) || n.dot(p) >= 0) return false;
    const int u = int(std::lround(fx * p.x() / p.z() + cx));
    const int v = int(std::lround(fy * p.y() / p.z() + cy));
    if (u < 0 || v < 0 || u >= W || v >= H) return false;
    q = scene.points.at(u, v);
    nq = scene.normals.at(u, v);
    return std::isfinite(q.z()) && std::isfinite(nq.x());
  };
  auto to_camera = [](const Pose3f& T, const Vec3f& centre) { return Vec3f(-(T * centre).normalized()); };
  return RunIcp(model, T_camera_object, config, iterations, associate, to_camera);
}

IcpResult IcpCloud(const ScenePoints& scene, const SceneKdTree& tree, const PartModel& model,
                   const Pose3d& T_camera_object, const DetectConfig& config, int iterations) {
  const Vec3f to_sensor = scene.towards_sensor;
  auto associate = [&](const Vec3f& p, const Vec3f& n, Vec3f& q, Vec3f& nq) {
    if (n.dot(to_sensor) <= 0) return false;
    std::uint32_t j = 0;
    float d2 = 0;
    if (!tree.Nearest(p, j, d2)) return false;
    q = scene.positions[j];
    nq = scene.normals[j];
    if (!std::isfinite(nq.x())) return false;
    if (nq.dot(n) < 0) nq = -nq;  // scan normals may face either way
    return true;
  };
  auto to_camera = [&](const Pose3f&, const Vec3f&) { return to_sensor; };
  return RunIcp(model, T_camera_object, config, iterations, associate, to_camera);
}

}  // namespace

IcpResult RefineIcpOrganized(const OrganizedScene& scene, const PartModel& model, const Pose3d& T_camera_object,
                             const DetectConfig& config) {
  return IcpOrganized(scene, model, T_camera_object, config, config.refine.iterations);
}

IcpResult RefineIcpCloud(const ScenePoints& scene, const SceneKdTree& tree, const PartModel& model,
                         const Pose3d& T_camera_object, const DetectConfig& config) {
  return IcpCloud(scene, tree, model, T_camera_object, config, config.refine.iterations);
}

IcpResult MeasureFitOrganized(const OrganizedScene& scene, const PartModel& model, const Pose3d& T_camera_object,
                              const DetectConfig& config) {
  return IcpOrganized(scene, model, T_camera_object, config, 0);
}

IcpResult MeasureFitCloud(const ScenePoints& scene, const SceneKdTree& tree, const PartModel& model,
                          const Pose3d& T_camera_object, const DetectConfig& config) {
  return IcpCloud(scene, tree, model, T_camera_object, config, 0);
}

}  // namespace binpick

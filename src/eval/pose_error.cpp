// BOP pose error functions (see pose_error.hpp; the toolkit's pose_error.py,
// visibility.py and misc.py are the reference for every formula here).
#include "eval/pose_error.hpp"

#include <cmath>
#include <limits>
#include <nanoflann.hpp>
#include <string>

#include "core/error.hpp"
#include "core/render.hpp"

namespace binpick::eval {
namespace {

// Distance from the camera centre of the point at depth d seen at normalised
// image coordinates (x, y) = ((u - cx) / fx, (v - cy) / fy), as misc.py computes it.
inline double PixelDistance(double x, double y, double d) { return std::sqrt((x * d) * (x * d) + (y * d) * (y * d) + d * d); }

// visibility._estimate_visib_mask, "bop19" mode, for one pixel (distances in
// mm, 0 = none). The toolkit compares in float32.
inline bool IsVisible(double dist_model, double dist_test, double delta_mm) {
  const float diff = float(dist_model) - float(dist_test);
  return (diff <= delta_mm || dist_test == 0) && dist_model > 0;
}

std::vector<Vec3d> TransformPoints(const Pose3d& T, const std::vector<Vec3f>& points) {
  std::vector<Vec3d> out(points.size());
  const Mat3d R = T.linear();
  const Vec3d t = T.translation();
  for (std::size_t i = 0; i < points.size(); ++i) out[i] = R * points[i].cast<double>() + t;
  return out;
}

// misc.project_pts: (K (R p + t)) divided by its third coordinate.
std::vector<Eigen::Vector2d> ProjectPoints(const Pose3d& T, const CameraIntrinsics& K, const std::vector<Vec3f>& points) {
  const Mat3d KR = K.K() * T.linear();
  const Vec3d Kt = K.K() * T.translation();
  std::vector<Eigen::Vector2d> out(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3d x = KR * points[i].cast<double>() + Kt;
    out[i] = Eigen::Vector2d(x.x() / x.z(), x.y() / x.z());
  }
  return out;
}

// nanoflann adaptor over a borrowed vector of points (must outlive the index).
struct PointsAdaptor {
  const std::vector<Vec3d>& pts;
  std::size_t kdtree_get_point_count() const { return pts.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return pts[i][int(d)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointsAdaptor>, PointsAdaptor, 3,
                                                   std::size_t>;

void CheckSameSize(const DepthImage& a, const DepthImage& b, const char* what) {
  if (a.width != b.width || a.height != b.height)
    throw InputError("VSD", std::string(what) + " is " + std::to_string(b.width) + "x" + std::to_string(b.height) +
                                " but the test depth image is " + std::to_string(a.width) + "x" + std::to_string(a.height));
}

}  // namespace

double Add(const Pose3d& T_camera_est, const Pose3d& T_camera_gt, const std::vector<Vec3f>& points) {
  if (points.empty()) throw InputError("ADD", "the model has no points");
  const std::vector<Vec3d> est = TransformPoints(T_camera_est, points);
  const std::vector<Vec3d> gt = TransformPoints(T_camera_gt, points);
  double sum = 0;
  for (std::size_t i = 0; i < est.size(); ++i) sum += (est[i] - gt[i]).norm();
  return sum / double(points.size());
}

struct ModelPointIndex::Impl {
  std::vector<Vec3d> points;  // object frame
  PointsAdaptor adaptor{points};
  KdTree tree{3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10)};
};

ModelPointIndex::ModelPointIndex(const std::vector<Vec3f>& points) {
  if (points.empty()) throw InputError("ADI", "the model has no points");
  std::vector<Vec3d> pts(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) pts[i] = points[i].cast<double>();
  impl_ = std::make_unique<Impl>();
  impl_->points = std::move(pts);
  impl_->tree.buildIndex();
}

ModelPointIndex::~ModelPointIndex() = default;

double ModelPointIndex::Adi(const Pose3d& T_camera_est, const Pose3d& T_camera_gt) const {
  // The shortcut needs an exact rotation; BOP files may hold rotations with
  // ~1e-3 of drift, which the toolkit applies as they are: compute as it does.
  if (!IsRotation(T_camera_est.linear(), 1e-9) || !IsRotation(T_camera_gt.linear(), 1e-9)) {
    std::vector<Vec3f> pts(impl_->points.size());
    for (std::size_t i = 0; i < pts.size(); ++i) pts[i] = impl_->points[i].cast<float>();
    return eval::Adi(T_camera_est, T_camera_gt, pts);
  }
  // || T_gt p - T_est q || = || T_est^-1 T_gt p - q || for a rigid T_est.
  const Pose3d T_est_gt = T_camera_est.inverse(Eigen::Isometry) * T_camera_gt;
  double sum = 0;
  for (const Vec3d& p : impl_->points) {
    const Vec3d q = T_est_gt * p;
    std::size_t nearest = 0;
    double dist_sq = 0;
    impl_->tree.knnSearch(q.data(), 1, &nearest, &dist_sq);
    sum += std::sqrt(dist_sq);
  }
  return sum / double(impl_->points.size());
}

double Adi(const Pose3d& T_camera_est, const Pose3d& T_camera_gt, const std::vector<Vec3f>& points) {
  if (points.empty()) throw InputError("ADI", "the model has no points");
  const std::vector<Vec3d> est = TransformPoints(T_camera_est, points);
  const std::vector<Vec3d> gt = TransformPoints(T_camera_gt, points);
  PointsAdaptor adaptor{est};
  KdTree index(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  index.buildIndex();
  double sum = 0;
  for (const Vec3d& q : gt) {
    std::size_t nearest = 0;
    double dist_sq = 0;
    index.knnSearch(q.data(), 1, &nearest, &dist_sq);
    sum += std::sqrt(dist_sq);
  }
  return sum / double(points.size());
}

std::vector<Pose3d> SymmetryTransformations(const BopModelInfo& info, double max_sym_disc_step) {
  if (!(max_sym_disc_step > 0) || !std::isfinite(max_sym_disc_step))
    throw InputError("max_sym_disc_step", "must be a positive fraction of the diameter");
  std::vector<Pose3d> discrete{Pose3d::Identity()};
  discrete.insert(discrete.end(), info.symmetries_discrete.begin(), info.symmetries_discrete.end());

  std::vector<Pose3d> continuous;
  for (const BopContinuousSymmetry& sym : info.symmetries_continuous) {
    const double axis_norm = sym.axis.norm();
    if (!(axis_norm > 0) || !std::isfinite(axis_norm))
      throw InputError("models_info.json", "a continuous symmetry has a zero or non-finite axis");
    const Vec3d axis = sym.axis / axis_norm;
    // (pi * diameter) / (max_sym_disc_step * diameter) = number of steps.
    const int steps = int(std::ceil(M_PI / max_sym_disc_step));
    const double step = 2.0 * M_PI / steps;
    for (int i = 0; i < steps; ++i) {
      Pose3d T = Pose3d::Identity();
      T.linear() = Eigen::AngleAxisd(i * step, axis).toRotationMatrix();
      T.translation() = -T.linear() * sym.offset + sym.offset;
      continuous.push_back(T);
    }
  }
  if (continuous.empty()) return discrete;
  std::vector<Pose3d> out;
  out.reserve(discrete.size() * continuous.size());
  for (const Pose3d& d : discrete) {
    for (const Pose3d& c : continuous) {
      Pose3d T = Pose3d::Identity();
      T.linear() = c.linear() * d.linear();
      T.translation() = c.linear() * d.translation() + c.translation();
      out.push_back(T);
    }
  }
  return out;
}

double Mssd(const Pose3d& T_camera_est, const Pose3d& T_camera_gt, const std::vector<Vec3f>& points,
            const std::vector<Pose3d>& symmetries) {
  if (points.empty()) throw InputError("MSSD", "the model has no points");
  if (symmetries.empty()) throw InputError("MSSD", "the symmetry set is empty (it must hold at least the identity)");
  const std::vector<Vec3d> est = TransformPoints(T_camera_est, points);
  double best = std::numeric_limits<double>::infinity();
  for (const Pose3d& S : symmetries) {
    const Mat3d R = T_camera_gt.linear() * S.linear();
    const Vec3d t = T_camera_gt.linear() * S.translation() + T_camera_gt.translation();
    // The max over points only matters while it stays below the best so far.
    const double best_sq = best * best;
    double max_sq = 0;
    for (std::size_t i = 0; i < points.size() && max_sq < best_sq; ++i)
      max_sq = std::max(max_sq, (est[i] - (R * points[i].cast<double>() + t)).squaredNorm());
    if (max_sq < best_sq) best = std::sqrt(max_sq);
  }
  return best;
}

double Mspd(const Pose3d& T_camera_est, const Pose3d& T_camera_gt, const CameraIntrinsics& K,
            const std::vector<Vec3f>& points, const std::vector<Pose3d>& symmetries) {
  if (points.empty()) throw InputError("MSPD", "the model has no points");
  if (symmetries.empty()) throw InputError("MSPD", "the symmetry set is empty (it must hold at least the identity)");
  const std::vector<Eigen::Vector2d> est = ProjectPoints(T_camera_est, K, points);
  double best = std::numeric_limits<double>::infinity();
  for (const Pose3d& S : symmetries) {
    Pose3d T_gt_sym = Pose3d::Identity();
    T_gt_sym.linear() = T_camera_gt.linear() * S.linear();
    T_gt_sym.translation() = T_camera_gt.linear() * S.translation() + T_camera_gt.translation();
    const std::vector<Eigen::Vector2d> gt = ProjectPoints(T_gt_sym, K, points);
    double max_d = 0;
    for (std::size_t i = 0; i < points.size(); ++i) max_d = std::max(max_d, (est[i] - gt[i]).norm());
    if (max_d < best) best = max_d;
  }
  return best;
}

Image<double> DepthToDistance(const DepthImage& depth, const CameraIntrinsics& K) {
  Image<double> dist(depth.width, depth.height, 0.0);
  for (int v = 0; v < depth.height; ++v) {
    const double y = (v - K.cy) / K.fy;
    for (int u = 0; u < depth.width; ++u) {
      dist.at(u, v) = PixelDistance((u - K.cx) / K.fx, y, depth.at(u, v));
    }
  }
  return dist;
}

Mask EstimateVisibMaskGt(const Image<double>& dist_test, const Image<double>& dist_gt, double delta_mm) {
  Mask visib(dist_test.width, dist_test.height, 0);
  for (std::size_t p = 0; p < visib.data.size(); ++p) {
    visib.data[p] = IsVisible(dist_gt.data[p], dist_test.data[p], delta_mm) ? 255 : 0;
  }
  return visib;
}

Mask EstimateVisibMaskEst(const Image<double>& dist_test, const Image<double>& dist_est, const Mask& visib_gt,
                          double delta_mm) {
  Mask visib = EstimateVisibMaskGt(dist_test, dist_est, delta_mm);
  for (std::size_t p = 0; p < visib.data.size(); ++p)
    if (visib_gt.data[p] && dist_est.data[p] > 0) visib.data[p] = 255;
  return visib;
}

bool SphereProjectionsOverlap(double radius_mm, const Vec3d& center_a, const Vec3d& center_b) {
  if (center_a.z() == 0 || center_b.z() == 0) return false;
  const Eigen::Vector2d proj_a = (center_a / center_a.z()).head<2>();
  const Eigen::Vector2d proj_b = (center_b / center_b.z()).head<2>();
  const double proj_dist = (proj_a - proj_b).norm();
  const double proj_dist_thresh = radius_mm * (1.0 / center_a.z() + 1.0 / center_b.z());
  return proj_dist < proj_dist_thresh;
}

std::vector<double> VsdFromRenders(const DepthImage& depth_test, const DepthImage& depth_est,
                                   const DepthImage& depth_gt, const CameraIntrinsics& K, const VsdParams& params) {
  CheckSameSize(depth_test, depth_est, "the rendered estimate");
  CheckSameSize(depth_test, depth_gt, "the rendered ground truth");
  if (params.normalized_by_diameter && !(params.diameter_mm > 0))
    throw InputError("VSD", "the model diameter must be positive to normalise by it");
  const int W = depth_test.width, H = depth_test.height;
  // Only pixels covered by one of the two renders can enter any mask: scan
  // their bounding box (the result is the same as over the whole image).
  int u0 = W, v0 = H, u1 = -1, v1 = -1;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u)
      if (depth_est.at(u, v) > 0 || depth_gt.at(u, v) > 0) {
        u0 = std::min(u0, u), u1 = std::max(u1, u);
        v0 = std::min(v0, v), v1 = std::max(v1, v);
      }
  std::vector<double> dists;  // |dist_gt - dist_est| over the intersection of the masks
  std::size_t union_count = 0, inter_count = 0;
  for (int v = v0; v <= v1; ++v) {
    const double y = (v - K.cy) / K.fy;
    for (int u = u0; u <= u1; ++u) {
      const double x = (u - K.cx) / K.fx;
      const double d_test = PixelDistance(x, y, depth_test.at(u, v));
      const double d_est = PixelDistance(x, y, depth_est.at(u, v));
      const double d_gt = PixelDistance(x, y, depth_gt.at(u, v));
      const bool visib_gt = IsVisible(d_gt, d_test, params.delta_mm);
      const bool visib_est = IsVisible(d_est, d_test, params.delta_mm) || (visib_gt && d_est > 0);
      if (visib_gt || visib_est) ++union_count;
      if (visib_gt && visib_est) {
        ++inter_count;
        dists.push_back(std::abs(d_gt - d_est));
      }
    }
  }
  std::vector<double> errors(params.taus.size(), 1.0);
  if (union_count == 0) return errors;
  if (params.normalized_by_diameter)
    for (double& d : dists) d /= params.diameter_mm;
  const std::size_t comp_count = union_count - inter_count;
  for (std::size_t k = 0; k < params.taus.size(); ++k) {
    std::size_t costs = 0;
    for (double d : dists) costs += d >= params.taus[k] ? 1 : 0;
    errors[k] = double(costs + comp_count) / double(union_count);
  }
  return errors;
}

DepthImage RenderModelDepth(const TriangleMesh& mesh, const Pose3d& T_camera_object, const CameraIntrinsics& K,
                            double z_near_mm) {
  RenderConfig config;
  config.z_near_mm = z_near_mm;
  return RenderDepth({RenderInstance{&mesh, T_camera_object}}, K, config, 1).depth;
}

std::vector<double> Vsd(const Pose3d& T_camera_est, const Pose3d& T_camera_gt, const DepthImage& depth_test,
                        const CameraIntrinsics& K, const TriangleMesh& mesh, const VsdParams& params) {
  const DepthImage depth_est = RenderModelDepth(mesh, T_camera_est, K, params.render_z_near_mm);
  const DepthImage depth_gt = RenderModelDepth(mesh, T_camera_gt, K, params.render_z_near_mm);
  return VsdFromRenders(depth_test, depth_est, depth_gt, K, params);
}

}  // namespace binpick::eval

#include "pick/sweep.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace binpick::detail {
namespace {

// Intersects [lo, hi] with {s : a0 + s * d in [-h, h]}.
bool ClipSlab(double a0, double d, double h, double& lo, double& hi) {
  if (std::abs(d) < 1e-12) return a0 >= -h && a0 <= h;
  double t0 = (-h - a0) / d, t1 = (h - a0) / d;
  if (t0 > t1) std::swap(t0, t1);
  lo = std::max(lo, t0);
  hi = std::min(hi, t1);
  return lo <= hi;
}

using Vec2 = Eigen::Vector2d;

double Cross(const Vec2& o, const Vec2& a, const Vec2& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// Andrew's monotone chain, counter-clockwise.
std::vector<Vec2> ConvexHull(std::vector<Vec2> pts) {
  std::sort(pts.begin(), pts.end(), [](const Vec2& a, const Vec2& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  if (pts.size() < 3) return pts;
  std::vector<Vec2> hull(2 * pts.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && Cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && Cross(hull[k - 2], hull[k - 1], pts[i - 1]) <= 0) --k;
    hull[k++] = pts[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

// Sutherland-Hodgman against the half-plane n . p >= c.
std::vector<Vec2> ClipHalfPlane(const std::vector<Vec2>& poly, const Vec2& n, double c) {
  std::vector<Vec2> out;
  const std::size_t m = poly.size();
  for (std::size_t i = 0; i < m; ++i) {
    const Vec2& p = poly[i];
    const Vec2& q = poly[(i + 1) % m];
    const double dp = n.dot(p) - c, dq = n.dot(q) - c;
    if (dp >= 0) out.push_back(p);
    if ((dp >= 0) != (dq >= 0)) out.push_back(p + (dp / (dp - dq)) * (q - p));
  }
  return out;
}

// Vertices of the swept hull in the grasp frame.
std::vector<Vec3d> SweptHullGrasp(const SweptPrimitive& sp) {
  std::vector<Vec3d> local;
  const GripperPrimitive& p = *sp.primitive;
  if (p.shape == PrimitiveShape::kBox) {
    for (int i = 0; i < 8; ++i)
      local.emplace_back((i & 1) ? sp.half.x() : -sp.half.x(), (i & 2) ? sp.half.y() : -sp.half.y(),
                         (i & 4) ? sp.half.z() : -sp.half.z());
  } else {
    constexpr int kSides = 16;
    const double r = sp.half.x() / std::cos(M_PI / kSides);  // circumscribed polygon
    for (int i = 0; i < kSides; ++i) {
      const double a = 2 * M_PI * i / kSides;
      local.emplace_back(r * std::cos(a), r * std::sin(a), -sp.half.z());
      local.emplace_back(r * std::cos(a), r * std::sin(a), sp.half.z());
    }
  }
  const Pose3d T_grasp_primitive = sp.T_primitive_grasp.inverse();
  std::vector<Vec3d> out;
  out.reserve(2 * local.size());
  for (const Vec3d& l : local) {
    const Vec3d g = T_grasp_primitive * l;
    out.push_back(g);
    out.push_back(g - Vec3d(0, 0, sp.sweep_mm));
  }
  return out;
}

}  // namespace

SweptPrimitive PrepareSwept(const GripperPrimitive& p, double opening_mm, double margin_mm, double sweep_mm) {
  SweptPrimitive sp;
  sp.primitive = &p;
  sp.T_primitive_grasp = PrimitivePoseAt(p, opening_mm).inverse();
  sp.dir_primitive = sp.T_primitive_grasp.linear() * Vec3d::UnitZ();
  if (p.shape == PrimitiveShape::kBox)
    sp.half = 0.5 * p.size_mm + Vec3d::Constant(margin_mm);
  else
    sp.half = Vec3d(p.radius_mm + margin_mm, p.radius_mm + margin_mm, 0.5 * p.height_mm + margin_mm);
  sp.sweep_mm = sweep_mm;
  return sp;
}

bool SweptHits(const SweptPrimitive& sp, const Vec3d& q_grasp) {
  // The gripper at offset s sits at T_grasp * Trans(0, 0, -s): the point is seen at q + s e_z.
  const Vec3d a = sp.T_primitive_grasp * q_grasp;
  const Vec3d& d = sp.dir_primitive;
  double lo = 0, hi = sp.sweep_mm;
  if (sp.primitive->shape == PrimitiveShape::kBox) {
    return ClipSlab(a.x(), d.x(), sp.half.x(), lo, hi) && ClipSlab(a.y(), d.y(), sp.half.y(), lo, hi) &&
           ClipSlab(a.z(), d.z(), sp.half.z(), lo, hi);
  }
  if (!ClipSlab(a.z(), d.z(), sp.half.z(), lo, hi)) return false;
  // Radial: (ax + s dx)^2 + (ay + s dy)^2 <= r^2.
  const double r2 = sp.half.x() * sp.half.x();
  const double qa = d.x() * d.x() + d.y() * d.y();
  const double qb = 2 * (a.x() * d.x() + a.y() * d.y());
  const double qc = a.x() * a.x() + a.y() * a.y() - r2;
  if (qa < 1e-12) return qc <= 0;
  const double disc = qb * qb - 4 * qa * qc;
  if (disc < 0) return false;
  const double sq = std::sqrt(disc);
  const double s0 = (-qb - sq) / (2 * qa), s1 = (-qb + sq) / (2 * qa);
  return std::max(lo, s0) <= std::min(hi, s1);
}

namespace {

// Interval of v . x over the parallelogram a + t e + s d, (t, s) in [0,1] x [0,D].
void ProjectParallelogram(const Vec3d& v, const Vec3d& a, const Vec3d& e, const Vec3d& d, double D, double& lo, double& hi) {
  const double c = v.dot(a), pe = v.dot(e), pd = D * v.dot(d);
  lo = c + std::min(0.0, pe) + std::min(0.0, pd);
  hi = c + std::max(0.0, pe) + std::max(0.0, pd);
}

// Least |A + t E + s F|^2 over the convex polygon `poly` of (t, s).
double MinRadial2(const Vec2& A, const Vec2& E, const Vec2& F, const std::vector<Vec2>& poly) {
  const auto f = [&](const Vec2& ts) { return (A + ts.x() * E + ts.y() * F).squaredNorm(); };
  double best = std::numeric_limits<double>::infinity();
  const std::size_t m = poly.size();
  for (std::size_t i = 0; i < m; ++i) {
    const Vec2& p = poly[i];
    const Vec2 q = poly[(i + 1) % m];
    best = std::min(best, f(p));
    // Along the edge p + u (q - p): the residual is r0 + u r1.
    const Vec2 r0 = A + p.x() * E + p.y() * F, r1 = (q.x() - p.x()) * E + (q.y() - p.y()) * F;
    const double rr = r1.squaredNorm();
    if (rr > 1e-18) {
      const double u = std::clamp(-r0.dot(r1) / rr, 0.0, 1.0);
      best = std::min(best, (r0 + u * r1).squaredNorm());
    }
  }
  // The unconstrained minimiser, when it is unique and inside the polygon.
  Eigen::Matrix2d M;
  M << E.dot(E), E.dot(F), E.dot(F), F.dot(F);
  const double det = M.determinant();
  if (m >= 3 && std::abs(det) > 1e-12 * std::max(1.0, M.squaredNorm())) {
    const Vec2 ts = M.inverse() * Vec2(-A.dot(E), -A.dot(F));
    bool inside = true;
    for (std::size_t i = 0; i < m && inside; ++i) inside = Cross(poly[i], poly[(i + 1) % m], ts) >= -1e-12;
    if (inside) best = std::min(best, f(ts));
  }
  return best;
}

}  // namespace

bool SweptHitsSegment(const SweptPrimitive& sp, const Vec3d& a_grasp, const Vec3d& b_grasp) {
  // In the primitive frame the swept segment is the parallelogram a + t e + s d.
  const Vec3d a = sp.T_primitive_grasp * a_grasp;
  const Vec3d e = sp.T_primitive_grasp.linear() * (b_grasp - a_grasp);
  const Vec3d& d = sp.dir_primitive;
  const double D = sp.sweep_mm;
  if (sp.primitive->shape == PrimitiveShape::kBox) {
    // Separating axes of a box and a parallelogram: the box's face normals,
    // the parallelogram's normal, and the box edges crossed with its edges.
    std::array<Vec3d, 10> axes = {Vec3d::UnitX(), Vec3d::UnitY(), Vec3d::UnitZ(), e.cross(d)};
    for (int i = 0; i < 3; ++i) {
      axes[4 + 2 * i] = Vec3d::Unit(i).cross(e);
      axes[5 + 2 * i] = Vec3d::Unit(i).cross(d);
    }
    for (const Vec3d& v : axes) {
      const double n = v.norm();
      if (n < 1e-9) continue;
      double lo = 0, hi = 0;
      ProjectParallelogram(v, a, e, d, D, lo, hi);
      const double r = std::abs(v.x()) * sp.half.x() + std::abs(v.y()) * sp.half.y() + std::abs(v.z()) * sp.half.z();
      const double tol = 1e-9 * n;
      if (lo > r + tol || hi < -r - tol) return false;
    }
    return true;
  }
  // Cylinder: the (t, s) rectangle clipped to the axial slab |a_z + t e_z + s d_z| <= h.
  std::vector<Vec2> poly = {Vec2(0, 0), Vec2(1, 0), Vec2(1, D), Vec2(0, D)};
  if (D <= 0) poly = {Vec2(0, 0), Vec2(1, 0)};
  const double h = sp.half.z();
  const auto clip = [&](const Vec2& n, double c) {
    if (poly.size() >= 3) {
      poly = ClipHalfPlane(poly, n, c);
      return;
    }
    // A degenerate polygon (a segment or a point): clip the segment directly.
    std::vector<Vec2> out;
    if (poly.empty()) return;
    const Vec2 p = poly.front(), q = poly.back();
    const double dp = n.dot(p) - c, dq = n.dot(q) - c;
    if (dp >= 0) out.push_back(p);
    if ((dp >= 0) != (dq >= 0)) out.push_back(p + (dp / (dp - dq)) * (q - p));
    if (dq >= 0 && (out.empty() || (q - out.back()).squaredNorm() > 0)) out.push_back(q);
    poly = out;
  };
  // e_z t + d_z s >= -h - a_z and -(e_z t + d_z s) >= -h + a_z.
  const Vec2 n(e.z(), d.z());
  if (n.squaredNorm() < 1e-24) {
    if (std::abs(a.z()) > h) return false;
  } else {
    clip(n, -h - a.z());
    clip(-n, -h + a.z());
  }
  if (poly.empty()) return false;
  const double r2 = sp.half.x() * sp.half.x();
  return MinRadial2(a.head<2>(), e.head<2>(), d.head<2>(), poly) <= r2 * (1 + 1e-12);
}

PixelRect SweptPixelRect(const std::vector<SweptPrimitive>& prims, const Pose3d& T_camera_grasp, const CameraIntrinsics& K) {
  PixelRect r;
  double umin = std::numeric_limits<double>::infinity(), vmin = umin, umax = -umin, vmax = -umin;
  for (const SweptPrimitive& sp : prims) {
    for (const Vec3d& g : SweptHullGrasp(sp)) {
      const Vec3d c = T_camera_grasp * g;
      if (c.z() < 1.0) return PixelRect{0, 0, K.width - 1, K.height - 1};
      const double u = K.fx * c.x() / c.z() + K.cx, v = K.fy * c.y() / c.z() + K.cy;
      umin = std::min(umin, u), umax = std::max(umax, u), vmin = std::min(vmin, v), vmax = std::max(vmax, v);
    }
  }
  // The hull vertices bound the projection of the convex swept volume (projection
  // preserves convex hulls for points in front of the camera).
  r.u0 = std::max(0, int(std::floor(umin)));
  r.v0 = std::max(0, int(std::floor(vmin)));
  r.u1 = std::min(K.width - 1, int(std::ceil(umax)));
  r.v1 = std::min(K.height - 1, int(std::ceil(vmax)));
  return r;
}

std::vector<std::size_t> SweptSceneHits(const PointCloud& cloud, const CameraIntrinsics& K, const Pose3d& T_camera_grasp,
                                        const std::vector<SweptPrimitive>& prims,
                                        const std::function<bool(std::size_t)>& skip) {
  // Every pixel at its measured point (the uncertainty-free case of the overload below).
  return SweptSceneHits(cloud, K, T_camera_grasp, prims, prims, [&](std::size_t idx) {
    return skip && skip(idx) ? PixelTest{} : PixelTest{PixelTest::kPoint, 0, 0};
  });
}

std::vector<std::size_t> SweptSceneHits(const PointCloud& cloud, const CameraIntrinsics& K, const Pose3d& T_camera_grasp,
                                        const std::vector<SweptPrimitive>& prims,
                                        const std::vector<SweptPrimitive>& prims_wide,
                                        const std::function<PixelTest(std::size_t)>& test) {
  std::vector<std::size_t> hits;
  if (prims_wide.empty()) return hits;
  const PixelRect rect = SweptPixelRect(prims_wide, T_camera_grasp, K);
  if (rect.empty()) return hits;
  const Pose3d T_grasp_camera = T_camera_grasp.inverse();
  for (int v = rect.v0; v <= rect.v1; ++v) {
    for (int u = rect.u0; u <= rect.u1; ++u) {
      const std::size_t idx = std::size_t(v) * cloud.width + u;
      const PixelTest t = test(idx);
      bool hit = false;
      if (t.kind == PixelTest::kPoint) {
        const Vec3f& p = cloud.positions[idx];
        if (!PointCloud::IsValid(p)) continue;
        const Vec3d q = T_grasp_camera * p.cast<double>();
        for (const SweptPrimitive& sp : prims)
          if ((hit = SweptHits(sp, q))) break;
      } else if (t.kind == PixelTest::kRay) {
        const Vec3d ray = K.Unproject(u, v, 1.0).cast<double>();
        const Vec3d a = T_grasp_camera * (t.z0 * ray), b = T_grasp_camera * (t.z1 * ray);
        for (const SweptPrimitive& sp : prims_wide)
          if ((hit = SweptHitsSegment(sp, a, b))) break;
      }
      if (hit) hits.push_back(idx);
    }
  }
  return hits;
}

BinContact SweptBinContact(const SweptPrimitive& sp, const Pose3d& T_camera_grasp, const BinModel& bin) {
  const Pose3d T_bin_grasp = bin.T_camera_bin.inverse() * T_camera_grasp;
  std::vector<Vec3d> hull;
  for (const Vec3d& g : SweptHullGrasp(sp)) hull.push_back(T_bin_grasp * g);
  // Floor: the lowest point of a convex set is one of its vertices.
  double zmin = std::numeric_limits<double>::infinity();
  for (const Vec3d& p : hull) zmin = std::min(zmin, p.z());
  const double rim = bin.inner_size_mm.z();
  // Walls: the region {sign * x_axis >= size / 2, z <= rim} constrains two
  // coordinates, so the convex hull meets it iff its projection onto them does.
  for (int axis = 0; axis < 2; ++axis) {
    for (int sign = -1; sign <= 1; sign += 2) {
      std::vector<Vec2> pts;
      pts.reserve(hull.size());
      for (const Vec3d& p : hull) pts.emplace_back(sign * p[axis], p.z());
      std::vector<Vec2> poly = ConvexHull(pts);
      if (poly.size() < 3) continue;
      poly = ClipHalfPlane(poly, Vec2(1, 0), 0.5 * bin.inner_size_mm[axis]);
      if (poly.size() < 3) continue;
      poly = ClipHalfPlane(poly, Vec2(0, -1), -rim);
      if (poly.size() >= 3) return BinContact::kWall;
    }
  }
  if (zmin < 0) return BinContact::kFloor;
  return BinContact::kNone;
}

double SweptLowestBinZ(const SweptPrimitive& sp, const Pose3d& T_camera_grasp, const BinModel& bin) {
  const Pose3d T_bin_grasp = bin.T_camera_bin.inverse() * T_camera_grasp;
  double zmin = std::numeric_limits<double>::infinity();
  for (const Vec3d& g : SweptHullGrasp(sp)) zmin = std::min(zmin, (T_bin_grasp * g).z());
  return zmin;
}

bool IsBinPoint(const Vec3d& p_camera, const Pose3d& T_bin_camera, const BinModel& bin, double margin_mm) {
  const Vec3d p = T_bin_camera * p_camera;
  if (p.z() > bin.inner_size_mm.z() + margin_mm) return false;
  return p.z() < margin_mm || std::abs(p.x()) > 0.5 * bin.inner_size_mm.x() - margin_mm ||
         std::abs(p.y()) > 0.5 * bin.inner_size_mm.y() - margin_mm;
}

std::optional<FingerExtent> FingerExtentOf(const GripperModel& gripper) {
  std::optional<FingerExtent> out;
  for (const GripperPrimitive& p : gripper.primitives) {
    if (p.role != PrimitiveRole::kFinger) continue;
    const Vec3d half = p.shape == PrimitiveShape::kBox ? Vec3d(0.5 * p.size_mm)
                                                       : Vec3d(p.radius_mm, p.radius_mm, 0.5 * p.height_mm);
    for (int k = 0; k < 8; ++k) {
      const Vec3d c((k & 1 ? 1 : -1) * half.x(), (k & 2 ? 1 : -1) * half.y(), (k & 4 ? 1 : -1) * half.z());
      const Vec3d q = p.T_grasp_primitive * c;
      if (!out) out = FingerExtent{q.z(), q.z(), std::abs(q.y())};
      out->z_min = std::min(out->z_min, q.z());
      out->z_max = std::max(out->z_max, q.z());
      out->half_width = std::max(out->half_width, std::abs(q.y()));
    }
  }
  return out;
}

double JawHoldMm(const GripperModel& gripper, double opening_mm, const Pose3d& T_grasp_object,
                 const std::vector<Vec3d>& points) {
  const std::optional<FingerExtent> f = FingerExtentOf(gripper);
  if (!f) return 0;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Vec3d& p : points) {
    const Vec3d q = T_grasp_object * p;
    if (std::abs(q.x()) > 0.5 * opening_mm || std::abs(q.y()) > f->half_width || q.z() < f->z_min || q.z() > f->z_max)
      continue;
    lo = std::min(lo, q.z());
    hi = std::max(hi, q.z());
  }
  return hi >= lo ? hi - lo : 0.0;
}

}  // namespace binpick::detail

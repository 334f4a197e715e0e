#include "model/symmetry.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include <Eigen/Eigenvalues>

#include "core/parallel.hpp"
#include "model/point_index.hpp"
#include "model/views.hpp"

namespace binpick {
namespace {

using model_detail::PointIndex;

constexpr double kNormalCos = 0.866;  // normals within 30 deg match
// Rotations closer than this are one symmetry: at a tolerance of 1% of the
// diameter, 2 degrees is about what the surface test can resolve.
constexpr double kAxisResolution = 2.0 * M_PI / 180.0;

// Error of one probe point; sets `outlier` when it has no compatible match.
double PointError(const PointIndex& index, const SymmetrySurface& s, const Vec3f& q, const Vec3f& nq, float slack,
                  float outlier_mm, bool& outlier) {
  constexpr std::size_t kK = 4;
  std::size_t idx[kK];
  float d2[kK];
  float best = outlier_mm;
  bool found = false;
  const std::size_t got = index.Knn(q, kK, idx, d2);
  for (std::size_t k = 0; k < got; ++k) {
    const Vec3f& p = (*s.dense_positions)[idx[k]];
    const Vec3f& n = (*s.dense_normals)[idx[k]];
    if (n.dot(nq) < float(kNormalCos)) continue;
    const float plane = std::abs((q - p).dot(n));
    const float tangential = std::sqrt(std::max(0.0f, (q - p).squaredNorm() - plane * plane));
    const float t = std::max(0.0f, tangential - slack);
    const float e = std::sqrt(plane * plane + t * t);
    if (e < best) {
      best = e;
      found = true;
    }
  }
  outlier = !found;
  return best;
}

// Returns the error; stops early (returning a failing value) once the outlier
// allowance is exceeded when `early_exit`.
SymmetryError Evaluate(const PointIndex& index, const SymmetrySurface& s, const Pose3d& T, const SymmetryConfig& c,
                       bool early_exit, const std::vector<std::uint32_t>& order) {
  SymmetryError err;
  const PointCloud& probe = *s.probe;
  if (order.empty()) return err;
  const Pose3f Tf = T.cast<float>();
  const Mat3f R = Tf.linear();
  const float slack = float(1.5 * s.dense_spacing);
  const float outlier_mm = float(2.0 * c.tolerance_mm);
  const std::size_t allowed = std::size_t(c.max_outlier_fraction * double(order.size()));
  std::size_t outliers = 0;
  double sum = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::uint32_t i = order[k];
    bool outlier = false;
    sum += PointError(index, s, Tf * probe.positions[i], R * probe.normals[i], slack, outlier_mm, outlier);
    if (outlier) ++outliers;
    if (early_exit && outliers > allowed) {
      err.mean_mm = std::numeric_limits<double>::infinity();
      err.outlier_fraction = 1.0;
      return err;
    }
  }
  err.mean_mm = sum / double(order.size());
  err.outlier_fraction = double(outliers) / double(order.size());
  return err;
}

bool Accept(const SymmetryError& e, const SymmetryConfig& c) {
  return e.mean_mm <= c.tolerance_mm && e.outlier_fraction <= c.max_outlier_fraction;
}

void AddAxis(std::vector<Vec3d>& axes, Vec3d a) {
  const double len = a.norm();
  if (!(len > 1e-9)) return;
  a /= len;
  for (const Vec3d& b : axes)
    if (std::abs(a.dot(b)) > std::cos(kAxisResolution)) return;
  axes.push_back(a);
}

// Principal axes of the dense surface, then the dominant normal directions and
// their pairwise bisectors and cross products (the cube's 2- and 3-fold axes
// follow from its 4-fold ones by group closure anyway).
std::vector<Vec3d> CandidateAxes(const SymmetrySurface& s) {
  std::vector<Vec3d> axes;

  // Dominant normal directions: histogram over a fixed direction lattice.
  const std::vector<Vec3f> bins = SphereViewDirections(600);
  std::vector<std::size_t> counts(bins.size(), 0);
  const auto& normals = s.probe->normals;
  std::vector<std::uint32_t> bin_of(normals.size());
  for (std::size_t i = 0; i < normals.size(); ++i) {
    std::uint32_t best = 0;
    float best_dot = -2;
    for (std::uint32_t b = 0; b < bins.size(); ++b) {
      const float d = bins[b].dot(normals[i]);
      if (d > best_dot) {
        best_dot = d;
        best = b;
      }
    }
    bin_of[i] = best;
    ++counts[best];
  }
  std::vector<std::uint32_t> order(bins.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return counts[a] > counts[b]; });
  std::vector<Vec3d> clusters;
  for (std::uint32_t b : order) {
    if (clusters.size() >= 8 || double(counts[b]) < 0.02 * double(normals.size())) break;
    Vec3d mean = Vec3d::Zero();
    for (std::size_t i = 0; i < normals.size(); ++i)
      if (normals[i].dot(bins[b]) > std::cos(10.0 * M_PI / 180.0)) mean += normals[i].cast<double>();
    if (mean.norm() < 1e-9) continue;
    mean.normalize();
    bool dup = false;
    for (const Vec3d& c : clusters) dup = dup || std::abs(c.dot(mean)) > std::cos(5.0 * M_PI / 180.0);
    if (!dup) clusters.push_back(mean);
  }
  for (const Vec3d& c : clusters) AddAxis(axes, c);
  for (std::size_t i = 0; i < clusters.size() && i < 6; ++i)
    for (std::size_t j = i + 1; j < clusters.size() && j < 6; ++j) {
      AddAxis(axes, clusters[i] + clusters[j]);
      AddAxis(axes, clusters[i] - clusters[j]);
      AddAxis(axes, clusters[i].cross(clusters[j]));
    }
  // Principal axes last: they carry the sampling noise of the dense points, so
  // an exact face-normal axis wins the de-duplication.
  Mat3d cov = Mat3d::Zero();
  for (const Vec3f& p : *s.dense_positions) {
    const Vec3d d = p.cast<double>() - s.centre;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Mat3d> eig(cov);
  for (int k = 2; k >= 0; --k) AddAxis(axes, eig.eigenvectors().col(k));
  if (axes.size() > 64) axes.resize(64);
  return axes;
}

bool SamePose(const Pose3d& a, const Pose3d& b, double tol_mm) {
  return RotationAngle(a.linear(), b.linear()) < kAxisResolution && (a.translation() - b.translation()).norm() < tol_mm;
}

// True when T is a rotation about the continuous axis (axis and point fixed).
bool IsAboutAxis(const Pose3d& T, const ContinuousSymmetry& c, double tol_mm) {
  const Eigen::AngleAxisd aa(T.linear());
  if (std::abs(aa.angle()) < 1e-6) return (T.translation()).norm() < tol_mm;
  return std::abs(aa.axis().dot(c.axis)) > std::cos(1.0 * M_PI / 180.0) && (T * c.offset - c.offset).norm() < tol_mm;
}

}  // namespace

Symmetries DeclaredSymmetries(const std::vector<Pose3d>& discrete,
                              const std::vector<BopContinuousSymmetry>& continuous) {
  Symmetries s;
  s.discrete = discrete;
  for (const BopContinuousSymmetry& c : continuous) {
    const double n = c.axis.norm();
    s.continuous.push_back({n > 0 ? Vec3d(c.axis / n) : c.axis, c.offset});
  }
  return s;
}

Pose3d RotationAboutLine(const Vec3d& axis, const Vec3d& point, double angle) {
  Pose3d T = Pose3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  T.translation() = point - T.linear() * point;
  return T;
}

SymmetryError MeasureSymmetryError(const SymmetrySurface& surface, const Pose3d& T, const SymmetryConfig& config) {
  if (!surface.dense_positions || !surface.probe || surface.dense_positions->empty()) return {};
  PointIndex index(*surface.dense_positions);
  std::vector<std::uint32_t> order(surface.probe->size());
  std::iota(order.begin(), order.end(), 0u);
  return Evaluate(index, surface, T, config, false, order);
}

Symmetries DetectSymmetries(const SymmetrySurface& s, const SymmetryConfig& config) {
  Symmetries out;
  if (!s.dense_positions || !s.dense_normals || !s.probe || s.dense_positions->size() < 3 || s.probe->size() < 3 ||
      !s.probe->HasNormals())
    return out;
  PointIndex index(*s.dense_positions);
  // A fixed shuffled probe order makes early exits fire on the first few points.
  std::vector<std::uint32_t> order(s.probe->size());
  std::iota(order.begin(), order.end(), 0u);
  std::mt19937 rng(20101);
  std::shuffle(order.begin(), order.end(), rng);

  const std::vector<Vec3d> axes = CandidateAxes(s);
  // Angles unrelated to any 2 pi / k, k <= 12, for the continuous test.
  const double kContinuousAngles[] = {0.37, 1.1, 1.9, 2.71, 3.53, 4.4, 5.3};
  struct AxisResult {
    bool continuous = false;
    std::vector<int> orders;  // k with 2 pi / k a symmetry
  };
  std::vector<AxisResult> results(axes.size());
  ParallelFor(axes.size(), config.threads, [&](std::size_t a) {
    bool continuous = true;
    for (double angle : kContinuousAngles) {
      if (!Accept(Evaluate(index, s, RotationAboutLine(axes[a], s.centre, angle), config, true, order), config)) {
        continuous = false;
        break;
      }
    }
    results[a].continuous = continuous;
    if (continuous) return;
    for (int k = 2; k <= config.max_order; ++k)
      if (Accept(Evaluate(index, s, RotationAboutLine(axes[a], s.centre, 2.0 * M_PI / k), config, true, order), config))
        results[a].orders.push_back(k);
  }, 1);

  std::vector<Pose3d> generators;
  for (std::size_t a = 0; a < axes.size(); ++a) {
    if (results[a].continuous) {
      ContinuousSymmetry c;
      c.axis = axes[a];
      c.offset = s.centre;
      out.continuous.push_back(c);
    }
    for (int k : results[a].orders) generators.push_back(RotationAboutLine(axes[a], s.centre, 2.0 * M_PI / k));
  }

  // Close the discrete set under composition.
  const double tol = std::max(config.tolerance_mm, 1e-6);
  std::vector<Pose3d> group{Pose3d::Identity()};
  constexpr std::size_t kMaxGroup = 128;
  for (std::size_t i = 0; i < group.size() && group.size() < kMaxGroup; ++i)
    for (const Pose3d& g : generators) {
      const Pose3d p = OrthonormalizePose(g * group[i]);
      if (std::none_of(group.begin(), group.end(), [&](const Pose3d& q) { return SamePose(p, q, tol); }))
        group.push_back(p);
      if (group.size() >= kMaxGroup) break;
    }
  // Keep verified elements that add something beyond the continuous symmetries.
  std::vector<Pose3d> kept;
  for (std::size_t i = 1; i < group.size(); ++i) {
    const Pose3d& g = group[i];
    bool redundant = false;
    for (const ContinuousSymmetry& c : out.continuous) {
      redundant = redundant || IsAboutAxis(g, c, tol);
      for (const Pose3d& k : kept) redundant = redundant || IsAboutAxis(k.inverse() * g, c, tol);
    }
    if (redundant) continue;
    if (!Accept(Evaluate(index, s, g, config, true, order), config)) continue;
    kept.push_back(g);
  }
  out.discrete = std::move(kept);
  return out;
}

bool IsSymmetricRotation(const Symmetries& symmetries, const Mat3d& R_rel, double min_angle) {
  std::vector<Mat3d> candidates = {R_rel};
  for (const Pose3d& S : symmetries.discrete) candidates.push_back(R_rel * S.linear().transpose());
  for (const Mat3d& R : candidates) {
    if (RotationAngle(R, Mat3d::Identity()) <= min_angle) return true;
    for (const ContinuousSymmetry& c : symmetries.continuous)
      if (std::acos(std::clamp((R * c.axis).dot(c.axis), -1.0, 1.0)) <= min_angle) return true;
  }
  return false;
}

std::vector<std::uint8_t> SymmetryReferenceMask(const PointCloud& samples, const Symmetries& symmetries,
                                                double radius, const std::vector<std::uint8_t>* candidates) {
  const std::size_t n = samples.size();
  std::vector<std::uint8_t> keep(n, 1);
  if (candidates && candidates->size() == n) keep = *candidates;
  if (n == 0 || !samples.HasNormals() || !(radius > 0) ||
      (symmetries.discrete.empty() && symmetries.continuous.empty()))
    return keep;
  const double r2 = radius * radius, cos_max = std::cos(30.0 * M_PI / 180.0);
  // The group's elements applied before the comparison: the identity and the
  // discrete turns (a continuous axis's turns are in the comparison itself).
  std::vector<Pose3d> group = {Pose3d::Identity()};
  for (const Pose3d& S : symmetries.discrete) group.push_back(S);
  // A point on an orbit of the continuous axis is told by its height along the
  // axis, its distance from it and its normal in the (radial, axial,
  // tangential) frame: all that any turn about the axis keeps.
  struct Invariant {
    Vec3d p, n;  // (radial, axial, 0) and the normal in that frame, or plain position and normal
  };
  const bool continuous = !symmetries.continuous.empty();
  auto invariant = [&](const Vec3d& p, const Vec3d& nrm) {
    if (!continuous) return Invariant{p, nrm};
    const ContinuousSymmetry& c = symmetries.continuous.front();
    const Vec3d v = p - c.offset;
    const double z = c.axis.dot(v);
    Vec3d radial = v - z * c.axis;
    const double r = radial.norm();
    // On the axis any radial direction will do: the normal is nearly along it.
    radial = r > 1e-9 ? Vec3d(radial / r) : c.axis.unitOrthogonal();
    const Vec3d tangent = c.axis.cross(radial);
    return Invariant{Vec3d(r, z, 0), Vec3d(nrm.dot(radial), nrm.dot(c.axis), nrm.dot(tangent))};
  };
  std::vector<Invariant> self(n);
  for (std::size_t i = 0; i < n; ++i)
    self[i] = invariant(samples.positions[i].cast<double>(), samples.normals[i].cast<double>());
  // The images of the kept samples under every group element.
  std::vector<Invariant> images;
  for (std::size_t i = 0; i < n; ++i) {
    if (!keep[i]) continue;
    const Invariant& q = self[i];
    bool covered = false;
    for (std::size_t k = 0; k < images.size() && !covered; ++k)
      covered = (images[k].p - q.p).squaredNorm() <= r2 && images[k].n.dot(q.n) >= cos_max;
    if (covered) {
      keep[i] = 0;
      continue;
    }
    const Vec3d p = samples.positions[i].cast<double>(), nrm = samples.normals[i].cast<double>();
    for (const Pose3d& g : group) images.push_back(invariant(g * p, g.linear() * nrm));
  }
  return keep;
}

namespace {

// Fraction of every `stride`-th sample that T maps within one sampling step
// of another sample with a normal within 45 degrees.
double SelfOverlap(const PartModel& model, const PointIndex& index, const Pose3d& T, std::size_t stride = 1) {
  const float tol2 = float(model.sampling_step * model.sampling_step);
  const float cos_max = float(std::cos(45.0 * M_PI / 180.0));
  const Pose3f Tf = T.cast<float>();
  std::size_t hit = 0, total = 0;
  for (std::size_t i = 0; i < model.samples.size(); i += stride) {
    ++total;
    std::uint32_t j = 0;
    float d2 = 0;
    if (!index.Nearest(Tf * model.samples.positions[i], j, d2) || d2 > tol2) continue;
    hit += (Tf.linear() * model.samples.normals[i]).dot(model.samples.normals[j]) >= cos_max;
  }
  return total ? double(hit) / double(total) : 0.0;
}

// S refined by point-to-plane ICP of the samples onto themselves.
Pose3d SelfAlign(const PartModel& model, const PointIndex& index, Pose3d S) {
  using Vec6d = Eigen::Matrix<double, 6, 1>;
  using Mat6d = Eigen::Matrix<double, 6, 6>;
  const double step = model.sampling_step;
  const float cos_max = float(std::cos(45.0 * M_PI / 180.0));
  for (int it = 0; it < 10; ++it) {
    const Pose3f Sf = S.cast<float>();
    const Vec3d centre = S * model.surface_centroid;
    Mat6d A = Mat6d::Zero();
    Vec6d b = Vec6d::Zero();
    int used = 0;
    for (std::size_t i = 0; i < model.samples.size(); ++i) {
      const Vec3f p = Sf * model.samples.positions[i];
      std::uint32_t j = 0;
      float d2 = 0;
      if (!index.Nearest(p, j, d2) || d2 > float(4 * step * step)) continue;
      const Vec3f& nq = model.samples.normals[j];
      if ((Sf.linear() * model.samples.normals[i]).dot(nq) < cos_max) continue;
      const Vec3d pd = p.cast<double>(), n = nq.cast<double>();
      const double r = n.dot(pd - model.samples.positions[j].cast<double>());
      if (std::abs(r) > step) continue;
      Vec6d J;
      J.head<3>() = (pd - centre).cross(n);
      J.tail<3>() = n;
      A += J * J.transpose();
      b -= J * r;
      ++used;
    }
    if (used < 6) break;
    const Vec6d x = A.ldlt().solve(b);
    if (!x.allFinite()) break;
    Pose3d dT = Pose3d::Identity();
    const double angle = x.head<3>().norm();
    if (angle > 1e-12) dT.linear() = Eigen::AngleAxisd(angle, x.head<3>() / angle).toRotationMatrix();
    dT.translation() = centre - dT.linear() * centre + x.tail<3>();
    S = OrthonormalizePose(dT * S);
    if (angle < 1e-5 && x.tail<3>().norm() < 1e-3) break;
  }
  return S;
}


// The largest planar face of the samples, with the face opposite it when the
// part is a plate there (a bracket's base plate, both sides): its samples,
// its centroid and its axes (normal first, then the in-plane principal axes,
// longest first). Empty when no face holds min_fraction of the samples.
struct PlanarFace {
  std::vector<std::uint32_t> samples;
  Vec3d centre = Vec3d::Zero();
  Vec3d axes[3] = {Vec3d::UnitZ(), Vec3d::UnitX(), Vec3d::UnitY()};
};

PlanarFace LargestPlanarFace(const PartModel& model, double min_fraction) {
  PlanarFace best;
  const auto& P = model.samples.positions;
  const auto& N = model.samples.normals;
  const double step = model.sampling_step;
  const float cos_face = float(std::cos(10.0 * M_PI / 180.0));
  const std::size_t stride = std::max<std::size_t>(1, P.size() / 100);
  std::vector<std::uint32_t> members;
  for (std::size_t i = 0; i < P.size(); i += stride) {
    const Vec3f m = N[i];
    const float h0 = m.dot(P[i]);
    // Samples on the plane through sample i with its normal, and on the
    // parallel plane facing away from it (the plate's other side).
    members.clear();
    std::vector<float> opposite;
    for (std::size_t j = 0; j < P.size(); ++j) {
      const float c = m.dot(N[j]);
      if (c >= cos_face && std::abs(m.dot(P[j]) - h0) <= float(step)) members.push_back(std::uint32_t(j));
      else if (c <= -cos_face && m.dot(P[j]) < h0) opposite.push_back(m.dot(P[j]));
    }
    if (members.size() <= best.samples.size()) continue;
    // The nearest opposite plane holding as many samples, within 3 steps on either side of the thickest level.
    if (!opposite.empty()) {
      const float h1 = *std::max_element(opposite.begin(), opposite.end());
      std::size_t back = 0;
      for (std::size_t j = 0; j < P.size(); ++j)
        back += m.dot(N[j]) <= -cos_face && std::abs(m.dot(P[j]) - h1) <= float(step);
      if (back * 2 >= members.size())
        for (std::size_t j = 0; j < P.size(); ++j)
          if (m.dot(N[j]) <= -cos_face && std::abs(m.dot(P[j]) - h1) <= float(step)) members.push_back(std::uint32_t(j));
    }
    if (members.size() <= best.samples.size()) continue;
    best.samples = members;
    best.axes[0] = m.cast<double>().normalized();
  }
  if (double(best.samples.size()) < min_fraction * double(P.size())) return PlanarFace{};
  // The normal: the members' mean normal (the back side's turned), not one
  // sample's; the in-plane axes: the principal axes of the members across it.
  Vec3d n = Vec3d::Zero();
  for (std::uint32_t j : best.samples) {
    const Vec3d nj = N[j].cast<double>();
    n += nj.dot(best.axes[0]) >= 0 ? nj : Vec3d(-nj);
  }
  n.normalize();
  Vec3d c = Vec3d::Zero();
  for (std::uint32_t j : best.samples) c += P[j].cast<double>();
  c /= double(best.samples.size());
  Mat3d cov = Mat3d::Zero();
  for (std::uint32_t j : best.samples) {
    Vec3d d = P[j].cast<double>() - c;
    d -= d.dot(n) * n;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Mat3d> eig(cov);
  best.axes[0] = n;
  best.axes[1] = (eig.eigenvectors().col(2) - eig.eigenvectors().col(2).dot(n) * n).normalized();
  best.axes[2] = n.cross(best.axes[1]).normalized();
  // The centre: the middle of the face's extent along each in-plane axis
  // (the samples' mean follows the sampling's unevenness and the holes).
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (std::uint32_t j : best.samples) {
    const Vec3d d = P[j].cast<double>() - c;
    for (int k = 0; k < 2; ++k) lo[k] = std::min(lo[k], d.dot(best.axes[k + 1])), hi[k] = std::max(hi[k], d.dot(best.axes[k + 1]));
  }
  best.centre = c + 0.5 * (lo[0] + hi[0]) * best.axes[1] + 0.5 * (lo[1] + hi[1]) * best.axes[2];
  return best;
}

// Fraction of the face's samples that T maps within a sampling step of one
// of the face's samples with a normal within 45 degrees.
double FaceOverlap(const PartModel& model, const PlanarFace& face, const Pose3d& T) {
  std::vector<Vec3f> pts;
  for (std::uint32_t j : face.samples) pts.push_back(model.samples.positions[j]);
  const PointIndex index(pts);
  const float tol2 = float(model.sampling_step * model.sampling_step);
  const float cos_max = float(std::cos(45.0 * M_PI / 180.0));
  const Pose3f Tf = T.cast<float>();
  std::size_t hit = 0;
  for (std::uint32_t j : face.samples) {
    std::uint32_t k = 0;
    float d2 = 0;
    if (!index.Nearest(Tf * model.samples.positions[j], k, d2) || d2 > tol2) continue;
    hit += (Tf.linear() * model.samples.normals[j]).dot(model.samples.normals[face.samples[k]]) >= cos_max;
  }
  return face.samples.empty() ? 0.0 : double(hit) / double(face.samples.size());
}
}  // namespace

constexpr double kMinFaceFraction = 0.3;  // of the samples, on the largest face (with its back)
constexpr double kMinFaceOverlap = 0.8;   // of the face's samples, mapped onto the face

std::vector<Pose3d> FindNearSymmetries(const PartModel& model, double min_overlap) {
  std::vector<Pose3d> out;
  if (model.samples.size() < 3 || !model.samples.HasNormals() || !(model.sampling_step > 0)) return out;
  const Vec3d c = model.surface_centroid;
  Mat3d cov = Mat3d::Zero();
  for (const Vec3f& p : model.samples.positions) {
    const Vec3d d = p.cast<double>() - c;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Mat3d> eig(cov);
  const PointIndex index(model.samples.positions);
  const double min_angle = 30.0 * M_PI / 180.0;
  const double step = model.sampling_step;
  // The grid of lines: offsets across the axis up to 0.15 d, one step apart,
  // judged on about 200 samples.
  const int n = int(std::ceil(0.15 * model.diameter / step));
  const std::size_t stride = std::max<std::size_t>(1, model.samples.size() / 200);
  for (const double angle : {M_PI, M_PI / 2, -M_PI / 2})
    for (int k = 2; k >= 0; --k) {  // the longest axis first
      const Vec3d a = eig.eigenvectors().col(k).normalized();
      Pose3d S = RotationAboutLine(a, c, angle);
      if (IsSymmetricRotation(model.symmetries, S.linear(), min_angle)) continue;
      double overlap = SelfOverlap(model, index, S);
      if (overlap < min_overlap) {
        const Vec3d e1 = a.unitOrthogonal(), e2 = a.cross(e1);
        double best = -1;
        for (int i = -n; i <= n; ++i)
          for (int j = -n; j <= n; ++j) {
            const Pose3d T = RotationAboutLine(a, c + step * (double(i) * e1 + double(j) * e2), angle);
            const double f = SelfOverlap(model, index, T, stride);
            if (f > best) best = f, S = T;
          }
        S = SelfAlign(model, index, S);
        if (IsSymmetricRotation(model.symmetries, S.linear(), min_angle)) continue;  // collapsed onto one
        overlap = SelfOverlap(model, index, S);
      }
      if (overlap < min_overlap) continue;
      bool repeated = false;  // the same reading up to a symmetry (a disc's two flips)
      for (const Pose3d& o : out) repeated |= IsSymmetricRotation(model.symmetries, o.linear().transpose() * S.linear(), min_angle);
      if (!repeated) out.push_back(S);
    }
  // The half turns of the largest planar face about its own axes: a view that
  // shows mostly that face (a bracket's base plate, its holes symmetric) tells
  // them from the pose only by what little else it shows, however much of the
  // whole part they move.
  const PlanarFace face = LargestPlanarFace(model, kMinFaceFraction);
  for (const Vec3d& a : face.axes) {
    if (face.samples.empty()) break;
    const Pose3d S = RotationAboutLine(a, face.centre, M_PI);
    if (IsSymmetricRotation(model.symmetries, S.linear(), min_angle)) continue;
    if (FaceOverlap(model, face, S) < kMinFaceOverlap) continue;
    bool repeated = false;
    for (const Pose3d& o : out) repeated |= IsSymmetricRotation(model.symmetries, o.linear().transpose() * S.linear(), min_angle);
    if (!repeated) out.push_back(S);
  }
  return out;
}

}  // namespace binpick

// Training, the offline phase (000 §III-A, 001 §2, 003 §II):
//   RepairOrientation -> SampleSurfaceDense -> SubsampleUniform -> ComputeViews
//   -> DetectSymmetries -> BuildPpfTable (a reference per symmetry orbit) -> GenerateGrasps
#include "model/train.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>

#include "core/error.hpp"
#include "core/parallel.hpp"
#include "model/grasps.hpp"
#include "model/point_index.hpp"
#include "model/ppf_table.hpp"
#include "model/sampling.hpp"
#include "model/symmetry.hpp"
#include "model/units.hpp"
#include "model/views.hpp"

namespace binpick {
namespace {

constexpr double kClusterNormalAngle = 30.0 * M_PI / 180.0;  // Vidal 2018: keep both sides of thin walls

void Report(const ProgressFn& progress, double f, std::string_view stage) {
  if (progress) progress(f, stage);
}

void ValidateConfig(const TrainConfig& c) {
  auto bad = [](const std::string& field, const std::string& why) {
    throw UsageError("training parameter " + field + " " + why);
  };
  if (!(c.sampling_rel > 0 && c.sampling_rel <= 0.5)) bad("sampling_rel", "must be in (0, 0.5]");
  if (!(c.angle_step_deg >= 1 && c.angle_step_deg <= 90)) bad("angle_step_deg", "must be in [1, 90] degrees");
  if (c.view_count < 0 || c.view_count > 10000) bad("view_count", "must be in [0, 10000]");
  if (c.visible_pairs_only && c.view_count == 0) bad("view_count", "must be positive when visible_pairs_only is set");
  if (!(c.symmetry_tolerance_rel > 0 && c.symmetry_tolerance_rel < 0.2)) bad("symmetry_tolerance_rel", "must be in (0, 0.2)");
  if (!(c.grasps.cup_radius_mm > 0 && std::isfinite(c.grasps.cup_radius_mm))) bad("grasps.cup_radius_mm", "must be positive");
  if (!(c.grasps.max_jaw_width_mm > 0 && std::isfinite(c.grasps.max_jaw_width_mm))) bad("grasps.max_jaw_width_mm", "must be positive");
}

void SetExtent(PartModel& m, const std::vector<Vec3f>& points) {
  Vec3f lo = points.front(), hi = points.front();
  for (const Vec3f& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  m.bbox_min = lo;
  m.bbox_size = hi - lo;
  m.diameter = Diameter(points);
  if (const auto w = CheckDiameterPlausible(m.diameter, LengthUnit::kMillimetre)) m.warnings.push_back(*w);
  m.sampling_step = m.config.sampling_rel * m.diameter;
}

// A declared symmetry is accepted as a fit with more outliers than detection
// allows: a tessellation's noisy normals put about 6 % of the meshed tee's
// samples off its true half turn (tests/model/test_builtin_symmetries.cpp).
constexpr double kDeclaredMaxOutlierFraction = 0.15;

void ValidateDeclared(const Symmetries& s) {
  for (const Pose3d& T : s.discrete) {
    const Mat3d R = T.linear();
    if (!T.matrix().allFinite() || (R * R.transpose() - Mat3d::Identity()).norm() > 1e-3 || R.determinant() < 0)
      throw UsageError("declared discrete symmetry is not a rotation (a proper rigid transform)");
  }
  for (const ContinuousSymmetry& c : s.continuous)
    if (!c.axis.allFinite() || !c.offset.allFinite() || std::abs(c.axis.norm() - 1.0) > 1e-3)
      throw UsageError("declared continuous symmetry axis must be a finite unit vector");
}

// Words for a warning: "180 deg about (0, 0, 1)".
std::string DescribeTurn(const Pose3d& T) {
  const Eigen::AngleAxisd aa(T.linear());
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.0f deg about (%.2f, %.2f, %.2f)", aa.angle() * 180.0 / M_PI, aa.axis().x(),
                aa.axis().y(), aa.axis().z());
  return buf;
}

// Measures each declared symmetry against the surface (a continuous axis at six
// turns) and warns about those that do not fit.
void CheckDeclared(PartModel& m, const SymmetrySurface& surface, const SymmetryConfig& config) {
  auto fits = [&](const Pose3d& T, SymmetryError& e) {
    e = MeasureSymmetryError(surface, T, config);
    return e.mean_mm <= config.tolerance_mm && e.outlier_fraction <= kDeclaredMaxOutlierFraction;
  };
  auto warn = [&](const std::string& what, const SymmetryError& e) {
    char buf[160];
    std::snprintf(buf, sizeof buf, ": mean deviation %.2f mm (tolerance %.2f mm), %.0f %% of the samples off the surface",
                  e.mean_mm, config.tolerance_mm, 100.0 * e.outlier_fraction);
    m.warnings.push_back("declared symmetry " + what + " does not map the surface onto itself" + buf);
  };
  for (const Pose3d& T : m.symmetries.discrete) {
    SymmetryError e;
    if (!fits(T, e)) warn(DescribeTurn(T), e);
  }
  for (const ContinuousSymmetry& c : m.symmetries.continuous)
    for (int k = 1; k <= 6; ++k) {
      SymmetryError e;
      const Pose3d T = RotationAboutLine(c.axis, c.offset, 2.0 * M_PI * k / 7.0);
      if (!fits(T, e)) {
        char through[96];
        std::snprintf(through, sizeof through, "(%.1f, %.1f, %.1f)", c.offset.x(), c.offset.y(), c.offset.z());
        warn("(every turn about the axis through " + std::string(through) + ", e.g. " + DescribeTurn(T) + ")", e);
        break;
      }
    }
}

// Views, symmetries, PPF table and grasps: the same for meshes and scans.
void BuildDescriptors(PartModel& m, const std::vector<Vec3f>& dense_positions, const std::vector<Vec3f>& dense_normals,
                      double dense_spacing, const ProgressFn& progress, const std::optional<Symmetries>& declared) {
  const TrainConfig& c = m.config;
  Report(progress, 0.3, "views");
  m.views = ComputeViews(m.samples, m.mesh.faces.empty() ? nullptr : &m.mesh, SphereViewDirections(c.view_count),
                         m.sampling_step, c.threads);

  Report(progress, 0.4, "symmetries");
  SymmetrySurface surface;
  surface.dense_positions = &dense_positions;
  surface.dense_normals = &dense_normals;
  surface.dense_spacing = dense_spacing;
  surface.probe = &m.samples;
  surface.centre = m.surface_centroid;
  SymmetryConfig sym;
  sym.tolerance_mm = c.symmetry_tolerance_rel * m.diameter;
  sym.threads = c.threads;
  if (declared) {
    m.symmetries = *declared;
    CheckDeclared(m, surface, sym);
  } else {
    m.symmetries = DetectSymmetries(surface, sym);
  }
  m.near_symmetries = FindNearSymmetries(m);

  Report(progress, 0.55, "point pair features");
  PpfBuildConfig ppf;
  const double voting_step = m.sampling_step;
  ppf.quantizer = PpfQuantizer::Make(float(m.diameter), float(voting_step), float(c.angle_step_deg * M_PI / 180.0));
  std::size_t words = 0;
  const std::vector<std::uint64_t> bits = VisibilityBits(m.views, m.samples.size(), words);
  if (c.visible_pairs_only) {
    ppf.visibility = &bits;
    ppf.visibility_words = words;
  }
  // One reference point per orbit of the symmetries found above.
  std::vector<std::uint8_t> references;
  if (c.orbit_references != TrainConfig::OrbitReferences::kNone) {
    Symmetries orbits = m.symmetries;
    orbits.discrete.clear();
    if (!orbits.continuous.empty()) {
      references = SymmetryReferenceMask(m.samples, orbits, 0.5 * voting_step, nullptr);
      ppf.references = &references;
    }
  }
  ppf.threads = c.threads;
  m.ppf = BuildPpfTable(m.samples, ppf);

  Report(progress, 0.85, "grasps");
  GraspSurface gs;
  gs.dense_positions = &dense_positions;
  gs.dense_normals = &dense_normals;
  gs.dense_spacing = dense_spacing;
  gs.samples = &m.samples;
  gs.centre = m.surface_centroid;
  gs.diameter = m.diameter;
  gs.sampling_step = m.sampling_step;
  m.grasps = GenerateGrasps(gs, c.grasps, c.threads);
  Report(progress, 1.0, "done");
}

// PCA normals over the k nearest neighbours, oriented towards the sensor (the
// frame origin) when it lies outside the cloud's bounds, as for a camera-frame
// scan, else away from the centroid (a scan merged all around the part).
std::vector<Vec3f> EstimateNormals(const std::vector<Vec3f>& points, const std::vector<Vec3f>& given, int threads) {
  model_detail::PointIndex index(points);
  Vec3f lo = points.front(), hi = points.front();
  Vec3d centroid = Vec3d::Zero();
  for (const Vec3f& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    centroid += p.cast<double>();
  }
  centroid /= double(points.size());
  const bool origin_outside = (lo.array() > 0).any() || (hi.array() < 0).any();
  std::vector<Vec3f> normals(points.size());
  ParallelFor(points.size(), threads, [&](std::size_t i) {
    if (i < given.size() && given[i].allFinite() && std::abs(given[i].norm() - 1.0f) < 1e-2f) {
      normals[i] = given[i];
      return;
    }
    constexpr std::size_t kK = 12;
    std::size_t idx[kK];
    float d2[kK];
    const std::size_t got = index.Knn(points[i], kK, idx, d2);
    Vec3d mean = Vec3d::Zero();
    for (std::size_t k = 0; k < got; ++k) mean += points[idx[k]].cast<double>();
    mean /= double(got);
    Mat3d cov = Mat3d::Zero();
    for (std::size_t k = 0; k < got; ++k) {
      const Vec3d d = points[idx[k]].cast<double>() - mean;
      cov += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Mat3d> eig(cov);
    Vec3f n = eig.eigenvectors().col(0).cast<float>();
    const Vec3f towards = origin_outside ? Vec3f(-points[i]) : Vec3f(points[i] - centroid.cast<float>());
    if (n.dot(towards) < 0) n = -n;
    normals[i] = n;
  });
  return normals;
}

double MedianNeighbourSpacing(const std::vector<Vec3f>& points) {
  model_detail::PointIndex index(points);
  std::vector<float> d;
  const std::size_t stride = std::max<std::size_t>(1, points.size() / 2000);
  for (std::size_t i = 0; i < points.size(); i += stride) {
    std::size_t idx[2];
    float d2[2];
    if (index.Knn(points[i], 2, idx, d2) == 2) d.push_back(std::sqrt(d2[1]));
  }
  if (d.empty()) return 0;
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

PartModel TrainFromMesh(const TriangleMesh& mesh, const TrainConfig& config, const std::string& name,
                        const ProgressFn& progress, const std::optional<Symmetries>& declared) {
  const auto t0 = std::chrono::steady_clock::now();
  ValidateConfig(config);
  if (declared) ValidateDeclared(*declared);
  if (mesh.vertices.empty() || mesh.faces.empty()) throw InputError(name, "the mesh has no triangles to train from");
  for (const Vec3f& v : mesh.vertices)
    if (!v.allFinite()) throw InputError(name, "the mesh has a vertex with a non-finite coordinate");
  const int nv = int(mesh.vertices.size());
  for (const Vec3i& f : mesh.faces)
    if (f.minCoeff() < 0 || f.maxCoeff() >= nv) throw InputError(name, "a mesh face refers to a vertex that does not exist");

  PartModel m;
  m.name = name;
  m.config = config;
  m.mesh = mesh;
  Report(progress, 0.0, "orientation");
  OrientationRepair repair = RepairOrientation(m.mesh);
  m.warnings = std::move(repair.warnings);
  m.mesh.normals = m.mesh.HasNormals() ? ComputeVertexNormals(m.mesh) : std::vector<Vec3f>{};
  m.mesh_closed_outward = IsClosedOutward(m.mesh);
  SetExtent(m, m.mesh.vertices);
  if (!(m.diameter > 0)) throw InputError(name, "the mesh has zero size (all vertices coincide)");
  m.surface_centroid = SurfaceCentroid(m.mesh);

  Report(progress, 0.05, "sampling");
  const double dense_spacing = std::min(m.sampling_step / 4.0, config.grasps.cup_radius_mm / 6.0);
  const DenseSurface dense = SampleSurfaceDense(m.mesh, dense_spacing, config.seed);
  if (dense.positions.empty()) throw InputError(name, "the mesh has no triangles with non-zero area");
  m.samples = SubsampleUniform(dense.positions, dense.normals, m.sampling_step, kClusterNormalAngle, config.seed + 1);
  BuildDescriptors(m, dense.positions, dense.normals, dense.spacing, progress, declared);
  m.train_seconds = Seconds(t0);
  return m;
}

PartModel TrainFromCloud(const PointCloud& cloud, const TrainConfig& config, const std::string& name,
                         const ProgressFn& progress, const std::optional<Symmetries>& declared) {
  const auto t0 = std::chrono::steady_clock::now();
  ValidateConfig(config);
  if (declared) ValidateDeclared(*declared);
  const PointCloud valid = RemoveInvalid(cloud);
  if (valid.size() < 10)
    throw InputError(name, "the point cloud has " + std::to_string(valid.size()) +
                               " valid points; training needs at least 10");
  PartModel m;
  m.name = name;
  m.config = config;
  Report(progress, 0.0, "normals");
  const std::vector<Vec3f> normals =
      EstimateNormals(valid.positions, valid.HasNormals() ? valid.normals : std::vector<Vec3f>{}, config.threads);
  SetExtent(m, valid.positions);
  if (!(m.diameter > 0)) throw InputError(name, "the point cloud has zero size (all points coincide)");
  Vec3d centroid = Vec3d::Zero();
  for (const Vec3f& p : valid.positions) centroid += p.cast<double>();
  m.surface_centroid = centroid / double(valid.size());

  Report(progress, 0.1, "sampling");
  m.samples = SubsampleUniform(valid.positions, normals, m.sampling_step, kClusterNormalAngle, config.seed + 1);
  BuildDescriptors(m, valid.positions, normals, MedianNeighbourSpacing(valid.positions), progress, declared);
  m.train_seconds = Seconds(t0);
  return m;
}

}  // namespace binpick

// The built-in parts' analytic symmetries (BuiltinSymmetries) checked against
// their meshes: each declared rotation maps a dense surface sampling onto the
// mesh (exact point-to-triangle distance), rotations that are not declared do
// not, among the 24 axis-aligned turns about the surface centroid exactly the
// declared ones fit, the training's detector (DetectSymmetries) agrees, and
// the BOP dataset writer puts them into models_info.json.
#include <gtest/gtest.h>

#include <unistd.h>

#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <random>

#include "core/error.hpp"
#include "io/bop.hpp"
#include "model/sampling.hpp"
#include "model/symmetry.hpp"
#include "sim/dataset.hpp"
#include "sim/mesh_builders.hpp"
#include "sim/parts.hpp"
#include "sim/simulate.hpp"
#include "model/train.hpp"

namespace binpick::sim {
namespace {
namespace fs = std::filesystem;

constexpr double kDeg = M_PI / 180.0;

// A symmetry moves the surface samples by at most the tessellation error.
constexpr double kFitMeanMm = 0.3;
constexpr double kFitMaxMm = 1.0;
// A non-symmetry moves some of them by clearly more.
constexpr double kMissMaxMm = 1.5;

Pose3d Turn(const Vec3d& axis, double angle, const Vec3d& point = Vec3d::Zero()) {
  Pose3d T = Pose3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  T.translation() = point - T.linear() * point;
  return T;
}

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection §5.1.5).
Vec3d ClosestOnTriangle(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Vec3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// Area-weighted random points on the mesh, with the face each lies on.
struct FaceSamples {
  std::vector<Vec3f> points;
  std::vector<int> faces;
};
FaceSamples SampleFaces(const TriangleMesh& m, std::size_t count, std::uint64_t seed) {
  std::vector<double> cumulative;
  double total = 0;
  for (const Vec3i& f : m.faces) {
    const Vec3d a = m.vertices[f[0]].cast<double>(), b = m.vertices[f[1]].cast<double>(), c = m.vertices[f[2]].cast<double>();
    total += 0.5 * (b - a).cross(c - a).norm();
    cumulative.push_back(total);
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  FaceSamples out;
  for (std::size_t i = 0; i < count; ++i) {
    const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), u(rng) * total);
    const int fi = int(std::min<std::ptrdiff_t>(it - cumulative.begin(), std::ptrdiff_t(m.faces.size()) - 1));
    double s = u(rng), t = u(rng);
    if (s + t > 1) s = 1 - s, t = 1 - t;
    const Vec3i& f = m.faces[std::size_t(fi)];
    out.points.push_back(m.vertices[f[0]] + float(s) * (m.vertices[f[1]] - m.vertices[f[0]]) + float(t) * (m.vertices[f[2]] - m.vertices[f[0]]));
    out.faces.push_back(fi);
  }
  return out;
}

struct CloudAdaptor {
  const std::vector<Vec3f>* points;
  std::size_t kdtree_get_point_count() const { return points->size(); }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return (*points)[i][int(d)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, CloudAdaptor>, CloudAdaptor, 3>;

// Distance from a point to the mesh surface: exact distance to the faces
// under its nearest dense samples (0.4 mm apart), so never an underestimate
// and exact wherever the nearest face carries one of those samples.
class SurfaceDistance {
 public:
  explicit SurfaceDistance(const TriangleMesh& mesh) : mesh_(mesh) {
    double area = 0;
    for (const Vec3i& f : mesh.faces)
      area += 0.5 * (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]).norm();
    dense_ = SampleFaces(mesh, std::size_t(area / (0.4 * 0.4)), 7);
    adaptor_.points = &dense_.points;
    tree_ = std::make_unique<KdTree>(3, adaptor_, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    tree_->buildIndex();
  }
  // Distance (mm) and the unit normal of the nearest face.
  double Query(const Vec3d& p, Vec3d* normal) const {
    constexpr std::size_t kK = 12;
    unsigned idx[kK];
    float d2[kK];
    const Vec3f q = p.cast<float>();
    const std::size_t n = tree_->knnSearch(q.data(), kK, idx, d2);
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3i& f = mesh_.faces[std::size_t(dense_.faces[idx[i]])];
      const Vec3d a = mesh_.vertices[f[0]].cast<double>(), b = mesh_.vertices[f[1]].cast<double>(), c = mesh_.vertices[f[2]].cast<double>();
      const double d = (ClosestOnTriangle(p, a, b, c) - p).norm();
      if (d < best) {
        best = d;
        *normal = (b - a).cross(c - a).normalized();
      }
    }
    return best;
  }

 private:
  const TriangleMesh& mesh_;
  FaceSamples dense_;
  CloudAdaptor adaptor_{nullptr};
  std::unique_ptr<KdTree> tree_;
};

struct Deviation {
  double mean_mm = 0, max_mm = 0;
  double flipped_fraction = 0;  // samples whose moved normal opposes the nearest face's (cos < 0.5)
};

// One built-in part: its mesh, a distance oracle and a probe sampling.
struct Part {
  std::string name;
  TriangleMesh mesh;
  std::unique_ptr<SurfaceDistance> distance;
  FaceSamples probe;
  Vec3d centroid;

  explicit Part(const std::string& n) : name(n), mesh(MakeBuiltinPart(n)) {
    distance = std::make_unique<SurfaceDistance>(mesh);
    probe = SampleFaces(mesh, 2500, 11);
    centroid = SurfaceCentroid(mesh);
  }
  // How far T_object_object' moves the surface off itself.
  Deviation Measure(const Pose3d& T) const {
    Deviation d;
    for (std::size_t i = 0; i < probe.points.size(); ++i) {
      const Vec3i& f = mesh.faces[std::size_t(probe.faces[i])];
      const Vec3d a = mesh.vertices[f[0]].cast<double>(), b = mesh.vertices[f[1]].cast<double>(), c = mesh.vertices[f[2]].cast<double>();
      const Vec3d n = T.linear() * (b - a).cross(c - a).normalized();
      Vec3d face_normal = Vec3d::Zero();
      const double e = distance->Query(T * probe.points[i].cast<double>(), &face_normal);
      d.mean_mm += e;
      d.max_mm = std::max(d.max_mm, e);
      if (n.dot(face_normal) < 0.5) d.flipped_fraction += 1;
    }
    d.mean_mm /= double(probe.points.size());
    d.flipped_fraction /= double(probe.points.size());
    return d;
  }
  bool Fits(const Pose3d& T) const {
    const Deviation d = Measure(T);
    return d.mean_mm < kFitMeanMm && d.max_mm < kFitMaxMm && d.flipped_fraction < 0.01;
  }
};

const Part& GetPart(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Part>> cache;
  auto& p = cache[name];
  if (!p) p = std::make_unique<Part>(name);
  return *p;
}

std::vector<std::string> Names() {
  std::vector<std::string> out;
  for (const BuiltinPartInfo& info : BuiltinParts()) out.push_back(info.name);
  return out;
}

std::string Describe(const Deviation& d) {
  return "mean " + std::to_string(d.mean_mm) + " mm, max " + std::to_string(d.max_mm) + " mm, flipped normals " +
         std::to_string(100 * d.flipped_fraction) + " %";
}

// Whether T is in the declared group: some declared discrete rotation D (or
// the identity) with D^-1 T a rotation about a declared axis (or the
// identity), its translation within `mm`.
bool Declared(const PartSymmetries& s, const Pose3d& T, double mm = 1e-6) {
  std::vector<Pose3d> group{Pose3d::Identity()};
  group.insert(group.end(), s.discrete.begin(), s.discrete.end());
  for (const Pose3d& D : group) {
    const Pose3d M = D.inverse() * T;
    if ((M.linear() - Mat3d::Identity()).norm() < 1e-6 && M.translation().norm() < mm) return true;
    for (const SymmetryAxis& a : s.continuous)
      if ((M.linear() * a.axis - a.axis).norm() < 1e-6 && (M * a.offset - a.offset).norm() < mm) return true;
  }
  return false;
}

TEST(SimSymmetries, AnalyticListIsAsDocumented) {
  auto counts = [](const std::string& n) {
    const PartSymmetries s = BuiltinSymmetries(n);
    return std::make_pair(s.discrete.size(), s.continuous.size());
  };
  EXPECT_EQ(counts("bracket"), std::make_pair(std::size_t(0), std::size_t(0)));
  EXPECT_EQ(counts("tee"), std::make_pair(std::size_t(1), std::size_t(0)));
  EXPECT_EQ(counts("ring"), std::make_pair(std::size_t(1), std::size_t(1)));
  EXPECT_EQ(counts("card"), std::make_pair(std::size_t(3), std::size_t(0)));
  EXPECT_EQ(counts("rod"), std::make_pair(std::size_t(0), std::size_t(0)));
  EXPECT_EQ(counts("disc"), std::make_pair(std::size_t(0), std::size_t(1)));
  EXPECT_THROW(BuiltinSymmetries("gear"), UsageError);
  for (const std::string& n : Names()) {
    const PartSymmetries s = BuiltinSymmetries(n);
    for (const Pose3d& D : s.discrete) {
      EXPECT_LT((D.linear() * D.linear().transpose() - Mat3d::Identity()).norm(), 1e-12) << n;
      EXPECT_NEAR(D.linear().determinant(), 1.0, 1e-12) << n;
      EXPECT_FALSE((D.matrix() - Pose3d::Identity().matrix()).norm() < 1e-9) << n << ": identity listed";
      // Closed under composition, up to the continuous rotations (BOP's contract).
      for (const Pose3d& E : s.discrete) EXPECT_TRUE(Declared(s, D * E)) << n;
    }
    for (const SymmetryAxis& a : s.continuous) EXPECT_NEAR(a.axis.norm(), 1.0, 1e-12) << n;
  }
}

TEST(SimSymmetries, DeclaredRotationsMapTheMeshOntoItself) {
  for (const std::string& n : Names()) {
    const Part& part = GetPart(n);
    const PartSymmetries s = BuiltinSymmetries(n);
    for (const Pose3d& D : s.discrete) {
      EXPECT_TRUE(part.Fits(D)) << n << " discrete: " << Describe(part.Measure(D));
    }
    for (const SymmetryAxis& a : s.continuous) {
      for (double deg : {17.0, 90.0, 133.0, 241.0}) {
        const Pose3d T = Turn(a.axis, deg * kDeg, a.offset);
        EXPECT_TRUE(part.Fits(T)) << n << " continuous at " << deg << " deg: " << Describe(part.Measure(T));
        for (const Pose3d& D : s.discrete)  // the combinations BOP generates
          EXPECT_TRUE(part.Fits(T * D)) << n << " discrete x continuous at " << deg << " deg: " << Describe(part.Measure(T * D));
      }
    }
  }
}

TEST(SimSymmetries, RotationsThatAreNotSymmetriesMoveTheSurface) {
  const std::vector<std::pair<std::string, Pose3d>> cases = {
      {"bracket", Turn(Vec3d::UnitZ(), M_PI, GetPart("bracket").centroid)},
      {"bracket", Turn(Vec3d::UnitX(), M_PI, GetPart("bracket").centroid)},
      {"bracket", Turn(Vec3d(1, 1, 1), 2 * M_PI / 3, GetPart("bracket").centroid)},
      {"tee", Turn(Vec3d::UnitZ(), M_PI / 2)},
      {"tee", Turn(Vec3d::UnitX(), M_PI)},
      {"ring", Turn(Vec3d::UnitX(), M_PI / 2)},
      {"card", Turn(Vec3d::UnitZ(), M_PI / 2)},
      {"rod", Turn(Vec3d::UnitZ(), M_PI / 2)},  // the flat moves
      {"rod", Turn(Vec3d::UnitZ(), M_PI)},
      {"rod", Turn(Vec3d::UnitX(), M_PI)},       // the collar moves
      {"disc", Turn(Vec3d::UnitX(), M_PI, GetPart("disc").centroid)},
  };
  for (const auto& [n, T] : cases) {
    const Deviation d = GetPart(n).Measure(T);
    EXPECT_GT(d.max_mm, kMissMaxMm) << n << ": " << Describe(d);
    EXPECT_FALSE(Declared(BuiltinSymmetries(n), T)) << n;
  }
  // The rod's flat is 2 mm deep: a turn about the axis moves it by about that.
  EXPECT_NEAR(GetPart("rod").Measure(Turn(Vec3d::UnitZ(), M_PI)).max_mm, 2.0, 0.3);
}

// Completeness: of the 24 rotations of the cube about the surface centroid,
// exactly those in the declared group fit the mesh.
TEST(SimSymmetries, AmongAxisAlignedTurnsExactlyTheDeclaredOnesFit) {
  std::vector<Mat3d> cube;
  for (int p = 0; p < 6; ++p) {
    int perm[3] = {0, 1, 2};
    for (int k = 0; k < p; ++k) std::next_permutation(perm, perm + 3);
    for (int signs = 0; signs < 8; ++signs) {
      Mat3d R = Mat3d::Zero();
      for (int r = 0; r < 3; ++r) R(r, perm[r]) = (signs >> r) & 1 ? -1.0 : 1.0;
      if (R.determinant() > 0) cube.push_back(R);
    }
  }
  ASSERT_EQ(cube.size(), 24u);
  for (const std::string& n : Names()) {
    const Part& part = GetPart(n);
    const PartSymmetries s = BuiltinSymmetries(n);
    for (const Mat3d& R : cube) {
      Pose3d T = Pose3d::Identity();
      T.linear() = R;
      T.translation() = part.centroid - R * part.centroid;
      const Deviation d = part.Measure(T);
      const bool fits = part.Fits(T);
      // The meshed tee's centroid lies 0.007 mm off its axis.
      EXPECT_EQ(fits, Declared(s, T, 0.05)) << n << " R =\n" << R << "\n" << Describe(d);
      if (!fits) {
        EXPECT_GT(d.max_mm, kMissMaxMm) << n << ": neither a fit nor a clear miss: " << Describe(d);
      }
    }
  }
}

// The training's detector (DetectSymmetries, set up as TrainFromMesh does)
// finds the same group on every part but the tee. The tee's half turn is a
// true symmetry of the shape and of the mesh's surface (mean 0.04 mm, see
// above), but the marching-tetrahedra mesh has noisy face normals (about 3 %
// of the run's outer samples are more than 30 degrees off the true normal,
// and the triangulation is not itself symmetric), so about 6 % of the
// detector's probe points find no normal-compatible match under the turn,
// more than its 2 % allowance. The rod agrees although its flat is only 2 mm
// deep (under the 1.2 mm x 2 outlier distance): the flat is about 6 % of the
// surface, and turned about the axis its normals miss the cylinder's.
TEST(SimSymmetries, DetectorAgreesWithTheAnalyticListExceptOnTheMeshedTee) {
  for (const std::string& n : Names()) {
    const Part& part = GetPart(n);
    const MeshStats stats = ComputeMeshStats(part.mesh);
    const TrainConfig tc;
    const double step = tc.sampling_rel * stats.diameter;
    const DenseSurface dense = SampleSurfaceDense(part.mesh, std::min(step / 4.0, tc.suction_cup_radius_mm / 6.0), tc.seed);
    const PointCloud probe = SubsampleUniform(dense.positions, dense.normals, step, 30.0 * kDeg, tc.seed + 1);
    SymmetrySurface surface;
    surface.dense_positions = &dense.positions;
    surface.dense_normals = &dense.normals;
    surface.dense_spacing = dense.spacing;
    surface.probe = &probe;
    surface.centre = part.centroid;
    SymmetryConfig config;
    config.tolerance_mm = tc.symmetry_tolerance_rel * stats.diameter;
    config.threads = 1;
    const Symmetries found = DetectSymmetries(surface, config);
    const PartSymmetries declared = BuiltinSymmetries(n);
    SCOPED_TRACE(::testing::Message() << n << ": detector finds " << found.discrete.size() << " discrete, "
                                      << found.continuous.size() << " continuous (tolerance " << config.tolerance_mm
                                      << " mm)");
    if (n == "tee") {
      ASSERT_EQ(declared.discrete.size(), 1u);
      const SymmetryError e = MeasureSymmetryError(surface, declared.discrete[0], config);
      EXPECT_LT(e.mean_mm, config.tolerance_mm / 4) << "tee: half turn, detector's mean " << e.mean_mm << " mm";
      EXPECT_GT(e.outlier_fraction, config.max_outlier_fraction)
          << "tee: half turn, outliers " << 100 * e.outlier_fraction << " %";
      EXPECT_TRUE(found.discrete.empty());
      EXPECT_TRUE(found.continuous.empty());
      SymmetryConfig lenient = config;
      lenient.max_outlier_fraction = 0.1;
      const Symmetries relaxed = DetectSymmetries(surface, lenient);
      ASSERT_EQ(relaxed.discrete.size(), 1u);
      // The same half turn, up to the detector's 2-degree axis resolution.
      const Eigen::AngleAxisd diff(declared.discrete[0].linear().transpose() * relaxed.discrete[0].linear());
      EXPECT_LT(diff.angle(), 2 * kDeg) << relaxed.discrete[0].matrix();
      continue;
    }
    EXPECT_EQ(found.discrete.size(), declared.discrete.size()) << n;
    EXPECT_EQ(found.continuous.size(), declared.continuous.size()) << n;
    // The detector's rotations are in the declared group (about radial axes
    // other than x for the ring's flip), up to its 2-degree resolution.
    for (const Pose3d& D : found.discrete) EXPECT_LT(part.Measure(D).mean_mm, kFitMeanMm) << n << "\n" << D.matrix();
    for (std::size_t i = 0; i < std::min(found.continuous.size(), declared.continuous.size()); ++i) {
      EXPECT_GT(std::abs(found.continuous[i].axis.normalized().dot(declared.continuous[i].axis)), 0.999) << n;
      EXPECT_LT((found.continuous[i].offset - declared.continuous[i].offset).cross(declared.continuous[i].axis).norm(), 0.1) << n;
    }
  }
}

TEST(SimSymmetries, DatasetWritesThemIntoModelsInfo) {
  const fs::path root = fs::temp_directory_path() / ("binpick_sim_symmetries_" + std::to_string(::getpid()));
  fs::remove_all(root);
  DatasetConfig c;
  c.sim.bin.inner_size_mm = Vec3d(200, 200, 100);
  c.sim.parts.push_back({BuiltinSimPart("ring"), 2});
  c.sim.parts.push_back({BuiltinSimPart("card"), 1});
  // A mesh from a file keeps empty lists, even under a built-in name.
  c.sim.parts.push_back({MeshSimPart(MakeBuiltinPart("ring"), "ring.ply", nullptr), 1});
  c.sim.parts.push_back({MeshSimPart(MakeBox(Vec3f(30, 20, 10)), "ring", nullptr), 1});
  c.noise = false;
  c.scenes = 1;
  WriteBopDataset(c, root.string());
  const auto info = io::ReadModelsInfo((root / "models" / "models_info.json").string());
  ASSERT_EQ(info.size(), 4u);
  const io::BopModelInfo& ring = info.at(1);
  ASSERT_EQ(ring.symmetries_continuous.size(), 1u);
  EXPECT_LT((ring.symmetries_continuous[0].axis - Vec3d::UnitZ()).norm(), 1e-9);
  EXPECT_LT(ring.symmetries_continuous[0].offset.norm(), 1e-9);
  ASSERT_EQ(ring.symmetries_discrete.size(), 1u);
  EXPECT_LT((ring.symmetries_discrete[0].matrix() - Turn(Vec3d::UnitX(), M_PI).matrix()).norm(), 1e-6);
  const io::BopModelInfo& card = info.at(2);
  EXPECT_TRUE(card.symmetries_continuous.empty());
  ASSERT_EQ(card.symmetries_discrete.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_LT((card.symmetries_discrete[i].matrix() - BuiltinSymmetries("card").discrete[i].matrix()).norm(), 1e-6);
  for (int id : {3, 4}) {
    EXPECT_TRUE(info.at(id).symmetries_discrete.empty()) << id;
    EXPECT_TRUE(info.at(id).symmetries_continuous.empty()) << id;
  }
  fs::remove_all(root);
}

}  // namespace
// What detection misses on the meshed tee, training takes when it is declared:
// `binpick train tee`, the simulator's BOP files (models_info.json) and the
// benchmarks train the built-in parts with KnownSymmetries. The declared half
// turn passes training's own check (no warning), and only the built-in mesh
// under its built-in name has known symmetries.
// By default a continuous symmetry's orbits have one PPF reference each (a
// ring's table shrinks to its profile's), a discrete one's keep every sample
// (the tee's table above is the same as without its half turn).
TEST(SimSymmetries, ByDefaultOnlyAContinuousSymmetryThinsTheReferences) {
  const SimPartType ring = BuiltinSimPart("ring");
  const std::optional<PartSymmetries> known = KnownSymmetries(ring);
  ASSERT_TRUE(known);
  ASSERT_EQ(known->continuous.size(), 1u);
  const Symmetries declared = DeclaredSymmetries(known->discrete, known->continuous);
  TrainConfig tc;
  tc.threads = 2;
  ASSERT_EQ(tc.orbit_references, TrainConfig::OrbitReferences::kContinuous);
  const PartModel orbits = TrainFromMesh(ring.mesh, tc, "ring", {}, declared);
  tc.orbit_references = TrainConfig::OrbitReferences::kNone;
  const PartModel every = TrainFromMesh(ring.mesh, tc, "ring", {}, declared);
  ASSERT_EQ(orbits.samples.positions, every.samples.positions);
  EXPECT_LT(double(orbits.ppf.entries.size()), 0.1 * double(every.ppf.entries.size()));
  // Every kept entry is one of the full table's: the same pairs, fewer references.
  std::vector<std::uint8_t> is_ref(orbits.samples.size(), 0);
  for (const PpfEntry& e : orbits.ppf.entries) is_ref[e.model_point] = 1;
  std::size_t kept_of_every = 0;
  for (const PpfEntry& e : every.ppf.entries) kept_of_every += is_ref[e.model_point];
  EXPECT_EQ(kept_of_every, orbits.ppf.entries.size());
}

TEST(SimSymmetries, TheTeeTrainsWithItsDeclaredHalfTurn) {
  const SimPartType tee = BuiltinSimPart("tee");
  const std::optional<PartSymmetries> known = KnownSymmetries(tee);
  ASSERT_TRUE(known);
  ASSERT_EQ(known->discrete.size(), 1u);
  TrainConfig tc;
  tc.threads = 2;
  const PartModel detected = TrainFromMesh(tee.mesh, tc, "tee");
  EXPECT_TRUE(detected.symmetries.discrete.empty());
  const PartModel declared = TrainFromMesh(tee.mesh, tc, "tee", {}, DeclaredSymmetries(known->discrete, known->continuous));
  ASSERT_EQ(declared.symmetries.discrete.size(), 1u);
  EXPECT_TRUE(declared.symmetries.discrete[0].isApprox(known->discrete[0]));
  EXPECT_TRUE(declared.warnings.empty()) << declared.warnings[0];
  // The rest of the model is the same as detection's.
  EXPECT_EQ(declared.samples.positions, detected.samples.positions);
  EXPECT_EQ(declared.ppf.entries.size(), detected.ppf.entries.size());

  SimPartType renamed = tee;
  renamed.name = "tee.ply";
  EXPECT_FALSE(KnownSymmetries(renamed));
  SimPartType edited = tee;
  edited.mesh.vertices[0].x() += 0.5f;
  EXPECT_FALSE(KnownSymmetries(edited));
  const std::optional<PartSymmetries> ring = KnownSymmetries(BuiltinSimPart("ring"));
  ASSERT_TRUE(ring);
  EXPECT_EQ(ring->continuous.size(), 1u);
}

}  // namespace binpick::sim

// Drop-and-settle orchestration: spawn layers of parts above the pile at
// random orientations, let each layer fall, settle everything, then drop the
// parts that ended outside the bin.
#include "sim/simulate.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "sim/parts.hpp"

namespace binpick::sim {
namespace {

void FillDerived(SimPartType& t) {
  const MeshStats s = ComputeMeshStats(t.mesh);
  t.volume_mm3 = s.signed_volume;
  t.closed = s.closed;
  t.radius_mm = 0;
  for (const Vec3f& v : t.mesh.vertices) t.radius_mm = std::max(t.radius_mm, double(v.norm()));
}

Mat3d RandomRotation(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
  q.normalize();
  return q.toRotationMatrix();
}

// A part fits when it can lie in the bin footprint with its two largest
// extents along the bin's two floor axes.
void CheckFits(const SimPartType& t, const BinGeometry& bin) {
  const MeshStats s = ComputeMeshStats(t.mesh);
  Vec3d e = (s.max_corner - s.min_corner).cast<double>();
  std::sort(e.data(), e.data() + 3, std::greater<>());
  const double big = std::max(bin.inner_size_mm.x(), bin.inner_size_mm.y());
  const double small = std::min(bin.inner_size_mm.x(), bin.inner_size_mm.y());
  if (e[0] > big || e[1] > small || e[2] > bin.inner_size_mm.z())
    throw InputError("bin", "part '" + t.name + "' (" + std::to_string(int(std::ceil(e[0]))) + " x " + std::to_string(int(std::ceil(e[1]))) +
                                " x " + std::to_string(int(std::ceil(e[2]))) + " mm) does not fit in the bin's inner size " +
                                std::to_string(int(bin.inner_size_mm.x())) + " x " + std::to_string(int(bin.inner_size_mm.y())) + " x " +
                                std::to_string(int(bin.inner_size_mm.z())) + " mm");
}

bool InsideBin(const Pose3d& T, const BinGeometry& bin) {
  const Vec3d p = T.translation();
  return std::abs(p.x()) <= bin.inner_size_mm.x() / 2 && std::abs(p.y()) <= bin.inner_size_mm.y() / 2 && p.z() > -1.0 &&
         p.z() < bin.inner_size_mm.z();
}

}  // namespace

std::optional<PartSymmetries> KnownSymmetries(const SimPartType& type) {
  if (!IsBuiltinPart(type.name)) return std::nullopt;
  const TriangleMesh m = MakeBuiltinPart(type.name);  // the builders are deterministic
  if (m.vertices != type.mesh.vertices || m.faces != type.mesh.faces) return std::nullopt;
  return BuiltinSymmetries(type.name);
}

SimPartType BuiltinSimPart(const std::string& name) {
  SimPartType t;
  t.name = name;
  t.mesh = MakeBuiltinPart(name);
  t.collision = BuiltinCollisionShape(name);
  FillDerived(t);
  return t;
}

SimPartType MeshSimPart(const TriangleMesh& mesh, const std::string& source, std::string* warning) {
  if (mesh.faces.empty()) throw InputError(source, "the mesh has no faces; the simulator needs a surface mesh");
  const MeshStats s = ComputeMeshStats(mesh);
  if (!(s.signed_volume > 0))
    throw InputError(source, "the mesh encloses no positive volume (" + std::to_string(s.signed_volume) +
                                 " mm^3): it is open, flat or wound inside-out; physics cannot give it a mass");
  if (warning) {
    warning->clear();
    if (!s.closed) *warning = source + ": the mesh is not closed; its volume and mass are approximate and its convex hull is used for collisions";
  }
  SimPartType t;
  t.name = source;
  t.mesh = mesh;
  t.collision = ConvexHullCollisionShape(mesh);
  FillDerived(t);
  return t;
}

SimPartType ScaledSimPart(const SimPartType& type, double scale) {
  if (!(scale > 0) || !std::isfinite(scale)) throw InputError("scale", "a part's scale must be a positive number");
  SimPartType t = type;
  const float f = float(scale);
  for (Vec3f& v : t.mesh.vertices) v *= f;
  for (ConvexPiece& p : t.collision.pieces) {
    p.T_object_piece.translation() *= scale;
    p.half_extents *= scale;
    for (Vec3f& q : p.hull_points) q *= f;
  }
  FillDerived(t);
  return t;
}

BinSimulation::BinSimulation(const SimConfig& config, const ProgressFn& progress) {
  const BinGeometry& bin = config.bin;
  if (!(bin.inner_size_mm.minCoeff() > 0) || !(bin.wall_thickness_mm > 0))
    throw InputError("bin", "inner size and wall thickness must be positive (mm)");
  bin_.bin = bin;
  bin_.bin_mesh = MakeBinMesh(bin);
  std::vector<int> order;
  for (const PartCount& pc : config.parts) {
    if (pc.count < 0) throw InputError("parts", "count for '" + pc.type.name + "' is negative");
    CheckFits(pc.type, bin);
    bin_.types.push_back(pc.type);
    for (int i = 0; i < pc.count; ++i) order.push_back(int(bin_.types.size()) - 1);
  }
  bin_.requested = int(order.size());
  std::mt19937_64 rng(config.seed);
  std::shuffle(order.begin(), order.end(), rng);

  physics_ = std::make_unique<BinPhysics>(bin, config.physics);
  double r_max = 0;
  for (const auto& t : bin_.types) r_max = std::max(r_max, t.radius_mm);
  const double cell = 2 * r_max + config.drop_gap_mm;
  const int nx = std::max(1, int(bin.inner_size_mm.x() / cell));
  const int ny = std::max(1, int(bin.inner_size_mm.y() / cell));
  // Spheres of r_max about each spawn point never overlap each other, and stay
  // inside the walls when the cells fit the footprint.
  const bool cells_fit = cell <= bin.inner_size_mm.x() && cell <= bin.inner_size_mm.y();
  std::uniform_real_distribution<double> jitter(-0.5 * config.drop_gap_mm, 0.5 * config.drop_gap_mm);
  std::vector<SimInstance> all;
  const std::size_t per_layer = std::size_t(nx) * ny;
  for (std::size_t start = 0; start < order.size(); start += per_layer) {
    double top = 0;
    for (const SimInstance& s : all) top = std::max(top, physics_->T_world_object(s.body).translation().z() + bin_.types[s.type].radius_mm);
    double z = top + r_max + config.drop_gap_mm;
    if (!cells_fit) z = std::max(z, bin.inner_size_mm.z() + r_max + config.drop_gap_mm);
    for (std::size_t k = start; k < std::min(order.size(), start + per_layer); ++k) {
      const int cx = int((k - start) % nx), cy = int((k - start) / nx);
      SimInstance s;
      s.type = order[k];
      s.T_world_object.linear() = RandomRotation(rng);
      s.T_world_object.translation() = Vec3d((cx + 0.5) * bin.inner_size_mm.x() / nx - bin.inner_size_mm.x() / 2 + jitter(rng),
                                             (cy + 0.5) * bin.inner_size_mm.y() / ny - bin.inner_size_mm.y() / 2 + jitter(rng), z);
      const SimPartType& t = bin_.types[s.type];
      s.body = physics_->AddPart(t.collision, t.volume_mm3, s.T_world_object);
      all.push_back(s);
    }
    physics_->Step(0.6);
    if (progress) progress(0.8 * double(std::min(order.size(), start + per_layer)) / double(order.size()), "dropping parts");
  }
  bin_.instances = all;
  bin_.at_rest = physics_->Settle().at_rest;
  RefreshPoses();
  bin_.max_penetration_mm = physics_->MaxPenetrationMm();
  if (progress) progress(1.0, "settled");
}

BinSimulation::~BinSimulation() = default;

void BinSimulation::RefreshPoses() {
  std::vector<SimInstance> kept;
  for (SimInstance& s : bin_.instances) {
    s.T_world_object = OrthonormalizePose(physics_->T_world_object(s.body));
    if (InsideBin(s.T_world_object, bin_.bin)) {
      kept.push_back(s);
    } else {
      physics_->RemovePart(s.body);
      ++bin_.removed_outside;
    }
  }
  bin_.instances = kept;
}

void BinSimulation::RemoveAndSettle(int index) {
  if (index < 0 || index >= int(bin_.instances.size()))
    throw UsageError("RemoveAndSettle: no instance " + std::to_string(index) + " (the bin holds " + std::to_string(bin_.instances.size()) + ")");
  physics_->RemovePart(bin_.instances[index].body);
  bin_.instances.erase(bin_.instances.begin() + index);
  bin_.at_rest = physics_->Settle().at_rest;
  RefreshPoses();
  bin_.max_penetration_mm = physics_->MaxPenetrationMm();
}

void BinSimulation::StirAndSettle(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  physics_->Stir(rng);
  bin_.at_rest = physics_->Settle().at_rest;
  RefreshPoses();
  bin_.max_penetration_mm = physics_->MaxPenetrationMm();
}

SimBin SimulateBin(const SimConfig& config, const ProgressFn& progress) { return BinSimulation(config, progress).bin(); }

}  // namespace binpick::sim

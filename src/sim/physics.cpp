#include "sim/physics.hpp"

#include <btBulletDynamicsCommon.h>

#include <cmath>

#include "core/error.hpp"
#include "sim/mesh_builders.hpp"

namespace binpick::sim {
namespace {

constexpr double kUnitsPerMm = 0.1;  // Bullet runs in cm
constexpr btScalar kMargin = btScalar(0.04);  // 0.4 mm

btVector3 ToBt(const Vec3d& v_mm) { return btVector3(btScalar(v_mm.x() * kUnitsPerMm), btScalar(v_mm.y() * kUnitsPerMm), btScalar(v_mm.z() * kUnitsPerMm)); }
btTransform ToBt(const Pose3d& T) {
  const Eigen::Quaterniond q(T.linear());
  return btTransform(btQuaternion(btScalar(q.x()), btScalar(q.y()), btScalar(q.z()), btScalar(q.w())), ToBt(Vec3d(T.translation())));
}
Pose3d FromBt(const btTransform& t) {
  const btQuaternion q = t.getRotation();
  Pose3d T = Pose3d::Identity();
  T.linear() = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix();
  const btVector3& o = t.getOrigin();
  T.translation() = Vec3d(o.x(), o.y(), o.z()) / kUnitsPerMm;
  return T;
}

std::unique_ptr<btCollisionShape> MakeChildShape(const ConvexPiece& p) {
  std::unique_ptr<btCollisionShape> s;
  switch (p.kind) {
    case ConvexPiece::Kind::kBox:
      s = std::make_unique<btBoxShape>(ToBt(p.half_extents));
      break;
    case ConvexPiece::Kind::kCylinder:
      s = std::make_unique<btCylinderShapeZ>(ToBt(p.half_extents));
      break;
    case ConvexPiece::Kind::kHull: {
      auto hull = std::make_unique<btConvexHullShape>();
      for (const Vec3f& v : p.hull_points) hull->addPoint(ToBt(v.cast<double>()), false);
      hull->recalcLocalAabb();
      hull->optimizeConvexHull();
      s = std::move(hull);
      break;
    }
  }
  s->setMargin(kMargin);
  return s;
}

}  // namespace

TriangleMesh MakeBinMesh(const BinGeometry& bin) {
  const Vec3d s = bin.inner_size_mm;
  const double t = bin.wall_thickness_mm;
  TriangleMesh out;
  auto add = [&](const Vec3d& size, const Vec3d& centre) {
    TriangleMesh b = MakeBox(size.cast<float>());
    Pose3f T = Pose3f::Identity();
    T.translation() = centre.cast<float>();
    TransformInPlace(b, T);
    AppendMesh(out, b);
  };
  add(Vec3d(s.x() + 2 * t, s.y() + 2 * t, t), Vec3d(0, 0, -t / 2));
  for (int side : {-1, 1}) {
    add(Vec3d(s.x() + 2 * t, t, s.z()), Vec3d(0, side * (s.y() + t) / 2, s.z() / 2));
    add(Vec3d(t, s.y(), s.z()), Vec3d(side * (s.x() + t) / 2, 0, s.z() / 2));
  }
  return out;
}

struct BinPhysics::Impl {
  PhysicsConfig config;
  btDefaultCollisionConfiguration collision_config;
  btCollisionDispatcher dispatcher{&collision_config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &collision_config};
  std::vector<std::unique_ptr<btCollisionShape>> shapes;  // all shapes, children included
  std::vector<std::unique_ptr<btDefaultMotionState>> motion_states;
  std::vector<std::unique_ptr<btRigidBody>> statics;
  std::vector<std::unique_ptr<btRigidBody>> bodies;  // by id; null once removed

  void AddStaticBox(const Vec3d& size, const Vec3d& centre) {
    auto shape = std::make_unique<btBoxShape>(ToBt(size * 0.5));
    shape->setMargin(kMargin);
    btTransform t;
    t.setIdentity();
    t.setOrigin(ToBt(centre));
    btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, shape.get());
    info.m_startWorldTransform = t;
    info.m_friction = btScalar(config.friction);
    info.m_restitution = btScalar(config.restitution);
    auto body = std::make_unique<btRigidBody>(info);
    world.addRigidBody(body.get());
    shapes.push_back(std::move(shape));
    statics.push_back(std::move(body));
  }
};

BinPhysics::BinPhysics(const BinGeometry& bin, const PhysicsConfig& config) : impl_(std::make_unique<Impl>()) {
  impl_->config = config;
  impl_->world.setGravity(btVector3(0, 0, btScalar(-9810.0 * kUnitsPerMm)));
  impl_->world.getSolverInfo().m_numIterations = 20;
  const Vec3d s = bin.inner_size_mm;
  const double t = bin.wall_thickness_mm;
  // Floor and walls exactly as in MakeBinMesh: a pile higher than the walls
  // spills over. The bin stands on an infinite ground plane (z = -wall
  // thickness), where spilled parts come to rest outside the bin.
  const double wall_h = s.z();
  {
    auto ground = std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), btScalar(-t * kUnitsPerMm));
    btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, ground.get());
    info.m_friction = btScalar(config.friction);
    auto body = std::make_unique<btRigidBody>(info);
    impl_->world.addRigidBody(body.get());
    impl_->shapes.push_back(std::move(ground));
    impl_->statics.push_back(std::move(body));
  }
  impl_->AddStaticBox(Vec3d(s.x() + 2 * t, s.y() + 2 * t, t), Vec3d(0, 0, -t / 2));
  for (int side : {-1, 1}) {
    impl_->AddStaticBox(Vec3d(s.x() + 2 * t, t, wall_h), Vec3d(0, side * (s.y() + t) / 2, wall_h / 2));
    impl_->AddStaticBox(Vec3d(t, s.y(), wall_h), Vec3d(side * (s.x() + t) / 2, 0, wall_h / 2));
  }
}

BinPhysics::~BinPhysics() {
  for (auto& b : impl_->bodies)
    if (b) impl_->world.removeRigidBody(b.get());
  for (auto& b : impl_->statics) impl_->world.removeRigidBody(b.get());
}

int BinPhysics::AddPart(const CollisionShapeSpec& spec, double volume_mm3, const Pose3d& T_world_object) {
  if (spec.pieces.empty()) throw UsageError("BinPhysics::AddPart: the collision shape has no pieces");
  auto compound = std::make_unique<btCompoundShape>(false, int(spec.pieces.size()));
  double min_half = 1e9;
  for (const ConvexPiece& p : spec.pieces) {
    auto child = MakeChildShape(p);
    compound->addChildShape(ToBt(p.T_object_piece), child.get());
    if (p.kind != ConvexPiece::Kind::kHull) min_half = std::min(min_half, p.half_extents.minCoeff());
    impl_->shapes.push_back(std::move(child));
  }
  compound->setMargin(kMargin);
  const btScalar mass = btScalar(std::max(volume_mm3, 1.0) * impl_->config.density_kg_mm3);
  btVector3 inertia(0, 0, 0);
  compound->calculateLocalInertia(mass, inertia);
  impl_->motion_states.push_back(std::make_unique<btDefaultMotionState>(ToBt(T_world_object)));
  btRigidBody::btRigidBodyConstructionInfo info(mass, impl_->motion_states.back().get(), compound.get(), inertia);
  info.m_friction = btScalar(impl_->config.friction);
  info.m_restitution = btScalar(impl_->config.restitution);
  info.m_linearDamping = btScalar(0.2);
  info.m_angularDamping = btScalar(0.6);
  auto body = std::make_unique<btRigidBody>(info);
  // Continuous collision detection so that thin parts do not tunnel.
  const double thin_mm = std::min(min_half, 5.0);
  body->setCcdMotionThreshold(btScalar(thin_mm * kUnitsPerMm));
  body->setCcdSweptSphereRadius(btScalar(0.5 * thin_mm * kUnitsPerMm));
  // Bullet's sleeping doubles as the rest criterion: a body slower than the
  // rest thresholds for its deactivation time stops being simulated.
  body->setSleepingThresholds(btScalar(impl_->config.rest_linear_mm_s * kUnitsPerMm), btScalar(impl_->config.rest_angular_rad_s));
  impl_->world.addRigidBody(body.get());
  impl_->shapes.push_back(std::move(compound));
  impl_->bodies.push_back(std::move(body));
  return int(impl_->bodies.size()) - 1;
}

void BinPhysics::Stir(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0), up(0.5, 1.0);
  for (auto& b : impl_->bodies) {
    if (!b) continue;
    // Drawn in a fixed order per body, so the same seed gives the same toss.
    const double vx = unit(rng), vy = unit(rng), vz = up(rng);
    const Vec3d spin(unit(rng), unit(rng), unit(rng));
    const Vec3d v(vx * impl_->config.stir_sideways_mm_s, vy * impl_->config.stir_sideways_mm_s, vz * impl_->config.stir_up_mm_s);
    b->activate(true);
    b->setLinearVelocity(ToBt(v));
    const Vec3d w = spin * impl_->config.stir_spin_rad_s;
    b->setAngularVelocity(btVector3(btScalar(w.x()), btScalar(w.y()), btScalar(w.z())));
  }
}

void BinPhysics::Step(double seconds) {
  const int n = int(std::lround(seconds / impl_->config.time_step_s));
  const btScalar dt = btScalar(impl_->config.time_step_s);
  for (int i = 0; i < n; ++i) impl_->world.stepSimulation(dt, 1, dt);
}

SettleResult BinPhysics::Settle() {
  for (auto& b : impl_->bodies)
    if (b) b->activate(true);
  SettleResult r;
  const btScalar dt = btScalar(impl_->config.time_step_s);
  const int max_steps = int(std::lround(impl_->config.max_settle_time_s / impl_->config.time_step_s));
  const int window = std::max(1, int(std::lround(impl_->config.rest_duration_s / impl_->config.time_step_s)));
  // At rest: over one window, no body moved more than rest_displacement_mm
  // (at its origin) nor turned more than rest_rotation_rad. Contact jitter
  // makes instantaneous velocities a poor test; displacement is what matters
  // for ground truth.
  std::vector<btTransform> before(impl_->bodies.size());
  auto snapshot = [&] {
    for (std::size_t i = 0; i < impl_->bodies.size(); ++i)
      if (impl_->bodies[i]) before[i] = impl_->bodies[i]->getWorldTransform();
  };
  snapshot();
  while (r.steps < max_steps) {
    impl_->world.stepSimulation(dt, 1, dt);
    ++r.steps;
    if (r.steps % window) continue;
    double moved = 0, turned = 0;
    for (std::size_t i = 0; i < impl_->bodies.size(); ++i) {
      if (!impl_->bodies[i]) continue;
      const btTransform& now = impl_->bodies[i]->getWorldTransform();
      moved = std::max(moved, double((now.getOrigin() - before[i].getOrigin()).length()) / kUnitsPerMm);
      turned = std::max(turned, double(now.getRotation().angleShortestPath(before[i].getRotation())));
    }
    if (moved < impl_->config.rest_displacement_mm && turned < impl_->config.rest_rotation_rad) {
      r.at_rest = true;
      break;
    }
    snapshot();
  }
  r.simulated_s = r.steps * impl_->config.time_step_s;
  return r;
}

void BinPhysics::RemovePart(int id) {
  if (!HasPart(id)) throw UsageError("BinPhysics::RemovePart: no part with id " + std::to_string(id));
  impl_->world.removeRigidBody(impl_->bodies[id].get());
  impl_->bodies[id].reset();
  // Whatever rested on it must move again.
  for (auto& b : impl_->bodies)
    if (b) b->activate(true);
}

bool BinPhysics::HasPart(int id) const { return id >= 0 && id < int(impl_->bodies.size()) && impl_->bodies[id]; }

Pose3d BinPhysics::T_world_object(int id) const {
  if (!HasPart(id)) throw UsageError("BinPhysics::T_world_object: no part with id " + std::to_string(id));
  return FromBt(impl_->bodies[id]->getWorldTransform());
}

double BinPhysics::MaxPenetrationMm() {
  impl_->world.performDiscreteCollisionDetection();
  double worst = 0;
  const int n = impl_->dispatcher.getNumManifolds();
  for (int i = 0; i < n; ++i) {
    const btPersistentManifold* m = impl_->dispatcher.getManifoldByIndexInternal(i);
    for (int c = 0; c < m->getNumContacts(); ++c) worst = std::max(worst, -double(m->getContactPoint(c).getDistance()) / kUnitsPerMm);
  }
  return worst;
}

double BinPhysics::MaxSpeedMmS() const {
  double v = 0;
  for (const auto& b : impl_->bodies)
    if (b) v = std::max(v, double(b->getLinearVelocity().length()) / kUnitsPerMm);
  return v;
}

}  // namespace binpick::sim

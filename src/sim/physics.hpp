#pragma once
// Rigid-body bin physics (Bullet, single-threaded discrete world, fixed time
// step: the same inputs give the same poses, bit for bit). World frame: bin
// floor centre at the origin, z up, mm. Bullet itself runs in centimetres (its
// tolerances are tuned for objects of 0.1..10 units); the conversion stays in
// physics.cpp.
#include <memory>
#include <random>
#include <vector>

#include "core/mesh.hpp"
#include "core/types.hpp"
#include "sim/collision.hpp"

namespace binpick::sim {

// Open box: floor top at z = 0, inner size x * y * height, walls around it.
struct BinGeometry {
  Vec3d inner_size_mm{400, 300, 200};
  double wall_thickness_mm = 10;
};

// The bin as five closed boxes (floor and walls), world frame.
TriangleMesh MakeBinMesh(const BinGeometry& bin);

struct PhysicsConfig {
  double time_step_s = 1.0 / 240.0;
  double max_settle_time_s = 8.0;           // per Settle() call
  double rest_duration_s = 0.25;            // at rest: over this window, every body moved less than...
  double rest_displacement_mm = 0.5;        // ...this (at its origin)...
  double rest_rotation_rad = 0.01;          // ...and turned less than this
  double rest_linear_mm_s = 5.0;            // Bullet's sleeping thresholds (a sleeping body
  double rest_angular_rad_s = 0.1;          // is no longer simulated)
  double friction = 0.8;
  double restitution = 0.05;
  double density_kg_mm3 = 7.85e-6;          // steel
  // Stir (a cell's recovery when no part can be taken where it lies, seed
  // 004): every part is tossed with a random upward and sideways speed and
  // spin, drawn uniformly up to these, and the pile settles again.
  double stir_up_mm_s = 800;                // up to about 33 mm high
  double stir_sideways_mm_s = 150;
  double stir_spin_rad_s = 30;
};

struct SettleResult {
  bool at_rest = false;   // false: the step cap was hit
  double simulated_s = 0;
  int steps = 0;
};

class BinPhysics {
 public:
  BinPhysics(const BinGeometry& bin, const PhysicsConfig& config);
  ~BinPhysics();
  BinPhysics(const BinPhysics&) = delete;
  BinPhysics& operator=(const BinPhysics&) = delete;

  // Adds a dynamic body; `volume_mm3` sets its mass. Returns its id (0, 1, ...).
  int AddPart(const CollisionShapeSpec& shape, double volume_mm3, const Pose3d& T_world_object);
  // Steps until every body is at rest (see PhysicsConfig) or the time cap.
  SettleResult Settle();
  // Tosses every part (PhysicsConfig::stir_*), speeds drawn from `rng`; call
  // Settle() after it.
  void Stir(std::mt19937_64& rng);
  // Steps a fixed time regardless of motion.
  void Step(double seconds);
  void RemovePart(int id);
  bool HasPart(int id) const;
  Pose3d T_world_object(int id) const;
  // Deepest interpenetration among all current contacts (part-part and
  // part-bin), mm; 0 when nothing penetrates.
  double MaxPenetrationMm();
  // Largest linear speed of any body, mm/s.
  double MaxSpeedMmS() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace binpick::sim

#pragma once
// The bin simulator: parts dropped into a bin, settled by physics, seen by a
// virtual depth camera. Library API, no I/O (the dataset writer and the CLI
// are the adapters). World frame: bin floor centre at the origin, z up, mm.
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "core/camera.hpp"
#include "core/image.hpp"
#include "core/mesh.hpp"
#include "core/progress.hpp"
#include "core/types.hpp"
#include "sim/camera_presets.hpp"
#include "sim/collision.hpp"
#include "sim/noise.hpp"
#include "sim/parts.hpp"
#include "sim/physics.hpp"

namespace binpick::sim {

// One kind of part: its render mesh and its physics approximation.
struct SimPartType {
  std::string name;               // built-in name or the file it came from
  TriangleMesh mesh;              // object frame, mm
  CollisionShapeSpec collision;
  double volume_mm3 = 0;
  double radius_mm = 0;           // of the bounding sphere about the object origin
  bool closed = false;            // ComputeMeshStats(mesh).closed (renderer may cull back faces)
  // A mesh from a file: its symmetries as measured by training (the CLI runs
  // binpick train's analysis), written to models_info.json; nullopt: not
  // measured (empty lists). Built-in parts use KnownSymmetries instead.
  std::optional<PartSymmetries> measured_symmetries;
};

// A built-in part, ready for simulation. Throws UsageError for unknown names.
SimPartType BuiltinSimPart(const std::string& name);
// The analytic symmetries (sim/parts.hpp BuiltinSymmetries) of a type that is a
// built-in part (its built-in name and that part's mesh); nullopt for any other
// mesh, whose symmetries are not known here (training detects its own), even
// when it carries a built-in name.
std::optional<PartSymmetries> KnownSymmetries(const SimPartType& type);
// A user mesh (already read): convex hull for physics. Throws InputError
// naming `source` when the mesh has no faces or non-positive volume; returns
// a warning in `warning` (empty if none) when it is not closed.
SimPartType MeshSimPart(const TriangleMesh& mesh, const std::string& source, std::string* warning);
// The same part made `scale` times its size about its origin (mesh, collision
// pieces and derived values; the name is kept): a real part that does not
// match its CAD. Throws InputError for a scale that is not positive.
SimPartType ScaledSimPart(const SimPartType& type, double scale);

struct PartCount {
  SimPartType type;
  int count = 0;
};

struct SimConfig {
  BinGeometry bin;                       // inner 400 x 300 x 200 mm, 10 mm walls
  std::vector<PartCount> parts;          // types and how many of each
  PhysicsConfig physics;
  std::uint64_t seed = 1;
  double drop_gap_mm = 5;                // spacing between dropped parts in a layer
};

struct SimInstance {
  int type = 0;                          // index into SimBin::types
  Pose3d T_world_object = Pose3d::Identity();
  int body = -1;                         // physics body id
};

struct SimBin {
  std::vector<SimPartType> types;
  std::vector<SimInstance> instances;    // parts at rest inside the bin
  BinGeometry bin;
  TriangleMesh bin_mesh;                 // floor and walls, world frame
  int requested = 0;                     // parts dropped
  int removed_outside = 0;               // parts that ended outside the bin (not in `instances`)
  bool at_rest = false;                  // false: the settle time cap was hit
  double max_penetration_mm = 0;         // deepest contact after settling
};

// Drops the parts and settles them; owns the physics world so that parts can
// be picked one at a time (RemoveAndSettle). Deterministic for a given config.
class BinSimulation {
 public:
  // Throws InputError when a part does not fit the bin, or for a count < 0.
  explicit BinSimulation(const SimConfig& config, const ProgressFn& progress = {});
  ~BinSimulation();
  const SimBin& bin() const { return bin_; }
  // Removes instance `index` (into bin().instances; later indices shift down)
  // and lets the pile settle again, as after a pick.
  void RemoveAndSettle(int index);
  // Stirs the pile (BinPhysics::Stir, speeds drawn from `seed`) and lets it
  // settle; parts tossed out of the bin leave `instances` (removed_outside).
  void StirAndSettle(std::uint64_t seed);

 private:
  void RefreshPoses();
  SimBin bin_;
  std::unique_ptr<BinPhysics> physics_;
};

// Convenience: the settled bin only.
SimBin SimulateBin(const SimConfig& config, const ProgressFn& progress = {});

struct SceneImageConfig {
  bool want_gray = true;
  double albedo_part = 0.75, albedo_bin = 0.45;
  double specular_part = 0.35, shininess = 20;   // Blinn-Phong term for metal parts; 0 = Lambert only
  double ambient = 0.05;
  // The light: at the camera (none given), or a directional light, the unit
  // direction towards it in the camera frame (a lamp over the cell); its
  // intensity scaled by light_gain.
  std::optional<Vec3d> light_camera;
  double light_gain = 1.0;
  int threads = 0;  // 0 = all cores; results do not depend on it
};

struct InstanceGt {
  Mask mask;            // full silhouette (as if alone)
  Mask mask_visib;      // where it is the nearest surface
  int px_count_all = 0, px_count_visib = 0, px_count_valid = 0;
  double visib_fract = 0;
  std::array<int, 4> bbox_obj{-1, -1, -1, -1}, bbox_visib{-1, -1, -1, -1};  // x, y, w, h
};

struct SceneImage {
  DepthImage depth;             // clean, mm (bin included)
  Image<std::int32_t> instance; // index into SimBin::instances; -2 = bin; -1 = nothing
  Image<Vec3f> normals;         // camera frame
  GrayImage gray;               // light at the camera
  std::vector<InstanceGt> gt;   // per SimBin::instances
};

// Renders the bin as seen from T_camera_world. Exact: the same inputs give the
// same image, and px_count_valid counts pixels with clean depth (recount it
// with CountValid after adding noise).
SceneImage RenderSceneImage(const SimBin& bin, const Pose3d& T_camera_world, const CameraIntrinsics& K,
                            const SceneImageConfig& config = {});
// px_count_valid of each instance against a (noisy) depth image.
void CountValid(const DepthImage& depth, std::vector<InstanceGt>& gt);

}  // namespace binpick::sim

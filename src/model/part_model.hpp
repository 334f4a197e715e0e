#pragma once
// Everything detection and pick planning need about one part, built once by
// training (model/train.hpp) and stored in a .bpm file (io/model_file.hpp).
// All geometry in the object frame, mm.
#include <cstdint>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "core/point_cloud.hpp"
#include "core/types.hpp"
#include "model/ppf.hpp"

namespace binpick {

// How the grasps of a part are generated at training (GenerateGrasps).
struct GraspConfig {
  double cup_radius_mm = 10.0;         // suction cup radius
  // The cup seals where the patch under it deviates from its tangent plane by at most flat_tolerance_mm, mm, with
  // normals within max_normal_deviation_deg, degrees: the same bounds as the scene's support check
  // (PickConfig::max_flatness_mm, max_support_normal_deg). Higher: more suction grasps, on patches that may not seal.
  double flat_tolerance_mm = 1.5;
  double max_normal_deviation_deg = 20.0;
  // Suction grasps kept at most, best quality first (each a cup radius from the others or facing over 60 deg away).
  std::size_t max_suction = 64;
  // Parallel grasps: the contacts' distance within [min_jaw_width_mm, max_jaw_width_mm], mm (max: the gripper's
  // opening; must be positive).
  double max_jaw_width_mm = 80.0;
  double min_jaw_width_mm = 1.0;
  double antipodal_angle_deg = 15.0;   // each contact normal within this of the closing axis
  // Parallel grasps kept at most, best quality first.
  std::size_t max_parallel = 32;
  // Spread over the part: at most max_parallel_per_region grasps with centres within parallel_region_rel x the diameter
  // of each other (here "_rel" is of the diameter). A higher count or a smaller region: the grasps bunch where the
  // quality is highest (near the centre of mass).
  std::size_t max_parallel_per_region = 4;
  double parallel_region_rel = 0.15;
};

// Training parameters; stored in the model file. Defaults live here only.
struct TrainConfig {
  // Sampling step, fraction of the model diameter (Drost 2010: 0.05; Hinterstoisser 2016 / Vidal 2018: about
  // 0.025-0.04). Lower: finer detail and accuracy, larger table, slower training and detection.
  double sampling_rel = 0.04;
  // Angle quantisation step, degrees (Drost 2010: 12 deg, 30 bins over 2 pi).
  double angle_step_deg = 12.0;
  // Virtual views on a sphere for visibility (001 §2.1; 003's appearance models).
  int view_count = 162;
  // Keep only point pairs seen together from at least one view (Hinterstoisser 2016).
  bool visible_pairs_only = true;
  // Symmetry detection tolerance, fraction of the diameter (here "_rel" is of the diameter). Higher: near-symmetric
  // parts are treated as symmetric.
  double symmetry_tolerance_rel = 0.01;
  // The grasps generated; their cup radius and jaw width are stored in the
  // model file.
  GraspConfig grasps;
  // Which samples are PPF reference points (SymmetryReferenceMask): every one, as Drost 2010 does (kNone), or one per
  // orbit of a continuous symmetry (kContinuous: a ring's or disc's table shrinks to its profile, ~20x; the pairs of
  // an orbit vote for the same poses). Not stored in the model file: the table shows which it was.
  enum class OrbitReferences { kNone, kContinuous };
  OrbitReferences orbit_references = OrbitReferences::kContinuous;
  int threads = 0;  // 0 = all cores; results do not depend on it (not stored in the model file)
  // Seed of the dense surface sampling and of the subsampling order.
  std::uint64_t seed = 1;
};

// Flat PPF hash table (CSR): entries for key k are entries[offsets[k] .. offsets[k+1]).
// Keys are PpfQuantizer::Key over the model's quantizer.
struct PpfEntry {
  std::uint32_t model_point;  // index into PartModel::samples (the reference point m_r)
  float alpha_model;          // PlaneAngle(AlignToXAxis(m_r, n_r), m_i), radians
};
struct PpfTable {
  PpfQuantizer quantizer;
  std::vector<std::uint32_t> offsets;  // size quantizer.KeyCount() + 1
  std::vector<PpfEntry> entries;       // sorted by key, then model_point, then alpha
  std::size_t MemoryBytes() const { return offsets.size() * sizeof(std::uint32_t) + entries.size() * sizeof(PpfEntry); }
};

// Sampled views: view_dirs[v] is the unit direction from the object centre
// towards the camera; visible[v] lists sample indices visible from it (sorted).
struct ViewSet {
  std::vector<Vec3f> view_dirs;
  std::vector<std::vector<std::uint32_t>> visible;
};

struct ContinuousSymmetry {
  Vec3d axis = Vec3d::UnitZ();   // unit, object frame
  Vec3d offset = Vec3d::Zero();  // point on the axis, mm
};
struct Symmetries {
  // T_object_object' such that the mesh maps onto itself; identity excluded.
  std::vector<Pose3d> discrete;
  std::vector<ContinuousSymmetry> continuous;
};

struct SuctionGrasp {
  Vec3f position = Vec3f::Zero();  // on the surface, mm, object frame
  Vec3f approach = -Vec3f::UnitZ();  // unit direction the cup moves along (into the surface)
  float flat_radius_mm = 0;        // radius of the flat patch around it
  float quality = 0;               // [0, 1], higher is better
};
struct ParallelGrasp {
  Vec3f center = Vec3f::Zero();     // between the jaws, mm, object frame
  Vec3f closing_axis = Vec3f::UnitX();  // unit, jaws move along +/- this axis
  Vec3f approach = -Vec3f::UnitZ();     // unit, the hand moves along it to reach the centre
  float width_mm = 0;               // opening needed (object width at the jaws)
  float quality = 0;
};
struct Grasps {
  std::vector<SuctionGrasp> suction;
  std::vector<ParallelGrasp> parallel;
  bool user_defined = false;  // true when they came from a user file
};

struct PartModel {
  std::string name;
  TrainConfig config;
  TriangleMesh mesh;        // may be empty for a model from a scanned segment
  // IsClosedOutward(mesh): renders of it may cull back faces. Derived, not
  // stored: set by TrainFromMesh and ReadModel.
  bool mesh_closed_outward = false;
  double diameter = 0;      // mm
  Vec3f bbox_min = Vec3f::Zero();
  Vec3f bbox_size = Vec3f::Zero();
  double sampling_step = 0; // mm = sampling_rel * diameter
  PointCloud samples;       // subsampled surface points with outward normals
  PpfTable ppf;
  ViewSet views;
  Symmetries symmetries;
  // Turns T_object_object' that map most of the surface onto itself without
  // being symmetries: a rod end for end, a disc face down, a tee rolled about
  // its run (FindNearSymmetries). Detection compares an instance's readings
  // under them against the rendered depth.
  std::vector<Pose3d> near_symmetries;
  Grasps grasps;
  Vec3d surface_centroid = Vec3d::Zero();  // mm, area-weighted; every rotational symmetry fixes it
  // Problems found while training (inward or inconsistent winding, implausible
  // size, ...), for the person who supplied the geometry. Stored in the file.
  std::vector<std::string> warnings;
  double train_seconds = 0;  // wall time of training; 0 when loaded from a file (not stored)

  // Thinner than two sampling steps (a card): its references look like a
  // floor's, it fits any flat patch, and only its outline tells it apart.
  bool IsPlateLike() const { return bbox_size.minCoeff() < 2.0f * float(sampling_step); }
};

}  // namespace binpick

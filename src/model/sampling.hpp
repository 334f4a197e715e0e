#pragma once
// Surface sampling for training (Drost 2010 §3.1; Vidal 2018 §2.1): outward
// orientation repair, dense area-weighted samples, then uniform subsampling at
// the sampling step that keeps differently-oriented surfaces apart.
#include <cstdint>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "core/point_cloud.hpp"
#include "core/types.hpp"

namespace binpick {

struct OrientationRepair {
  std::size_t flipped_faces = 0;       // faces whose winding was reversed
  std::size_t components = 0;          // edge-connected face components
  std::size_t open_components = 0;     // components with boundary or non-manifold edges
  std::vector<std::string> warnings;   // for the person who supplied the mesh
};

// Makes face winding consistent within each edge-connected component
// (breadth-first propagation across manifold edges, lowest face index first),
// then flips every closed component whose signed volume is negative, so that
// face normals (right-hand rule) point outward. Open components keep the
// orientation of their majority winding. Deterministic.
OrientationRepair RepairOrientation(TriangleMesh& mesh);

// Dense samples on the surface: positions and the unit normal of the face each
// lies on. Expected density one sample per spacing^2 mm^2 (area-weighted),
// drawn from std::mt19937_64{seed}; at most `max_samples` (spacing is widened
// to fit). Zero-area faces get none.
struct DenseSurface {
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;
  double spacing = 0;  // mm, the mean spacing actually used
  double area = 0;     // mm^2
};
DenseSurface SampleSurfaceDense(const TriangleMesh& mesh, double spacing, std::uint64_t seed,
                                std::size_t max_samples = 2'000'000);

// Poisson-disk elimination: visits the dense points in a seeded random order
// and keeps a point unless a kept point lies closer than `step` with a normal
// within `max_normal_angle` (radians; Vidal 2018's ~30 deg keeps both sides of
// thin walls). Each kept point's normal is then the normalised mean of the
// dense normals assigned to it (nearest compatible kept point within `step`).
// Returns an unorganized cloud with positions on the surface and unit normals.
PointCloud SubsampleUniform(const std::vector<Vec3f>& positions, const std::vector<Vec3f>& normals, double step,
                            double max_normal_angle, std::uint64_t seed);

// Area-weighted centroid of the surface (mm). Zero for a mesh without area.
Vec3d SurfaceCentroid(const TriangleMesh& mesh);

}  // namespace binpick

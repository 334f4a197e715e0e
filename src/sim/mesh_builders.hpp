#pragma once
// Building blocks for watertight parametric meshes (mm, outward normals).
// No I/O. Every builder returns a closed mesh (ComputeMeshStats(..).closed)
// with positive signed volume.
#include <functional>
#include <vector>

#include "core/mesh.hpp"

namespace binpick::sim {

// Axis-aligned box with the given full size, centred at the origin (12 triangles).
TriangleMesh MakeBox(const Vec3f& size_mm);

// Surface of revolution about the object z axis. `profile` is a polyline of
// (r, z) points, r >= 0: either a closed loop with every r > 0 (an annulus,
// e.g. a washer), or an open polyline whose first and last points lie on the
// axis (r == 0) and whose interior points have r > 0 (a solid, e.g. a rod).
// `segments` vertices per ring (>= 3). Throws UsageError for a profile that
// fits neither case.
TriangleMesh MakeLathe(const std::vector<Eigen::Vector2f>& profile_rz, int segments);

// Signed distance (negative inside), mm.
using SdfFn = std::function<float(const Vec3f&)>;

// Iso-surface f = 0 of `sdf` over [min_corner, max_corner] (the solid must lie
// strictly inside) by marching tetrahedra on a cubic grid of `cell_mm`, with
// the Freudenthal six-tetrahedra split of every cell so that neighbouring cells
// agree on shared faces: the result is a closed 2-manifold. Sharp edges of the
// solid are bevelled by up to about one cell.
TriangleMesh MeshFromSdf(const SdfFn& sdf, const Vec3f& min_corner, const Vec3f& max_corner, float cell_mm);

// SDF primitives and operators (exact distances for the primitives, the usual
// bound for union/difference).
float SdfBox(const Vec3f& p, const Vec3f& centre, const Vec3f& half_size);
// Capped cylinder of `radius` about the line through `centre` along unit `axis`, length 2 * half_length.
float SdfCylinder(const Vec3f& p, const Vec3f& centre, const Vec3f& axis, float radius, float half_length);
inline float SdfUnion(float a, float b) { return std::min(a, b); }
inline float SdfSubtract(float a, float b) { return std::max(a, -b); }

// Flips every face when the signed volume is negative (used by builders whose
// winding depends on the input's orientation).
void OrientOutward(TriangleMesh& mesh);

}  // namespace binpick::sim

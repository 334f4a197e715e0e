#pragma once
// Triangle mesh in mm, in the object frame.
#include <array>
#include <cstdint>
#include <vector>

#include "core/types.hpp"

namespace binpick {

// Invariants: every face index is in [0, vertices.size()); faces are wound
// counter-clockwise seen from outside (outward normals by the right-hand rule)
// for closed meshes. normals/colors are empty or one per vertex.
struct TriangleMesh {
  std::vector<Vec3f> vertices;
  std::vector<Vec3f> normals;
  std::vector<std::array<std::uint8_t, 3>> colors;
  std::vector<Vec3i> faces;

  bool HasNormals() const { return !normals.empty() && normals.size() == vertices.size(); }
  bool HasColors() const { return !colors.empty() && colors.size() == vertices.size(); }
};

struct MeshStats {
  Vec3f min_corner = Vec3f::Zero();
  Vec3f max_corner = Vec3f::Zero();
  double surface_area = 0.0;   // mm^2
  double signed_volume = 0.0;  // mm^3, positive for a closed outward-wound mesh
  double diameter = 0.0;       // mm, largest distance between two vertices
  bool closed = false;         // every edge shared by exactly two faces, opposite directions
  std::size_t degenerate_faces = 0;  // zero-area faces
};

MeshStats ComputeMeshStats(const TriangleMesh& mesh);

// Closed (MeshStats::closed) and wound outward (positive signed volume): seen
// from outside, such a mesh renders the same with its back faces culled.
bool IsClosedOutward(const TriangleMesh& mesh);

// Largest distance between two points (BOP's model diameter). Exact for up to a
// few thousand points; above that, exact over the convex-extreme candidates
// found by repeated farthest-point sweeps (error far below a sampling step).
double Diameter(const std::vector<Vec3f>& points);

// Area-weighted vertex normals from the faces (unit length).
std::vector<Vec3f> ComputeVertexNormals(const TriangleMesh& mesh);

// Face normal (unit) and area of face f.
Vec3f FaceNormal(const TriangleMesh& mesh, std::size_t f);
double FaceArea(const TriangleMesh& mesh, std::size_t f);

// Applies T to vertices and normals.
void TransformInPlace(TriangleMesh& mesh, const Pose3f& T);

// Appends `other` to `mesh` (indices shifted). Normals/colors are kept only if both have them.
void AppendMesh(TriangleMesh& mesh, const TriangleMesh& other);

// The same surface with every edge longer than max_edge_mm split at its
// midpoint, pass after pass, until none is. A split edge gets one midpoint
// shared by both faces on it (no T-junctions: a closed mesh stays closed), and
// a face splits into 2, 3 or 4 by how many of its edges split, keeping its
// winding. Normals and colours are interpolated. Throws InputError for a
// max_edge_mm that is not positive.
TriangleMesh SubdivideLongEdges(const TriangleMesh& mesh, double max_edge_mm);

}  // namespace binpick

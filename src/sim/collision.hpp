#pragma once
// Convex approximations of parts for the physics engine (object frame, mm).
// Bullet collides convex shapes only, so concave parts are represented by a
// compound of convex pieces. What each approximation gets wrong is written in
// `approximation` and in README.md.
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "core/types.hpp"

namespace binpick::sim {

struct ConvexPiece {
  enum class Kind { kBox, kCylinder, kHull };
  Kind kind = Kind::kBox;
  Pose3d T_object_piece = Pose3d::Identity();
  Vec3d half_extents = Vec3d::Zero();  // kBox: half sizes; kCylinder: (radius, radius, half height along piece z)
  std::vector<Vec3f> hull_points;      // kHull: points in the piece frame
};

struct CollisionShapeSpec {
  std::vector<ConvexPiece> pieces;
  std::string approximation;  // one line: what the physics does not see
};

// Hand-built compound for a built-in part (matches the parametric mesh of
// MakeBuiltinPart). Throws UsageError for an unknown name.
CollisionShapeSpec BuiltinCollisionShape(const std::string& name);

// Convex hull of the mesh's vertices: concavities and holes are filled.
CollisionShapeSpec ConvexHullCollisionShape(const TriangleMesh& mesh);

}  // namespace binpick::sim

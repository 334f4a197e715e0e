#pragma once
// Built-in parametric CAD parts (watertight, outward normals, mm). Each part
// documents its frame in parts.cpp and in README.md.
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "core/types.hpp"
#include "core/bop_types.hpp"

namespace binpick::sim {

struct BuiltinPartInfo {
  std::string name;         // e.g. "bracket"
  std::string description;  // one line, with the default dimensions
};

// In a stable order.
std::vector<BuiltinPartInfo> BuiltinParts();
bool IsBuiltinPart(const std::string& name);
// Throws UsageError naming the unknown part and listing the known ones.
TriangleMesh MakeBuiltinPart(const std::string& name);

// A continuous rotational symmetry: every rotation about the line through
// `offset` (mm, object frame) along unit `axis` maps the part onto itself
// (the models_info.json entry's type, so that the list goes to BOP files and
// to training, model/symmetry.hpp DeclaredSymmetries, as it is).
using SymmetryAxis = BopContinuousSymmetry;
// The proper rotational symmetries of a built-in part, exact by construction
// of its shape (not measured from the mesh), in BOP's models_info.json
// convention: `discrete` holds T_object_object' (identity excluded) and, for a
// part that also has a continuous axis, only the rotations that are not about
// that axis (e.g. the ring's 180-degree flip); the full set is every discrete
// one (and the identity) composed with every rotation about every axis
// (bop_toolkit misc.get_symmetry_transformations). The triangulated meshes
// match them to within their tessellation (< 0.1 mm for lathe parts, up to
// a few tenths of a mm at the SDF parts' edges; tests/sim/test_sim_symmetries).
struct PartSymmetries {
  std::vector<Pose3d> discrete;
  std::vector<SymmetryAxis> continuous;
};
// Throws UsageError for an unknown name, as MakeBuiltinPart.
PartSymmetries BuiltinSymmetries(const std::string& name);

}  // namespace binpick::sim

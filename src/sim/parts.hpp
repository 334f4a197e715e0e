#pragma once
// Built-in parametric CAD parts (watertight, outward normals, mm). Each part
// documents its frame in parts.cpp and in README.md.
#include <string>
#include <vector>

#include "core/mesh.hpp"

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

}  // namespace binpick::sim

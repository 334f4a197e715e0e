// Extension dispatch for meshes and point clouds.
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/mesh_io.hpp"

namespace binpick::io {

TriangleMesh ReadMesh(const std::string& path) {
  const std::string ext = LowerExtension(path);
  if (ext == "ply") return ReadPly(path);
  if (ext == "stl") return ReadStl(path);
  if (ext == "obj") return ReadObj(path);
  throw InputError(path, "unknown mesh file extension '" + ext + "' (expected .ply, .stl or .obj)");
}

void WriteMesh(const std::string& path, const TriangleMesh& mesh) {
  const std::string ext = LowerExtension(path);
  if (ext == "ply") return WritePly(path, mesh);
  if (ext == "stl") return WriteStl(path, mesh);
  if (ext == "obj") return WriteObj(path, mesh);
  throw InputError(path, "unknown mesh file extension '" + ext + "' (expected .ply, .stl or .obj)");
}

PointCloud MeshVerticesAsCloud(const TriangleMesh& mesh) {
  PointCloud cloud;
  cloud.positions = mesh.vertices;
  if (mesh.HasNormals()) {
    // PointCloud normals are unit length or NaN; mesh files often carry
    // unnormalized ones.
    cloud.normals.reserve(mesh.normals.size());
    for (const Vec3f& n : mesh.normals) {
      const float len = n.norm();
      cloud.normals.push_back(len > 0 && std::isfinite(len) ? Vec3f(n / len) : Vec3f::Constant(std::numeric_limits<float>::quiet_NaN()));
    }
  }
  if (mesh.HasColors()) cloud.colors = mesh.colors;
  cloud.width = static_cast<int>(cloud.positions.size());
  cloud.height = cloud.positions.empty() ? 0 : 1;
  return cloud;
}

PointCloud ReadPointCloud(const std::string& path) {
  const std::string ext = LowerExtension(path);
  if (ext == "ply") return MeshVerticesAsCloud(ReadPly(path));
  if (ext == "pcd") return ReadPcd(path);
  throw InputError(path, "unknown point cloud file extension '" + ext + "' (expected .ply or .pcd)");
}

void WritePointCloud(const std::string& path, const PointCloud& cloud) {
  const std::string ext = LowerExtension(path);
  if (ext == "pcd") return WritePcd(path, cloud);
  if (ext == "ply") {
    // PLY has no organized layout: only the valid points are written.
    const PointCloud valid = RemoveInvalid(cloud);
    TriangleMesh mesh;
    mesh.vertices = valid.positions;
    if (valid.HasNormals()) mesh.normals = valid.normals;
    if (valid.HasColors()) mesh.colors = valid.colors;
    return WritePly(path, mesh);
  }
  throw InputError(path, "unknown point cloud file extension '" + ext + "' (expected .ply or .pcd)");
}

}  // namespace binpick::io

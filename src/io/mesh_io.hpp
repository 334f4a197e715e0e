#pragma once
// Mesh and point cloud file formats: PLY (ascii, binary_little_endian,
// binary_big_endian), STL (ascii, binary), OBJ, PCD (ascii, binary,
// binary_compressed). Every reader validates what it reads and throws
// InputError("<path>", "<what is wrong>") — never crashes or reads out of bounds.
// Every writer is atomic (io/atomic_file.hpp).
//
// The *FromBytes variants parse an in-memory buffer; `source` names it in
// errors. They are what the fuzz targets call.
#include <string>
#include <string_view>

#include "core/mesh.hpp"
#include "core/point_cloud.hpp"

namespace binpick::io {

enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };
enum class PcdFormat { kAscii, kBinary, kBinaryCompressed };

// PLY: vertices (x, y, z; optional nx, ny, nz; optional red, green, blue as
// uchar or float), faces as lists (vertex_indices or vertex_index; polygons are
// fan-triangulated). Unknown elements and properties are skipped.
TriangleMesh ParsePly(std::string_view bytes, const std::string& source);
TriangleMesh ReadPly(const std::string& path);
std::string SerializePly(const TriangleMesh& mesh, PlyFormat format);
void WritePly(const std::string& path, const TriangleMesh& mesh, PlyFormat format = PlyFormat::kBinaryLittleEndian);

TriangleMesh ParseStl(std::string_view bytes, const std::string& source);
TriangleMesh ReadStl(const std::string& path);  // vertices are welded (exact duplicates merged)
void WriteStl(const std::string& path, const TriangleMesh& mesh, bool binary = true);

TriangleMesh ParseObj(std::string_view bytes, const std::string& source);
TriangleMesh ReadObj(const std::string& path);
void WriteObj(const std::string& path, const TriangleMesh& mesh);

// PCD v0.7 (PCL): fields x y z, optional normal_x normal_y normal_z, optional
// rgb/rgba packed float; organized when HEIGHT > 1 (NaN = invalid point).
PointCloud ParsePcd(std::string_view bytes, const std::string& source);
PointCloud ReadPcd(const std::string& path);
std::string SerializePcd(const PointCloud& cloud, PcdFormat format);
void WritePcd(const std::string& path, const PointCloud& cloud, PcdFormat format = PcdFormat::kBinary);

// By extension: .ply .stl .obj for meshes.
TriangleMesh ReadMesh(const std::string& path);
void WriteMesh(const std::string& path, const TriangleMesh& mesh);

// By extension: .ply (vertices only; faces ignored) or .pcd.
PointCloud ReadPointCloud(const std::string& path);
void WritePointCloud(const std::string& path, const PointCloud& cloud);

// Mesh vertices (with normals and colours) as an unorganized cloud.
PointCloud MeshVerticesAsCloud(const TriangleMesh& mesh);

}  // namespace binpick::io

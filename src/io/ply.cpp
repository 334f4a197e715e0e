// PLY reader/writer (Turk 1994 format: ascii, binary_little_endian,
// binary_big_endian). The reader is table-driven: the header becomes a list of
// elements, each a list of properties with a destination slot, and the body is
// decoded with one switch per property (no virtual dispatch, no iostreams).
#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/detail/parse_util.hpp"
#include "io/mesh_io.hpp"

namespace binpick::io {
namespace {
using detail::ScalarKind;

// Where a vertex property goes.
enum class Slot { kSkip, kX, kY, kZ, kNx, kNy, kNz, kRed, kGreen, kBlue };

struct PlyProperty {
  std::string name;
  bool is_list = false;
  ScalarKind count_kind = ScalarKind::kUInt8;  // lists only
  ScalarKind kind = ScalarKind::kFloat32;      // value (or list item) kind
  Slot slot = Slot::kSkip;
  bool is_face_indices = false;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

enum class Encoding { kAscii, kLittle, kBig };

struct PlyHeader {
  Encoding encoding = Encoding::kAscii;
  std::vector<PlyElement> elements;
  std::size_t body_offset = 0;
};

bool ParseScalarKind(std::string_view s, ScalarKind& k) {
  if (s == "char" || s == "int8") k = ScalarKind::kInt8;
  else if (s == "uchar" || s == "uint8") k = ScalarKind::kUInt8;
  else if (s == "short" || s == "int16") k = ScalarKind::kInt16;
  else if (s == "ushort" || s == "uint16") k = ScalarKind::kUInt16;
  else if (s == "int" || s == "int32") k = ScalarKind::kInt32;
  else if (s == "uint" || s == "uint32") k = ScalarKind::kUInt32;
  else if (s == "float" || s == "float32") k = ScalarKind::kFloat32;
  else if (s == "double" || s == "float64") k = ScalarKind::kFloat64;
  else return false;
  return true;
}

Slot VertexSlot(std::string_view name) {
  if (name == "x") return Slot::kX;
  if (name == "y") return Slot::kY;
  if (name == "z") return Slot::kZ;
  if (name == "nx") return Slot::kNx;
  if (name == "ny") return Slot::kNy;
  if (name == "nz") return Slot::kNz;
  if (name == "red" || name == "diffuse_red" || name == "r") return Slot::kRed;
  if (name == "green" || name == "diffuse_green" || name == "g") return Slot::kGreen;
  if (name == "blue" || name == "diffuse_blue" || name == "b") return Slot::kBlue;
  return Slot::kSkip;
}

PlyHeader ParseHeader(std::string_view bytes, const std::string& src) {
  if (bytes.substr(0, 3) != "ply" || bytes.size() < 4 || (bytes[3] != '\n' && bytes[3] != '\r'))
    throw InputError(src, "not a PLY file (does not start with \"ply\")");
  detail::LineReader lines{bytes};
  std::string_view line;
  lines.Next(line);
  PlyHeader h;
  bool have_format = false;
  for (;;) {
    if (!lines.Next(line)) throw InputError(src, "PLY header has no end_header line");
    const std::size_t ln = lines.line_number;
    std::string_view rest = line;
    const std::string_view key = detail::NextWord(rest);
    const auto bad = [&](const std::string& what) { return InputError(src, "header line " + std::to_string(ln) + ": " + what); };
    if (key.empty() || key == "comment" || key == "obj_info") continue;
    if (key == "end_header") {
      h.body_offset = lines.pos;
      break;
    }
    if (key == "format") {
      const std::string_view f = detail::NextWord(rest);
      if (f == "ascii") h.encoding = Encoding::kAscii;
      else if (f == "binary_little_endian") h.encoding = Encoding::kLittle;
      else if (f == "binary_big_endian") h.encoding = Encoding::kBig;
      else throw bad("unknown format '" + std::string(f) + "' (expected ascii, binary_little_endian or binary_big_endian)");
      have_format = true;
    } else if (key == "element") {
      PlyElement e;
      e.name = std::string(detail::NextWord(rest));
      if (e.name.empty() || !detail::ParseInt(detail::NextWord(rest), e.count))
        throw bad("expected 'element <name> <count>'");
      for (const PlyElement& other : h.elements)
        if (other.name == e.name) throw bad("element '" + e.name + "' declared twice");
      h.elements.push_back(std::move(e));
    } else if (key == "property") {
      if (h.elements.empty()) throw bad("property before any element");
      PlyElement& e = h.elements.back();
      PlyProperty p;
      const std::string_view t = detail::NextWord(rest);
      if (t == "list") {
        p.is_list = true;
        const std::string_view ct = detail::NextWord(rest);
        const std::string_view it = detail::NextWord(rest);
        if (!ParseScalarKind(ct, p.count_kind) || !ParseScalarKind(it, p.kind))
          throw bad("unknown list types '" + std::string(ct) + " " + std::string(it) + "'");
        if (detail::IsFloatKind(p.count_kind)) throw bad("list count type must be an integer type");
      } else if (!ParseScalarKind(t, p.kind)) {
        throw bad("unknown property type '" + std::string(t) + "'");
      }
      p.name = std::string(detail::NextWord(rest));
      if (p.name.empty()) throw bad("property has no name");
      for (const PlyProperty& other : e.properties)
        if (other.name == p.name) throw bad("property '" + p.name + "' declared twice in element '" + e.name + "'");
      if (e.name == "vertex" && !p.is_list) p.slot = VertexSlot(p.name);
      if (e.name == "face" && p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index")) {
        if (detail::IsFloatKind(p.kind)) throw bad("face indices must have an integer type");
        p.is_face_indices = true;
      }
      e.properties.push_back(std::move(p));
    } else {
      throw bad("unknown header keyword '" + std::string(key) + "'");
    }
  }
  if (!have_format) throw InputError(src, "PLY header has no format line");
  return h;
}

// Bounds-checked reader over the body, ascii or binary.
class BodyReader {
 public:
  BodyReader(std::string_view bytes, std::size_t offset, Encoding enc, const std::string& src)
      : bytes_(bytes), pos_(offset), enc_(enc), src_(src), tok_{bytes, offset} {}

  // Reads one value of kind k (binary) or one number token (ascii).
  double Read(ScalarKind k) {
    if (enc_ == Encoding::kAscii) {
      const std::string_view t = tok_.Next();
      if (t.empty()) throw Truncated(tok_.pos);
      double v = 0;
      if (!detail::ParseDouble(t, v))
        throw InputError(src_, "bad number '" + std::string(t.substr(0, 40)) + "' at byte " + std::to_string(tok_.pos - t.size()) + " in " + What());
      return v;
    }
    const std::size_t n = detail::ScalarSize(k);
    if (bytes_.size() - pos_ < n) throw Truncated(pos_);
    const double v = detail::LoadAsDouble(bytes_.data() + pos_, k, enc_ == Encoding::kBig);
    pos_ += n;
    return v;
  }
  // Skips `n` values of kind k.
  void Skip(ScalarKind k, std::uint64_t n) {
    if (enc_ == Encoding::kAscii) {
      for (std::uint64_t i = 0; i < n; ++i) Read(k);
      return;
    }
    const std::uint64_t size = detail::ScalarSize(k);
    if (n > (bytes_.size() - pos_) / size) throw Truncated(bytes_.size());
    pos_ += static_cast<std::size_t>(n * size);
  }
  std::size_t Remaining() const { return bytes_.size() - (enc_ == Encoding::kAscii ? std::min(tok_.pos, bytes_.size()) : pos_); }
  // The element being read, for messages.
  void SetElement(const PlyElement* e, std::uint64_t index) { element_ = e; index_ = index; }
  std::string What() const { return element_->name + " " + std::to_string(index_); }

 private:
  InputError Truncated(std::size_t at) const {
    return InputError(src_, "truncated at byte " + std::to_string(at) + " in " + What() + " (header promised " +
                                std::to_string(element_->count) + " " + detail::Plural(element_->name) + ")");
  }
  std::string_view bytes_;
  std::size_t pos_;
  Encoding enc_;
  const std::string& src_;
  detail::Tokenizer tok_;
  const PlyElement* element_ = nullptr;
  std::uint64_t index_ = 0;
};

// Smallest number of body bytes one element can take (lists may be empty).
std::uint64_t MinElementBytes(const PlyElement& e, Encoding enc) {
  std::uint64_t n = 0;
  for (const PlyProperty& p : e.properties)
    n += enc == Encoding::kAscii ? 2 : detail::ScalarSize(p.is_list ? p.count_kind : p.kind);
  return n;
}

void CheckCountsAgainstSize(const PlyHeader& h, std::size_t file_size, const std::string& src) {
  // Allocation is sized from header counts only after this check.
  const std::uint64_t body_bytes = file_size - h.body_offset;
  // The last ascii value needs no trailing separator: allow one byte of slack.
  const std::uint64_t budget = body_bytes + (h.encoding == Encoding::kAscii ? 1 : 0);
  std::uint64_t used = 0;
  for (const PlyElement& e : h.elements) {
    if (e.count == 0) continue;
    if (e.properties.empty())
      throw InputError(src, "element '" + e.name + "' has " + std::to_string(e.count) + " entries but no properties");
    const std::uint64_t per = MinElementBytes(e, h.encoding);
    if (e.count > (budget - used) / per)
      throw InputError(src, "truncated at byte " + std::to_string(file_size) + " (header promised " + std::to_string(e.count) +
                                " " + detail::Plural(e.name) + " of at least " + std::to_string(per) + " bytes each)");
    used += e.count * per;
  }
}

}  // namespace

TriangleMesh ParsePly(std::string_view bytes, const std::string& source) {
  const PlyHeader h = ParseHeader(bytes, source);
  CheckCountsAgainstSize(h, bytes.size(), source);

  const PlyElement* vertex = nullptr;
  for (const PlyElement& e : h.elements)
    if (e.name == "vertex") vertex = &e;
  const std::uint64_t num_vertices = vertex ? vertex->count : 0;
  if (num_vertices > static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
    throw InputError(source, "too many vertices (" + std::to_string(num_vertices) + ")");
  bool has_xyz[3] = {false, false, false}, has_n[3] = {false, false, false}, has_c[3] = {false, false, false};
  if (vertex) {
    for (const PlyProperty& p : vertex->properties) {
      const int s = static_cast<int>(p.slot);
      if (s >= 1 && s <= 3) has_xyz[s - 1] = true;
      if (s >= 4 && s <= 6) has_n[s - 4] = true;
      if (s >= 7 && s <= 9) has_c[s - 7] = true;
    }
    if (!(has_xyz[0] && has_xyz[1] && has_xyz[2]))
      throw InputError(source, "vertex element lacks one of the properties x, y, z");
  }
  const bool with_normals = has_n[0] && has_n[1] && has_n[2];
  const bool with_colors = has_c[0] && has_c[1] && has_c[2];

  TriangleMesh mesh;
  mesh.vertices.reserve(num_vertices);
  if (with_normals) mesh.normals.reserve(num_vertices);
  if (with_colors) mesh.colors.reserve(num_vertices);

  BodyReader in(bytes, h.body_offset, h.encoding, source);
  std::vector<long long> polygon;
  for (const PlyElement& e : h.elements) {
    const bool is_vertex = &e == vertex;
    const bool is_face = e.name == "face";
    for (std::uint64_t i = 0; i < e.count; ++i) {
      in.SetElement(&e, i);
      float v[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
      for (const PlyProperty& p : e.properties) {
        if (!p.is_list) {
          const double value = in.Read(p.kind);
          if (is_vertex && p.slot != Slot::kSkip) {
            const int s = static_cast<int>(p.slot) - 1;
            v[s] = s >= 6 ? static_cast<float>(detail::ToColorChannel(value, detail::IsFloatKind(p.kind)))
                          : static_cast<float>(value);
          }
          continue;
        }
        long long count = 0;
        if (!detail::ToIndex(in.Read(p.count_kind), count) || count < 0)
          throw InputError(source, in.What() + ": negative or non-integer list length");
        if (static_cast<std::uint64_t>(count) > in.Remaining())
          throw InputError(source, in.What() + ": list length " + std::to_string(count) + " exceeds the remaining file size");
        if (!(is_face && p.is_face_indices)) {
          in.Skip(p.kind, static_cast<std::uint64_t>(count));
          continue;
        }
        if (count < 3) throw InputError(source, "face " + std::to_string(i) + " has " + std::to_string(count) + " vertices (needs at least 3)");
        polygon.clear();
        for (long long k = 0; k < count; ++k) {
          long long idx = 0;
          const double raw = in.Read(p.kind);
          if (!detail::ToIndex(raw, idx)) throw InputError(source, "face " + std::to_string(i) + " has a non-integer vertex index");
          if (idx < 0 || static_cast<std::uint64_t>(idx) >= num_vertices)
            throw InputError(source, "face " + std::to_string(i) + " refers to vertex " + std::to_string(idx) + " but there are " +
                                         std::to_string(num_vertices) + " vertices");
          polygon.push_back(idx);
        }
        for (std::size_t k = 1; k + 1 < polygon.size(); ++k)
          mesh.faces.emplace_back(static_cast<int>(polygon[0]), static_cast<int>(polygon[k]), static_cast<int>(polygon[k + 1]));
      }
      if (is_vertex) {
        if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
          throw InputError(source, "vertex " + std::to_string(i) + " has a non-finite coordinate (" +
                                       std::to_string(v[0]) + ", " + std::to_string(v[1]) + ", " + std::to_string(v[2]) + ")");
        mesh.vertices.emplace_back(v[0], v[1], v[2]);
        if (with_normals) mesh.normals.emplace_back(v[3], v[4], v[5]);
        if (with_colors)
          mesh.colors.push_back({static_cast<std::uint8_t>(v[6]), static_cast<std::uint8_t>(v[7]), static_cast<std::uint8_t>(v[8])});
      }
    }
  }
  return mesh;
}

TriangleMesh ReadPly(const std::string& path) { return ParsePly(ReadFileBytes(path), path); }

namespace {
// Throws InputError(source, ...) for a face index outside the vertex array.
void CheckFaceIndices(const TriangleMesh& mesh, const std::string& source) {
  for (std::size_t f = 0; f < mesh.faces.size(); ++f)
    for (int k = 0; k < 3; ++k)
      if (mesh.faces[f][k] < 0 || static_cast<std::size_t>(mesh.faces[f][k]) >= mesh.vertices.size())
        throw InputError(source, "cannot write face " + std::to_string(f) + ": it refers to vertex " + std::to_string(mesh.faces[f][k]) +
                                    " but there are " + std::to_string(mesh.vertices.size()) + " vertices");
}
}  // namespace

std::string SerializePly(const TriangleMesh& mesh, PlyFormat format) {
  CheckFaceIndices(mesh, "mesh");
  const bool normals = mesh.HasNormals(), colors = mesh.HasColors();
  std::string out = "ply\nformat ";
  out += format == PlyFormat::kAscii ? "ascii" : format == PlyFormat::kBinaryLittleEndian ? "binary_little_endian" : "binary_big_endian";
  out += " 1.0\ncomment binpick\nelement vertex " + std::to_string(mesh.vertices.size()) + "\n";
  out += "property float x\nproperty float y\nproperty float z\n";
  if (normals) out += "property float nx\nproperty float ny\nproperty float nz\n";
  if (colors) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  out += "element face " + std::to_string(mesh.faces.size()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  const std::size_t n = mesh.vertices.size();
  if (format == PlyFormat::kAscii) {
    out.reserve(out.size() + n * 40 + mesh.faces.size() * 24);
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) { if (k) out += ' '; detail::AppendFloat(out, mesh.vertices[i][k]); }
      if (normals) for (int k = 0; k < 3; ++k) { out += ' '; detail::AppendFloat(out, mesh.normals[i][k]); }
      if (colors) for (int k = 0; k < 3; ++k) { out += ' '; detail::AppendInt(out, mesh.colors[i][static_cast<std::size_t>(k)]); }
      out += '\n';
    }
    for (const Vec3i& f : mesh.faces) {
      out += '3';
      for (int k = 0; k < 3; ++k) { out += ' '; detail::AppendInt(out, f[k]); }
      out += '\n';
    }
    return out;
  }
  const bool big = format == PlyFormat::kBinaryBigEndian;
  out.reserve(out.size() + n * (12 + (normals ? 12 : 0) + (colors ? 3 : 0)) + mesh.faces.size() * 13);
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) detail::StoreScalar<float>(out, mesh.vertices[i][k], big);
    if (normals) for (int k = 0; k < 3; ++k) detail::StoreScalar<float>(out, mesh.normals[i][k], big);
    if (colors) for (std::size_t k = 0; k < 3; ++k) out += static_cast<char>(mesh.colors[i][k]);
  }
  for (const Vec3i& f : mesh.faces) {
    out += static_cast<char>(3);
    for (int k = 0; k < 3; ++k) detail::StoreScalar<std::int32_t>(out, f[k], big);
  }
  return out;
}

void WritePly(const std::string& path, const TriangleMesh& mesh, PlyFormat format) {
  CheckFaceIndices(mesh, path);
  WriteFileAtomic(path, SerializePly(mesh, format));
}

}  // namespace binpick::io

// PCD v0.7 (Point Cloud Library) reader/writer: ascii, binary and
// binary_compressed. binary stores points interleaved (array of structs);
// binary_compressed stores, after two uint32 sizes (compressed, uncompressed),
// the LZF-compressed field-major layout: all values of field 0, then field 1...
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/detail/lzf.hpp"
#include "io/detail/parse_util.hpp"
#include "io/mesh_io.hpp"

namespace binpick::io {
namespace {
using detail::ScalarKind;

enum class Role { kSkip, kX, kY, kZ, kNx, kNy, kNz, kRgb };

struct PcdField {
  std::string name;
  std::size_t size = 4;
  char type = 'F';
  std::uint64_t count = 1;
  ScalarKind kind = ScalarKind::kFloat32;
  Role role = Role::kSkip;
  std::size_t offset = 0;  // byte offset inside one binary point
};

struct PcdHeader {
  std::vector<PcdField> fields;
  std::uint64_t width = 0, height = 1, points = 0;
  bool have_points = false;
  std::string data;
  std::size_t body_offset = 0;
  std::uint64_t point_bytes = 0;
};

Role RoleOf(const std::string& n) {
  if (n == "x") return Role::kX;
  if (n == "y") return Role::kY;
  if (n == "z") return Role::kZ;
  if (n == "normal_x") return Role::kNx;
  if (n == "normal_y") return Role::kNy;
  if (n == "normal_z") return Role::kNz;
  if (n == "rgb" || n == "rgba") return Role::kRgb;
  return Role::kSkip;
}

bool KindOf(char type, std::size_t size, ScalarKind& k) {
  switch (type) {
    case 'F': if (size == 4) k = ScalarKind::kFloat32; else if (size == 8) k = ScalarKind::kFloat64; else return false; return true;
    case 'I': if (size == 1) k = ScalarKind::kInt8; else if (size == 2) k = ScalarKind::kInt16; else if (size == 4) k = ScalarKind::kInt32; else if (size == 8) k = ScalarKind::kInt64; else return false; return true;
    case 'U': if (size == 1) k = ScalarKind::kUInt8; else if (size == 2) k = ScalarKind::kUInt16; else if (size == 4) k = ScalarKind::kUInt32; else if (size == 8) k = ScalarKind::kUInt64; else return false; return true;
    default: return false;
  }
}

PcdHeader ParseHeader(std::string_view bytes, const std::string& src) {
  PcdHeader h;
  detail::LineReader lines{bytes};
  std::string_view line;
  std::vector<std::string_view> sizes, types, counts;
  bool have_fields = false, have_size = false, have_type = false, have_width = false;
  while (h.data.empty()) {
    if (!lines.Next(line)) throw InputError(src, "PCD header has no DATA line");
    const std::size_t ln = lines.line_number;
    const auto bad = [&](const std::string& what) { return InputError(src, "header line " + std::to_string(ln) + ": " + what); };
    std::string_view rest = line;
    const std::string_view key = detail::NextWord(rest);
    if (key.empty() || key.front() == '#') continue;
    std::vector<std::string_view> words;
    for (std::string_view w = detail::NextWord(rest); !w.empty(); w = detail::NextWord(rest)) words.push_back(w);
    const auto one_int = [&](std::uint64_t& out) {
      if (words.size() != 1 || !detail::ParseInt(words[0], out)) throw bad(std::string(key) + " needs one non-negative integer");
    };
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS" || key == "COLUMNS") {
      if (words.empty()) throw bad("FIELDS is empty");
      for (std::string_view w : words) {
        PcdField f;
        f.name = std::string(w);
        f.role = RoleOf(f.name);
        for (const PcdField& g : h.fields)
          if (g.role != Role::kSkip && g.role == f.role) throw bad("field '" + f.name + "' appears twice");
        h.fields.push_back(std::move(f));
      }
      have_fields = true;
    } else if (key == "SIZE") { sizes = words; have_size = true; }
    else if (key == "TYPE") { types = words; have_type = true; }
    else if (key == "COUNT") { counts = words; }
    else if (key == "WIDTH") { one_int(h.width); have_width = true; }
    else if (key == "HEIGHT") { one_int(h.height); }
    else if (key == "POINTS") { one_int(h.points); h.have_points = true; }
    else if (key == "DATA") {
      if (words.size() != 1 || (words[0] != "ascii" && words[0] != "binary" && words[0] != "binary_compressed"))
        throw bad("DATA must be ascii, binary or binary_compressed");
      h.data = std::string(words[0]);
    } else {
      throw bad("unknown header keyword '" + std::string(key.substr(0, 40)) + "'");
    }
  }
  h.body_offset = lines.pos;
  if (!have_fields) throw InputError(src, "PCD header has no FIELDS line");
  if (!have_size) throw InputError(src, "PCD header has no SIZE line");
  if (!have_type) throw InputError(src, "PCD header has no TYPE line");
  if (!have_width) throw InputError(src, "PCD header has no WIDTH line");
  const std::size_t nf = h.fields.size();
  const auto check_len = [&](const std::vector<std::string_view>& v, const char* name) {
    if (v.size() != nf)
      throw InputError(src, std::string(name) + " has " + std::to_string(v.size()) + " entries but FIELDS has " + std::to_string(nf));
  };
  check_len(sizes, "SIZE");
  check_len(types, "TYPE");
  if (!counts.empty()) check_len(counts, "COUNT");
  std::uint64_t offset = 0;
  for (std::size_t i = 0; i < nf; ++i) {
    PcdField& f = h.fields[i];
    std::uint64_t size = 0;
    if (!detail::ParseInt(sizes[i], size) || types[i].size() != 1 || !KindOf(types[i][0], static_cast<std::size_t>(size), f.kind))
      throw InputError(src, "field '" + f.name + "': unsupported SIZE " + std::string(sizes[i].substr(0, 20)) + " / TYPE " +
                                std::string(types[i].substr(0, 20)) + " (TYPE is I, U or F; SIZE 1, 2, 4 or 8)");
    f.size = static_cast<std::size_t>(size);
    f.type = types[i][0];
    if (!counts.empty() && (!detail::ParseInt(counts[i], f.count) || f.count == 0 || f.count > (1u << 20)))
      throw InputError(src, "field '" + f.name + "': COUNT must be an integer from 1 to 1048576");
    if (f.role != Role::kSkip && f.count != 1)
      throw InputError(src, "field '" + f.name + "' must have COUNT 1, not " + std::to_string(f.count));
    if (f.role == Role::kRgb && f.size != 4) throw InputError(src, "field '" + f.name + "' must have SIZE 4 (packed colour)");
    f.offset = static_cast<std::size_t>(offset);
    offset += f.size * f.count;
  }
  h.point_bytes = offset;
  if (h.height == 0 && h.width != 0) throw InputError(src, "HEIGHT is 0 but WIDTH is " + std::to_string(h.width));
  if (h.width > (1ull << 32) || h.height > (1ull << 32)) throw InputError(src, "WIDTH x HEIGHT is too large");
  const std::uint64_t wh = h.width * h.height;
  if (!h.have_points) h.points = wh;
  if (h.points != wh)
    throw InputError(src, "POINTS is " + std::to_string(h.points) + " but WIDTH x HEIGHT is " + std::to_string(h.width) + " x " +
                              std::to_string(h.height) + " = " + std::to_string(wh));
  if (h.points > static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
    throw InputError(src, "too many points (" + std::to_string(h.points) + ")");
  return h;
}

// Decodes field `f` of every point from `data`: point p's value k of field f
// is at data + base(p) + k * f.size where base(p) depends on the layout.
struct Sink {
  std::vector<Vec3f> pos, nrm;
  std::vector<std::array<std::uint8_t, 3>> rgb;
  bool has_n = false, has_rgb = false;
  void Put(Role role, std::size_t i, const char* p, const PcdField& f) {
    if (role == Role::kRgb) {
      std::uint32_t bits = detail::LoadScalar<std::uint32_t>(p, false);
      rgb[i] = {static_cast<std::uint8_t>(bits >> 16), static_cast<std::uint8_t>(bits >> 8), static_cast<std::uint8_t>(bits)};
      return;
    }
    const float v = static_cast<float>(detail::LoadAsDouble(p, f.kind, false));
    const int r = static_cast<int>(role);
    if (r <= 3) pos[i][r - 1] = v;
    else nrm[i][r - 4] = v;
  }
};

}  // namespace

PointCloud ParsePcd(std::string_view bytes, const std::string& source) {
  const PcdHeader h = ParseHeader(bytes, source);
  bool roles[8] = {false, false, false, false, false, false, false, false};
  for (const PcdField& f : h.fields) roles[static_cast<int>(f.role)] = true;
  if (!roles[1] || !roles[2] || !roles[3]) throw InputError(source, "PCD has no x, y, z fields");
  const std::size_t n = static_cast<std::size_t>(h.points);
  const std::string_view body = bytes.substr(h.body_offset);

  // Cap the allocation by what the file can hold before allocating.
  // Sizes below are products of header numbers: compare by division so they cannot overflow.
  const bool fits_binary = h.points <= body.size() / h.point_bytes;
  if (h.data == "binary" && !fits_binary)
    throw InputError(source, "truncated: header promised " + std::to_string(h.points) + " points (" +
                                 std::to_string(h.point_bytes) + " bytes each) but only " + std::to_string(body.size()) +
                                 " bytes follow the header");
  std::uint64_t values_per_point = 0;
  for (const PcdField& f : h.fields) values_per_point += f.count;
  if (h.data == "ascii" && h.points > 0 && h.points > (body.size() + 1) / values_per_point)
    throw InputError(source, "truncated: header promised " + std::to_string(h.points) + " points but only " +
                                 std::to_string(body.size()) + " bytes follow the header");
  std::string decompressed;
  if (h.data == "binary_compressed") {
    if (body.size() < 8) throw InputError(source, "truncated: binary_compressed data lacks its 8-byte size header");
    const std::uint32_t csize = detail::LoadScalar<std::uint32_t>(body.data(), false);
    const std::uint32_t usize = detail::LoadScalar<std::uint32_t>(body.data() + 4, false);
    if (csize > body.size() - 8)
      throw InputError(source, "truncated: compressed size is " + std::to_string(csize) + " bytes but only " +
                                   std::to_string(body.size() - 8) + " bytes follow");
    if (h.points > std::numeric_limits<std::uint32_t>::max() / h.point_bytes || usize != h.point_bytes * h.points)
      throw InputError(source, "uncompressed size is " + std::to_string(usize) + " bytes but " + std::to_string(h.points) +
                                   " points of " + std::to_string(h.point_bytes) + " bytes each do not match");
    decompressed = detail::LzfDecompress(body.substr(8, csize), usize, source);
  }

  Sink sink;
  sink.pos.assign(n, Vec3f::Zero());
  sink.has_n = roles[4] && roles[5] && roles[6];
  sink.has_rgb = roles[7];
  if (roles[4] || roles[5] || roles[6]) sink.nrm.assign(n, Vec3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  if (sink.has_rgb) sink.rgb.assign(n, {0, 0, 0});

  if (h.data == "ascii") {
    detail::LineReader lines{body};
    std::string_view line;
    std::size_t i = 0;
    std::vector<char> buf(16);
    while (i < n) {
      if (!lines.Next(line))
        throw InputError(source, "truncated: header promised " + std::to_string(n) + " points but the data has " + std::to_string(i));
      std::string_view rest = line;
      std::string_view first = detail::NextWord(rest);
      if (first.empty()) continue;  // blank line
      rest = line;
      for (const PcdField& f : h.fields) {
        for (std::uint64_t k = 0; k < f.count; ++k) {
          const std::string_view w = detail::NextWord(rest);
          if (w.empty())
            throw InputError(source, "point " + std::to_string(i) + ": expected " + std::to_string(values_per_point) + " values on the line");
          if (f.role == Role::kSkip) continue;
          char raw[8];
          if (f.role == Role::kRgb) {
            // Packed colour: a float's bits (TYPE F) or an integer (TYPE U/I).
            std::uint32_t bits = 0;
            if (f.type == 'F') {
              float v = 0;
              if (!detail::ParseFloat(w, v)) throw InputError(source, "point " + std::to_string(i) + ": bad number '" + std::string(w.substr(0, 40)) + "'");
              std::memcpy(&bits, &v, 4);
            } else {
              long long v = 0;
              if (!detail::ParseInt(w, v)) throw InputError(source, "point " + std::to_string(i) + ": bad integer '" + std::string(w.substr(0, 40)) + "'");
              bits = static_cast<std::uint32_t>(v);
            }
            std::memcpy(raw, &bits, 4);
            sink.Put(f.role, i, raw, f);
            continue;
          }
          double v = 0;
          if (!detail::ParseDouble(w, v)) throw InputError(source, "point " + std::to_string(i) + ": bad number '" + std::string(w.substr(0, 40)) + "'");
          const float fv = static_cast<float>(v);
          const int r = static_cast<int>(f.role);
          if (r <= 3) sink.pos[i][r - 1] = fv;
          else sink.nrm[i][r - 4] = fv;
        }
      }
      if (!detail::NextWord(rest).empty())
        throw InputError(source, "point " + std::to_string(i) + ": more than " + std::to_string(values_per_point) + " values on the line");
      ++i;
    }
  } else if (h.data == "binary") {
    for (std::size_t i = 0; i < n; ++i) {
      const char* point = body.data() + i * h.point_bytes;
      for (const PcdField& f : h.fields)
        if (f.role != Role::kSkip) sink.Put(f.role, i, point + f.offset, f);
    }
  } else {
    std::size_t field_start = 0;
    for (const PcdField& f : h.fields) {
      const std::size_t stride = f.size * static_cast<std::size_t>(f.count);
      if (f.role != Role::kSkip)
        for (std::size_t i = 0; i < n; ++i) sink.Put(f.role, i, decompressed.data() + field_start + i * stride, f);
      field_start += stride * n;
    }
  }

  PointCloud cloud;
  const bool organized = h.height > 1 && n > 0;
  if (organized) {
    cloud.positions = std::move(sink.pos);
    if (sink.has_n) cloud.normals = std::move(sink.nrm);
    if (sink.has_rgb) cloud.colors = std::move(sink.rgb);
    cloud.width = static_cast<int>(h.width);
    cloud.height = static_cast<int>(h.height);
    return cloud;
  }
  // Unorganized clouds hold no invalid points: NaN rows are dropped.
  for (std::size_t i = 0; i < n; ++i) {
    if (!PointCloud::IsValid(sink.pos[i])) continue;
    cloud.positions.push_back(sink.pos[i]);
    if (sink.has_n) cloud.normals.push_back(sink.nrm[i]);
    if (sink.has_rgb) cloud.colors.push_back(sink.rgb[i]);
  }
  cloud.width = static_cast<int>(cloud.positions.size());
  cloud.height = cloud.positions.empty() ? 0 : 1;
  return cloud;
}

PointCloud ReadPcd(const std::string& path) { return ParsePcd(ReadFileBytes(path), path); }

std::string SerializePcd(const PointCloud& cloud, PcdFormat format) {
  const bool normals = cloud.HasNormals(), colors = cloud.HasColors();
  const std::size_t n = cloud.size();
  const bool organized = cloud.IsOrganized();
  const std::size_t width = organized ? static_cast<std::size_t>(cloud.width) : n;
  const std::size_t height = organized ? static_cast<std::size_t>(cloud.height) : 1;
  const std::size_t nf = 3 + (normals ? 3 : 0) + (colors ? 1 : 0);
  std::string out = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z";
  if (normals) out += " normal_x normal_y normal_z";
  if (colors) out += " rgb";
  out += "\nSIZE";
  for (std::size_t i = 0; i < nf; ++i) out += " 4";
  out += "\nTYPE";
  for (std::size_t i = 0; i < nf; ++i) out += (colors && i + 1 == nf) ? " U" : " F";
  out += "\nCOUNT";
  for (std::size_t i = 0; i < nf; ++i) out += " 1";
  out += "\nWIDTH " + std::to_string(width) + "\nHEIGHT " + std::to_string(height) +
         "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) + "\nDATA ";
  out += format == PcdFormat::kAscii ? "ascii\n" : format == PcdFormat::kBinary ? "binary\n" : "binary_compressed\n";
  const auto packed = [&](std::size_t i) {
    const auto& c = cloud.colors[i];
    return (std::uint32_t{c[0]} << 16) | (std::uint32_t{c[1]} << 8) | std::uint32_t{c[2]};
  };
  if (format == PcdFormat::kAscii) {
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) { if (k) out += ' '; detail::AppendFloat(out, cloud.positions[i][k]); }
      if (normals) for (int k = 0; k < 3; ++k) { out += ' '; detail::AppendFloat(out, cloud.normals[i][k]); }
      if (colors) { out += ' '; detail::AppendInt(out, packed(i)); }
      out += '\n';
    }
    return out;
  }
  if (format == PcdFormat::kBinary) {
    out.reserve(out.size() + n * nf * 4);
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) detail::StoreScalar<float>(out, cloud.positions[i][k], false);
      if (normals) for (int k = 0; k < 3; ++k) detail::StoreScalar<float>(out, cloud.normals[i][k], false);
      if (colors) detail::StoreScalar<std::uint32_t>(out, packed(i), false);
    }
    return out;
  }
  std::string soa;
  soa.reserve(n * nf * 4);
  for (int k = 0; k < 3; ++k) for (std::size_t i = 0; i < n; ++i) detail::StoreScalar<float>(soa, cloud.positions[i][k], false);
  if (normals) for (int k = 0; k < 3; ++k) for (std::size_t i = 0; i < n; ++i) detail::StoreScalar<float>(soa, cloud.normals[i][k], false);
  if (colors) for (std::size_t i = 0; i < n; ++i) detail::StoreScalar<std::uint32_t>(soa, packed(i), false);
  const std::string compressed = detail::LzfCompress(soa);
  detail::StoreScalar<std::uint32_t>(out, static_cast<std::uint32_t>(compressed.size()), false);
  detail::StoreScalar<std::uint32_t>(out, static_cast<std::uint32_t>(soa.size()), false);
  out += compressed;
  return out;
}

void WritePcd(const std::string& path, const PointCloud& cloud, PcdFormat format) {
  WriteFileAtomic(path, SerializePcd(cloud, format));
}

}  // namespace binpick::io

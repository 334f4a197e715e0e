#include "io/model_file.hpp"

#include <bit>
#include <cstring>
#include <type_traits>

#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "model/symmetry.hpp"

namespace binpick::io {
namespace {

static_assert(std::endian::native == std::endian::little, "the .bpm writer and reader assume a little-endian host");
static_assert(sizeof(Vec3f) == 12 && sizeof(Vec3i) == 12 && sizeof(PpfEntry) == 8, "packed array layouts");

constexpr char kMagic[8] = {'B', 'P', 'M', 'O', 'D', 'E', 'L', '\0'};

constexpr std::uint32_t Tag(const char (&s)[5]) {
  return std::uint32_t(std::uint8_t(s[0])) | std::uint32_t(std::uint8_t(s[1])) << 8 |
         std::uint32_t(std::uint8_t(s[2])) << 16 | std::uint32_t(std::uint8_t(s[3])) << 24;
}
constexpr std::uint32_t kInfo = Tag("INFO"), kConf = Tag("CONF"), kMesh = Tag("MESH"), kSamp = Tag("SAMP"),
                        kPpft = Tag("PPFT"), kView = Tag("VIEW"), kSymm = Tag("SYMM"), kGrsp = Tag("GRSP"),
                        kNsym = Tag("NSYM");

class Writer {
 public:
  template <typename T>
  void Put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const char*>(&v);
    buf_.append(p, sizeof(T));
  }
  void PutVec(const Vec3f& v) { PutArray(v.data(), 3); }
  void PutVecd(const Vec3d& v) { PutArray(v.data(), 3); }
  // T: a scalar or a fixed-size Eigen vector of scalars (contiguous, no padding).
  template <typename T>
  void PutArray(const T* data, std::size_t n) {
    buf_.append(reinterpret_cast<const char*>(static_cast<const void*>(data)), n * sizeof(T));
  }
  void PutString(const std::string& s) {
    Put(std::uint32_t(s.size()));
    buf_.append(s);
  }
  // Starts a section; EndSection patches its length.
  std::size_t BeginSection(std::uint32_t tag) {
    Put(tag);
    Put(std::uint64_t(0));
    return buf_.size();
  }
  void EndSection(std::size_t start) {
    const std::uint64_t len = buf_.size() - start;
    std::memcpy(buf_.data() + start - sizeof(std::uint64_t), &len, sizeof(len));
  }
  std::string& bytes() { return buf_; }

 private:
  std::string buf_;
};

class Reader {
 public:
  Reader(std::string_view bytes, std::string source, std::string what)
      : bytes_(bytes), source_(std::move(source)), what_(std::move(what)) {}
  template <typename T>
  T Get() {
    T v;
    Need(sizeof(T), 1);
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  template <typename T>
  void GetArray(T* out, std::size_t n) {
    Need(sizeof(T), n);
    if (n) std::memcpy(static_cast<void*>(out), bytes_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
  }
  template <typename T>
  std::vector<T> GetVector(std::size_t n) {
    Need(sizeof(T), n);  // before allocating: a corrupt count must not allocate gigabytes
    std::vector<T> v(n);
    GetArray(v.data(), n);
    return v;
  }
  Vec3f GetVec() {
    Vec3f v;
    GetArray(v.data(), 3);
    return v;
  }
  Vec3d GetVecd() {
    Vec3d v;
    GetArray(v.data(), 3);
    return v;
  }
  std::string GetString() {
    const std::uint32_t n = Get<std::uint32_t>();
    Need(1, n);
    std::string s(bytes_.substr(pos_, n));
    pos_ += n;
    return s;
  }
  std::size_t remaining() const { return bytes_.size() - pos_; }
  std::size_t pos() const { return pos_; }
  std::string_view Take(std::size_t n) {
    Need(1, n);
    const std::string_view s = bytes_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  [[noreturn]] void Fail(const std::string& msg) const { throw InputError(source_, what_ + ": " + msg); }
  void Check(bool ok, const std::string& msg) const {
    if (!ok) Fail(msg);
  }

 private:
  void Need(std::size_t size, std::size_t n) const {
    if (n > remaining() / size) Fail("section is shorter than its contents claim (file corrupt)");
  }
  std::string_view bytes_;
  std::size_t pos_ = 0;
  std::string source_, what_;
};

void WriteInfo(Writer& w, const PartModel& m) {
  const auto s = w.BeginSection(kInfo);
  w.PutString(m.name);
  w.Put(m.diameter);
  w.PutVec(m.bbox_min);
  w.PutVec(m.bbox_size);
  w.Put(m.sampling_step);
  w.PutVecd(m.surface_centroid);
  w.Put(std::uint32_t(m.warnings.size()));
  for (const auto& x : m.warnings) w.PutString(x);
  w.EndSection(s);
}

void WriteConf(Writer& w, const TrainConfig& c) {
  const auto s = w.BeginSection(kConf);
  w.Put(c.sampling_rel);
  w.Put(c.angle_step_deg);
  w.Put(std::int32_t(c.view_count));
  w.Put(std::uint8_t(c.visible_pairs_only));
  w.Put(c.symmetry_tolerance_rel);
  w.Put(c.grasps.cup_radius_mm);
  w.Put(c.grasps.max_jaw_width_mm);
  w.Put(c.seed);
  w.EndSection(s);
}

void WriteMesh(Writer& w, const TriangleMesh& mesh) {
  const auto s = w.BeginSection(kMesh);
  w.Put(std::uint32_t(mesh.vertices.size()));
  w.PutArray(mesh.vertices.data(), mesh.vertices.size());
  w.Put(std::uint32_t(mesh.normals.size()));
  w.PutArray(mesh.normals.data(), mesh.normals.size());
  w.Put(std::uint32_t(mesh.colors.size()));
  w.PutArray(mesh.colors.data(), mesh.colors.size());
  w.Put(std::uint32_t(mesh.faces.size()));
  w.PutArray(mesh.faces.data(), mesh.faces.size());
  w.EndSection(s);
}

void WriteSamples(Writer& w, const PointCloud& c) {
  const auto s = w.BeginSection(kSamp);
  w.Put(std::uint32_t(c.size()));
  w.PutArray(c.positions.data(), c.size());
  w.PutArray(c.normals.data(), c.normals.size());
  w.EndSection(s);
}

void WritePpf(Writer& w, const PpfTable& t) {
  const auto s = w.BeginSection(kPpft);
  w.Put(t.quantizer.distance_step);
  w.Put(t.quantizer.angle_step);
  w.Put(std::int32_t(t.quantizer.distance_bins));
  w.Put(std::int32_t(t.quantizer.angle_bins));
  w.Put(std::uint64_t(t.offsets.size()));
  w.PutArray(t.offsets.data(), t.offsets.size());
  w.Put(std::uint64_t(t.entries.size()));
  w.PutArray(t.entries.data(), t.entries.size());
  w.EndSection(s);
}

void WriteViews(Writer& w, const ViewSet& v) {
  const auto s = w.BeginSection(kView);
  w.Put(std::uint32_t(v.view_dirs.size()));
  w.PutArray(v.view_dirs.data(), v.view_dirs.size());
  for (std::size_t i = 0; i < v.view_dirs.size(); ++i) {
    const auto& vis = i < v.visible.size() ? v.visible[i] : std::vector<std::uint32_t>{};
    w.Put(std::uint32_t(vis.size()));
    w.PutArray(vis.data(), vis.size());
  }
  w.EndSection(s);
}

void WriteSymmetries(Writer& w, const Symmetries& sym) {
  const auto s = w.BeginSection(kSymm);
  w.Put(std::uint32_t(sym.discrete.size()));
  for (const Pose3d& T : sym.discrete)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) w.Put(T.matrix()(r, c));
  w.Put(std::uint32_t(sym.continuous.size()));
  for (const auto& c : sym.continuous) {
    w.PutVecd(c.axis);
    w.PutVecd(c.offset);
  }
  w.EndSection(s);
}

void WriteNearSymmetries(Writer& w, const std::vector<Pose3d>& near) {
  const auto s = w.BeginSection(kNsym);
  w.Put(std::uint32_t(near.size()));
  for (const Pose3d& T : near)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) w.Put(T.matrix()(r, c));
  w.EndSection(s);
}

void WriteGrasps(Writer& w, const Grasps& g) {
  const auto s = w.BeginSection(kGrsp);
  w.Put(std::uint8_t(g.user_defined));
  w.Put(std::uint32_t(g.suction.size()));
  for (const auto& x : g.suction) {
    w.PutVec(x.position);
    w.PutVec(x.approach);
    w.Put(x.flat_radius_mm);
    w.Put(x.quality);
  }
  w.Put(std::uint32_t(g.parallel.size()));
  for (const auto& x : g.parallel) {
    w.PutVec(x.center);
    w.PutVec(x.closing_axis);
    w.PutVec(x.approach);
    w.Put(x.width_mm);
    w.Put(x.quality);
  }
  w.EndSection(s);
}

void ReadInfo(Reader& r, PartModel& m) {
  m.name = r.GetString();
  m.diameter = r.Get<double>();
  m.bbox_min = r.GetVec();
  m.bbox_size = r.GetVec();
  m.sampling_step = r.Get<double>();
  m.surface_centroid = r.GetVecd();
  const std::uint32_t n = r.Get<std::uint32_t>();
  r.Check(n <= r.remaining() / 4, "warning count exceeds the section");
  for (std::uint32_t i = 0; i < n; ++i) m.warnings.push_back(r.GetString());
  r.Check(std::isfinite(m.diameter) && m.diameter > 0, "diameter must be a positive number");
  r.Check(std::isfinite(m.sampling_step) && m.sampling_step > 0, "sampling step must be a positive number");
}

void ReadConf(Reader& r, TrainConfig& c) {
  c.sampling_rel = r.Get<double>();
  c.angle_step_deg = r.Get<double>();
  c.view_count = r.Get<std::int32_t>();
  c.visible_pairs_only = r.Get<std::uint8_t>() != 0;
  c.symmetry_tolerance_rel = r.Get<double>();
  c.grasps.cup_radius_mm = r.Get<double>();
  c.grasps.max_jaw_width_mm = r.Get<double>();
  c.seed = r.Get<std::uint64_t>();
  c.threads = 0;
}

void ReadMesh(Reader& r, TriangleMesh& mesh) {
  mesh.vertices = r.GetVector<Vec3f>(r.Get<std::uint32_t>());
  const std::uint32_t nn = r.Get<std::uint32_t>();
  r.Check(nn == 0 || nn == mesh.vertices.size(), "mesh normal count differs from its vertex count");
  mesh.normals = r.GetVector<Vec3f>(nn);
  const std::uint32_t nc = r.Get<std::uint32_t>();
  r.Check(nc == 0 || nc == mesh.vertices.size(), "mesh colour count differs from its vertex count");
  mesh.colors = r.GetVector<std::array<std::uint8_t, 3>>(nc);
  mesh.faces = r.GetVector<Vec3i>(r.Get<std::uint32_t>());
  const int nv = int(mesh.vertices.size());
  for (const Vec3i& f : mesh.faces)
    r.Check(f.minCoeff() >= 0 && f.maxCoeff() < nv, "mesh face refers to a vertex that does not exist");
}

void ReadSamples(Reader& r, PointCloud& c) {
  const std::uint32_t n = r.Get<std::uint32_t>();
  c.positions = r.GetVector<Vec3f>(n);
  c.normals = r.GetVector<Vec3f>(n);
  c.width = int(n);
  c.height = n ? 1 : 0;
}

void ReadPpf(Reader& r, PpfTable& t, std::size_t samples) {
  t.quantizer.distance_step = r.Get<float>();
  t.quantizer.angle_step = r.Get<float>();
  t.quantizer.distance_bins = r.Get<std::int32_t>();
  t.quantizer.angle_bins = r.Get<std::int32_t>();
  const auto& q = t.quantizer;
  r.Check(std::isfinite(q.distance_step) && q.distance_step > 0 && std::isfinite(q.angle_step) && q.angle_step > 0,
          "quantiser steps must be positive");
  r.Check(q.distance_bins >= 1 && q.distance_bins <= 100000 && q.angle_bins >= 1 && q.angle_bins <= 1000 &&
              double(q.distance_bins) * q.angle_bins * q.angle_bins * q.angle_bins < 4.0e9,
          "quantiser bin counts out of range");
  const std::uint64_t no = r.Get<std::uint64_t>();
  r.Check(no == std::uint64_t(q.KeyCount()) + 1, "PPF offsets do not match the quantiser's key count");
  t.offsets = r.GetVector<std::uint32_t>(no);
  const std::uint64_t ne = r.Get<std::uint64_t>();
  t.entries = r.GetVector<PpfEntry>(ne);
  r.Check(t.offsets.front() == 0 && t.offsets.back() == ne, "PPF offsets do not cover the entries");
  for (std::size_t k = 0; k + 1 < t.offsets.size(); ++k)
    r.Check(t.offsets[k] <= t.offsets[k + 1], "PPF offsets are not increasing");
  for (const PpfEntry& e : t.entries)
    r.Check(e.model_point < samples && std::isfinite(e.alpha_model), "PPF entry refers to a sample that does not exist");
}

void ReadViews(Reader& r, ViewSet& v, std::size_t samples) {
  const std::uint32_t n = r.Get<std::uint32_t>();
  v.view_dirs = r.GetVector<Vec3f>(n);
  v.visible.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    v.visible[i] = r.GetVector<std::uint32_t>(r.Get<std::uint32_t>());
    for (std::uint32_t s : v.visible[i]) r.Check(s < samples, "view lists a sample that does not exist");
  }
}

// A u32 count and that many rigid transforms (3 x 4, row-major doubles).
void ReadRigidTransforms(Reader& r, std::vector<Pose3d>& out, const std::string& what) {
  const std::uint32_t n = r.Get<std::uint32_t>();
  r.Check(n <= r.remaining() / 96, what + " count exceeds the section");
  for (std::uint32_t i = 0; i < n; ++i) {
    Pose3d T = Pose3d::Identity();
    for (int row = 0; row < 3; ++row)
      for (int c = 0; c < 4; ++c) T.matrix()(row, c) = r.Get<double>();
    r.Check(IsRotation(T.linear(), 1e-3) && T.translation().allFinite(), what + " is not a rigid transform");
    out.push_back(T);
  }
}

void ReadSymmetries(Reader& r, Symmetries& sym) {
  ReadRigidTransforms(r, sym.discrete, "discrete symmetry");
  const std::uint32_t nc = r.Get<std::uint32_t>();
  r.Check(nc <= r.remaining() / 48, "symmetry count exceeds the section");
  for (std::uint32_t i = 0; i < nc; ++i) {
    ContinuousSymmetry c;
    c.axis = r.GetVecd();
    c.offset = r.GetVecd();
    r.Check(std::abs(c.axis.norm() - 1.0) < 1e-3 && c.offset.allFinite(), "continuous symmetry axis is not a unit vector");
    sym.continuous.push_back(c);
  }
}

void ReadGrasps(Reader& r, Grasps& g) {
  g.user_defined = r.Get<std::uint8_t>() != 0;
  const std::uint32_t ns = r.Get<std::uint32_t>();
  r.Check(ns <= r.remaining() / 32, "suction grasp count exceeds the section");
  for (std::uint32_t i = 0; i < ns; ++i) {
    SuctionGrasp s;
    s.position = r.GetVec();
    s.approach = r.GetVec();
    s.flat_radius_mm = r.Get<float>();
    s.quality = r.Get<float>();
    g.suction.push_back(s);
  }
  const std::uint32_t np = r.Get<std::uint32_t>();
  r.Check(np <= r.remaining() / 44, "parallel grasp count exceeds the section");
  for (std::uint32_t i = 0; i < np; ++i) {
    ParallelGrasp p;
    p.center = r.GetVec();
    p.closing_axis = r.GetVec();
    p.approach = r.GetVec();
    p.width_mm = r.Get<float>();
    p.quality = r.Get<float>();
    g.parallel.push_back(p);
  }
}

template <typename T>
T ReadLe(std::string_view bytes, std::size_t at) {
  T v;
  std::memcpy(&v, bytes.data() + at, sizeof(T));
  return v;
}

nlohmann::json Arr3(const Vec3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

}  // namespace

std::uint64_t Fnv1a64(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return h;
}

std::string SerializeModel(const PartModel& m) {
  Writer w;
  WriteInfo(w, m);
  WriteConf(w, m.config);
  WriteMesh(w, m.mesh);
  WriteSamples(w, m.samples);
  WritePpf(w, m.ppf);
  WriteViews(w, m.views);
  WriteSymmetries(w, m.symmetries);
  WriteGrasps(w, m.grasps);
  WriteNearSymmetries(w, m.near_symmetries);
  const std::string& payload = w.bytes();
  Writer h;
  h.PutArray(kMagic, 8);
  h.Put(kModelFormatVersion);
  h.Put(std::uint32_t(0));
  h.Put(std::uint64_t(payload.size()));
  h.Put(Fnv1a64(payload));
  std::string out = std::move(h.bytes());
  out += payload;
  return out;
}

PartModel ParseModel(std::string_view bytes, const std::string& source) {
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kMagic, 8) != 0) throw InputError(source, "not a binpick model file");
  if (bytes.size() < kModelHeaderBytes)
    throw InputError(source, "truncated (expected at least " + std::to_string(kModelHeaderBytes) + " bytes, found " +
                                 std::to_string(bytes.size()) + ")");
  const auto version = ReadLe<std::uint32_t>(bytes, 8);
  if (version != kModelFormatVersion)
    throw InputError(source, "model format version " + std::to_string(version) + ", this binpick reads version " +
                                 std::to_string(kModelFormatVersion) + " — retrain with `binpick train`");
  const auto payload_size = ReadLe<std::uint64_t>(bytes, 16);
  const auto checksum = ReadLe<std::uint64_t>(bytes, 24);
  const std::size_t available = bytes.size() - kModelHeaderBytes;
  if (payload_size > available)
    throw InputError(source, "truncated (expected " + std::to_string(payload_size + kModelHeaderBytes) + " bytes, found " +
                                 std::to_string(bytes.size()) + ")");
  if (payload_size < available)
    throw InputError(source, "unexpected data after the model (expected " +
                                 std::to_string(payload_size + kModelHeaderBytes) + " bytes, found " +
                                 std::to_string(bytes.size()) + "; file corrupt)");
  const std::string_view payload = bytes.substr(kModelHeaderBytes);
  if (Fnv1a64(payload) != checksum) throw InputError(source, "checksum mismatch (file corrupt)");

  PartModel m;
  std::uint32_t seen = 0;
  Reader top(payload, source, "model payload");
  // Sections in file order; SAMP precedes PPFT and VIEW, whose indices refer to it.
  while (top.remaining() > 0) {
    const auto tag = top.Get<std::uint32_t>();
    const auto len = top.Get<std::uint64_t>();
    if (len > top.remaining()) top.Fail("section length exceeds the file");
    const char name[5] = {char(tag & 0xFF), char(tag >> 8 & 0xFF), char(tag >> 16 & 0xFF), char(tag >> 24), '\0'};
    Reader r(top.Take(std::size_t(len)), source, std::string("section ") + name);
    std::uint32_t bit = 0;
    if (tag == kInfo) ReadInfo(r, m), bit = 1;
    else if (tag == kConf) ReadConf(r, m.config), bit = 2;
    else if (tag == kMesh) ReadMesh(r, m.mesh), bit = 4;
    else if (tag == kSamp) ReadSamples(r, m.samples), bit = 8;
    else if (tag == kPpft) {
      if (!(seen & 8)) r.Fail("appears before the samples");
      ReadPpf(r, m.ppf, m.samples.size()), bit = 16;
    } else if (tag == kView) {
      if (!(seen & 8)) r.Fail("appears before the samples");
      ReadViews(r, m.views, m.samples.size()), bit = 32;
    } else if (tag == kSymm) ReadSymmetries(r, m.symmetries), bit = 64;
    else if (tag == kGrsp) ReadGrasps(r, m.grasps), bit = 128;
    else if (tag == kNsym) ReadRigidTransforms(r, m.near_symmetries, "near-symmetry"), bit = 256;
    else continue;  // unknown section from a compatible writer
    if (seen & bit) r.Fail("appears twice");
    if (r.remaining() != 0) r.Fail("has " + std::to_string(r.remaining()) + " bytes more than its contents");
    seen |= bit;
  }
  if ((seen & 255u) != 255u) top.Fail("a required section is missing (file corrupt)");
  m.mesh_closed_outward = IsClosedOutward(m.mesh);
  // Files written before near-symmetries were stored (optional section).
  if (!(seen & 256u)) m.near_symmetries = FindNearSymmetries(m);
  return m;
}

void WriteModel(const std::string& path, const PartModel& model) { WriteFileAtomic(path, SerializeModel(model)); }

PartModel ReadModel(const std::string& path) { return ParseModel(ReadFileBytes(path), path); }

Grasps ReadGraspsFile(const std::string& path) { return ParseGraspsJson(ReadFileBytes(path), path); }

nlohmann::json ModelsInfoEntry(const PartModel& m) {
  nlohmann::json j;
  j["diameter"] = m.diameter;
  j["min_x"] = m.bbox_min.x();
  j["min_y"] = m.bbox_min.y();
  j["min_z"] = m.bbox_min.z();
  j["size_x"] = m.bbox_size.x();
  j["size_y"] = m.bbox_size.y();
  j["size_z"] = m.bbox_size.z();
  if (!m.symmetries.discrete.empty()) {
    j["symmetries_discrete"] = nlohmann::json::array();
    for (const Pose3d& T : m.symmetries.discrete) {
      nlohmann::json row = nlohmann::json::array();
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) row.push_back(T.matrix()(r, c));
      j["symmetries_discrete"].push_back(row);
    }
  }
  if (!m.symmetries.continuous.empty()) {
    j["symmetries_continuous"] = nlohmann::json::array();
    for (const auto& c : m.symmetries.continuous)
      j["symmetries_continuous"].push_back({{"axis", Arr3(c.axis)}, {"offset", Arr3(c.offset)}});
  }
  return j;
}

}  // namespace binpick::io

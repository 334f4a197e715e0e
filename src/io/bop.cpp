// BOP dataset files, following bop_toolkit_lib/inout.py: JSON object keys are
// decimal strings of image/object ids; rotations are 9 numbers row-major;
// translations 3 numbers in mm; symmetries_discrete 16 numbers row-major (4x4,
// translation in mm). Written JSON uses inout.save_json's layout (one top-level
// entry per line, keys sorted, numbers in shortest round-trip form, i.e. full
// double precision), so inout.load_json reads it back.
#include "io/bop.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "io/atomic_file.hpp"

namespace binpick::io {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// How far (|R^T R - I|, |det R - 1|) a stored rotation may be off SO(3). BOP
// stores 6-8 decimals (error ~1e-6), but real ground truth drifts more: LM-O's
// scene 2 image 3, obj 8 is off by 3.3e-3. A reflection (det -1), a scaled or
// garbage matrix is off by far more than 1e-2. Accepted rotations are projected
// exactly onto SO(3).
constexpr double kRotationTolerance = 1e-2;
// Deeper nesting than this is not a BOP file; refusing it bounds the parser's work.
constexpr int kMaxJsonDepth = 32;

std::string Fmt(double x) {
  std::ostringstream os;
  os.precision(10);
  os << x;
  return os.str();
}

// "source: entry: what" / "source: what".
[[noreturn]] void Fail(const std::string& source, const std::string& entry, const std::string& what) {
  throw InputError(source, entry.empty() ? what : entry + ": " + what);
}

std::string Describe(const json& j) {
  switch (j.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return j.get<bool>() ? "true" : "false";
    case json::value_t::string: return "a string";
    case json::value_t::array: return "a list of " + std::to_string(j.size());
    case json::value_t::object: return "an object";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float: return j.dump();
    default: return "an unsupported value";
  }
}

void CheckNesting(std::string_view bytes, const std::string& source) {
  int depth = 0;
  bool in_string = false, escaped = false;
  for (const char c : bytes) {
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth)
        throw InputError(source, "JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels; not a BOP file");
    } else if (c == ']' || c == '}') --depth;
  }
}

json ParseJson(std::string_view bytes, const std::string& source) {
  CheckNesting(bytes, source);
  try {
    return json::parse(bytes.begin(), bytes.end());
  } catch (const json::exception& e) {
    std::string what = e.what();
    if (const auto p = what.find("] "); what.rfind("[json.exception", 0) == 0 && p != std::string::npos) what.erase(0, p + 2);
    throw InputError(source, "not valid JSON (" + what + ")");
  }
}

// Field access with messages naming the entry: "image 3 has no cam_K".
const json& Field(const json& obj, const char* key, const std::string& source, const std::string& entry) {
  if (!obj.is_object()) Fail(source, entry, std::string("expected an object, got ") + Describe(obj));
  const auto it = obj.find(key);
  if (it == obj.end()) throw InputError(source, entry.empty() ? std::string("has no ") + key : entry + " has no " + key);
  return *it;
}

double Number(const json& j, const char* key, const std::string& source, const std::string& entry) {
  if (!j.is_number()) Fail(source, entry, std::string(key) + " must be a number, got " + Describe(j));
  const double x = j.get<double>();
  if (!std::isfinite(x)) Fail(source, entry, std::string(key) + " must be finite");
  return x;
}
double NumberField(const json& obj, const char* key, const std::string& source, const std::string& entry) {
  return Number(Field(obj, key, source, entry), key, source, entry);
}

int Integer(const json& j, const char* key, const std::string& source, const std::string& entry) {
  if (!j.is_number()) Fail(source, entry, std::string(key) + " must be an integer, got " + Describe(j));
  const double x = j.get<double>();
  if (!(std::abs(x) < 2147483647.0) || x != std::floor(x))
    Fail(source, entry, std::string(key) + " must be an integer, got " + Describe(j));
  return int(x);
}
int IntegerField(const json& obj, const char* key, const std::string& source, const std::string& entry, int min_value) {
  const int v = Integer(Field(obj, key, source, entry), key, source, entry);
  if (v < min_value) Fail(source, entry, std::string(key) + " must be at least " + std::to_string(min_value) + ", got " + std::to_string(v));
  return v;
}

template <std::size_t N>
std::array<double, N> NumbersField(const json& obj, const char* key, const std::string& source, const std::string& entry) {
  const json& j = Field(obj, key, source, entry);
  if (!j.is_array() || j.size() != N)
    Fail(source, entry, std::string(key) + " must be a list of " + std::to_string(N) + " numbers, got " + Describe(j));
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i) out[i] = Number(j[i], key, source, entry);
  return out;
}

std::array<int, 4> IntegersField4(const json& obj, const char* key, const std::string& source, const std::string& entry) {
  const json& j = Field(obj, key, source, entry);
  if (!j.is_array() || j.size() != 4) Fail(source, entry, std::string(key) + " must be a list of 4 integers, got " + Describe(j));
  std::array<int, 4> out{};
  for (std::size_t i = 0; i < 4; ++i) out[i] = Integer(j[i], key, source, entry);
  return out;
}

Mat3d RowMajor3(const double* v) {
  Mat3d R;
  R << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
  return R;
}

// Validates R (within kRotationTolerance) and returns the pose with R projected exactly onto SO(3).
Pose3d MakeValidatedPose(const Mat3d& R, const Vec3d& t, const char* key, const std::string& source, const std::string& entry) {
  if (!IsRotation(R, kRotationTolerance)) {
    std::ostringstream os;
    os << key << " is not a rotation matrix (|R^T R - I| = " << Fmt((R.transpose() * R - Mat3d::Identity()).norm())
       << ", det = " << Fmt(R.determinant()) << ")";
    Fail(source, entry, os.str());
  }
  Pose3d T = Pose3d::Identity();
  T.linear() = R;
  T.translation() = t;
  return OrthonormalizePose(T);
}

// Object keys are decimal ids ("3", "000003" is accepted too, as Python's int() does).
int ParseId(const std::string& key, const std::string& source, const char* what) {
  int id = 0;
  const char* b = key.data();
  const char* e = key.data() + key.size();
  const auto r = std::from_chars(b, e, id);
  if (key.empty() || r.ec != std::errc() || r.ptr != e || id < 0)
    throw InputError(source, "key \"" + key.substr(0, 40) + "\" is not " + what + " (expected a non-negative integer)");
  return id;
}

const json& TopObject(const json& j, const std::string& source, const char* keyed_by) {
  if (!j.is_object()) throw InputError(source, std::string("expected a JSON object keyed by ") + keyed_by + ", got " + Describe(j));
  return j;
}

json RowMajor(const Mat3d& R) {
  json a = json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a.push_back(R(r, c));
  return a;
}
json Vec(const Vec3d& v) { return json::array({v.x(), v.y(), v.z()}); }

// inout.save_json's layout: "{\n  \"key\": value,\n ...}" / "[\n  value,\n ...]".
std::string SaveJsonText(const std::vector<std::pair<std::string, json>>& dict) {
  std::string out = "{\n";
  for (std::size_t i = 0; i < dict.size(); ++i) {
    out += "  \"" + dict[i].first + "\": " + dict[i].second.dump();
    out += i + 1 < dict.size() ? ",\n" : "\n";
  }
  return out + "}";
}
std::string SaveJsonText(const std::vector<json>& list) {
  std::string out = "[\n";
  for (std::size_t i = 0; i < list.size(); ++i) {
    out += "  " + list[i].dump();
    out += i + 1 < list.size() ? ",\n" : "\n";
  }
  return out + "]";
}

std::string ImageEntry(int im_id) { return "image " + std::to_string(im_id); }

// Numbers as Python's str(float) would write them: shortest round-trip form.
std::string Shortest(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r' || s.front() == '\n')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '\n')) s.remove_suffix(1);
  return s;
}

bool ParseDouble(std::string_view s, double& out) {
  s = Trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return !s.empty() && r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(out);
}

std::vector<std::string_view> SplitWhitespace(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    const std::size_t b = i;
    while (i < s.size() && s[i] != ' ' && s[i] != '\t') ++i;
    if (i > b) out.push_back(s.substr(b, i - b));
  }
  return out;
}

constexpr std::string_view kResultsHeader = "scene_id,im_id,obj_id,score,R,t,time";

void CheckOneTimePerImage(const std::vector<BopResult>& results, const std::string& source) {
  std::map<std::pair<int, int>, double> times;
  for (const BopResult& r : results) {
    const auto [it, inserted] = times.emplace(std::make_pair(r.scene_id, r.im_id), r.time_s);
    if (!inserted && std::abs(it->second - r.time_s) > 0.001) {
      std::ostringstream os;
      os << "scene " << r.scene_id << " image " << r.im_id << ": estimates have different times (" << Fmt(it->second)
         << " s and " << Fmt(r.time_s) << " s); BOP requires one time per image";
      throw InputError(source, os.str());
    }
  }
}

bool IsSixDigitName(const std::string& name) {
  return name.size() == 6 && std::all_of(name.begin(), name.end(), [](char c) { return c >= '0' && c <= '9'; });
}

}  // namespace

// ---------------------------------------------------------------- camera.json

BopCamera ParseBopCamera(std::string_view bytes, const std::string& source) {
  const json j = ParseJson(bytes, source);
  if (!j.is_object()) throw InputError(source, "expected a JSON object with fx, fy, cx, cy, width, height, got " + Describe(j));
  BopCamera cam;
  cam.K.fx = NumberField(j, "fx", source, "");
  cam.K.fy = NumberField(j, "fy", source, "");
  cam.K.cx = NumberField(j, "cx", source, "");
  cam.K.cy = NumberField(j, "cy", source, "");
  cam.K.width = IntegerField(j, "width", source, "", 1);
  cam.K.height = IntegerField(j, "height", source, "", 1);
  if (j.contains("depth_scale")) {
    cam.depth_scale = NumberField(j, "depth_scale", source, "");
    if (!(cam.depth_scale > 0)) Fail(source, "", "depth_scale must be positive, got " + Fmt(cam.depth_scale));
  }
  cam.K.Validate(source);
  return cam;
}

BopCamera ReadBopCamera(const std::string& path) { return ParseBopCamera(ReadFileBytes(path), path); }

void WriteBopCamera(const std::string& path, const BopCamera& camera) {
  camera.K.Validate(path);
  if (!(std::isfinite(camera.depth_scale) && camera.depth_scale > 0))
    throw InputError(path, "depth_scale must be positive, got " + Fmt(camera.depth_scale));
  WriteFileAtomic(path, SaveJsonText(std::vector<std::pair<std::string, json>>{
                            {"cx", camera.K.cx},
                            {"cy", camera.K.cy},
                            {"depth_scale", camera.depth_scale},
                            {"fx", camera.K.fx},
                            {"fy", camera.K.fy},
                            {"height", camera.K.height},
                            {"width", camera.K.width}}));
}

// ---------------------------------------------------------- scene_camera.json

std::map<int, BopSceneCamera> ParseSceneCamera(std::string_view bytes, const std::string& source, int width, int height) {
  const json parsed = ParseJson(bytes, source);
  const json& top = TopObject(parsed, source, "image id");
  std::map<int, BopSceneCamera> out;
  for (const auto& [key, value] : top.items()) {
    const int im_id = ParseId(key, source, "an image id");
    const std::string entry = ImageEntry(im_id);
    if (!value.is_object()) Fail(source, entry, "expected an object with cam_K and depth_scale, got " + Describe(value));
    BopSceneCamera cam;
    const auto k = NumbersField<9>(value, "cam_K", source, entry);
    if (std::abs(k[1]) > 1e-6 || std::abs(k[3]) > 1e-9 || std::abs(k[6]) > 1e-9 || std::abs(k[7]) > 1e-9 || std::abs(k[8] - 1.0) > 1e-9)
      Fail(source, entry, "cam_K must be a pinhole matrix [fx 0 cx, 0 fy cy, 0 0 1] (no skew)");
    cam.K.fx = k[0];
    cam.K.cx = k[2];
    cam.K.fy = k[4];
    cam.K.cy = k[5];
    cam.K.width = width;
    cam.K.height = height;
    cam.K.Validate(source + ": " + entry);
    cam.depth_scale = NumberField(value, "depth_scale", source, entry);
    if (!(cam.depth_scale > 0)) Fail(source, entry, "depth_scale must be positive, got " + Fmt(cam.depth_scale));
    const bool has_R = value.contains("cam_R_w2c"), has_t = value.contains("cam_t_w2c");
    if (has_R != has_t) Fail(source, entry, has_R ? "has cam_R_w2c but no cam_t_w2c" : "has cam_t_w2c but no cam_R_w2c");
    if (has_R) {
      const auto R = NumbersField<9>(value, "cam_R_w2c", source, entry);
      const auto t = NumbersField<3>(value, "cam_t_w2c", source, entry);
      cam.T_camera_world = MakeValidatedPose(RowMajor3(R.data()), Vec3d(t[0], t[1], t[2]), "cam_R_w2c", source, entry);
    }
    if (!out.emplace(im_id, cam).second) Fail(source, entry, "appears twice");
  }
  return out;
}

std::map<int, BopSceneCamera> ReadSceneCamera(const std::string& path, int width, int height) {
  return ParseSceneCamera(ReadFileBytes(path), path, width, height);
}

void WriteSceneCamera(const std::string& path, const std::map<int, BopSceneCamera>& cameras) {
  std::vector<std::pair<std::string, json>> dict;
  for (const auto& [im_id, cam] : cameras) {
    json e;
    e["cam_K"] = RowMajor(cam.K.K());
    e["depth_scale"] = cam.depth_scale;
    if (cam.T_camera_world) {
      e["cam_R_w2c"] = RowMajor(cam.T_camera_world->linear());
      e["cam_t_w2c"] = Vec(cam.T_camera_world->translation());
    }
    dict.emplace_back(std::to_string(im_id), std::move(e));
  }
  WriteFileAtomic(path, SaveJsonText(dict));
}

// -------------------------------------------------------------- scene_gt.json

std::map<int, std::vector<BopGtInstance>> ParseSceneGt(std::string_view bytes, const std::string& source) {
  const json parsed = ParseJson(bytes, source);
  const json& top = TopObject(parsed, source, "image id");
  std::map<int, std::vector<BopGtInstance>> out;
  for (const auto& [key, value] : top.items()) {
    const int im_id = ParseId(key, source, "an image id");
    if (!value.is_array()) Fail(source, ImageEntry(im_id), "expected a list of instances, got " + Describe(value));
    std::vector<BopGtInstance> instances;
    for (std::size_t i = 0; i < value.size(); ++i) {
      std::string entry = ImageEntry(im_id) + ", instance " + std::to_string(i);
      BopGtInstance gt;
      gt.obj_id = IntegerField(value[i], "obj_id", source, entry, 0);
      entry += " (obj " + std::to_string(gt.obj_id) + ")";
      const auto R = NumbersField<9>(value[i], "cam_R_m2c", source, entry);
      const auto t = NumbersField<3>(value[i], "cam_t_m2c", source, entry);
      gt.T_camera_object = MakeValidatedPose(RowMajor3(R.data()), Vec3d(t[0], t[1], t[2]), "cam_R_m2c", source, entry);
      instances.push_back(gt);
    }
    if (!out.emplace(im_id, std::move(instances)).second) Fail(source, ImageEntry(im_id), "appears twice");
  }
  return out;
}

std::map<int, std::vector<BopGtInstance>> ReadSceneGt(const std::string& path) { return ParseSceneGt(ReadFileBytes(path), path); }

void WriteSceneGt(const std::string& path, const std::map<int, std::vector<BopGtInstance>>& gt) {
  std::vector<std::pair<std::string, json>> dict;
  for (const auto& [im_id, instances] : gt) {
    json list = json::array();
    for (const BopGtInstance& g : instances) {
      json e;
      e["cam_R_m2c"] = RowMajor(g.T_camera_object.linear());
      e["cam_t_m2c"] = Vec(g.T_camera_object.translation());
      e["obj_id"] = g.obj_id;
      list.push_back(std::move(e));
    }
    dict.emplace_back(std::to_string(im_id), std::move(list));
  }
  WriteFileAtomic(path, SaveJsonText(dict));
}

// --------------------------------------------------------- scene_gt_info.json

std::map<int, std::vector<BopGtInfo>> ParseSceneGtInfo(std::string_view bytes, const std::string& source) {
  const json parsed = ParseJson(bytes, source);
  const json& top = TopObject(parsed, source, "image id");
  std::map<int, std::vector<BopGtInfo>> out;
  for (const auto& [key, value] : top.items()) {
    const int im_id = ParseId(key, source, "an image id");
    if (!value.is_array()) Fail(source, ImageEntry(im_id), "expected a list of entries, got " + Describe(value));
    std::vector<BopGtInfo> infos;
    for (std::size_t i = 0; i < value.size(); ++i) {
      const std::string entry = ImageEntry(im_id) + ", instance " + std::to_string(i);
      const json& e = value[i];
      BopGtInfo info;
      info.bbox_obj = IntegersField4(e, "bbox_obj", source, entry);
      info.bbox_visib = IntegersField4(e, "bbox_visib", source, entry);
      for (const auto* box : {&info.bbox_obj, &info.bbox_visib})
        if ((*box)[2] < -1 || (*box)[3] < -1)
          Fail(source, entry, std::string(box == &info.bbox_obj ? "bbox_obj" : "bbox_visib") + " has a negative width or height");
      info.px_count_all = IntegerField(e, "px_count_all", source, entry, 0);
      info.px_count_valid = IntegerField(e, "px_count_valid", source, entry, 0);
      info.px_count_visib = IntegerField(e, "px_count_visib", source, entry, 0);
      info.visib_fract = NumberField(e, "visib_fract", source, entry);
      if (info.visib_fract < 0 || info.visib_fract > 1 + 1e-9)
        Fail(source, entry, "visib_fract must be in [0, 1], got " + Fmt(info.visib_fract));
      infos.push_back(info);
    }
    if (!out.emplace(im_id, std::move(infos)).second) Fail(source, ImageEntry(im_id), "appears twice");
  }
  return out;
}

std::map<int, std::vector<BopGtInfo>> ReadSceneGtInfo(const std::string& path) { return ParseSceneGtInfo(ReadFileBytes(path), path); }

void WriteSceneGtInfo(const std::string& path, const std::map<int, std::vector<BopGtInfo>>& info) {
  std::vector<std::pair<std::string, json>> dict;
  for (const auto& [im_id, entries] : info) {
    json list = json::array();
    for (const BopGtInfo& g : entries) {
      json e;
      e["bbox_obj"] = g.bbox_obj;
      e["bbox_visib"] = g.bbox_visib;
      e["px_count_all"] = g.px_count_all;
      e["px_count_valid"] = g.px_count_valid;
      e["px_count_visib"] = g.px_count_visib;
      e["visib_fract"] = g.visib_fract;
      list.push_back(std::move(e));
    }
    dict.emplace_back(std::to_string(im_id), std::move(list));
  }
  WriteFileAtomic(path, SaveJsonText(dict));
}

void CheckGtInfoMatchesGt(const std::map<int, std::vector<BopGtInstance>>& gt,
                          const std::map<int, std::vector<BopGtInfo>>& info, const std::string& source) {
  for (const auto& [im_id, instances] : gt) {
    const auto it = info.find(im_id);
    if (it == info.end()) Fail(source, ImageEntry(im_id), "is in scene_gt.json but not in scene_gt_info.json");
    if (it->second.size() != instances.size())
      Fail(source, ImageEntry(im_id), "has " + std::to_string(instances.size()) + " instances in scene_gt.json but " +
                                          std::to_string(it->second.size()) + " entries in scene_gt_info.json");
  }
  for (const auto& [im_id, entries] : info)
    if (!gt.count(im_id)) Fail(source, ImageEntry(im_id), "is in scene_gt_info.json but not in scene_gt.json");
}

// ------------------------------------------------------- models_info.json

std::map<int, BopModelInfo> ParseModelsInfo(std::string_view bytes, const std::string& source) {
  const json parsed = ParseJson(bytes, source);
  const json& top = TopObject(parsed, source, "object id");
  std::map<int, BopModelInfo> out;
  for (const auto& [key, value] : top.items()) {
    const int obj_id = ParseId(key, source, "an object id");
    const std::string entry = "object " + std::to_string(obj_id);
    if (!value.is_object()) Fail(source, entry, "expected an object with diameter, min_* and size_*, got " + Describe(value));
    BopModelInfo m;
    m.diameter = NumberField(value, "diameter", source, entry);
    if (!(m.diameter > 0)) Fail(source, entry, "diameter must be positive, got " + Fmt(m.diameter));
    m.min_x = NumberField(value, "min_x", source, entry);
    m.min_y = NumberField(value, "min_y", source, entry);
    m.min_z = NumberField(value, "min_z", source, entry);
    m.size_x = NumberField(value, "size_x", source, entry);
    m.size_y = NumberField(value, "size_y", source, entry);
    m.size_z = NumberField(value, "size_z", source, entry);
    if (m.size_x < 0 || m.size_y < 0 || m.size_z < 0) Fail(source, entry, "size_x, size_y and size_z must not be negative");
    if (value.contains("symmetries_discrete")) {
      const json& list = value["symmetries_discrete"];
      if (!list.is_array()) Fail(source, entry, "symmetries_discrete must be a list, got " + Describe(list));
      for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string name = "symmetries_discrete[" + std::to_string(i) + "]";
        const json& s = list[i];
        if (!s.is_array() || s.size() != 16)
          Fail(source, entry, name + " must be a list of 16 numbers (4x4 row-major), got " + Describe(s));
        std::array<double, 16> v{};
        for (std::size_t k = 0; k < 16; ++k) v[k] = Number(s[k], name.c_str(), source, entry);
        if (std::abs(v[12]) > 1e-6 || std::abs(v[13]) > 1e-6 || std::abs(v[14]) > 1e-6 || std::abs(v[15] - 1) > 1e-6)
          Fail(source, entry, name + " is not a rigid transform (its last row must be 0 0 0 1)");
        Mat3d R;
        R << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
        m.symmetries_discrete.push_back(MakeValidatedPose(R, Vec3d(v[3], v[7], v[11]), name.c_str(), source, entry));
      }
    }
    if (value.contains("symmetries_continuous")) {
      const json& list = value["symmetries_continuous"];
      if (!list.is_array()) Fail(source, entry, "symmetries_continuous must be a list, got " + Describe(list));
      for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string name = entry + ": symmetries_continuous[" + std::to_string(i) + "]";
        const auto axis = NumbersField<3>(list[i], "axis", source, name);
        const auto offset = NumbersField<3>(list[i], "offset", source, name);
        BopContinuousSymmetry sym;
        sym.axis = Vec3d(axis[0], axis[1], axis[2]);
        if (!(sym.axis.norm() > 1e-9)) Fail(source, name, "axis must be a non-zero vector");
        sym.axis.normalize();
        sym.offset = Vec3d(offset[0], offset[1], offset[2]);
        m.symmetries_continuous.push_back(sym);
      }
    }
    if (!out.emplace(obj_id, std::move(m)).second) Fail(source, entry, "appears twice");
  }
  return out;
}

std::map<int, BopModelInfo> ReadModelsInfo(const std::string& path) { return ParseModelsInfo(ReadFileBytes(path), path); }

void WriteModelsInfo(const std::string& path, const std::map<int, BopModelInfo>& info) {
  std::vector<std::pair<std::string, json>> dict;
  for (const auto& [obj_id, m] : info) {
    json e;
    e["diameter"] = m.diameter;
    e["min_x"] = m.min_x;
    e["min_y"] = m.min_y;
    e["min_z"] = m.min_z;
    e["size_x"] = m.size_x;
    e["size_y"] = m.size_y;
    e["size_z"] = m.size_z;
    if (!m.symmetries_discrete.empty()) {
      json list = json::array();
      for (const Pose3d& T : m.symmetries_discrete) {
        json s = json::array();
        for (int r = 0; r < 3; ++r) {
          for (int c = 0; c < 3; ++c) s.push_back(T.linear()(r, c));
          s.push_back(T.translation()(r));
        }
        for (double x : {0.0, 0.0, 0.0, 1.0}) s.push_back(x);
        list.push_back(std::move(s));
      }
      e["symmetries_discrete"] = std::move(list);
    }
    if (!m.symmetries_continuous.empty()) {
      json list = json::array();
      for (const BopContinuousSymmetry& s : m.symmetries_continuous) list.push_back({{"axis", Vec(s.axis)}, {"offset", Vec(s.offset)}});
      e["symmetries_continuous"] = std::move(list);
    }
    dict.emplace_back(std::to_string(obj_id), std::move(e));
  }
  WriteFileAtomic(path, SaveJsonText(dict));
}

// ---------------------------------------------------- test_targets_bop19.json

std::vector<BopTarget> ParseTargets(std::string_view bytes, const std::string& source) {
  const json j = ParseJson(bytes, source);
  if (!j.is_array()) throw InputError(source, "expected a JSON list of targets, got " + Describe(j));
  std::vector<BopTarget> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string entry = "target " + std::to_string(i);
    BopTarget t;
    t.scene_id = IntegerField(j[i], "scene_id", source, entry, 0);
    t.im_id = IntegerField(j[i], "im_id", source, entry, 0);
    t.obj_id = IntegerField(j[i], "obj_id", source, entry, 0);
    t.inst_count = IntegerField(j[i], "inst_count", source, entry, 1);
    out.push_back(t);
  }
  return out;
}

std::vector<BopTarget> ReadTargets(const std::string& path) { return ParseTargets(ReadFileBytes(path), path); }

void WriteTargets(const std::string& path, const std::vector<BopTarget>& targets) {
  std::vector<json> list;
  for (const BopTarget& t : targets)
    list.push_back({{"im_id", t.im_id}, {"inst_count", t.inst_count}, {"obj_id", t.obj_id}, {"scene_id", t.scene_id}});
  WriteFileAtomic(path, SaveJsonText(list));
}

// ------------------------------------------------------------- results CSV

std::vector<BopResult> ParseResultsCsv(std::string_view bytes, const std::string& source) {
  std::vector<BopResult> out;
  std::size_t pos = 0;
  int line_no = 0;
  while (pos < bytes.size()) {
    const std::size_t nl = bytes.find('\n', pos);
    const std::string_view line = Trim(bytes.substr(pos, nl == std::string_view::npos ? std::string_view::npos : nl - pos));
    pos = nl == std::string_view::npos ? bytes.size() : nl + 1;
    ++line_no;
    // As inout.load_bop_results: the first line is skipped when it holds the header.
    if (line_no == 1 && line.find(kResultsHeader) != std::string_view::npos) continue;
    if (line.empty()) continue;
    const std::string entry = "line " + std::to_string(line_no);
    std::vector<std::string_view> cols;
    for (std::size_t b = 0;;) {
      const std::size_t c = line.find(',', b);
      cols.push_back(line.substr(b, c == std::string_view::npos ? std::string_view::npos : c - b));
      if (c == std::string_view::npos) break;
      b = c + 1;
    }
    if (cols.size() != 7)
      Fail(source, entry, "expected 7 comma-separated fields (scene_id,im_id,obj_id,score,R,t,time), got " + std::to_string(cols.size()));
    BopResult r;
    const char* names[] = {"scene_id", "im_id", "obj_id"};
    int* ids[] = {&r.scene_id, &r.im_id, &r.obj_id};
    for (int k = 0; k < 3; ++k) {
      const std::string_view s = Trim(cols[std::size_t(k)]);
      const auto res = std::from_chars(s.data(), s.data() + s.size(), *ids[k]);
      if (s.empty() || res.ec != std::errc() || res.ptr != s.data() + s.size() || *ids[k] < 0)
        Fail(source, entry, std::string(names[k]) + " must be a non-negative integer, got \"" + std::string(s.substr(0, 40)) + "\"");
    }
    if (!ParseDouble(cols[3], r.score)) Fail(source, entry, "score must be a finite number, got \"" + std::string(Trim(cols[3]).substr(0, 40)) + "\"");
    if (!ParseDouble(cols[6], r.time_s)) Fail(source, entry, "time must be a finite number, got \"" + std::string(Trim(cols[6]).substr(0, 40)) + "\"");
    const auto R_tokens = SplitWhitespace(cols[4]);
    const auto t_tokens = SplitWhitespace(cols[5]);
    if (R_tokens.size() != 9) Fail(source, entry, "R must be 9 space-separated numbers, got " + std::to_string(R_tokens.size()));
    if (t_tokens.size() != 3) Fail(source, entry, "t must be 3 space-separated numbers, got " + std::to_string(t_tokens.size()));
    double R[9], t[3];
    for (std::size_t k = 0; k < 9; ++k)
      if (!ParseDouble(R_tokens[k], R[k])) Fail(source, entry, "R holds \"" + std::string(R_tokens[k].substr(0, 40)) + "\", not a finite number");
    for (std::size_t k = 0; k < 3; ++k)
      if (!ParseDouble(t_tokens[k], t[k])) Fail(source, entry, "t holds \"" + std::string(t_tokens[k].substr(0, 40)) + "\", not a finite number");
    r.T_camera_object = MakeValidatedPose(RowMajor3(R), Vec3d(t[0], t[1], t[2]), "R", source, entry);
    out.push_back(r);
  }
  CheckOneTimePerImage(out, source);
  return out;
}

std::vector<BopResult> ReadResultsCsv(const std::string& path) { return ParseResultsCsv(ReadFileBytes(path), path); }

void WriteResultsCsv(const std::string& path, const std::vector<BopResult>& results) {
  CheckOneTimePerImage(results, path);
  std::string text(kResultsHeader);
  text += '\n';
  for (const BopResult& r : results) {
    if (r.scene_id < 0 || r.im_id < 0 || r.obj_id < 0 || !std::isfinite(r.score) || !std::isfinite(r.time_s) ||
        !r.T_camera_object.matrix().allFinite())
      throw InputError(path, "scene " + std::to_string(r.scene_id) + " image " + std::to_string(r.im_id) + " object " +
                                 std::to_string(r.obj_id) + ": ids must be non-negative and score, pose and time finite");
    text += std::to_string(r.scene_id) + ',' + std::to_string(r.im_id) + ',' + std::to_string(r.obj_id) + ',' + Shortest(r.score) + ',';
    for (int k = 0; k < 9; ++k) {
      if (k) text += ' ';
      text += Shortest(r.T_camera_object.linear()(k / 3, k % 3));
    }
    text += ',';
    for (int k = 0; k < 3; ++k) {
      if (k) text += ' ';
      text += Shortest(r.T_camera_object.translation()(k));
    }
    text += ',' + Shortest(r.time_s) + '\n';
  }
  WriteFileAtomic(path, text);
}

// --------------------------------------------------------------- folders

std::string BopSceneDir(const std::string& root, const std::string& split, int scene_id) {
  char name[32];
  std::snprintf(name, sizeof name, "%06d", scene_id);
  return (fs::path(root) / split / name).string();
}

// Images are %06d.png in BOP; some datasets store .tif (depth, gray) or .jpg (rgb):
// when the .png does not exist and one of those does, that one is returned.
std::string BopImagePath(const std::string& scene_dir, const std::string& kind, int im_id) {
  char name[32];
  std::snprintf(name, sizeof name, "%06d", im_id);
  const fs::path base = fs::path(scene_dir) / kind / name;
  const std::string png = base.string() + ".png";
  std::error_code ec;
  if (!fs::exists(png, ec))
    for (const char* ext : {".tif", ".jpg"})
      if (fs::exists(base.string() + ext, ec)) return base.string() + ext;
  return png;
}

std::string BopMaskPath(const std::string& scene_dir, const std::string& kind, int im_id, int gt_index) {
  char name[48];
  std::snprintf(name, sizeof name, "%06d_%06d.png", im_id, gt_index);
  return (fs::path(scene_dir) / kind / name).string();
}

std::string BopModelPath(const std::string& root, int obj_id) {
  char name[32];
  std::snprintf(name, sizeof name, "obj_%06d.ply", obj_id);
  return (fs::path(root) / "models" / name).string();
}

BopScene ReadBopScene(const std::string& scene_dir, int width, int height) {
  BopScene scene;
  scene.dir = scene_dir;
  const fs::path dir(scene_dir);
  const std::string camera_path = (dir / "scene_camera.json").string();
  std::error_code ec;
  if (!fs::is_regular_file(camera_path, ec)) throw InputError(scene_dir, "not a BOP scene folder (no scene_camera.json)");
  scene.cameras = ReadSceneCamera(camera_path, width, height);
  const std::string gt_path = (dir / "scene_gt.json").string();
  const std::string info_path = (dir / "scene_gt_info.json").string();
  if (fs::is_regular_file(gt_path, ec)) {
    scene.gt = ReadSceneGt(gt_path);
    scene.has_gt = true;
    for (const auto& [im_id, instances] : scene.gt)
      if (!scene.cameras.count(im_id)) Fail(gt_path, ImageEntry(im_id), "has ground truth but is not in scene_camera.json");
  }
  if (fs::is_regular_file(info_path, ec)) {
    scene.gt_info = ReadSceneGtInfo(info_path);
    scene.has_gt_info = true;
    if (scene.has_gt) CheckGtInfoMatchesGt(scene.gt, scene.gt_info, info_path);
  }
  return scene;
}

BopDatasetIndex IndexBopDataset(const std::string& root, const std::string& split) {
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw InputError(root, "not a folder (expected a BOP dataset root)");
  const fs::path camera_path = fs::path(root) / "camera.json";
  if (!fs::is_regular_file(camera_path, ec)) throw InputError(root, "not a BOP dataset root (no camera.json)");
  const BopCamera camera = ReadBopCamera(camera_path.string());

  // A split is a subfolder holding NNNNNN scene folders.
  std::vector<std::string> splits;
  for (const auto& e : fs::directory_iterator(root, ec)) {
    if (!e.is_directory(ec)) continue;
    bool has_scene = false;
    for (const auto& s : fs::directory_iterator(e.path(), ec))
      if (s.is_directory(ec) && IsSixDigitName(s.path().filename().string())) has_scene = true;
    if (has_scene) splits.push_back(e.path().filename().string());
  }
  std::sort(splits.begin(), splits.end());

  BopDatasetIndex index;
  index.root = root;
  if (split.empty()) {
    if (splits.empty()) throw InputError(root, "BOP dataset root has no split folder with scenes (like test/000001)");
    index.split = std::find(splits.begin(), splits.end(), "test") != splits.end() ? "test" : splits.front();
  } else {
    if (std::find(splits.begin(), splits.end(), split) == splits.end()) {
      std::string found;
      for (const auto& s : splits) found += (found.empty() ? "" : ", ") + s;
      throw InputError(root, "no split '" + split + "' with scene folders" + (found.empty() ? std::string(" (none found)") : " (splits found: " + found + ")"));
    }
    index.split = split;
  }
  const fs::path split_dir = fs::path(root) / index.split;
  for (const auto& s : fs::directory_iterator(split_dir, ec)) {
    const std::string name = s.path().filename().string();
    if (!s.is_directory(ec) || !IsSixDigitName(name)) continue;
    const int scene_id = std::stoi(name);
    const fs::path scene_camera = s.path() / "scene_camera.json";
    if (!fs::is_regular_file(scene_camera, ec)) throw InputError(s.path().string(), "BOP scene folder has no scene_camera.json");
    std::vector<int> ids;
    for (const auto& [im_id, cam] : ReadSceneCamera(scene_camera.string(), camera.K.width, camera.K.height)) ids.push_back(im_id);
    index.images[scene_id] = std::move(ids);  // std::map keys are sorted, so ids are too
  }
  return index;
}

}  // namespace binpick::io

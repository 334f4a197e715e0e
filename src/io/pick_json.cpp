#include "io/pick_json.hpp"

#include <cmath>
#include <filesystem>

#include "core/error.hpp"
#include "io/atomic_file.hpp"

namespace binpick::io {
namespace {

using nlohmann::json;

const json* Find(const json& j, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    auto it = j.find(n);
    if (it != j.end()) return &*it;
  }
  return nullptr;
}

double Number(const json& v, const std::string& source, const std::string& field) {
  if (!v.is_number()) throw InputError(source, field + " must be a number, got " + v.dump());
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw InputError(source, field + " must be finite");
  return d;
}

double OptNumber(const json& j, std::initializer_list<const char*> names, double fallback, const std::string& source,
                 const std::string& prefix) {
  const json* v = Find(j, names);
  return v ? Number(*v, source, prefix + *names.begin()) : fallback;
}

Vec3d Vector3(const json& v, const std::string& source, const std::string& field) {
  if (!v.is_array() || v.size() != 3) throw InputError(source, field + " must be an array of 3 numbers");
  return Vec3d(Number(v[0], source, field + "[0]"), Number(v[1], source, field + "[1]"), Number(v[2], source, field + "[2]"));
}

json Vec(const Vec3d& v) { return json::array({v.x(), v.y(), v.z()}); }

json ParseFile(const std::string& path) {
  const std::string bytes = ReadFileBytes(path);
  try {
    return json::parse(bytes);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number that overflows
    throw InputError(path, std::string("not valid JSON: ") + e.what());
  }
}

const char* RoleName(PrimitiveRole r) {
  switch (r) {
    case PrimitiveRole::kBody: return "body";
    case PrimitiveRole::kCup: return "cup";
    case PrimitiveRole::kFinger: return "finger";
  }
  return "body";
}

}  // namespace

json PoseToJson(const Pose3d& T) {
  json R = json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R.push_back(T.linear()(r, c));
  return json{{"R", R}, {"t", Vec(T.translation())}};
}

Pose3d PoseFromJson(const json& j, const std::string& source, const std::string& field) {
  if (!j.is_object()) throw InputError(source, field + " must be an object {\"R\": [9 numbers], \"t\": [3 numbers]}");
  const json* R = Find(j, {"R"});
  const json* t = Find(j, {"t"});
  if (!R || !R->is_array() || R->size() != 9) throw InputError(source, field + ".R must be an array of 9 numbers (row-major rotation)");
  if (!t) throw InputError(source, field + ".t is missing (translation in mm)");
  Pose3d T = Pose3d::Identity();
  for (int k = 0; k < 9; ++k) T.linear()(k / 3, k % 3) = Number((*R)[k], source, field + ".R[" + std::to_string(k) + "]");
  T.translation() = Vector3(*t, source, field + ".t");
  if (!IsRotation(T.linear(), 1e-3)) throw InputError(source, field + ".R is not a rotation matrix (orthonormal, det +1)");
  return OrthonormalizePose(T);
}

GripperModel GripperFromJson(const json& j, const std::string& source) {
  if (!j.is_object()) throw InputError(source, "a gripper description must be a JSON object");
  GripperModel g;
  if (const json* v = Find(j, {"name"})) {
    if (!v->is_string()) throw InputError(source, "name must be a string");
    g.name = v->get<std::string>();
  }
  const json* type = Find(j, {"type"});
  if (!type || !type->is_string()) throw InputError(source, "type must be \"suction\" or \"parallel\"");
  const std::string ts = type->get<std::string>();
  if (ts == "suction")
    g.type = GripperType::kSuction;
  else if (ts == "parallel" || ts == "two-finger")
    g.type = GripperType::kParallel;
  else
    throw InputError(source, "type must be \"suction\" or \"parallel\", got \"" + ts + "\"");
  g.cup_radius_mm = OptNumber(j, {"cup_radius_mm"}, g.type == GripperType::kSuction ? g.cup_radius_mm : 0, source, "");
  g.max_opening_mm = OptNumber(j, {"max_opening_mm"}, g.max_opening_mm, source, "");
  g.finger_width_mm = OptNumber(j, {"finger_width_mm"}, g.finger_width_mm, source, "");
  g.opening_clearance_mm = OptNumber(j, {"opening_clearance_mm"}, g.opening_clearance_mm, source, "");
  g.approach_distance_mm = OptNumber(j, {"approach_distance_mm"}, g.approach_distance_mm, source, "");
  const json* prims = Find(j, {"primitives"});
  if (!prims || !prims->is_array()) throw InputError(source, "primitives must be an array of cylinders and boxes");
  for (std::size_t i = 0; i < prims->size(); ++i) {
    const json& pj = (*prims)[i];
    const std::string f = "primitives[" + std::to_string(i) + "].";
    if (!pj.is_object()) throw InputError(source, f.substr(0, f.size() - 1) + " must be an object");
    GripperPrimitive p;
    if (const json* v = Find(pj, {"name"}); v && v->is_string()) p.name = v->get<std::string>();
    if (p.name.empty()) p.name = "primitive " + std::to_string(i);
    const json* pt = Find(pj, {"type", "shape"});
    const std::string shape = pt && pt->is_string() ? pt->get<std::string>() : "";
    if (shape == "cylinder") {
      p.shape = PrimitiveShape::kCylinder;
      const json* r = Find(pj, {"radius_mm", "radius"});
      const json* h = Find(pj, {"height_mm", "height"});
      if (!r) throw InputError(source, f + "radius_mm is missing");
      if (!h) throw InputError(source, f + "height_mm is missing");
      p.radius_mm = Number(*r, source, f + "radius_mm");
      p.height_mm = Number(*h, source, f + "height_mm");
    } else if (shape == "box") {
      p.shape = PrimitiveShape::kBox;
      const json* s = Find(pj, {"size_mm", "size"});
      if (!s) throw InputError(source, f + "size_mm is missing");
      p.size_mm = Vector3(*s, source, f + "size_mm");
    } else {
      throw InputError(source, f + "type must be \"cylinder\" or \"box\"");
    }
    if (const json* r = Find(pj, {"role"})) {
      const std::string rs = r->is_string() ? r->get<std::string>() : "";
      if (rs == "body")
        p.role = PrimitiveRole::kBody;
      else if (rs == "cup")
        p.role = PrimitiveRole::kCup;
      else if (rs == "finger")
        p.role = PrimitiveRole::kFinger;
      else
        throw InputError(source, f + "role must be \"body\", \"cup\" or \"finger\"");
    }
    if (const json* T = Find(pj, {"T_grasp_primitive"}))
      p.T_grasp_primitive = PoseFromJson(*T, source, f + "T_grasp_primitive");
    else if (const json* o = Find(pj, {"offset_mm", "offset"}))
      p.T_grasp_primitive.translation() = Vector3(*o, source, f + "offset_mm");
    if (const json* jw = Find(pj, {"jaw"})) {
      if (!jw->is_number_integer()) throw InputError(source, f + "jaw must be -1, 0 or 1");
      p.jaw = jw->get<int>();
    }
    g.primitives.push_back(p);
  }
  g.Validate(source);
  return g;
}

json GripperToJson(const GripperModel& g) {
  json prims = json::array();
  for (const GripperPrimitive& p : g.primitives) {
    json pj{{"name", p.name}, {"type", p.shape == PrimitiveShape::kBox ? "box" : "cylinder"}, {"role", RoleName(p.role)},
            {"T_grasp_primitive", PoseToJson(p.T_grasp_primitive)}, {"jaw", p.jaw}};
    if (p.shape == PrimitiveShape::kBox)
      pj["size_mm"] = Vec(p.size_mm);
    else
      pj["radius_mm"] = p.radius_mm, pj["height_mm"] = p.height_mm;
    prims.push_back(pj);
  }
  json j{{"name", g.name},
         {"type", g.type == GripperType::kSuction ? "suction" : "parallel"},
         {"approach_distance_mm", g.approach_distance_mm},
         {"primitives", prims}};
  if (g.type == GripperType::kSuction) {
    j["cup_radius_mm"] = g.cup_radius_mm;
  } else {
    j["max_opening_mm"] = g.max_opening_mm;
    j["finger_width_mm"] = g.finger_width_mm;
    j["opening_clearance_mm"] = g.opening_clearance_mm;
  }
  return j;
}

GripperModel ReadGripperJson(const std::string& path) { return GripperFromJson(ParseFile(path), path); }

void WriteGripperJson(const std::string& path, const GripperModel& gripper) {
  WriteFileAtomic(path, GripperToJson(gripper).dump(2) + "\n");
}

GripperModel LoadGripper(const std::string& preset_or_path) {
  if (IsGripperPreset(preset_or_path)) return GripperPreset(preset_or_path);
  if (!std::filesystem::exists(preset_or_path))
    throw UsageError("--gripper \"" + preset_or_path + "\" is neither a preset (suction, two-finger) nor an existing file");
  return ReadGripperJson(preset_or_path);
}

BinModel BinFromJson(const json& j, const std::string& source) {
  if (!j.is_object()) throw InputError(source, "a bin description must be a JSON object");
  BinModel b;
  const json* T = Find(j, {"T_camera_bin"});
  if (!T) throw InputError(source, "T_camera_bin is missing (bin floor centre in the camera frame, z up)");
  b.T_camera_bin = PoseFromJson(*T, source, "T_camera_bin");
  const json* s = Find(j, {"inner_size_mm"});
  if (!s) throw InputError(source, "inner_size_mm is missing ([x, y, wall height] in mm)");
  b.inner_size_mm = Vector3(*s, source, "inner_size_mm");
  b.wall_thickness_mm = OptNumber(j, {"wall_thickness_mm"}, b.wall_thickness_mm, source, "");
  b.floor_thickness_mm = OptNumber(j, {"floor_thickness_mm"}, b.floor_thickness_mm, source, "");
  b.Validate(source);
  return b;
}

json BinToJson(const BinModel& b) {
  return json{{"T_camera_bin", PoseToJson(b.T_camera_bin)},
              {"inner_size_mm", Vec(b.inner_size_mm)},
              {"wall_thickness_mm", b.wall_thickness_mm},
              {"floor_thickness_mm", b.floor_thickness_mm}};
}

BinModel ReadBinJson(const std::string& path) { return BinFromJson(ParseFile(path), path); }

void WriteBinJson(const std::string& path, const BinModel& bin) { WriteFileAtomic(path, BinToJson(bin).dump(2) + "\n"); }

Pose3d HandEyeFromJson(const json& j, const std::string& source) {
  if (!j.is_object() || !j.contains("T_base_camera")) throw InputError(source, "T_base_camera is missing");
  return PoseFromJson(j["T_base_camera"], source, "T_base_camera");
}

Pose3d ReadHandEyeJson(const std::string& path) { return HandEyeFromJson(ParseFile(path), path); }

namespace {
// The largest regions where the scene lies in front of a part: what the occlusion test judged.
json RegionsToJson(const std::vector<OccludedRegion>& regions) {
  json out = json::array();
  for (std::size_t k = 0; k < regions.size() && k < 5; ++k) {
    const OccludedRegion& r = regions[k];
    out.push_back(json{{"pixels", r.pixels},
                       {"centroid_px", {r.u, r.v}},
                       {"occluder", r.occluder},
                       {"counted", r.counted},
                       {"ignored_as", r.counted ? json(nullptr) : json(r.ignored_as)}});
  }
  return out;
}
}  // namespace

json PickResultToJson(const PickResult& r) {
  json picks = json::array();
  for (std::size_t k = 0; k < r.picks.size(); ++k) {
    const Pick& p = r.picks[k];
    json pj{{"rank", k + 1},
            {"instance", p.instance},
            {"part", p.part},
            {"model_index", p.model_index},
            {"score", p.score},
            {"occluded_fraction", p.occluded_fraction},
            {"seen_through_fraction", p.seen_through_fraction},
            {"occlusion_regions", RegionsToJson(p.occlusion_regions)},
            {"layer", p.layer},
            {"grasp_index", p.grasp.grasp_index},
            {"grasp_type", p.grasp.kind == GripperType::kSuction ? "suction" : "parallel"},
            {"tilt_deg", p.grasp.tilt_rad * 180 / M_PI},
            {"yaw_deg", p.grasp.yaw_rad * 180 / M_PI},
            {"height_mm", p.height_mm},
            {"centre_distance_mm", p.centre_distance_mm},
            {"rank_value", p.rank_value},
            {"tight_clearance", p.tight_clearance},
            {"pose_conflict", p.conflicting_instance >= 0 ? nlohmann::json{{"instance", p.conflicting_instance}, {"fraction", p.pose_conflict}}
                                                          : nlohmann::json(nullptr)},
            {"T_camera_object", PoseToJson(p.T_camera_object)},
            {"T_camera_grasp", PoseToJson(p.T_camera_grasp)},
            {"T_camera_pregrasp", PoseToJson(p.T_camera_pregrasp)},
            {"T_base_grasp", PoseToJson(p.T_base_grasp)}};
    if (p.grasp.kind == GripperType::kSuction)
      pj["support_fraction"] = p.support_fraction, pj["flatness_mm"] = p.flatness_mm;
    else
      pj["width_mm"] = p.grasp.width_mm, pj["approach_turned_to_vertical"] = p.grasp.reaimed && p.grasp.approach_turn_rad == 0,
      pj["approach_turn_deg"] = p.grasp.approach_turn_rad * 180 / M_PI, pj["lift_mm"] = p.grasp.lift_mm,
      pj["jaw_shift_mm"] = p.grasp.jaw_shift_mm;
    picks.push_back(pj);
  }
  json rejected = json::array();
  for (const Rejection& x : r.rejected)
    rejected.push_back(json{{"instance", x.instance},
                            {"part", x.part},
                            {"model_index", x.model_index},
                            {"score", x.score},
                            {"occluded_fraction", x.occluded_fraction},
                            {"seen_through_fraction", x.seen_through_fraction},
                            {"occlusion_regions", RegionsToJson(x.occlusion_regions)},
                            {"layer", x.layer},
                            {"code", ToString(x.code)},
                            {"reason", x.reason},
                            {"grasps_tried", x.grasps_tried},
                            {"T_camera_object", PoseToJson(x.T_camera_object)}});
  json layers = json::array();
  for (const LayerStats& l : r.layers)
    layers.push_back(json{{"layer", l.layer},
                          {"min_depth_mm", l.min_depth_mm},
                          {"max_depth_mm", l.max_depth_mm},
                          {"widenings", l.widenings},
                          {"detections", l.detections},
                          {"best_score", l.best_score},
                          {"feasible_picks", l.feasible_picks},
                          {"detect_ms", l.detect_ms},
                          {"plan_ms", l.plan_ms}});
  json j{{"strategy", r.strategy},
         {"picks", picks},
         {"rejected", rejected},
         {"layers", layers},
         {"bin_detected", r.bin_detected},
         {"advice", json{{"action", ToString(r.advice.action)}, {"reason", r.advice.reason}}},
         {"depth_noise", json{{"sigma_mm", r.depth_noise_mm}, {"source", r.depth_noise_estimated ? "estimated" : "given"}}},
         {"warnings", r.warnings},
         {"timings_ms", json{{"bin", r.timings.bin_ms},
                             {"occlusion", r.timings.occlusion_ms},
                             {"grasps", r.timings.grasps_ms},
                             {"collision", r.timings.collision_ms},
                             {"rank", r.timings.rank_ms},
                             {"detect", r.timings.detect_ms},
                             {"total", r.timings.total_ms}}}};
  j["bin"] = r.bin ? BinToJson(*r.bin) : json(nullptr);
  if (!r.bins_in_view.empty()) {
    json bins = json::array();
    for (std::size_t k = 0; k < r.bins_in_view.size(); ++k) {
      json b = BinToJson(r.bins_in_view[k]);
      b["explained_fraction"] = k < r.bins_explained.size() ? r.bins_explained[k] : 0.0;
      bins.push_back(b);
    }
    j["bins_in_view"] = bins;
  }
  return j;
}

}  // namespace binpick::io

#include "model/grasps.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.hpp"
#include "core/parallel.hpp"
#include "model/point_index.hpp"

namespace binpick {
namespace {

using model_detail::PointIndex;

// Largest flat radius in {r, 1.5 r, 2 r} around sample i, or 0.
float FlatRadius(const GraspSurface& s, const PointIndex& index, const GraspConfig& c, const Vec3f& p, const Vec3f& n,
                 std::vector<std::uint32_t>& scratch) {
  const float r = float(c.cup_radius_mm);
  index.Radius(p, 2.0f * r, scratch);
  Vec3f t1 = (std::abs(n.z()) < 0.9f ? Vec3f::UnitZ() : Vec3f::UnitX()).cross(n).normalized();
  const Vec3f t2 = n.cross(t1);
  const float cos_dev = float(std::cos(c.max_normal_deviation_deg * M_PI / 180.0));
  float best = 0;
  for (float scale : {1.0f, 1.5f, 2.0f}) {
    const float rho = r * scale;
    unsigned inner = 0, outer = 0;  // bit masks of occupied polar cells
    bool flat = true;
    for (std::uint32_t k : scratch) {
      const Vec3f d = (*s.dense_positions)[k] - p;
      const float dist2 = d.squaredNorm();
      if (dist2 > rho * rho) continue;
      const Vec3f& nk = (*s.dense_normals)[k];
      if (nk.dot(n) < -0.5f) continue;  // the far side of a thin wall
      if (std::abs(d.dot(n)) > float(c.flat_tolerance_mm) || nk.dot(n) < cos_dev) {
        flat = false;
        break;
      }
      const float u = d.dot(t1), v = d.dot(t2);
      const float rad = std::sqrt(u * u + v * v);
      const double ang = std::atan2(v, u) + M_PI;  // [0, 2 pi]
      if (rad < 0.5f * rho)
        inner |= 1u << std::min(3, int(ang / (M_PI / 2)));
      else
        outer |= 1u << std::min(7, int(ang / (M_PI / 4)));
    }
    if (!flat || inner != 0xFu || outer != 0xFFu) break;
    best = rho;
  }
  return best;
}

std::vector<SuctionGrasp> SuctionGrasps(const GraspSurface& s, const PointIndex& index, const GraspConfig& c,
                                        int threads) {
  const PointCloud& samples = *s.samples;
  std::vector<SuctionGrasp> candidates(samples.size());
  ParallelFor(samples.size(), threads, [&](std::size_t i) {
    std::vector<std::uint32_t> scratch;
    const Vec3f& p = samples.positions[i];
    const Vec3f& n = samples.normals[i];
    const float flat = FlatRadius(s, index, c, p, n, scratch);
    if (flat <= 0) return;
    // Torque arm: distance from the centre of mass to the approach line.
    const Vec3d arm = s.centre - p.cast<double>();
    const double lever = (arm - arm.dot(n.cast<double>()) * n.cast<double>()).norm();
    SuctionGrasp g;
    g.position = p;
    g.approach = -n;
    g.flat_radius_mm = flat;
    g.quality = float(0.5 * flat / (2.0 * c.cup_radius_mm) + 0.5 * (1.0 - std::min(1.0, lever / (0.5 * s.diameter))));
    candidates[i] = g;
  }, 16);
  std::vector<std::uint32_t> order;
  for (std::uint32_t i = 0; i < candidates.size(); ++i)
    if (candidates[i].flat_radius_mm > 0) order.push_back(i);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return candidates[a].quality > candidates[b].quality; });
  std::vector<SuctionGrasp> kept;
  const float min_sep2 = float(c.cup_radius_mm * c.cup_radius_mm);
  for (std::uint32_t i : order) {
    if (kept.size() >= c.max_suction) break;
    const SuctionGrasp& g = candidates[i];
    if (std::any_of(kept.begin(), kept.end(), [&](const SuctionGrasp& k) {
          return (k.position - g.position).squaredNorm() < min_sep2 && k.approach.dot(g.approach) > 0.5f;
        }))
      continue;
    kept.push_back(g);
  }
  return kept;
}

// True when no sample lies within `radius` of the segment from `start` along `dir` (length `length`).
bool RayFree(const PointCloud& samples, const Vec3f& start, const Vec3f& dir, float length, float radius) {
  const float r2 = radius * radius;
  for (const Vec3f& q : samples.positions) {
    const Vec3f d = q - start;
    const float t = std::clamp(d.dot(dir), 0.0f, length);
    if ((d - t * dir).squaredNorm() < r2) return false;
  }
  return true;
}

std::vector<ParallelGrasp> ParallelGrasps(const GraspSurface& s, const GraspConfig& c, int threads) {
  const PointCloud& samples = *s.samples;
  const std::size_t n = samples.size();
  const float cos_anti = float(std::cos(c.antipodal_angle_deg * M_PI / 180.0));
  const float wmax = float(c.max_jaw_width_mm), wmin = float(c.min_jaw_width_mm);
  std::vector<std::vector<ParallelGrasp>> per_i(n);
  ParallelFor(n, threads, [&](std::size_t i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const Vec3f d = samples.positions[j] - samples.positions[i];
      const float w = d.norm();
      if (w < wmin || w > wmax) continue;
      const Vec3f axis = d / w;
      const float ai = -samples.normals[i].dot(axis), aj = samples.normals[j].dot(axis);
      if (ai < cos_anti || aj < cos_anti) continue;
      ParallelGrasp g;
      g.center = 0.5f * (samples.positions[i] + samples.positions[j]);
      g.closing_axis = axis;
      g.width_mm = w;
      const Vec3f to_centre = (s.centre.cast<float>() - g.center);
      Vec3f perp = to_centre - to_centre.dot(axis) * axis;
      if (perp.norm() < 1e-3f) perp = (std::abs(axis.z()) < 0.9f ? Vec3f::UnitZ() : Vec3f::UnitX()).cross(axis);
      g.approach = perp.normalized();  // from outside towards the centre of mass
      const float align = (std::min(ai, aj) - cos_anti) / std::max(1e-6f, 1.0f - cos_anti);
      const float offset = std::min(1.0f, to_centre.norm() / float(0.5 * s.diameter));
      g.quality = 0.4f * align + 0.3f * (1.0f - w / wmax) + 0.3f * (1.0f - offset);
      per_i[i].push_back(g);
    }
  }, 8);
  std::vector<ParallelGrasp> all;
  for (auto& v : per_i) all.insert(all.end(), v.begin(), v.end());
  std::stable_sort(all.begin(), all.end(), [](const ParallelGrasp& a, const ParallelGrasp& b) { return a.quality > b.quality; });
  std::vector<ParallelGrasp> kept;
  const float step = float(s.sampling_step);
  const float reach = float(0.25 * s.diameter);
  const float region = float(c.parallel_region_rel * s.diameter);
  for (const ParallelGrasp& g : all) {
    if (kept.size() >= c.max_parallel) break;
    if (std::any_of(kept.begin(), kept.end(), [&](const ParallelGrasp& k) {
          return (k.center - g.center).norm() < 2.0f * step && std::abs(k.closing_axis.dot(g.closing_axis)) > cos_anti;
        }))
      continue;
    const auto nearby = std::count_if(kept.begin(), kept.end(),
                                      [&](const ParallelGrasp& k) { return (k.center - g.center).norm() < region; });
    if (std::size_t(nearby) >= c.max_parallel_per_region) continue;
    const Vec3f pi = g.center - 0.5f * g.width_mm * g.closing_axis, pj = g.center + 0.5f * g.width_mm * g.closing_axis;
    if (!RayFree(samples, pi - step * g.closing_axis, -g.closing_axis, reach, 0.9f * step) ||
        !RayFree(samples, pj + step * g.closing_axis, g.closing_axis, reach, 0.9f * step))
      continue;
    kept.push_back(g);
  }
  return kept;
}

Vec3f ReadVec(const nlohmann::json& j, const std::string& where, const char* field, bool unit) {
  if (!j.contains(field)) throw InputError(where + ": missing \"" + field + "\"");
  const auto& a = j.at(field);
  if (!a.is_array() || a.size() != 3 || !a[0].is_number() || !a[1].is_number() || !a[2].is_number())
    throw InputError(where + ": \"" + field + "\" must be an array of 3 numbers");
  Vec3f v(a[0].get<float>(), a[1].get<float>(), a[2].get<float>());
  if (!v.allFinite()) throw InputError(where + ": \"" + field + "\" is not finite");
  if (unit) {
    if (v.norm() < 1e-6f) throw InputError(where + ": \"" + field + "\" must be a non-zero direction");
    v.normalize();
  }
  return v;
}

float ReadNumber(const nlohmann::json& j, const std::string& where, const char* field, float fallback, bool required) {
  if (!j.contains(field)) {
    if (required) throw InputError(where + ": missing \"" + field + "\"");
    return fallback;
  }
  if (!j.at(field).is_number()) throw InputError(where + ": \"" + field + "\" must be a number");
  const float v = j.at(field).get<float>();
  if (!std::isfinite(v) || v < 0) throw InputError(where + ": \"" + field + "\" must be a finite number >= 0");
  return v;
}

nlohmann::json Arr(const Vec3f& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

}  // namespace

Grasps GenerateGrasps(const GraspSurface& s, const GraspConfig& config, int threads) {
  Grasps out;
  if (!s.samples || !s.samples->HasNormals() || !s.dense_positions || !s.dense_normals || s.samples->empty()) return out;
  PointIndex index(*s.dense_positions);
  out.suction = SuctionGrasps(s, index, config, threads);
  out.parallel = ParallelGrasps(s, config, threads);
  return out;
}

Grasps ParseGraspsJson(std::string_view text, const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for a number that overflows
    throw InputError(source, std::string("not valid JSON (") + e.what() + "); YAML is not supported");
  }
  if (!j.is_object()) throw InputError(source, "expected a JSON object with \"suction\" and/or \"parallel\" arrays");
  Grasps g;
  g.user_defined = true;
  for (const auto& [key, value] : j.items())
    if (key != "suction" && key != "parallel")
      throw InputError(source, "unknown key \"" + key + "\" (expected \"suction\" or \"parallel\")");
  if (j.contains("suction")) {
    if (!j["suction"].is_array()) throw InputError(source, "\"suction\" must be an array");
    for (std::size_t i = 0; i < j["suction"].size(); ++i) {
      const auto& e = j["suction"][i];
      const std::string where = source + ": suction[" + std::to_string(i) + "]";
      if (!e.is_object()) throw InputError(where + ": must be an object");
      SuctionGrasp s;
      s.position = ReadVec(e, where, "position", false);
      s.approach = ReadVec(e, where, "approach", true);
      s.flat_radius_mm = ReadNumber(e, where, "flat_radius_mm", 0, false);
      s.quality = ReadNumber(e, where, "quality", 1, false);
      g.suction.push_back(s);
    }
  }
  if (j.contains("parallel")) {
    if (!j["parallel"].is_array()) throw InputError(source, "\"parallel\" must be an array");
    for (std::size_t i = 0; i < j["parallel"].size(); ++i) {
      const auto& e = j["parallel"][i];
      const std::string where = source + ": parallel[" + std::to_string(i) + "]";
      if (!e.is_object()) throw InputError(where + ": must be an object");
      ParallelGrasp p;
      p.center = ReadVec(e, where, "center", false);
      p.closing_axis = ReadVec(e, where, "closing_axis", true);
      p.approach = ReadVec(e, where, "approach", true);
      if (std::abs(p.approach.dot(p.closing_axis)) > 0.1f)
        throw InputError(where + ": \"approach\" must be perpendicular to \"closing_axis\"");
      p.width_mm = ReadNumber(e, where, "width_mm", 0, true);
      p.quality = ReadNumber(e, where, "quality", 1, false);
      g.parallel.push_back(p);
    }
  }
  return g;
}


nlohmann::json GraspsToJson(const Grasps& grasps) {
  nlohmann::json j;
  j["suction"] = nlohmann::json::array();
  for (const auto& s : grasps.suction)
    j["suction"].push_back({{"position", Arr(s.position)}, {"approach", Arr(s.approach)},
                            {"flat_radius_mm", s.flat_radius_mm}, {"quality", s.quality}});
  j["parallel"] = nlohmann::json::array();
  for (const auto& p : grasps.parallel)
    j["parallel"].push_back({{"center", Arr(p.center)}, {"closing_axis", Arr(p.closing_axis)},
                             {"approach", Arr(p.approach)}, {"width_mm", p.width_mm}, {"quality", p.quality}});
  return j;
}

}  // namespace binpick

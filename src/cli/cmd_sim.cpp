// `binpick sim`: simulated bins of parts written as a BOP dataset.
//   binpick sim --part bracket --count 30 --scenes 10 --camera kinect-640x480 --seed 1 --out DIR
//   binpick sim --part bracket:10 --part ring:10 --part my_part.ply:5 --out DIR
//   binpick sim --part rod --material metal --camera zivid-1944x1200 --out DIR
// A --part without ":COUNT" gets --count parts.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include "cli/command.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/merge.hpp"
#include "io/mesh_io.hpp"
#include "model/train.hpp"
#include "sim/dataset.hpp"
#include "sim/parts.hpp"

namespace binpick::cli {
namespace {

struct SimOptions {
  std::vector<std::string> parts;
  int count = 30;
  int scenes = 1;
  std::string camera = "kinect-640x480";
  std::string noise = "on";
  std::string material = "matte";
  double cad_mismatch_pct = 0;
  int bins = 1;
  bool surroundings = false;
  bool realism = false;
  std::string bin = "400x300x200";
  double wall_mm = sim::BinGeometry{}.wall_thickness_mm;
  double distance_mm = 0;
  bool vary_distance = false;
  bool vary_lighting = false;
  double tilt_deg = 0;
  double offset_mm = 0;
  std::string out;
  std::string shard;  // "I/N"
  bool overwrite = false;
};

// "NAME", "NAME:COUNT", "FILE", "FILE:COUNT".
// A mesh's symmetries for models_info.json, measured as `binpick train`
// measures them (its default configuration), so that the BOP metrics treat
// the part as its model will.
sim::PartSymmetries MeasuredSymmetries(const TriangleMesh& mesh, const std::string& name, int threads) {
  TrainConfig config;
  config.threads = threads;
  const PartModel model = TrainFromMesh(mesh, config, name);
  sim::PartSymmetries out;
  out.discrete = model.symmetries.discrete;
  for (const ContinuousSymmetry& c : model.symmetries.continuous) out.continuous.push_back({c.axis, c.offset});
  LogInfo(name + ": symmetries measured as `binpick train` does: " + std::to_string(out.discrete.size()) +
          " discrete, " + std::to_string(out.continuous.size()) + " continuous axis/axes (written to models_info.json)");
  return out;
}

sim::PartCount ParsePart(const std::string& spec, int default_count, int threads) {
  std::string name = spec;
  int count = default_count;
  const auto colon = spec.rfind(':');
  if (colon != std::string::npos && colon + 1 < spec.size() && spec.find_first_not_of("0123456789", colon + 1) == std::string::npos) {
    name = spec.substr(0, colon);
    count = std::stoi(spec.substr(colon + 1));
  }
  if (name.empty()) throw UsageError("--part '" + spec + "': no part name");
  if (sim::IsBuiltinPart(name)) return {sim::BuiltinSimPart(name), count};
  const std::string ext = io::LowerExtension(name);
  if (ext != "ply" && ext != "stl" && ext != "obj") sim::MakeBuiltinPart(name);  // throws: unknown part, lists the known ones
  std::string warning;
  const TriangleMesh mesh = io::ReadMesh(name);
  sim::SimPartType t = sim::MeshSimPart(mesh, name, &warning);
  if (!warning.empty()) LogWarn(warning);
  t.measured_symmetries = MeasuredSymmetries(mesh, name, threads);
  return {t, count};
}

Vec3d ParseBin(const std::string& s) {
  double x = 0, y = 0, z = 0;
  char a = 0, b = 0;
  std::istringstream in(s);
  if (!(in >> x >> a >> y >> b >> z) || a != 'x' || b != 'x' || !(x > 0 && y > 0 && z > 0) || !in.eof())
    throw UsageError("--bin '" + s + "': expected the inner size as XxYxZ in mm, e.g. 400x300x200");
  return {x, y, z};
}

const Registrar kSim{"sim", "Simulate bins of parts and write a BOP dataset", [](CLI::App& app, const GlobalOptions& g) -> Action {
  auto o = std::make_shared<SimOptions>();
  app.add_option("--part", o->parts, "Part: built-in name or mesh file (mm), optionally NAME:COUNT; repeat for a mix")->required();
  app.add_option("--count", o->count, "Parts per --part given without a count")->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--scenes", o->scenes, "Number of scenes (one image each)")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--camera", o->camera, "Camera preset: kinect-640x480, ensenso-n35-1280x1024, zivid2-m70 (alias zivid-1944x1200), photoneo-phoxi-m, realsense-d415")->capture_default_str();
  app.add_option("--noise", o->noise, "'on' (the preset's sensor noise) or 'none' (clean depth)")->check(CLI::IsMember({"on", "none"}))->capture_default_str();
  app.add_option("--material", o->material, "The parts' material as the depth sensor sees it: matte, plastic (subsurface blur), metal (highlight and grazing dropouts, interreflections beside the parts)")->check(CLI::IsMember({"matte", "plastic", "metal"}))->capture_default_str();
  app.add_option("--cad-mismatch", o->cad_mismatch_pct, "Real parts off their CAD: each part type is made per scene at a scale within +/- this many percent, with a waviness of a quarter of that percent of its radius per wave and a boss or dent of 1-2 x that percent of its radius; models/ keeps the CAD as given")->check(CLI::Range(0.0, 49.0));
  app.add_option("--bins", o->bins, "Bins side by side in a rack sharing their walls; the parts lie in one drawn per scene, the camera above it, distractor parts in the others")->check(CLI::Range(1, 9))->capture_default_str();
  app.add_flag("--surroundings", o->surroundings, "A table under the bins, a wall behind them and distractor parts on the table");
  app.add_option("--bin", o->bin, "Bin inner size XxYxZ in mm")->capture_default_str();
  app.add_option("--wall-mm", o->wall_mm, "Bin wall thickness, mm")->check(CLI::PositiveNumber)->capture_default_str();
  auto* distance = app.add_option("--distance-mm", o->distance_mm, "Camera height above the floor, mm (0 = the preset's)")->check(CLI::NonNegativeNumber);
  app.add_flag("--vary-distance", o->vary_distance, "Draw the camera height per scene within the preset's mounting range (raised where the bin would not fit the image)")->excludes(distance);
  app.add_flag("--vary-lighting", o->vary_lighting, "Light the gray image by a lamp drawn per scene (direction, intensity, ambient) instead of a light at the camera; the depth is not touched");
  app.add_option("--camera-tilt-deg,--tilt-deg", o->tilt_deg, "Random camera tilt (the optical axis off the vertical) up to this angle, degrees")->check(CLI::Range(0.0, 79.0));
  app.add_option("--camera-offset-mm", o->offset_mm, "Random sideways camera offset (the bin off the image centre) up to this, mm")->check(CLI::NonNegativeNumber);
  app.add_option("--out", o->out, "Output dataset folder")->required();
  app.add_flag("--overwrite", o->overwrite, "Replace a dataset already in --out");
  app.add_option("--shard", o->shard, "Write only scenes I, I+N, ... of --scenes (shard I of N), each as the whole run writes it; `binpick merge` joins the folders");
  app.add_flag("--realism", o->realism, "Every hardship of a real cell at once, each unless given: --camera-tilt-deg 20 --camera-offset-mm 50 --bins 3 --surroundings --material metal --cad-mismatch 2 --vary-distance --vary-lighting");
  return [o, &g, &app]() -> int {
    if (o->realism) {
      // What a real cell shows (issue 35): each only where the user gave no value of their own.
      const auto unless_given = [&](const char* name, auto& field, auto value) {
        if (app.count(name) == 0) field = value;
      };
      unless_given("--camera-tilt-deg", o->tilt_deg, 20.0);
      unless_given("--camera-offset-mm", o->offset_mm, 50.0);
      unless_given("--bins", o->bins, 3);
      unless_given("--material", o->material, std::string("metal"));
      unless_given("--cad-mismatch", o->cad_mismatch_pct, 2.0);
      if (app.count("--distance-mm") == 0) o->vary_distance = true;
      o->vary_lighting = true;
      o->surroundings = true;
    }
    sim::DatasetConfig c;
    c.sim.bin.inner_size_mm = ParseBin(o->bin);
    c.sim.bin.wall_thickness_mm = o->wall_mm;
    for (const std::string& p : o->parts) c.sim.parts.push_back(ParsePart(p, o->count, g.threads));
    c.sim.seed = g.seed;
    c.camera = o->camera;
    sim::FindCameraPreset(c.camera);  // fail before simulating
    c.noise = o->noise != "none";
    c.material = sim::ParseMaterial(o->material);
    c.cad_mismatch_pct = o->cad_mismatch_pct;
    c.bins = o->bins;
    c.surroundings = o->surroundings;
    c.camera_distance_mm = o->distance_mm;
    c.vary_distance = o->vary_distance;
    c.vary_lighting = o->vary_lighting;
    c.max_tilt_deg = o->tilt_deg;
    c.max_offset_mm = o->offset_mm;
    c.scenes = o->scenes;
    if (!o->shard.empty()) c.shard = ParseShard(o->shard);
    c.overwrite = o->overwrite;
    c.threads = g.threads;
    ProgressBar bar("sim");
    const sim::DatasetSummary s = sim::WriteBopDataset(c, o->out, bar.AsCallback());
    if (!o->shard.empty())  // what `binpick merge` checks the shards by
      io::WriteFileAtomic((std::filesystem::path(o->out) / io::kShardTagFile).string(),
                          io::ShardTagJson({c.shard, RunSignature(g)}).dump(2) + "\n");
    nlohmann::json parts = nlohmann::json::array();
    for (const sim::PartCount& pc : c.sim.parts)
      parts.push_back({{"name", pc.type.name},
                       {"symmetries", sim::KnownSymmetries(pc.type) ? "built-in (exact by construction)"
                                      : pc.type.measured_symmetries ? "measured as binpick train does"
                                                                    : "none"}});
    nlohmann::json j = {{"root", s.root}, {"parts", parts}, {"scenes", nlohmann::json::array()}};
    for (const auto& sc : s.scenes) {
      nlohmann::json made = nlohmann::json::array();
      for (const sim::CadMismatch& m : sc.part_mismatch) {
        double waves = 0;
        for (const sim::SurfaceWave& w : m.waves) waves += w.displacement.norm();
        nlohmann::json details = nlohmann::json::array();
        for (const sim::SurfaceDetail& d : m.details)
          details.push_back({{"centre_mm", {d.centre.x(), d.centre.y(), d.centre.z()}}, {"radius_mm", d.radius_mm}, {"height_mm", d.height_mm}});
        made.push_back({{"scale", m.scale}, {"waviness_mm", waves}, {"details", details}});
      }
      j["scenes"].push_back({{"scene_id", sc.scene_id}, {"requested", sc.requested}, {"settled", sc.settled},
                             {"removed_outside", sc.removed_outside}, {"at_rest", sc.at_rest}, {"max_penetration_mm", sc.max_penetration_mm},
                             {"part_scale", sc.part_scale}, {"part_mismatch", made}, {"camera_distance_mm", sc.camera_distance_mm}});
      if (sc.removed_outside > 0)
        LogWarn("scene " + std::to_string(sc.scene_id) + ": more parts than fit: " + std::to_string(sc.settled) + " of " +
                std::to_string(sc.requested) + " settled inside the bin, " + std::to_string(sc.removed_outside) + " fell outside and were removed");
      if (!sc.at_rest) LogWarn("scene " + std::to_string(sc.scene_id) + ": the pile had not come fully to rest at the time cap");
    }
    if (g.json) PrintJson(j);
    else LogInfo("wrote " + std::to_string(s.scenes.size()) + " scenes to " + s.root);
    return kExitOk;
  };
}};

}  // namespace
}  // namespace binpick::cli

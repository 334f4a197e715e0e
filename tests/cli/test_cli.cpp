// End-to-end checks of the command-line adapter: exit codes, error messages,
// --json output, and the train/info/sim/parts round trips.
#include <gtest/gtest.h>

#include "io/image_io.hpp"
#include "io/mesh_io.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli/cli_runner.hpp"

using binpick::test::RunCli;
using binpick::test::TempDir;
using nlohmann::json;

TEST(Cli, VersionAndHelp) {
  const auto v = RunCli("--version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_NE(v.out.find("binpick "), std::string::npos) << v.out;
  const auto h = RunCli("--help");
  EXPECT_EQ(h.exit_code, 0);
  for (const char* sub : {"info", "train", "sim", "parts", "demo"})
    EXPECT_NE(h.out.find(sub), std::string::npos) << sub << " missing from --help";
  for (const char* sub : {"info", "train", "sim", "parts", "eval"}) {
    const auto s = RunCli(std::string(sub) + " --help");
    EXPECT_EQ(s.exit_code, 0) << sub;
    EXPECT_NE(s.out.find("Usage"), std::string::npos) << sub;
  }
}

TEST(Cli, UsageErrorsExitTwo) {
  EXPECT_EQ(RunCli("no-such-command").exit_code, 2);
  EXPECT_EQ(RunCli("").exit_code, 2);
  EXPECT_EQ(RunCli("info --no-such-flag x").exit_code, 2);
  EXPECT_EQ(RunCli("--log-level shouting info x").exit_code, 2);
  const auto r = RunCli("parts export no-such-part /tmp/x.ply");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no-such-part"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("bracket"), std::string::npos) << "the known parts should be listed: " << r.err;
}

// A given bin and no bin exclude each other; --no-bin is listed.
TEST(Cli, PickTakesABinOrNone) {
  EXPECT_EQ(RunCli("pick --bin b.json --no-bin --model m.bpm --depth d.png --K 1,1,1,1 --out p.json").exit_code, 2);
  const auto h = RunCli("pick --help");
  EXPECT_NE(h.out.find("--no-bin"), std::string::npos) << h.out;
}

TEST(Cli, BadInputExitsThreeAndNamesTheFile) {
  TempDir tmp;
  const auto missing = RunCli("info " + tmp / "missing.ply");
  EXPECT_EQ(missing.exit_code, 3);
  EXPECT_NE(missing.err.find("missing.ply"), std::string::npos) << missing.err;
  {
    std::ofstream(tmp / "junk.ply") << "this is not a ply file\n";
  }
  const auto junk = RunCli("info " + tmp / "junk.ply");
  EXPECT_EQ(junk.exit_code, 3);
  EXPECT_NE(junk.err.find("junk.ply"), std::string::npos) << junk.err;
}

TEST(Cli, PartsListAndExportRoundTripThroughInfo) {
  const auto list = RunCli("parts list");
  ASSERT_EQ(list.exit_code, 0) << list.err;
  for (const char* p : {"bracket", "tee", "ring", "card", "rod", "disc"})
    EXPECT_NE(list.out.find(p), std::string::npos) << p;
  TempDir tmp;
  const auto exp = RunCli("parts export ring " + tmp / "ring.ply");
  ASSERT_EQ(exp.exit_code, 0) << exp.err;
  const auto info = RunCli("--json info " + tmp / "ring.ply");
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const json j = json::parse(info.out);
  EXPECT_TRUE(j.dump().find("\"closed\":true") != std::string::npos) << j.dump();
}

TEST(Cli, TrainThenInfoShowsTheSameModel) {
  TempDir tmp;
  const auto train = RunCli("--json --threads 2 train ring --out " + tmp / "ring.bpm");
  ASSERT_EQ(train.exit_code, 0) << train.err;
  const json jt = json::parse(train.out);
  const auto info = RunCli("--json info " + tmp / "ring.bpm");
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const json ji = json::parse(info.out);
  ASSERT_TRUE(jt.contains("points")) << jt.dump();
  EXPECT_EQ(jt["points"], ji["points"]);
  // A flat ring is continuously symmetric about its axis.
  EXPECT_NE(ji.dump().find("continuous"), std::string::npos) << ji.dump();
  // By default its point pairs have one reference per orbit of that symmetry;
  // with --orbit-references none every sample is one.
  const auto every = RunCli("--json --threads 2 train ring --orbit-references none --out " + tmp / "every.bpm");
  ASSERT_EQ(every.exit_code, 0) << every.err;
  const json je = json::parse(every.out);
  EXPECT_EQ(je["points"], jt["points"]);
  EXPECT_LT(10 * jt["ppf_references"].get<int>(), je["ppf_references"].get<int>()) << jt.dump() << je.dump();
  EXPECT_EQ(RunCli("train ring --orbit-references sideways --out " + tmp / "x.bpm").exit_code, 2);

  // A corrupt model file is bad input, named in the message.
  {
    std::ofstream(tmp / "bad.bpm") << "BPMODEL garbage";
  }
  const auto bad = RunCli("info " + tmp / "bad.bpm");
  EXPECT_EQ(bad.exit_code, 3);
  EXPECT_NE(bad.err.find("bad.bpm"), std::string::npos) << bad.err;
}

// A built-in part trains with its exact symmetries (the tee's half turn, which
// detection misses on the mesh); a mesh file with those a models_info.json
// entry declares.
// A folder named like a built-in part (a dataset written to ./ring) does not
// hide the part; any other folder is named as one in the error.
TEST(Cli, TrainTakesABuiltInPartWhateverFolderBearsItsName) {
  TempDir tmp;
  std::filesystem::create_directories(tmp.path / "ring");
  const std::filesystem::path here = std::filesystem::current_path();
  std::filesystem::current_path(tmp.path);
  const auto train = RunCli("--threads 2 train ring --out ring.bpm");
  const auto folder = RunCli("train ring/ --out x.bpm");
  std::filesystem::current_path(here);
  EXPECT_EQ(train.exit_code, 0) << train.err;
  EXPECT_TRUE(std::filesystem::exists(tmp.path / "ring.bpm"));
  EXPECT_EQ(folder.exit_code, 3);
  EXPECT_NE(folder.err.find("is a folder"), std::string::npos) << folder.err;
}

TEST(Cli, TrainTakesDeclaredSymmetries) {
  TempDir tmp;
  const auto builtin = RunCli("--json --threads 2 train tee --out " + tmp / "tee.bpm");
  ASSERT_EQ(builtin.exit_code, 0) << builtin.err;
  EXPECT_EQ(json::parse(builtin.out)["symmetries"]["discrete"], 1) << builtin.out;

  ASSERT_EQ(RunCli("parts export tee " + tmp / "tee.ply").exit_code, 0);
  {
    std::ofstream(tmp / "models_info.json")
        << R"({"1": {"diameter": 64.1, "min_x": -30, "min_y": -12, "min_z": -12, "size_x": 60, "size_y": 24, "size_z": 48,)"
        << R"( "symmetries_discrete": [[-1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]]},)"
        << R"( "2": {"diameter": 64.1, "min_x": -30, "min_y": -12, "min_z": -12, "size_x": 60, "size_y": 24, "size_z": 48}})";
  }
  const std::string train = "--json --threads 2 train " + tmp / "tee.ply" + " --out " + tmp / "t.bpm";
  const auto detected = RunCli(train);
  ASSERT_EQ(detected.exit_code, 0) << detected.err;
  EXPECT_EQ(json::parse(detected.out)["symmetries"]["discrete"], 0) << detected.out;
  const auto one = RunCli(train + " --symmetries " + tmp / "models_info.json" + " --obj-id 1");
  ASSERT_EQ(one.exit_code, 0) << one.err;
  EXPECT_EQ(json::parse(one.out)["symmetries"]["discrete"], 1) << one.out;
  EXPECT_EQ(one.err.find("does not map"), std::string::npos) << one.err;  // the half turn fits
  const auto none = RunCli(train + " --symmetries " + tmp / "models_info.json" + " --obj-id 2");
  ASSERT_EQ(none.exit_code, 0) << none.err;
  EXPECT_EQ(json::parse(none.out)["symmetries"]["discrete"], 0) << none.out;

  const auto which = RunCli(train + " --symmetries " + tmp / "models_info.json");
  EXPECT_EQ(which.exit_code, 2);
  EXPECT_NE(which.err.find("--obj-id"), std::string::npos) << which.err;
  const auto missing = RunCli(train + " --symmetries " + tmp / "models_info.json" + " --obj-id 7");
  EXPECT_EQ(missing.exit_code, 3);
  EXPECT_NE(missing.err.find("has no object 7"), std::string::npos) << missing.err;
}

TEST(Cli, SimWritesADatasetAndRefusesToOverwriteIt) {
  TempDir tmp;
  const std::string out = tmp / "ds";
  const std::string args = "--seed 3 sim --part ring --count 3 --scenes 1 --camera kinect-640x480 --out " + out;
  const auto first = RunCli(args);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  EXPECT_TRUE(std::filesystem::exists(out + "/camera.json"));
  EXPECT_TRUE(std::filesystem::exists(out + "/test/000000/scene_gt.json"));
  const auto again = RunCli(args);
  EXPECT_EQ(again.exit_code, 3);
  EXPECT_NE(again.err.find("--overwrite"), std::string::npos) << again.err;
  const auto info = RunCli("info " + out);
  EXPECT_EQ(info.exit_code, 0) << info.err;
}

// --realism turns on every hardship at once, each unless given: the CAD
// mismatch (2 %) shows in the scenes' part_scale, and an explicit
// --cad-mismatch 0 keeps the parts at their CAD size.
TEST(Cli, SimRealismSetsEachHardshipUnlessGiven) {
  TempDir tmp;
  const auto real = RunCli("--json --seed 3 sim --part ring --count 3 --scenes 1 --realism --out " + tmp / "a");
  ASSERT_EQ(real.exit_code, 0) << real.err;
  const json j = json::parse(real.out);
  const double scale = j.at("scenes").at(0).at("part_scale").at(0).get<double>();
  EXPECT_NE(scale, 1.0);
  EXPECT_LE(std::abs(scale - 1.0), 0.02);
  EXPECT_NE(j.at("scenes").at(0).at("camera_distance_mm").get<double>(), 1000.0);  // the Kinect's mount varied
  const auto exact = RunCli("--json --seed 3 sim --part ring --count 3 --scenes 1 --realism --cad-mismatch 0 --out " + tmp / "b");
  ASSERT_EQ(exact.exit_code, 0) << exact.err;
  EXPECT_EQ(json::parse(exact.out).at("scenes").at(0).at("part_scale").at(0).get<double>(), 1.0);
}

// `bin detect --model`: in a rack of three bins the one holding the parts is
// written, as `pick` chooses it (the camera looks into the parts' bin, whose
// floor centre is the world origin of scene_camera.json).
TEST(Cli, BinDetectWithAModelWritesTheBinHoldingTheParts) {
  TempDir tmp;
  const std::string ds = tmp / "ds";
  ASSERT_EQ(RunCli("--seed 21 sim --part tee --count 6 --scenes 1 --bins 3 --bin 200x300x120 --out " + ds).exit_code, 0);
  ASSERT_EQ(RunCli("train tee --out " + tmp / "tee.bpm").exit_code, 0);
  const auto r = RunCli("bin detect --depth " + ds + "/test/000000/depth/000000.png --depth-scale 0.1 --K 585.6,585.6,319.5,239.5 --model " +
                        tmp / "tee.bpm" + " --out " + tmp / "bin.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find(" bins in view: bin "), std::string::npos) << r.err;  // the third may lie beyond the image edge
  std::ifstream cam_in(ds + "/test/000000/scene_camera.json"), bin_in(tmp / "bin.json");
  const json cam = json::parse(cam_in), bin = json::parse(bin_in);
  const auto t_world = cam.at("0").at("cam_t_w2c");  // the parts' bin floor centre, camera frame
  const auto t_bin = bin.at("T_camera_bin").at("t");
  double d2 = 0;
  for (int i = 0; i < 3; ++i) d2 += std::pow(t_world.at(i).get<double>() - t_bin.at(i).get<double>(), 2);
  EXPECT_LT(std::sqrt(d2), 15.0) << r.err;
}

// The BOP mode applies --min-depth-mm / --max-depth-mm (and --bin) to every
// image, as the single-image mode does: a band beyond the whole simulated bin
// (floor at 1000 mm) leaves no depth, a clear error naming the image; a band
// around it detects as usual.
TEST(Cli, DetectBopModeAppliesTheDepthBand) {
  TempDir tmp;
  const std::string ds = tmp / "ds";
  const auto sim = RunCli("--seed 3 sim --part ring --count 3 --scenes 1 --camera kinect-640x480 --out " + ds);
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const auto none = RunCli("detect --bop " + ds + " --min-depth-mm 1100 --out " + (tmp / "none.csv"));
  EXPECT_EQ(none.exit_code, 3) << none.err;
  EXPECT_NE(none.err.find("region of interest"), std::string::npos) << none.err;
  EXPECT_NE(none.err.find("000000.png"), std::string::npos) << none.err;
  EXPECT_FALSE(std::filesystem::exists(tmp / "none.csv"));
  const auto band = RunCli("detect --bop " + ds + " --min-depth-mm 500 --max-depth-mm 1100 --out " + (tmp / "band.csv"));
  EXPECT_EQ(band.exit_code, 0) << band.err;
  EXPECT_TRUE(std::filesystem::exists(tmp / "band.csv"));
}

// The BOP mode trains with the symmetries models_info.json lists (the
// simulator writes a built-in part's exact ones), and retrains a cached model
// whose symmetries differ.
TEST(Cli, DetectBopModeUsesTheDatasetsSymmetries) {
  TempDir tmp;
  const std::string ds = tmp / "ds";
  ASSERT_EQ(RunCli("--seed 3 sim --part tee --count 2 --scenes 1 --camera kinect-640x480 --out " + ds).exit_code, 0);
  const std::string detect = "--threads 2 detect --bop " + ds + " --out " + (tmp / "r.csv");
  std::string cached;  // r.models/obj_000001-<hash of the mesh>.bpm
  auto discrete = [&] {
    const auto info = RunCli("--json info " + cached);
    EXPECT_EQ(info.exit_code, 0) << info.err;
    return json::parse(info.out)["symmetries"]["discrete"];
  };
  const auto first = RunCli(detect);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  for (const auto& e : std::filesystem::directory_iterator(tmp.path / "r.models"))
    if (e.path().filename().string().rfind("obj_000001-", 0) == 0) cached = e.path().string();
  ASSERT_FALSE(cached.empty()) << "no cached model in r.models";
  EXPECT_EQ(discrete(), 1);  // the tee's half turn, which detection from the mesh misses
  // A stale cache (trained without the declared symmetry) is replaced.
  ASSERT_EQ(RunCli("--threads 2 train " + ds + "/models/obj_000001.ply --out " + cached).exit_code, 0);
  EXPECT_EQ(discrete(), 0);
  const auto again = RunCli("--log-level info " + detect);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.err.find("symmetries differ"), std::string::npos) << again.err;
  EXPECT_EQ(discrete(), 1);
}

namespace binpick::test {
namespace {

// A bin taught once: `bin detect` writes the simulated bin (floor 1000 mm
// from the camera, 400 x 300 x 200 mm inside by default), and detect and pick
// read the same file; --roi restricts both and is checked against the image.
TEST(Cli, BinDetectWritesTheBinThatDetectAndPickRead) {
  TempDir tmp;
  const std::string ds = tmp / "ds";
  ASSERT_EQ(RunCli("--seed 5 sim --part ring --count 4 --scenes 1 --camera kinect-640x480 --out " + ds).exit_code, 0);
  const std::string depth = ds + "/test/000000/depth/000000.png";
  const std::string K = "--K 585.6,585.6,319.5,239.5 --depth-scale 0.1";
  const std::string bin = tmp / "bin.json";
  const auto found = RunCli("bin detect --depth " + depth + " " + K + " --out " + bin);
  ASSERT_EQ(found.exit_code, 0) << found.err;
  std::ifstream in(bin);
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_TRUE(j.contains("T_camera_bin"));
  EXPECT_NEAR(j["T_camera_bin"]["t"][2].get<double>(), 1000.0, 10.0);  // Kinect noise: 2 mm sigma, 2.85 mm disparity steps
  const std::string model = tmp / "ring.bpm";
  ASSERT_EQ(RunCli("train ring --out " + model).exit_code, 0);
  const auto det = RunCli("detect --model " + model + " --depth " + depth + " " + K + " --bin " + bin + " --out " + (tmp / "d.json"));
  EXPECT_EQ(det.exit_code, 0) << det.err;
  // Without --bin, detect finds the same bin itself; --no-bin searches the whole image.
  ASSERT_EQ(RunCli("detect --model " + model + " --depth " + depth + " " + K + " --out " + (tmp / "e.json")).exit_code, 0);
  ASSERT_EQ(RunCli("detect --model " + model + " --depth " + depth + " " + K + " --no-bin --out " + (tmp / "f.json")).exit_code, 0);
  for (const auto& [file, source] : std::vector<std::pair<std::string, std::string>>{{"d.json", "given"}, {"e.json", "detected"}, {"f.json", "none"}}) {
    std::ifstream f(tmp / file);
    const nlohmann::json r = nlohmann::json::parse(f);
    EXPECT_EQ(r["bin_source"], source) << file;
    if (source == "none") {
      EXPECT_TRUE(r["bin"].is_null()) << file;
      continue;
    }
    ASSERT_TRUE(r["bin"].contains("T_camera_bin")) << file;
    EXPECT_NEAR(r["bin"]["T_camera_bin"]["t"][2].get<double>(), j["T_camera_bin"]["t"][2].get<double>(), 1e-6) << file;
    EXPECT_GE(r["instances"].size(), 1u) << file;
  }
  EXPECT_NE(RunCli("detect --model " + model + " --depth " + depth + " " + K + " --no-bin --bin " + bin + " --out " + (tmp / "g.json")).exit_code, 0);
  const auto pick = RunCli("pick --model " + model + " --depth " + depth + " " + K + " --bin " + bin + " --roi 100,60,440,360 --out " + (tmp / "p.json"));
  EXPECT_EQ(pick.exit_code, 0) << pick.err;
  const auto bad = RunCli("pick --model " + model + " --depth " + depth + " " + K + " --roi 600,400,100,100 --out " + (tmp / "q.json"));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--roi"), std::string::npos) << bad.err;
  // A frame without a bin: a clear error, nothing written.
  const std::string flat = tmp / "flat.png";
  ASSERT_EQ(RunCli("bin detect --depth " + depth + " " + K + " --roi 0,0,40,40 --out " + flat + ".json").exit_code, 3);
  EXPECT_FALSE(std::filesystem::exists(flat + ".json"));
}

// Overlays a person can judge: contours over the camera's own image. The
// simulated gray image is the background of pick's and detect's overlays
// (70 % bright, so the contours stand out); an image of another size is a
// clear error naming it, before anything is written; --rgb alone is a usage error.
TEST(Cli, OverlaysAreDrawnOverTheGivenImage) {
  TempDir tmp;
  const std::string ds = tmp / "ds";
  ASSERT_EQ(RunCli("--seed 6 sim --part ring --count 3 --scenes 1 --camera kinect-640x480 --out " + ds).exit_code, 0);
  const std::string depth = ds + "/test/000000/depth/000000.png", gray = ds + "/test/000000/gray/000000.png";
  const std::string K = "--K 585.6,585.6,319.5,239.5 --depth-scale 0.1";
  const std::string model = tmp / "ring.bpm";
  ASSERT_EQ(RunCli("train ring --out " + model).exit_code, 0);
  const RgbImage g = io::ReadRgbImage(gray);
  for (const std::string cmd : {"pick", "detect"}) {
    const std::string ov = tmp / (cmd + ".png"), out = tmp / (cmd + ".json");
    const auto r = RunCli(cmd + " --model " + model + " --depth " + depth + " " + K + " --rgb " + gray + " --overlay " + ov +
                          " --out " + out);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const RgbImage o = io::ReadRgbImage(ov);
    ASSERT_EQ(o.width, g.width);
    ASSERT_EQ(o.height, g.height);
    // The top-left corner lies outside the bin, far from any contour.
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(o.data[std::size_t(i)], 0.7 * g.data[std::size_t(i)], 1.0) << cmd;
    // A background of another size.
    const std::string small = tmp / "small.png";
    io::WriteGrayPng(small, GrayImage(64, 48, 128));
    const std::string out2 = tmp / (cmd + "2.json");
    const auto bad = RunCli(cmd + " --model " + model + " --depth " + depth + " " + K + " --rgb " + small + " --overlay " +
                            (tmp / "x.png") + " --out " + out2);
    EXPECT_EQ(bad.exit_code, 3) << bad.err;
    EXPECT_NE(bad.err.find("small.png"), std::string::npos) << bad.err;
    EXPECT_FALSE(std::filesystem::exists(out2));
    EXPECT_EQ(RunCli(cmd + " --model " + model + " --depth " + depth + " " + K + " --rgb " + gray + " --out " + out2).exit_code, 2);
  }
}

}  // namespace
}  // namespace binpick::test

namespace {

// Every file under `a` and `b`, byte for byte; the first difference, or "".
std::string FirstDifference(const std::filesystem::path& a, const std::filesystem::path& b) {
  namespace fs = std::filesystem;
  std::vector<fs::path> fa, fb;
  for (const auto& e : fs::recursive_directory_iterator(a))
    if (e.is_regular_file()) fa.push_back(fs::relative(e.path(), a));
  for (const auto& e : fs::recursive_directory_iterator(b))
    if (e.is_regular_file()) fb.push_back(fs::relative(e.path(), b));
  std::sort(fa.begin(), fa.end());
  std::sort(fb.begin(), fb.end());
  if (fa != fb) return "the file lists differ (" + std::to_string(fa.size()) + " vs " + std::to_string(fb.size()) + ")";
  const auto bytes = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  for (const fs::path& f : fa)
    if (bytes(a / f) != bytes(b / f)) return f.string();
  return "";
}

// A JSON document without its wall-clock fields (*_ms, *_time): what two runs
// of one command share.
json WithoutTimes(const json& j) {
  if (j.is_object()) {
    json out = json::object();
    for (const auto& [k, v] : j.items()) {
      const bool timed = (k.size() > 3 && k.compare(k.size() - 3, 3, "_ms") == 0) ||
                         (k.size() > 5 && k.compare(k.size() - 5, 5, "_time") == 0);
      if (!timed) out[k] = WithoutTimes(v);
    }
    return out;
  }
  if (j.is_array()) {
    json out = json::array();
    for (const auto& v : j) out.push_back(WithoutTimes(v));
    return out;
  }
  return j;
}

json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}

// The rows of a BOP results CSV without the time column.
std::string WithoutTimeColumn(const std::string& path) {
  std::ifstream in(path);
  std::string line, out;
  while (std::getline(in, line)) out += line.substr(0, line.rfind(',')) + "\n";
  return out;
}

}  // namespace

// `sim --shard I/N` writes scenes I, I+N, ... each as the whole run writes
// it; `merge` joins the folders into the whole run's dataset, byte for byte.
TEST(Cli, ShardedSimMergesToTheWholeRunByteForByte) {
  TempDir tmp;
  const std::string run = "--seed 5 sim --part ring --count 3 --scenes 3 --out ";
  ASSERT_EQ(RunCli(run + tmp / "whole").exit_code, 0);
  for (int i = 0; i < 2; ++i) {
    const auto r = RunCli(run + tmp / ("s" + std::to_string(i)) + " --shard " + std::to_string(i) + "/2");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(tmp / "s0/test/000001"));  // scene 1 is shard 1's
  const auto m = RunCli("merge " + tmp / "merged" + " " + tmp / "s1" + " " + tmp / "s0");
  ASSERT_EQ(m.exit_code, 0) << m.err;
  EXPECT_EQ(FirstDifference(tmp / "whole", tmp / "merged"), "");
  // Nothing is overwritten without --overwrite.
  EXPECT_EQ(RunCli("merge " + tmp / "merged" + " " + tmp / "s0" + " " + tmp / "s1").exit_code, 3);
}

// merge joins only the shards of one run, each once, all of them.
TEST(Cli, MergeRefusesShardsOfAnotherRunOrAMissingShard) {
  TempDir tmp;
  const std::string run = "sim --part ring --count 2 --scenes 2 --out ";
  ASSERT_EQ(RunCli("--seed 5 " + run + tmp / "a0" + " --shard 0/2").exit_code, 0);
  ASSERT_EQ(RunCli("--seed 5 " + run + tmp / "a1" + " --shard 1/2").exit_code, 0);
  ASSERT_EQ(RunCli("--seed 6 " + run + tmp / "b1" + " --shard 1/2").exit_code, 0);
  const auto other = RunCli("merge " + tmp / "m" + " " + tmp / "a0" + " " + tmp / "b1");
  EXPECT_EQ(other.exit_code, 3);
  EXPECT_NE(other.err.find("another run"), std::string::npos) << other.err;
  const auto missing = RunCli("merge " + tmp / "m" + " " + tmp / "a0");
  EXPECT_EQ(missing.exit_code, 3);
  EXPECT_NE(missing.err.find("shard 1/2 is missing"), std::string::npos) << missing.err;
  const auto twice = RunCli("merge " + tmp / "m" + " " + tmp / "a0" + " " + tmp / "a0" + " " + tmp / "a1");
  EXPECT_EQ(twice.exit_code, 3) << twice.err;
  EXPECT_EQ(RunCli("sim --part ring --scenes 2 --shard 2/2 --out " + tmp / "x").exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(tmp / "m"));
}

// detect --bop, pick --bop and eval clear take --shard too; their merged
// outputs equal the whole run's but for the wall-clock times.
TEST(Cli, ShardedDetectPickAndClearMergeToTheWholeRun) {
  TempDir tmp;
  const std::string ds = tmp / "ds";
  ASSERT_EQ(RunCli("--seed 8 sim --part ring --count 3 --scenes 2 --out " + ds).exit_code, 0);
  const auto run = [&](const std::string& args, const std::string& out, int i) {
    const std::string shard = i < 0 ? "" : " --shard " + std::to_string(i) + "/2";
    const auto r = RunCli(args + " --out " + out + shard);
    EXPECT_EQ(r.exit_code, 0) << args << shard << ": " << r.err;
  };
  const std::string detect = "detect --bop " + ds, pick = "pick --bop " + ds,
                    clear = "--seed 3 eval clear --part ring --bins 3 --count 3 --scale 0.5";
  run(detect, tmp / "d.csv", -1), run(detect, tmp / "d0.csv", 0), run(detect, tmp / "d1.csv", 1);
  run(pick, tmp / "p.json", -1), run(pick, tmp / "p0.json", 0), run(pick, tmp / "p1.json", 1);
  run(clear, tmp / "c.json", -1), run(clear, tmp / "c0.json", 0), run(clear, tmp / "c1.json", 1);
  for (const char* kind : {"d.csv", "p.json", "c.json"}) {
    const std::string k(kind), stem = k.substr(0, 1), ext = k.substr(1);
    const auto m = RunCli("merge " + tmp / (stem + "m" + ext) + " " + tmp / (stem + "1" + ext) + " " + tmp / (stem + "0" + ext));
    ASSERT_EQ(m.exit_code, 0) << kind << ": " << m.err;
  }
  const std::string rows = WithoutTimeColumn(tmp / "d.csv");
  EXPECT_GT(std::count(rows.begin(), rows.end(), '\n'), 2);
  EXPECT_EQ(WithoutTimeColumn(tmp / "dm.csv"), rows);
  EXPECT_EQ(WithoutTimes(ReadJson(tmp / "pm.json")), WithoutTimes(ReadJson(tmp / "p.json")));
  const json whole = ReadJson(tmp / "c.json"), merged = ReadJson(tmp / "cm.json");
  EXPECT_EQ(merged.at("bins").size(), 3u);
  EXPECT_EQ(WithoutTimes(merged), WithoutTimes(whole));
}

// scripts/run-sharded runs the shards as Dask tasks (here on a LocalCluster
// of two workers, offline) and merges them: the whole run's bytes.
TEST(Cli, RunShardedOnADaskLocalClusterEqualsTheWholeRun) {
  TempDir tmp;
  const std::string run = "--seed 9 sim --part tee --count 3 --scenes 3 --out ";
  ASSERT_EQ(RunCli(run + tmp / "whole").exit_code, 0);
  const std::string cmd = std::string("BINPICK=") + BINPICK_CLI_PATH + " " + BINPICK_SOURCE_DIR +
                          "/scripts/run-sharded --shards 3 --workers 2 -- " + run + tmp / "dask" + " 2>&1";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) out.append(buf, n);
  const int status = ::pclose(pipe);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << out;
  EXPECT_EQ(FirstDifference(tmp / "whole", tmp / "dask"), "");
  for (const auto& e : std::filesystem::directory_iterator(tmp.path))  // the shards' folder is gone
    EXPECT_EQ(e.path().filename().string().find(".dask.shards"), std::string::npos) << e.path();
}

// A part given as a mesh file gets the symmetries `binpick train` measures in
// models_info.json (the BOP metrics then pick ADD or ADI as for its model): the
// exported ring's as the built-in ring's analytic ones (a continuous axis and
// the flip), the bracket's none; `sim --json` says where they came from.
TEST(Cli, SimOfAMeshFileWritesTheSymmetriesTrainingMeasures) {
  TempDir tmp;
  ASSERT_EQ(RunCli("parts export ring " + tmp / "ring.ply").exit_code, 0);
  ASSERT_EQ(RunCli("parts export bracket " + tmp / "bracket.ply").exit_code, 0);
  const auto file = RunCli("--json sim --part " + tmp / "ring.ply" + " --part " + tmp / "bracket.ply" + " --count 2 --out " + tmp / "f");
  ASSERT_EQ(file.exit_code, 0) << file.err;
  ASSERT_EQ(RunCli("sim --part ring --part bracket --count 2 --out " + tmp / "b").exit_code, 0);
  const json measured = ReadJson(tmp / "f/models/models_info.json"), exact = ReadJson(tmp / "b/models/models_info.json");
  for (const char* obj : {"1", "2"})
    for (const char* key : {"symmetries_discrete", "symmetries_continuous"})
      EXPECT_EQ(measured.at(obj).value(key, json::array()).size(), exact.at(obj).value(key, json::array()).size())
          << "obj " << obj << " " << key;
  EXPECT_EQ(exact.at("1").at("symmetries_continuous").size(), 1u);
  const json parts = json::parse(file.out).at("parts");
  EXPECT_NE(parts.at(0).at("symmetries").get<std::string>().find("train"), std::string::npos);
}

// The BOP mode's model cache is keyed by the mesh: a cache folder reused for
// another dataset, whose object 1 is another part (a bracket 1.3 times the
// size; neither lists symmetries), trains that part afresh.
TEST(Cli, DetectBopModeDoesNotReuseAnotherPartsCachedModel) {
  TempDir tmp;
  ASSERT_EQ(RunCli("parts export bracket " + tmp / "bracket.ply").exit_code, 0);
  binpick::TriangleMesh big = binpick::io::ReadMesh(tmp / "bracket.ply");
  for (auto& v : big.vertices) v *= 1.3f;
  binpick::io::WritePly(tmp / "big.ply", big);
  ASSERT_EQ(RunCli("--seed 3 sim --part bracket --count 2 --scenes 1 --out " + tmp / "small").exit_code, 0);
  ASSERT_EQ(RunCli("--seed 3 sim --part " + tmp / "big.ply" + " --count 2 --scenes 1 --out " + tmp / "big").exit_code, 0);
  ASSERT_EQ(RunCli("detect --bop " + tmp / "small" + " --out " + tmp / "r.csv").exit_code, 0);
  const auto again = RunCli("--log-level info detect --bop " + tmp / "big" + " --out " + tmp / "r.csv");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(again.err.find("loaded cached model"), std::string::npos) << again.err;
  int cached = 0;
  for (const auto& e : std::filesystem::directory_iterator(tmp.path / "r.models")) cached += e.path().extension() == ".bpm";
  EXPECT_EQ(cached, 2);
}

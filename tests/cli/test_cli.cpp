// End-to-end checks of the command-line adapter: exit codes, error messages,
// --json output, and the train/info/sim/parts round trips.
#include <gtest/gtest.h>

#include <filesystem>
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

  // A corrupt model file is bad input, named in the message.
  {
    std::ofstream(tmp / "bad.bpm") << "BPMODEL garbage";
  }
  const auto bad = RunCli("info " + tmp / "bad.bpm");
  EXPECT_EQ(bad.exit_code, 3);
  EXPECT_NE(bad.err.find("bad.bpm"), std::string::npos) << bad.err;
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

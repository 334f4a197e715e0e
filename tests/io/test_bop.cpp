// BOP files: write -> read -> equal for every kind, the on-disk layout that
// bop_toolkit's inout.py expects, malformed fixtures (tests/data/bop) with their
// exact messages, scene cross-checks and the dataset index.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "io/io_test_util.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/bop.hpp"

namespace binpick::io {
namespace {
namespace fs = std::filesystem;
using testutil::InputErrorOf;
using testutil::TempDir;

const std::string kBop = std::string(BINPICK_TEST_DATA_DIR) + "/bop/";

void WriteText(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

Pose3d RandomPose(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> t(-500.0, 500.0);
  Pose3d T = Pose3d::Identity();
  T.linear() = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
  T.translation() = Vec3d(t(rng), t(rng), t(rng) + 1000.0);
  return T;
}

void ExpectPoseEq(const Pose3d& a, const Pose3d& b) {
  EXPECT_LT((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), 1e-12) << a.matrix() << "\nvs\n" << b.matrix();
}

CameraIntrinsics Kinect() {
  CameraIntrinsics K;
  K.fx = 572.4114;
  K.fy = 573.57043;
  K.cx = 325.2611;
  K.cy = 242.04899;
  K.width = 640;
  K.height = 480;
  return K;
}

// ------------------------------------------------------------- round trips

TEST(BopRoundTrip, Camera) {
  TempDir tmp;
  BopCamera cam{Kinect(), 0.1};
  WriteBopCamera(tmp / "camera.json", cam);
  const BopCamera r = ReadBopCamera(tmp / "camera.json");
  EXPECT_EQ(r.K.fx, cam.K.fx);
  EXPECT_EQ(r.K.fy, cam.K.fy);
  EXPECT_EQ(r.K.cx, cam.K.cx);
  EXPECT_EQ(r.K.cy, cam.K.cy);
  EXPECT_EQ(r.K.width, 640);
  EXPECT_EQ(r.K.height, 480);
  EXPECT_EQ(r.depth_scale, 0.1);
  // inout.save_json layout: one sorted key per line, ints stay ints.
  EXPECT_EQ(ReadFileBytes(tmp / "camera.json"),
            "{\n  \"cx\": 325.2611,\n  \"cy\": 242.04899,\n  \"depth_scale\": 0.1,\n  \"fx\": 572.4114,\n"
            "  \"fy\": 573.57043,\n  \"height\": 480,\n  \"width\": 640\n}");
  // depth_scale is optional in camera.json (inout.load_cam_params).
  WriteText(tmp / "c2.json", R"({"cx": 1, "cy": 1, "fx": 2, "fy": 2, "height": 2, "width": 2})");
  EXPECT_EQ(ReadBopCamera(tmp / "c2.json").depth_scale, 1.0);
}

TEST(BopRoundTrip, SceneCamera) {
  TempDir tmp;
  std::mt19937 rng(3);
  std::map<int, BopSceneCamera> cams;
  cams[0] = {Kinect(), 1.0, std::nullopt};
  cams[3] = {Kinect(), 0.1, RandomPose(rng)};
  cams[12] = {Kinect(), 0.25, std::nullopt};
  cams[12].K.fx = 600.125;
  WriteSceneCamera(tmp / "scene_camera.json", cams);
  const auto r = ReadSceneCamera(tmp / "scene_camera.json", 640, 480);
  ASSERT_EQ(r.size(), 3u);
  for (const auto& [id, c] : cams) {
    ASSERT_TRUE(r.count(id)) << id;
    const BopSceneCamera& b = r.at(id);
    EXPECT_EQ(b.K.fx, c.K.fx);
    EXPECT_EQ(b.K.fy, c.K.fy);
    EXPECT_EQ(b.K.cx, c.K.cx);
    EXPECT_EQ(b.K.cy, c.K.cy);
    EXPECT_EQ(b.K.width, 640);
    EXPECT_EQ(b.K.height, 480);
    EXPECT_EQ(b.depth_scale, c.depth_scale);
    ASSERT_EQ(b.T_camera_world.has_value(), c.T_camera_world.has_value());
    if (c.T_camera_world) ExpectPoseEq(*b.T_camera_world, *c.T_camera_world);
  }
  // Keys are strings of ints, in numeric order; the field names are bop_toolkit's.
  const nlohmann::json j = nlohmann::json::parse(ReadFileBytes(tmp / "scene_camera.json"));
  EXPECT_TRUE(j.contains("3") && j["3"].contains("cam_R_w2c") && j["3"].contains("cam_t_w2c"));
  EXPECT_EQ(j["0"]["cam_K"].size(), 9u);
  const std::string text = ReadFileBytes(tmp / "scene_camera.json");
  EXPECT_LT(text.find("\"3\""), text.find("\"12\""));
}

TEST(BopRoundTrip, SceneGt) {
  TempDir tmp;
  std::mt19937 rng(5);
  std::map<int, std::vector<BopGtInstance>> gt;
  gt[3] = {{1, RandomPose(rng)}, {5, RandomPose(rng)}, {5, RandomPose(rng)}};
  gt[7] = {};
  gt[100000] = {{12, RandomPose(rng)}};
  WriteSceneGt(tmp / "scene_gt.json", gt);
  const auto r = ReadSceneGt(tmp / "scene_gt.json");
  ASSERT_EQ(r.size(), gt.size());
  for (const auto& [id, list] : gt) {
    ASSERT_EQ(r.at(id).size(), list.size());
    for (std::size_t i = 0; i < list.size(); ++i) {
      EXPECT_EQ(r.at(id)[i].obj_id, list[i].obj_id);
      ExpectPoseEq(r.at(id)[i].T_camera_object, list[i].T_camera_object);
    }
  }
  const nlohmann::json j = nlohmann::json::parse(ReadFileBytes(tmp / "scene_gt.json"));
  EXPECT_EQ(j["3"][1]["obj_id"], 5);
  EXPECT_EQ(j["3"][1]["cam_R_m2c"].size(), 9u);
  EXPECT_EQ(j["3"][1]["cam_t_m2c"].size(), 3u);
}

TEST(BopRoundTrip, SceneGtInfo) {
  TempDir tmp;
  std::map<int, std::vector<BopGtInfo>> info;
  info[0] = {BopGtInfo{{1, 2, 30, 40}, {5, 6, 10, 12}, 1200, 1100, 300, 0.25}, BopGtInfo{}};
  info[4] = {BopGtInfo{{0, 0, 640, 480}, {0, 0, 640, 480}, 307200, 307200, 307200, 1.0}};
  WriteSceneGtInfo(tmp / "scene_gt_info.json", info);
  const auto r = ReadSceneGtInfo(tmp / "scene_gt_info.json");
  ASSERT_EQ(r.size(), 2u);
  for (const auto& [id, list] : info) {
    ASSERT_EQ(r.at(id).size(), list.size());
    for (std::size_t i = 0; i < list.size(); ++i) {
      const BopGtInfo& a = r.at(id)[i];
      const BopGtInfo& b = list[i];
      EXPECT_EQ(a.bbox_obj, b.bbox_obj);
      EXPECT_EQ(a.bbox_visib, b.bbox_visib);
      EXPECT_EQ(a.px_count_all, b.px_count_all);
      EXPECT_EQ(a.px_count_valid, b.px_count_valid);
      EXPECT_EQ(a.px_count_visib, b.px_count_visib);
      EXPECT_EQ(a.visib_fract, b.visib_fract);
    }
  }
}

TEST(BopRoundTrip, ModelsInfo) {
  TempDir tmp;
  std::mt19937 rng(9);
  std::map<int, BopModelInfo> info;
  BopModelInfo plain;
  plain.diameter = 102.099;
  plain.min_x = -37.9343;
  plain.min_y = -38.7996;
  plain.min_z = -45.8845;
  plain.size_x = 75.8686;
  plain.size_y = 77.5992;
  plain.size_z = 91.769;
  info[1] = plain;
  BopModelInfo sym = plain;
  sym.diameter = 164.628;
  sym.symmetries_discrete = {RandomPose(rng), RandomPose(rng)};
  sym.symmetries_continuous = {{Vec3d(0, 0, 1), Vec3d(0, 0, 0)}, {Vec3d(0.6, 0.8, 0), Vec3d(1.5, -2, 3)}};
  info[10] = sym;
  WriteModelsInfo(tmp / "models_info.json", info);
  const auto r = ReadModelsInfo(tmp / "models_info.json");
  ASSERT_EQ(r.size(), 2u);
  for (const auto& [id, m] : info) {
    const BopModelInfo& a = r.at(id);
    EXPECT_EQ(a.diameter, m.diameter);
    EXPECT_EQ(a.min_x, m.min_x);
    EXPECT_EQ(a.min_y, m.min_y);
    EXPECT_EQ(a.min_z, m.min_z);
    EXPECT_EQ(a.size_x, m.size_x);
    EXPECT_EQ(a.size_y, m.size_y);
    EXPECT_EQ(a.size_z, m.size_z);
    ASSERT_EQ(a.symmetries_discrete.size(), m.symmetries_discrete.size());
    for (std::size_t i = 0; i < m.symmetries_discrete.size(); ++i) ExpectPoseEq(a.symmetries_discrete[i], m.symmetries_discrete[i]);
    ASSERT_EQ(a.symmetries_continuous.size(), m.symmetries_continuous.size());
    for (std::size_t i = 0; i < m.symmetries_continuous.size(); ++i) {
      EXPECT_LT((a.symmetries_continuous[i].axis - m.symmetries_continuous[i].axis).norm(), 1e-15);
      EXPECT_EQ(a.symmetries_continuous[i].offset, m.symmetries_continuous[i].offset);
    }
  }
  // 16 numbers, row-major, translation in elements 3, 7, 11 (mm), last row 0 0 0 1.
  const nlohmann::json j = nlohmann::json::parse(ReadFileBytes(tmp / "models_info.json"));
  const auto& s = j["10"]["symmetries_discrete"][0];
  ASSERT_EQ(s.size(), 16u);
  EXPECT_EQ(s[3].get<double>(), sym.symmetries_discrete[0].translation().x());
  EXPECT_EQ(s[7].get<double>(), sym.symmetries_discrete[0].translation().y());
  EXPECT_EQ(s[11].get<double>(), sym.symmetries_discrete[0].translation().z());
  EXPECT_EQ(s[15].get<double>(), 1.0);
  EXPECT_EQ(s[1].get<double>(), sym.symmetries_discrete[0].linear()(0, 1));
  EXPECT_EQ(j["10"]["symmetries_continuous"][1]["offset"][1].get<double>(), -2.0);
  EXPECT_FALSE(j["1"].contains("symmetries_discrete"));
}

TEST(BopRoundTrip, Targets) {
  TempDir tmp;
  const std::vector<BopTarget> targets = {{2, 3, 1, 1}, {2, 3, 5, 2}, {48, 1000, 12, 1}};
  WriteTargets(tmp / "t.json", targets);
  const auto r = ReadTargets(tmp / "t.json");
  ASSERT_EQ(r.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(r[i].scene_id, targets[i].scene_id);
    EXPECT_EQ(r[i].im_id, targets[i].im_id);
    EXPECT_EQ(r[i].obj_id, targets[i].obj_id);
    EXPECT_EQ(r[i].inst_count, targets[i].inst_count);
  }
  EXPECT_EQ(ReadFileBytes(tmp / "t.json").rfind("[\n  {\"im_id\":3,\"inst_count\":1,\"obj_id\":1,\"scene_id\":2},\n  {", 0), 0u);
}

TEST(BopRoundTrip, ResultsCsv) {
  TempDir tmp;
  std::mt19937 rng(13);
  std::vector<BopResult> results;
  for (int i = 0; i < 6; ++i) results.push_back({2, 3 + i / 3, 1 + i, 0.1 * i + 1e-9, RandomPose(rng), 0.25 * (1 + i / 3)});
  results.push_back({5, 0, 7, 0.5, Pose3d::Identity(), -1});
  WriteResultsCsv(tmp / "r.csv", results);
  const auto r = ReadResultsCsv(tmp / "r.csv");
  ASSERT_EQ(r.size(), results.size());
  for (std::size_t i = 0; i < results.size(); ++i) {
    EXPECT_EQ(r[i].scene_id, results[i].scene_id);
    EXPECT_EQ(r[i].im_id, results[i].im_id);
    EXPECT_EQ(r[i].obj_id, results[i].obj_id);
    EXPECT_EQ(r[i].score, results[i].score);
    EXPECT_EQ(r[i].time_s, results[i].time_s);
    ExpectPoseEq(r[i].T_camera_object, results[i].T_camera_object);
  }
  const std::string text = ReadFileBytes(tmp / "r.csv");
  EXPECT_EQ(text.substr(0, 37), "scene_id,im_id,obj_id,score,R,t,time\n");
  EXPECT_NE(text.find("\n5,0,7,0.5,1 0 0 0 1 0 0 0 1,0 0 0,-1\n"), std::string::npos);
}

TEST(BopResultsCsv, ReadsHandWrittenFileAndSkipsHeaderAndBlankLines) {
  const auto r = ReadResultsCsv(kBop + "results_valid.csv");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].obj_id, 1);
  EXPECT_EQ(r[0].score, 0.9);
  EXPECT_EQ(r[0].T_camera_object.linear()(0, 1), -1.0);
  EXPECT_EQ(r[0].T_camera_object.linear()(1, 0), 1.0);
  EXPECT_EQ(r[0].T_camera_object.translation(), Vec3d(10.5, -20, 1000.25));
  EXPECT_EQ(r[1].time_s, 0.5);
  // Without a header and with CRLF line ends and a trailing blank line.
  const auto r2 = ParseResultsCsv("2,3,1,0.9,1 0 0 0 1 0 0 0 1,1 2 3,0.5\r\n\r\n", "x.csv");
  ASSERT_EQ(r2.size(), 1u);
  EXPECT_EQ(r2[0].T_camera_object.translation(), Vec3d(1, 2, 3));
  EXPECT_TRUE(ParseResultsCsv("scene_id,im_id,obj_id,score,R,t,time\n", "x.csv").empty());
}

TEST(BopResultsCsv, WriterRefusesTwoTimesForOneImage) {
  TempDir tmp;
  std::vector<BopResult> results = {{2, 3, 1, 0.9, Pose3d::Identity(), 0.5}, {2, 3, 5, 0.8, Pose3d::Identity(), 0.7}};
  EXPECT_EQ(InputErrorOf([&] { WriteResultsCsv(tmp / "r.csv", results); }),
            tmp / "r.csv" + ": scene 2 image 3: estimates have different times (0.5 s and 0.7 s); BOP requires one time per image");
  EXPECT_FALSE(fs::exists(tmp / "r.csv"));
}

// Rotations stored with BOP's 6-8 decimals are accepted and projected back onto SO(3).
TEST(BopRotations, RoundedRotationIsAcceptedAndOrthonormalised) {
  const auto gt = ParseSceneGt(R"({"0": [{"obj_id": 10, "cam_t_m2c": [0, 0, 1],
      "cam_R_m2c": [-0.999964, -0.00333777, -0.0077452, 0.00321462, -0.999869, 0.0158593, -0.00779712, 0.0158338, 0.999844]}]})",
                               "g.json");
  const Mat3d R = gt.at(0)[0].T_camera_object.linear();
  EXPECT_LT((R.transpose() * R - Mat3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_NEAR(R(0, 0), -0.999964, 1e-5);
}

// ------------------------------------------------------ malformed fixtures

struct Malformed {
  const char* file;
  const char* message;  // after "<path>: "
};

TEST(BopMalformed, FixturesGiveExactMessages) {
  const Malformed cases[] = {
      {"scene_camera_no_cam_K.json", "image 3 has no cam_K"},
      {"scene_camera_short_cam_K.json", "image 3: cam_K must be a list of 9 numbers, got a list of 8"},
      {"scene_camera_R_without_t.json", "image 3: has cam_R_w2c but no cam_t_w2c"},
      {"scene_camera_zero_depth_scale.json", "image 7: depth_scale must be positive, got 0"},
      {"scene_camera_bad_key.json", "key \"abc\" is not an image id (expected a non-negative integer)"},
      {"scene_gt_not_rotation.json", "image 0, instance 1 (obj 5): cam_R_m2c is not a rotation matrix (|R^T R - I| = 5.196152423, det = 8)"},
      {"scene_gt_no_obj_id.json", "image 2, instance 0 has no obj_id"},
      {"scene_gt_t_string.json", "image 2, instance 0 (obj 4): cam_t_m2c must be a list of 3 numbers, got a string"},
      {"scene_gt_list_top.json", "expected a JSON object keyed by image id, got a list of 1"},
      {"scene_gt_info_bad_fract.json", "image 3, instance 0: visib_fract must be in [0, 1], got 1.5"},
      {"scene_gt_info_float_count.json", "image 3, instance 0: px_count_all must be an integer, got 10.5"},
      {"models_info_no_diameter.json", "object 4 has no diameter"},
      {"models_info_short_symmetry.json", "object 10: symmetries_discrete[0] must be a list of 16 numbers (4x4 row-major), got a list of 15"},
      {"models_info_symmetry_last_row.json", "object 10: symmetries_discrete[0] is not a rigid transform (its last row must be 0 0 0 1)"},
      {"models_info_zero_axis.json", "object 2: symmetries_continuous[0]: axis must be a non-zero vector"},
      {"targets_object.json", "expected a JSON list of targets, got an object"},
      {"targets_no_inst_count.json", "target 1 has no inst_count"},
      {"camera_no_fx.json", "has no fx"},
      {"camera_negative_width.json", "width must be at least 1, got -640"},
      {"results_six_columns.csv", "line 3: expected 7 comma-separated fields (scene_id,im_id,obj_id,score,R,t,time), got 6"},
      {"results_short_R.csv", "line 2: R must be 9 space-separated numbers, got 8"},
      {"results_reflection.csv", "line 2: R is not a rotation matrix (|R^T R - I| = 0, det = -1)"},
      {"results_two_times.csv", "scene 2 image 3: estimates have different times (0.5 s and 0.7 s); BOP requires one time per image"},
  };
  for (const Malformed& c : cases) {
    const std::string path = kBop + c.file;
    const std::string name = c.file;
    std::string got;
    if (name.rfind("scene_camera", 0) == 0) got = InputErrorOf([&] { ReadSceneCamera(path, 640, 480); });
    else if (name.rfind("scene_gt_info", 0) == 0) got = InputErrorOf([&] { ReadSceneGtInfo(path); });
    else if (name.rfind("scene_gt", 0) == 0) got = InputErrorOf([&] { ReadSceneGt(path); });
    else if (name.rfind("models_info", 0) == 0) got = InputErrorOf([&] { ReadModelsInfo(path); });
    else if (name.rfind("targets", 0) == 0) got = InputErrorOf([&] { ReadTargets(path); });
    else if (name.rfind("camera", 0) == 0) got = InputErrorOf([&] { ReadBopCamera(path); });
    else got = InputErrorOf([&] { ReadResultsCsv(path); });
    EXPECT_EQ(got, path + ": " + c.message) << c.file;
  }
}

TEST(BopMalformed, InvalidJsonAndOtherBytes) {
  const std::string path = kBop + "truncated.json";
  const std::string got = InputErrorOf([&] { ReadSceneCamera(path, 640, 480); });
  EXPECT_EQ(got, path + ": not valid JSON (parse error at line 2, column 33: syntax error while parsing value - unexpected end of input; expected '[', '{', or a literal)");
  EXPECT_EQ(InputErrorOf([&] { ReadSceneGt(kBop + "missing.json"); }), kBop + "missing.json: cannot open: no such file");
  // Deep nesting is refused before parsing.
  const std::string deep = std::string(10000, '[') + std::string(10000, ']');
  EXPECT_EQ(InputErrorOf([&] { ParseSceneGt(deep, "d.json"); }), "d.json: JSON nested deeper than 32 levels; not a BOP file");
  EXPECT_EQ(InputErrorOf([&] { ParseTargets("", "e.json"); }).rfind("e.json: not valid JSON (", 0), 0u);
  EXPECT_EQ(InputErrorOf([&] { ParseSceneGt(R"({"-1": []})", "n.json"); }),
            "n.json: key \"-1\" is not an image id (expected a non-negative integer)");
  EXPECT_EQ(InputErrorOf([&] { ParseSceneGt(R"({"1": {}})", "o.json"); }), "o.json: image 1: expected a list of instances, got an object");
  EXPECT_EQ(InputErrorOf([&] { ParseSceneGt(R"({"1": [3]})", "o.json"); }), "o.json: image 1, instance 0: expected an object, got 3");
  // The image size comes from camera.json; a principal point far outside it is an error.
  EXPECT_EQ(InputErrorOf([&] { ParseSceneCamera(R"({"2": {"cam_K": [500, 0, 2000, 0, 500, 240, 0, 0, 1], "depth_scale": 1}})", "s.json", 640, 480); }),
            "s.json: image 2: principal point (2000, 240) is far outside the 640x480 image");
  EXPECT_EQ(InputErrorOf([&] { ParseSceneCamera(R"({"2": {"cam_K": [500, 3, 320, 0, 500, 240, 0, 0, 1], "depth_scale": 1}})", "s.json", 640, 480); }),
            "s.json: image 2: cam_K must be a pinhole matrix [fx 0 cx, 0 fy cy, 0 0 1] (no skew)");
  EXPECT_EQ(InputErrorOf([&] { ParseResultsCsv("2,3,1,nan,1 0 0 0 1 0 0 0 1,1 2 3,0.5\n", "r.csv"); }),
            "r.csv: line 1: score must be a finite number, got \"nan\"");
  EXPECT_EQ(InputErrorOf([&] { ParseResultsCsv("2,x,1,1,1 0 0 0 1 0 0 0 1,1 2 3,0.5\n", "r.csv"); }),
            "r.csv: line 1: im_id must be a non-negative integer, got \"x\"");
}

// ----------------------------------------------------- scenes and datasets

TEST(BopScene, ReadsFixtureSceneAndCrossChecks) {
  const BopScene s = ReadBopScene(kBop + "mini/test/000001", 4, 3);
  ASSERT_EQ(s.cameras.size(), 2u);
  EXPECT_EQ(s.cameras.at(5).depth_scale, 0.5);
  ASSERT_TRUE(s.cameras.at(5).T_camera_world.has_value());
  EXPECT_EQ(s.cameras.at(5).T_camera_world->translation(), Vec3d(1, 2, 3));
  EXPECT_TRUE(s.has_gt);
  EXPECT_TRUE(s.has_gt_info);
  EXPECT_EQ(s.gt.at(0).size(), 2u);
  EXPECT_EQ(s.gt.at(0)[1].obj_id, 2);
  EXPECT_EQ(s.gt_info.at(5)[0].bbox_visib, (std::array<int, 4>{-1, -1, -1, -1}));

  const BopScene no_gt = ReadBopScene(kBop + "mini/test/000004", 4, 3);
  EXPECT_EQ(no_gt.cameras.size(), 3u);
  EXPECT_FALSE(no_gt.has_gt);
  EXPECT_TRUE(no_gt.gt.empty());
}

TEST(BopScene, MismatchedGtInfoAndUnknownImagesAreErrors) {
  TempDir tmp;
  fs::copy(kBop + "mini/test/000001", tmp.str(), fs::copy_options::recursive);
  auto gt = ReadSceneGt(tmp / "scene_gt.json");
  gt[0].pop_back();
  WriteSceneGt(tmp / "scene_gt.json", gt);
  EXPECT_EQ(InputErrorOf([&] { ReadBopScene(tmp.str(), 4, 3); }),
            tmp / "scene_gt_info.json" + ": image 0: has 1 instances in scene_gt.json but 2 entries in scene_gt_info.json");
  gt[9] = {};
  WriteSceneGt(tmp / "scene_gt.json", gt);
  EXPECT_EQ(InputErrorOf([&] { ReadBopScene(tmp.str(), 4, 3); }),
            tmp / "scene_gt.json" + ": image 9: has ground truth but is not in scene_camera.json");
  EXPECT_EQ(InputErrorOf([&] { CheckGtInfoMatchesGt({}, {{4, {}}}, "x"); }), "x: image 4: is in scene_gt_info.json but not in scene_gt.json");
  EXPECT_EQ(InputErrorOf([&] { ReadBopScene(kBop, 4, 3); }), kBop + ": not a BOP scene folder (no scene_camera.json)");
}

TEST(BopDataset, IndexesSplitsScenesAndImages) {
  const BopDatasetIndex test = IndexBopDataset(kBop + "mini");
  EXPECT_EQ(test.split, "test");
  ASSERT_EQ(test.images.size(), 2u);
  EXPECT_EQ(test.images.at(1), (std::vector<int>{0, 5}));
  EXPECT_EQ(test.images.at(4), (std::vector<int>{1, 2, 10}));
  const BopDatasetIndex train = IndexBopDataset(kBop + "mini", "train");
  EXPECT_EQ(train.images.size(), 1u);
  EXPECT_EQ(train.images.at(0), std::vector<int>{0});
  EXPECT_EQ(IndexBopDataset(kBop + "mini", "").split, "test");  // "" = test if present, else the first split

  EXPECT_EQ(InputErrorOf([&] { IndexBopDataset(kBop + "mini", "val"); }),
            kBop + "mini: no split 'val' with scene folders (splits found: test, train)");
  EXPECT_EQ(InputErrorOf([&] { IndexBopDataset(kBop + "mini/test"); }), kBop + "mini/test: not a BOP dataset root (no camera.json)");
  EXPECT_EQ(InputErrorOf([&] { IndexBopDataset(kBop + "nothing_here"); }), kBop + "nothing_here: not a folder (expected a BOP dataset root)");

  TempDir tmp;
  fs::copy(kBop + "mini", tmp.str(), fs::copy_options::recursive);
  fs::remove(tmp / "test/000004/scene_camera.json");
  EXPECT_EQ(InputErrorOf([&] { IndexBopDataset(tmp.str()); }), tmp / "test/000004" + ": BOP scene folder has no scene_camera.json");
}

TEST(BopPaths, FollowTheBopLayout) {
  EXPECT_EQ(BopSceneDir("/data/lmo", "test", 2), "/data/lmo/test/000002");
  EXPECT_EQ(BopImagePath("/data/lmo/test/000002", "depth", 3), "/data/lmo/test/000002/depth/000003.png");
  EXPECT_EQ(BopMaskPath("/data/lmo/test/000002", "mask_visib", 3, 12), "/data/lmo/test/000002/mask_visib/000003_000012.png");
  EXPECT_EQ(BopModelPath("/data/lmo", 11), "/data/lmo/models/obj_000011.ply");
  EXPECT_EQ(BopImagePath(kBop + "mini/test/000001", "depth", 0), kBop + "mini/test/000001/depth/000000.png");
  TempDir tmp;
  WriteText(tmp / "gray/000004.tif", "x");
  EXPECT_EQ(BopImagePath(tmp.str(), "gray", 4), tmp / "gray/000004.tif");
}

}  // namespace
}  // namespace binpick::io

// Gripper / bin JSON: round trips and errors that name the file and the field.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "io/pick_json.hpp"
#include "pick/pick_test_util.hpp"

namespace binpick::test {
namespace {

std::string TempPath(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "binpick_test_pick";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

void WriteText(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(PickJson, GripperRoundTrip) {
  for (const GripperModel& g : {SuctionGripperPreset(), TwoFingerGripperPreset()}) {
    const std::string path = TempPath(g.name + ".json");
    io::WriteGripperJson(path, g);
    const GripperModel r = io::ReadGripperJson(path);
    EXPECT_EQ(r.name, g.name);
    EXPECT_EQ(r.type, g.type);
    ASSERT_EQ(r.primitives.size(), g.primitives.size());
    for (std::size_t i = 0; i < g.primitives.size(); ++i) {
      EXPECT_EQ(r.primitives[i].shape, g.primitives[i].shape);
      EXPECT_EQ(r.primitives[i].role, g.primitives[i].role);
      EXPECT_EQ(r.primitives[i].jaw, g.primitives[i].jaw);
      EXPECT_NEAR(r.primitives[i].radius_mm, g.primitives[i].radius_mm, 1e-12);
      EXPECT_LT((r.primitives[i].size_mm - g.primitives[i].size_mm).norm(), 1e-12);
      EXPECT_TRUE(r.primitives[i].T_grasp_primitive.isApprox(g.primitives[i].T_grasp_primitive, 1e-12));
    }
    EXPECT_NEAR(r.max_opening_mm, g.max_opening_mm, 1e-12);
    EXPECT_NEAR(r.cup_radius_mm, g.cup_radius_mm, 1e-12);
  }
  EXPECT_EQ(io::LoadGripper("suction").name, "suction");
  EXPECT_THROW(io::LoadGripper("/no/such/gripper.json"), UsageError);
}

TEST(PickJson, GripperErrorsNameTheFileAndField) {
  const std::string path = TempPath("bad_gripper.json");
  WriteText(path, R"({"type": "suction", "cup_radius_mm": 10, "primitives": [{"type": "cylinder", "role": "cup", "radius": 10, "height": "tall"}]})");
  EXPECT_NE(ErrorOf([&] { io::ReadGripperJson(path); }).find("bad_gripper.json: primitives[0].height_mm must be a number"), std::string::npos)
      << ErrorOf([&] { io::ReadGripperJson(path); });
  WriteText(path, R"({"type": "magnet", "primitives": []})");
  EXPECT_NE(ErrorOf([&] { io::ReadGripperJson(path); }).find("type must be \"suction\" or \"parallel\""), std::string::npos);
  WriteText(path, R"({"type": "parallel", "max_opening_mm": 50, "primitives": [{"type": "box", "size": [1, 2, 3]}]})");
  EXPECT_NE(ErrorOf([&] { io::ReadGripperJson(path); }).find("finger"), std::string::npos);
  WriteText(path, "{not json");
  EXPECT_NE(ErrorOf([&] { io::ReadGripperJson(path); }).find("not valid JSON"), std::string::npos);
  // The brief's short form: "radius", "height", "offset".
  WriteText(path, R"({"name": "c", "type": "suction", "cup_radius_mm": 8,
    "primitives": [{"type": "cylinder", "role": "cup", "radius": 8, "height": 10, "offset": [0, 0, -5]}]})");
  const GripperModel g = io::ReadGripperJson(path);
  EXPECT_NEAR(g.primitives[0].T_grasp_primitive.translation().z(), -5, 1e-12);
}

TEST(PickJson, BinRoundTripAndErrors) {
  TestScene ts;
  const std::string path = TempPath("bin.json");
  io::WriteBinJson(path, ts.bin);
  const BinModel b = io::ReadBinJson(path);
  EXPECT_TRUE(b.T_camera_bin.isApprox(ts.bin.T_camera_bin, 1e-12));
  EXPECT_LT((b.inner_size_mm - ts.bin.inner_size_mm).norm(), 1e-12);
  WriteText(path, R"({"T_camera_bin": {"R": [1, 0, 0, 0, 1, 0, 0, 0, 2], "t": [0, 0, 900]}, "inner_size_mm": [400, 300, 200]})");
  EXPECT_NE(ErrorOf([&] { io::ReadBinJson(path); }).find("bin.json: T_camera_bin.R is not a rotation"), std::string::npos);
  WriteText(path, R"({"T_camera_bin": {"R": [1, 0, 0, 0, 1, 0, 0, 0, 1], "t": [0, 0, 900]}, "inner_size_mm": [400, 300]})");
  EXPECT_NE(ErrorOf([&] { io::ReadBinJson(path); }).find("inner_size_mm must be an array of 3 numbers"), std::string::npos);
  // A number too large for a double is bad JSON too (nlohmann's out_of_range, not a parse_error; found by fuzz_pick_json).
  WriteText(path, "18888888888888888888888888e88888");
  EXPECT_NE(ErrorOf([&] { io::ReadBinJson(path); }).find("bin.json: not valid JSON"), std::string::npos);
}

TEST(PickJson, HandEyeReadsTBaseCameraAndNamesWhatIsWrong) {
  const std::string path = TempPath("he.json");
  WriteText(path, R"({"T_base_camera": {"R": [0, -1, 0, 1, 0, 0, 0, 0, 1], "t": [100, 20, 900]}})");
  const Pose3d T = io::ReadHandEyeJson(path);
  EXPECT_NEAR((T * Vec3d(1, 0, 0) - Vec3d(100, 21, 900)).norm(), 0, 1e-12);
  WriteText(path, R"({"T_camera_base": {"R": [1, 0, 0, 0, 1, 0, 0, 0, 1], "t": [0, 0, 0]}})");
  EXPECT_NE(ErrorOf([&] { io::ReadHandEyeJson(path); }).find("he.json: T_base_camera is missing"), std::string::npos);
  WriteText(path, R"({"T_base_camera": {"R": [1, 0, 0], "t": [0, 0, 0]}})");
  EXPECT_NE(ErrorOf([&] { io::ReadHandEyeJson(path); }).find("he.json"), std::string::npos);
  WriteText(path, "not json");
  EXPECT_NE(ErrorOf([&] { io::ReadHandEyeJson(path); }).find("not valid JSON"), std::string::npos);
}

TEST(PickJson, ResultCarriesPicksAndReasons) {
  PartModel box = BoxPart(Vec3f(60, 40, 20));
  TestScene ts;
  ts.models = {&box};
  ts.Add(0, Vec3d(0, 0, 10));
  ts.Add(0, Vec3d(20, 0, 30), RotZ(90));
  const PickResult r = PlanPicks(ts.Scene(), ts.models, ts.Detections(), ts.Config());
  const nlohmann::json j = io::PickResultToJson(r);
  ASSERT_EQ(j["picks"].size(), 1u);
  EXPECT_EQ(j["picks"][0]["instance"], 1);
  EXPECT_EQ(j["picks"][0]["T_camera_grasp"]["R"].size(), 9u);
  ASSERT_EQ(j["rejected"].size(), 1u);
  EXPECT_EQ(j["rejected"][0]["code"], "occluded");
  EXPECT_NE(j["rejected"][0]["reason"].get<std::string>().find("by instance 1"), std::string::npos);
}

}  // namespace
}  // namespace binpick::test

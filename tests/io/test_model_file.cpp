#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include <unistd.h>

#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/model_file.hpp"
#include "model/test_meshes.hpp"
#include "model/train.hpp"

using namespace binpick;
using namespace binpick::testing;

namespace {

const PartModel& TrainedBox() {
  static const PartModel m = [] {
    TrainConfig c;
    c.sampling_rel = 0.08;
    c.view_count = 42;
    return TrainFromMesh(Box(40, 30, 20), c, "box");
  }();
  return m;
}

std::string ErrorOf(std::string_view bytes) {
  try {
    io::ParseModel(bytes, "x.bpm");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

void ExpectSameModel(const PartModel& a, const PartModel& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.diameter, b.diameter);
  EXPECT_EQ(a.bbox_min, b.bbox_min);
  EXPECT_EQ(a.bbox_size, b.bbox_size);
  EXPECT_EQ(a.sampling_step, b.sampling_step);
  EXPECT_EQ(a.surface_centroid, b.surface_centroid);
  EXPECT_EQ(a.warnings, b.warnings);
  EXPECT_EQ(a.config.sampling_rel, b.config.sampling_rel);
  EXPECT_EQ(a.config.angle_step_deg, b.config.angle_step_deg);
  EXPECT_EQ(a.config.view_count, b.config.view_count);
  EXPECT_EQ(a.config.visible_pairs_only, b.config.visible_pairs_only);
  EXPECT_EQ(a.config.symmetry_tolerance_rel, b.config.symmetry_tolerance_rel);
  EXPECT_EQ(a.config.grasps.cup_radius_mm, b.config.grasps.cup_radius_mm);
  EXPECT_EQ(a.config.grasps.max_jaw_width_mm, b.config.grasps.max_jaw_width_mm);
  EXPECT_EQ(a.config.seed, b.config.seed);
  EXPECT_EQ(a.mesh.vertices, b.mesh.vertices);
  EXPECT_EQ(a.mesh.faces, b.mesh.faces);
  EXPECT_EQ(a.samples.positions, b.samples.positions);
  EXPECT_EQ(a.samples.normals, b.samples.normals);
  EXPECT_EQ(a.ppf.quantizer.distance_step, b.ppf.quantizer.distance_step);
  EXPECT_EQ(a.ppf.quantizer.angle_bins, b.ppf.quantizer.angle_bins);
  EXPECT_EQ(a.ppf.offsets, b.ppf.offsets);
  ASSERT_EQ(a.ppf.entries.size(), b.ppf.entries.size());
  EXPECT_EQ(0, std::memcmp(a.ppf.entries.data(), b.ppf.entries.data(), a.ppf.entries.size() * sizeof(PpfEntry)));
  EXPECT_EQ(a.mesh_closed_outward, b.mesh_closed_outward);
  EXPECT_EQ(a.views.view_dirs, b.views.view_dirs);
  EXPECT_EQ(a.views.visible, b.views.visible);
  ASSERT_EQ(a.near_symmetries.size(), b.near_symmetries.size());
  for (std::size_t i = 0; i < a.near_symmetries.size(); ++i)
    EXPECT_TRUE(a.near_symmetries[i].matrix() == b.near_symmetries[i].matrix());
  ASSERT_EQ(a.symmetries.discrete.size(), b.symmetries.discrete.size());
  for (std::size_t i = 0; i < a.symmetries.discrete.size(); ++i)
    EXPECT_TRUE(a.symmetries.discrete[i].matrix() == b.symmetries.discrete[i].matrix());
  ASSERT_EQ(a.grasps.suction.size(), b.grasps.suction.size());
  ASSERT_EQ(a.grasps.parallel.size(), b.grasps.parallel.size());
  for (std::size_t i = 0; i < a.grasps.suction.size(); ++i) EXPECT_EQ(a.grasps.suction[i].position, b.grasps.suction[i].position);
  for (std::size_t i = 0; i < a.grasps.parallel.size(); ++i) EXPECT_EQ(a.grasps.parallel[i].width_mm, b.grasps.parallel[i].width_mm);
}

}  // namespace

TEST(ModelFile, RoundTripKeepsEverything) {
  const PartModel& m = TrainedBox();
  ASSERT_GT(m.ppf.entries.size(), 0u);
  ASSERT_EQ(m.symmetries.discrete.size(), 3u);
  EXPECT_TRUE(m.mesh_closed_outward);  // derived again on reading
  const std::string bytes = io::SerializeModel(m);
  const PartModel back = io::ParseModel(bytes, "box.bpm");
  ExpectSameModel(m, back);
  EXPECT_EQ(io::SerializeModel(back), bytes);
  EXPECT_EQ(back.train_seconds, 0.0);
}

TEST(ModelFile, NearSymmetriesAreStoredAndComputedForOlderFiles) {
  // A bar with a bump on top at one end: end for end and upside down it is
  // the same bar but for the bump.
  TrainConfig c;
  c.sampling_rel = 0.06;
  c.view_count = 42;
  const PartModel m = TrainFromMesh(Voxels(8, 2, 3, 8.f, [](int i, int, int k) { return k < 2 || i == 0; }), c, "bar");
  ASSERT_FALSE(m.near_symmetries.empty());
  for (const Pose3d& S : m.near_symmetries) EXPECT_TRUE(IsRotation(S.linear(), 1e-9));
  const std::string bytes = io::SerializeModel(m);
  ExpectSameModel(m, io::ParseModel(bytes, "bar.bpm"));
  // A file from before the NSYM section (the last one): they are computed on reading.
  const std::size_t at = bytes.find("NSYM");
  ASSERT_NE(at, std::string::npos);
  std::string old = bytes.substr(0, at);
  const std::uint64_t size = old.size() - io::kModelHeaderBytes, sum = io::Fnv1a64(std::string_view(old).substr(io::kModelHeaderBytes));
  std::memcpy(old.data() + 16, &size, 8);
  std::memcpy(old.data() + 24, &sum, 8);
  ExpectSameModel(m, io::ParseModel(old, "old.bpm"));
}

TEST(ModelFile, WritesAtomicallyAndReadsBack) {
  const auto dir = std::filesystem::temp_directory_path() / ("binpick_model_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "box.bpm").string();
  io::WriteModel(path, TrainedBox());
  ExpectSameModel(TrainedBox(), io::ReadModel(path));
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1u) << "no temporary left behind";
  std::filesystem::remove_all(dir);
  EXPECT_THROW(io::ReadModel(path), InputError);
}

TEST(ModelFile, RejectsForeignCorruptTruncatedAndOtherVersions) {
  const std::string good = io::SerializeModel(TrainedBox());
  EXPECT_EQ(ErrorOf(""), "x.bpm: not a binpick model file");
  EXPECT_EQ(ErrorOf("ply\nformat ascii 1.0\n"), "x.bpm: not a binpick model file");
  EXPECT_EQ(ErrorOf(good.substr(0, 20)), "x.bpm: truncated (expected at least 32 bytes, found 20)");
  const std::string cut = good.substr(0, good.size() - 100);
  EXPECT_EQ(ErrorOf(cut), "x.bpm: truncated (expected " + std::to_string(good.size()) + " bytes, found " +
                              std::to_string(cut.size()) + ")");
  std::string v7 = good;
  v7[8] = 7;
  EXPECT_EQ(ErrorOf(v7), "x.bpm: model format version 7, this binpick reads version 1 — retrain with `binpick train`");
  // Every single-byte corruption of the payload is caught by the checksum.
  for (std::size_t at : {std::size_t(40), good.size() / 2, good.size() - 1}) {
    std::string bad = good;
    bad[at] = char(bad[at] ^ 0x5A);
    EXPECT_EQ(ErrorOf(bad), "x.bpm: checksum mismatch (file corrupt)") << "byte " << at;
  }
  EXPECT_NE(ErrorOf(good + "junk").find("unexpected data after the model"), std::string::npos);
}

// A payload that passes the checksum but lies about its contents is still refused.
TEST(ModelFile, RejectsInconsistentPayloadWithValidChecksum) {
  const std::string good = io::SerializeModel(TrainedBox());
  auto reseal = [](std::string bytes) {
    const std::uint64_t sum = io::Fnv1a64(std::string_view(bytes).substr(io::kModelHeaderBytes));
    std::memcpy(bytes.data() + 24, &sum, 8);
    return bytes;
  };
  // Section length of the first section (INFO) set beyond the file.
  std::string bad = good;
  const std::uint64_t huge = 1ull << 40;
  std::memcpy(bad.data() + io::kModelHeaderBytes + 4, &huge, 8);
  EXPECT_NE(ErrorOf(reseal(bad)).find("section length exceeds the file"), std::string::npos);
  // The name length inside INFO claims more than the section holds.
  bad = good;
  const std::uint32_t long_name = 1u << 30;
  std::memcpy(bad.data() + io::kModelHeaderBytes + 12, &long_name, 4);
  EXPECT_NE(ErrorOf(reseal(bad)).find("section INFO"), std::string::npos);
  // Random payload bytes, resealed: refused, never a crash.
  std::mt19937 rng(9);
  for (int trial = 0; trial < 200; ++trial) {
    std::string r = good;
    for (int k = 0; k < 4; ++k) r[io::kModelHeaderBytes + rng() % (r.size() - io::kModelHeaderBytes)] = char(rng());
    try {
      io::ParseModel(reseal(r), "x.bpm");
    } catch (const InputError&) {
    }
  }
}

TEST(ModelFile, ModelsInfoEntryHasBopFields) {
  const nlohmann::json j = io::ModelsInfoEntry(TrainedBox());
  EXPECT_NEAR(j["diameter"].get<double>(), std::sqrt(40.0 * 40 + 30 * 30 + 20 * 20), 1e-4);
  EXPECT_NEAR(j["min_x"].get<double>(), -20.0, 1e-5);
  EXPECT_NEAR(j["size_y"].get<double>(), 30.0, 1e-5);
  ASSERT_EQ(j["symmetries_discrete"].size(), 3u);
  EXPECT_EQ(j["symmetries_discrete"][0].size(), 16u);
  EXPECT_EQ(j["symmetries_discrete"][0][15].get<double>(), 1.0);
  EXPECT_FALSE(j.contains("symmetries_continuous"));
}

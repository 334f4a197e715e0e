// Plates lying flat on the support (SearchPlatesOnSupport): 2 mm cards on a
// bin floor, placed by hand (exact ground truth, no physics), seen by the
// Kinect-like preset at half its resolution with its noise (sigma about 2 mm
// and 2.9 mm depth steps at 1 m: each card is within the noise of the floor
// pixel by pixel).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "core/error.hpp"
#include "detect_test_util.hpp"
#include "detect/plate.hpp"
#include "detect/support_height.hpp"
#include "eval/pose_error.hpp"
#include "model/symmetry.hpp"
#include "model/train.hpp"
#include "sim/camera_presets.hpp"
#include "sim/noise.hpp"
#include "sim/parts.hpp"
#include "sim/physics.hpp"
#include "sim/simulate.hpp"

namespace binpick {
namespace {

using test::ComputePoseError;
using test::PoseError;

const PartModel& Model(const std::string& part) {
  static std::map<std::string, PartModel> cache;
  auto it = cache.find(part);
  if (it == cache.end()) {
    TrainConfig tc;
    tc.threads = 2;
    const sim::PartSymmetries known = sim::BuiltinSymmetries(part);
    it = cache.emplace(part, TrainFromMesh(sim::MakeBuiltinPart(part), tc, part, {},
                                           DeclaredSymmetries(known.discrete, known.continuous))).first;
  }
  return it->second;
}

// A part at (x, y) on the floor of the bin (world = floor centre, z up),
// turned by yaw degrees about the vertical, its lowest point `z` mm up.
struct Placed {
  std::string part;
  double x = 0, y = 0, yaw_deg = 0, z = 0;
  bool face_down = false;
  bool on_side = false;  // the part's z axis horizontal (a rod lying down)
};

struct PlateCase {
  sim::SimBin bin;
  sim::SceneImage image;
  Pose3d T_camera_world = Pose3d::Identity();
  DetectScene scene;
  DetectRoi roi;  // the bin's inside from `lift` (5) mm above the floor; the floor is its support
};

// The box starts `lift` mm above the floor; the image is the preset's
// resolution over `downscale`.
PlateCase MakeCase(const std::vector<Placed>& parts, std::uint64_t seed, double lift = 5, int downscale = 2) {
  PlateCase c;
  c.bin.bin = sim::BinGeometry{};
  c.bin.bin_mesh = sim::MakeBinMesh(c.bin.bin);
  std::map<std::string, int> type_of;
  for (const Placed& p : parts) {
    if (!type_of.count(p.part)) {
      type_of[p.part] = int(c.bin.types.size());
      c.bin.types.push_back(sim::BuiltinSimPart(p.part));
    }
    const TriangleMesh& mesh = c.bin.types[std::size_t(type_of[p.part])].mesh;
    sim::SimInstance inst;
    inst.type = type_of[p.part];
    Mat3d R = Eigen::AngleAxisd(p.yaw_deg * M_PI / 180, Vec3d::UnitZ()).toRotationMatrix();
    if (p.face_down) R = R * Eigen::AngleAxisd(M_PI, Vec3d::UnitX()).toRotationMatrix();
    if (p.on_side) R = R * Eigen::AngleAxisd(M_PI / 2, Vec3d::UnitX()).toRotationMatrix();
    double zmin = 1e30;
    for (const Vec3f& v : mesh.vertices) zmin = std::min(zmin, (R * v.cast<double>()).z());
    inst.T_world_object.linear() = R;
    inst.T_world_object.translation() = Vec3d(p.x, p.y, p.z - zmin);
    c.bin.instances.push_back(inst);
  }
  const sim::CameraPreset cam = sim::FindCameraPreset("kinect-640x480");
  const CameraIntrinsics K = cam.K.Scaled(cam.K.width / downscale, cam.K.height / downscale);
  std::mt19937_64 rng(seed);
  c.T_camera_world = sim::TopDownCameraPose(cam.mounting_distance_mm, 0, rng);
  sim::SceneImageConfig ic;
  ic.want_gray = false;
  c.image = sim::RenderSceneImage(c.bin, c.T_camera_world, K, ic);
  c.scene.depth = sim::ApplySensorNoise(c.image.depth, c.image.normals, K, cam.noise, rng);
  c.scene.K = K;
  const Vec3d inner = c.bin.bin.inner_size_mm;
  Pose3d T_world_box = Pose3d::Identity();
  T_world_box.translation() = Vec3d(0, 0, lift + 0.5 * (inner.z() - lift));
  c.roi.T_camera_box = c.T_camera_world * T_world_box;
  c.roi.box_size = Vec3d(inner.x(), inner.y(), inner.z() - lift);
  c.roi.support_below_box_mm = lift;
  return c;
}

Pose3d Gt(const PlateCase& c, std::size_t i) { return c.T_camera_world * c.bin.instances[i].T_world_object; }

DetectConfig Config(int threads = 2) {
  DetectConfig config;
  config.threads = threads;
  return config;
}

// Four cards apart on the floor, and a pair: one lying on the other, 12 mm
// and 12 degrees off it.
std::vector<Placed> Cards() {
  return {{"card", -120, -80, 10},  {"card", 20, -90, 75, 0, true}, {"card", 130, -60, -30},
          {"card", -110, 80, 95},   {"card", 60, 70, 20},           {"card", 68, 79, 32, 2.0}};
}

TEST(PlatesOnSupport, CardsFlatOnTheFloorAreFoundByTheirFootprints) {
  const PartModel& card = Model("card");
  ASSERT_LT(card.bbox_size.minCoeff(), 2 * card.sampling_step) << "the card is plate-like";
  for (std::uint64_t seed : {1u, 2u}) {
    const PlateCase c = MakeCase(Cards(), seed);
    const DetectResult r = Detect(c.scene, {&card}, Config(), c.roi);
    // Each card seen whole (GT visib >= 0.95) is found within 5 mm and 10
    // degrees: its outline is all that places a 2 mm plate in its plane, and
    // at half resolution (3.8 mm pixels) the yaw comes out 2-8 degrees off.
    int seen = 0;
    for (std::size_t g = 0; g < c.bin.instances.size(); ++g) {
      if (c.image.gt[g].visib_fract < 0.95) continue;
      ++seen;
      double best = 1e9;
      for (const Detection& d : r.instances) {
        const PoseError e = ComputePoseError(card, d.T_camera_object, Gt(c, g));
        if (e.translation_mm < 5 && e.rotation_deg < 10) best = std::min(best, e.translation_mm);
      }
      EXPECT_LT(best, 5) << "seed " << seed << ": card " << g << " not found within 5 mm and 10 degrees";
    }
    EXPECT_EQ(seen, 5) << "the card under the pair is covered";
    // Every detection is one of the cards, and the covered one ranks last.
    for (const Detection& d : r.instances) {
      double best_adi = 1e9;
      for (std::size_t g = 0; g < c.bin.instances.size(); ++g)
        best_adi = std::min(best_adi, eval::Adi(d.T_camera_object, Gt(c, g), card.samples.positions));
      EXPECT_LE(best_adi, 0.1 * card.diameter) << "seed " << seed << ": a detection that is no card (score " << d.score << ")";
      EXPECT_EQ(d.part, "card");
      EXPECT_GT(d.score, 0.6);
    }
    ASSERT_FALSE(r.instances.empty());
    // Of the pair, the card on top is the one read: no detection is nearer
    // the covered card than the one lying on it.
    for (const Detection& d : r.instances) {
      const double to_covered = eval::Adi(d.T_camera_object, Gt(c, 4), card.samples.positions);
      if (to_covered <= 0.1 * card.diameter) {
        EXPECT_LT(eval::Adi(d.T_camera_object, Gt(c, 5), card.samples.positions), to_covered)
            << "seed " << seed << ": the covered card is read";
      }
    }
  }
}

TEST(PlatesOnSupport, TheSameWithOneAndTwoThreads) {
  const PartModel& card = Model("card");
  const PlateCase c = MakeCase(Cards(), 3);
  const DetectResult a = Detect(c.scene, {&card}, Config(1), c.roi);
  const DetectResult b = Detect(c.scene, {&card}, Config(2), c.roi);
  ASSERT_EQ(a.instances.size(), b.instances.size());
  for (std::size_t i = 0; i < a.instances.size(); ++i) {
    EXPECT_EQ(a.instances[i].score, b.instances[i].score);
    EXPECT_TRUE(a.instances[i].T_camera_object.isApprox(b.instances[i].T_camera_object, 0));
  }
}

TEST(PlatesOnSupport, NoPlateOnABareFloorOrOnOtherParts) {
  const PartModel& card = Model("card");
  // A bare floor, and brackets, tees and rods lying on it: the card's
  // rectangle fits none of their footprints. (A disc's 4 mm flange can pass
  // for a card at this resolution: see SearchPlatesOnSupport.)
  for (const auto& parts : {std::vector<Placed>{},
                            std::vector<Placed>{{"bracket", -100, -60, 0}, {"tee", 80, 40, 20},
                                                {"rod", 0, 90, 30}, {"rod", 120, -90, -60}}}) {
    const PlateCase c = MakeCase(parts, 4);
    const PlateSupport support = [&] {
      PlateSupport s;
      s.T_camera_support = c.T_camera_world;
      s.half_extent_mm = 0.5 * c.bin.bin.inner_size_mm.head<2>();
      return s;
    }();
    PreparedScene prepared = PrepareScene(c.scene, SupportBandRoi(c.roi), card.sampling_step, Config());
    const std::vector<Detection> plates =
        SearchPlatesOnSupport(*prepared.organized, card, 0, support, c.roi, Config());
    EXPECT_TRUE(plates.empty()) << parts.size() << " parts: " << plates.size() << " plates, the best at score "
                                << (plates.empty() ? 0.0 : plates[0].score);
  }
}

TEST(PlatesOnSupport, NothingAboveTheBoxFloorIsNotAnErrorWhenPlatesMayLieBelowIt) {
  const PartModel& card = Model("card");
  const PlateCase c = MakeCase({{"card", 30, 20, 40}}, 5);
  const DetectResult r = Detect(c.scene, {&card}, Config(), c.roi);
  ASSERT_EQ(r.instances.size(), 1u);
  EXPECT_LE(eval::Adi(r.instances[0].T_camera_object, Gt(c, 0), card.samples.positions), 0.05 * card.diameter);
  // A box 30 mm off the floor without a support below it holds no depth at
  // all: a clear error.
  DetectRoi no_support = c.roi;
  no_support.T_camera_box = c.T_camera_world * Pose3d(Eigen::Translation3d(0, 0, 30 + 0.5 * (c.bin.bin.inner_size_mm.z() - 30)));
  no_support.box_size = c.bin.bin.inner_size_mm - Vec3d(20, 20, 30);
  no_support.support_below_box_mm = 0;
  EXPECT_THROW(Detect(c.scene, {&card}, Config(), no_support), InputError);
  // Turned off, the card on the floor is not found.
  DetectConfig off = Config();
  off.plates.enabled = false;
  EXPECT_TRUE(Detect(c.scene, {&card}, off, c.roi).instances.empty());
}

// Parts resting on the floor with their top inside the box's floor margin
// (RefineHeightOnSupport): pick planning's box starts 5 mm + 2 sigma above a
// Kinect bin's floor at 640 x 480, 8.5 mm here, above the top of a ring lying
// flat (8 mm thick). ICP sees only the pixels that noise lifted into the box
// and reads such a ring about 2.4 mm high; refitted to every pixel under its
// top face it comes out at its height. A disc's 4 mm flange lies under the
// margin beside its 10 mm hub, and a rod lying down (12 mm) reaches into the
// box: the floor beside them must not pull them down.
double HeightError(const PlateCase& c, const Detection& d, std::size_t g) {
  return (c.T_camera_world.inverse() * d.T_camera_object).translation().z() - c.bin.instances[g].T_world_object.translation().z();
}

// With both searches: the fast one's references are another set, and the
// refit must not depend on which reading of a ring the voting found (judged
// with the pixels under the box discounted, the true height of a ring read
// from a lower-scoring reading fell under the minimum score).
class SupportHeight : public ::testing::TestWithParam<bool> {};

TEST_P(SupportHeight, PartsLyingOnTheFloorUnderTheBoxMarginAreReadAtTheirHeight) {
  const DetectConfig config = GetParam() ? WithFastSearch(Config()) : Config();
  const std::vector<Placed> rings = {{"ring", -130, -80, 0},        {"ring", 0, -85, 0, 0, true},
                                     {"ring", 125, -80, 0},         {"ring", -125, 75, 0, 0, true},
                                     {"ring", 5, 80, 0},            {"ring", 130, 75, 0, 0, true}};
  const std::vector<Placed> others = {{"disc", -110, -60, 10},      {"disc", 20, -70, 40, 0, true},
                                      {"rod", 110, 40, 30, 0, false, true}, {"rod", -60, 80, -20, 0, false, true}};
  for (const auto& [parts, name] : {std::pair{rings, "ring"}, std::pair{others, "other"}}) {
    std::vector<const PartModel*> models;
    std::vector<std::string> names;
    for (const Placed& p : parts)
      if (std::find(names.begin(), names.end(), p.part) == names.end()) names.push_back(p.part);
    for (const std::string& n : names) models.push_back(&Model(n));
    const PlateCase c = MakeCase(parts, 7, 8.5, 1);
    DetectConfig off = config;
    off.support_height.enabled = false;
    const DetectResult before = Detect(c.scene, models, off, c.roi);
    const DetectResult after = Detect(c.scene, models, config, c.roi);
    double sum_before = 0, sum_after = 0;
    int n = 0;
    for (std::size_t g = 0; g < c.bin.instances.size(); ++g) {
      const PartModel& m = Model(parts[g].part);
      auto nearest = [&](const DetectResult& r) -> const Detection* {
        const Detection* best = nullptr;
        double best_adi = 0.1 * m.diameter;
        for (const Detection& d : r.instances) {
          if (d.part != parts[g].part) continue;
          const double a = eval::Adi(d.T_camera_object, Gt(c, g), m.samples.positions);
          if (a < best_adi) best_adi = a, best = &d;
        }
        return best;
      };
      const Detection* b = nearest(before);
      const Detection* a = nearest(after);
      // Every ring is found; a part the voting finds is not lost by the refit.
      if (parts[g].part == "ring" || b) {
        ASSERT_NE(a, nullptr) << name << " " << g << " (" << parts[g].part << ") not found";
        EXPECT_LT(std::abs(HeightError(c, *a, g)), 1.0) << parts[g].part << " " << g << " read off its height";
      }
      if (a && b) {
        sum_before += std::abs(HeightError(c, *b, g));
        sum_after += std::abs(HeightError(c, *a, g));
        ++n;
      }
    }
    ASSERT_GT(n, 0);
    if (std::string(name) == "ring") {
      EXPECT_GT(sum_before / n, 1.5) << "the rings lie under the margin: ICP alone reads them high (mean height error "
                                     << sum_before / n << " mm without the refit, " << sum_after / n
                                     << " mm with it, " << n << " parts)";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Search, SupportHeight, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& info) { return info.param ? "fast" : "default"; });

}  // namespace
}  // namespace binpick

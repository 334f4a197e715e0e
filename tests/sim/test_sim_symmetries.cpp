// The built-in parts' analytic symmetries (BuiltinSymmetries) checked against
// their meshes: each declared rotation maps a dense surface sampling onto the
// mesh (exact point-to-triangle distance, sim/symmetry_oracle.hpp), rotations
// that are not declared do not, among the 24 axis-aligned turns about the
// surface centroid exactly the declared ones fit, only the built-in mesh under
// its name has them (KnownSymmetries), and the BOP dataset writer puts them
// into models_info.json. What training finds and makes of them on these
// parts is tested in tests/model/test_builtin_symmetries.cpp.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "io/bop.hpp"
#include "sim/dataset.hpp"
#include "sim/mesh_builders.hpp"
#include "sim/parts.hpp"
#include "sim/simulate.hpp"
#include "sim/symmetry_oracle.hpp"

namespace binpick::sim {
namespace {
namespace fs = std::filesystem;
using namespace oracle;

TEST(SimSymmetries, AnalyticListIsAsDocumented) {
  auto counts = [](const std::string& n) {
    const PartSymmetries s = BuiltinSymmetries(n);
    return std::make_pair(s.discrete.size(), s.continuous.size());
  };
  EXPECT_EQ(counts("bracket"), std::make_pair(std::size_t(0), std::size_t(0)));
  EXPECT_EQ(counts("tee"), std::make_pair(std::size_t(1), std::size_t(0)));
  EXPECT_EQ(counts("ring"), std::make_pair(std::size_t(1), std::size_t(1)));
  EXPECT_EQ(counts("card"), std::make_pair(std::size_t(3), std::size_t(0)));
  EXPECT_EQ(counts("rod"), std::make_pair(std::size_t(0), std::size_t(0)));
  EXPECT_EQ(counts("disc"), std::make_pair(std::size_t(0), std::size_t(1)));
  EXPECT_THROW(BuiltinSymmetries("gear"), UsageError);
  for (const std::string& n : Names()) {
    const PartSymmetries s = BuiltinSymmetries(n);
    for (const Pose3d& D : s.discrete) {
      EXPECT_LT((D.linear() * D.linear().transpose() - Mat3d::Identity()).norm(), 1e-12) << n;
      EXPECT_NEAR(D.linear().determinant(), 1.0, 1e-12) << n;
      EXPECT_FALSE((D.matrix() - Pose3d::Identity().matrix()).norm() < 1e-9) << n << ": identity listed";
      // Closed under composition, up to the continuous rotations (BOP's contract).
      for (const Pose3d& E : s.discrete) EXPECT_TRUE(Declared(s, D * E)) << n;
    }
    for (const SymmetryAxis& a : s.continuous) EXPECT_NEAR(a.axis.norm(), 1.0, 1e-12) << n;
  }
}

TEST(SimSymmetries, DeclaredRotationsMapTheMeshOntoItself) {
  for (const std::string& n : Names()) {
    const Part& part = GetPart(n);
    const PartSymmetries s = BuiltinSymmetries(n);
    for (const Pose3d& D : s.discrete) {
      EXPECT_TRUE(part.Fits(D)) << n << " discrete: " << Describe(part.Measure(D));
    }
    for (const SymmetryAxis& a : s.continuous) {
      for (double deg : {17.0, 90.0, 133.0, 241.0}) {
        const Pose3d T = Turn(a.axis, deg * kDeg, a.offset);
        EXPECT_TRUE(part.Fits(T)) << n << " continuous at " << deg << " deg: " << Describe(part.Measure(T));
        for (const Pose3d& D : s.discrete)  // the combinations BOP generates
          EXPECT_TRUE(part.Fits(T * D)) << n << " discrete x continuous at " << deg << " deg: " << Describe(part.Measure(T * D));
      }
    }
  }
}

TEST(SimSymmetries, RotationsThatAreNotSymmetriesMoveTheSurface) {
  const std::vector<std::pair<std::string, Pose3d>> cases = {
      {"bracket", Turn(Vec3d::UnitZ(), M_PI, GetPart("bracket").centroid)},
      {"bracket", Turn(Vec3d::UnitX(), M_PI, GetPart("bracket").centroid)},
      {"bracket", Turn(Vec3d(1, 1, 1), 2 * M_PI / 3, GetPart("bracket").centroid)},
      {"tee", Turn(Vec3d::UnitZ(), M_PI / 2)},
      {"tee", Turn(Vec3d::UnitX(), M_PI)},
      {"ring", Turn(Vec3d::UnitX(), M_PI / 2)},
      {"card", Turn(Vec3d::UnitZ(), M_PI / 2)},
      {"rod", Turn(Vec3d::UnitZ(), M_PI / 2)},  // the flat moves
      {"rod", Turn(Vec3d::UnitZ(), M_PI)},
      {"rod", Turn(Vec3d::UnitX(), M_PI)},       // the collar moves
      {"disc", Turn(Vec3d::UnitX(), M_PI, GetPart("disc").centroid)},
  };
  for (const auto& [n, T] : cases) {
    const Deviation d = GetPart(n).Measure(T);
    EXPECT_GT(d.max_mm, kMissMaxMm) << n << ": " << Describe(d);
    EXPECT_FALSE(Declared(BuiltinSymmetries(n), T)) << n;
  }
  // The rod's flat is 2 mm deep: a turn about the axis moves it by about that.
  EXPECT_NEAR(GetPart("rod").Measure(Turn(Vec3d::UnitZ(), M_PI)).max_mm, 2.0, 0.3);
}

// Completeness: of the 24 rotations of the cube about the surface centroid,
// exactly those in the declared group fit the mesh.
TEST(SimSymmetries, AmongAxisAlignedTurnsExactlyTheDeclaredOnesFit) {
  std::vector<Mat3d> cube;
  for (int p = 0; p < 6; ++p) {
    int perm[3] = {0, 1, 2};
    for (int k = 0; k < p; ++k) std::next_permutation(perm, perm + 3);
    for (int signs = 0; signs < 8; ++signs) {
      Mat3d R = Mat3d::Zero();
      for (int r = 0; r < 3; ++r) R(r, perm[r]) = (signs >> r) & 1 ? -1.0 : 1.0;
      if (R.determinant() > 0) cube.push_back(R);
    }
  }
  ASSERT_EQ(cube.size(), 24u);
  for (const std::string& n : Names()) {
    const Part& part = GetPart(n);
    const PartSymmetries s = BuiltinSymmetries(n);
    for (const Mat3d& R : cube) {
      Pose3d T = Pose3d::Identity();
      T.linear() = R;
      T.translation() = part.centroid - R * part.centroid;
      const Deviation d = part.Measure(T);
      const bool fits = part.Fits(T);
      // The meshed tee's centroid lies 0.007 mm off its axis.
      EXPECT_EQ(fits, Declared(s, T, 0.05)) << n << " R =\n" << R << "\n" << Describe(d);
      if (!fits) {
        EXPECT_GT(d.max_mm, kMissMaxMm) << n << ": neither a fit nor a clear miss: " << Describe(d);
      }
    }
  }
}

TEST(SimSymmetries, DatasetWritesThemIntoModelsInfo) {
  const fs::path root = fs::temp_directory_path() / ("binpick_sim_symmetries_" + std::to_string(::getpid()));
  fs::remove_all(root);
  DatasetConfig c;
  c.sim.bin.inner_size_mm = Vec3d(200, 200, 100);
  c.sim.parts.push_back({BuiltinSimPart("ring"), 2});
  c.sim.parts.push_back({BuiltinSimPart("card"), 1});
  // A mesh from a file keeps empty lists, even under a built-in name.
  c.sim.parts.push_back({MeshSimPart(MakeBuiltinPart("ring"), "ring.ply", nullptr), 1});
  c.sim.parts.push_back({MeshSimPart(MakeBox(Vec3f(30, 20, 10)), "ring", nullptr), 1});
  c.noise = false;
  c.scenes = 1;
  WriteBopDataset(c, root.string());
  const auto info = io::ReadModelsInfo((root / "models" / "models_info.json").string());
  ASSERT_EQ(info.size(), 4u);
  const BopModelInfo& ring = info.at(1);
  ASSERT_EQ(ring.symmetries_continuous.size(), 1u);
  EXPECT_LT((ring.symmetries_continuous[0].axis - Vec3d::UnitZ()).norm(), 1e-9);
  EXPECT_LT(ring.symmetries_continuous[0].offset.norm(), 1e-9);
  ASSERT_EQ(ring.symmetries_discrete.size(), 1u);
  EXPECT_LT((ring.symmetries_discrete[0].matrix() - Turn(Vec3d::UnitX(), M_PI).matrix()).norm(), 1e-6);
  const BopModelInfo& card = info.at(2);
  EXPECT_TRUE(card.symmetries_continuous.empty());
  ASSERT_EQ(card.symmetries_discrete.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_LT((card.symmetries_discrete[i].matrix() - BuiltinSymmetries("card").discrete[i].matrix()).norm(), 1e-6);
  for (int id : {3, 4}) {
    EXPECT_TRUE(info.at(id).symmetries_discrete.empty()) << id;
    EXPECT_TRUE(info.at(id).symmetries_continuous.empty()) << id;
  }
  fs::remove_all(root);
}

// `binpick train tee`, the simulator's BOP files (models_info.json) and the
// benchmarks train the built-in parts with KnownSymmetries: only the
// built-in mesh under its built-in name has them.
TEST(SimSymmetries, OnlyTheBuiltInMeshUnderItsNameHasKnownSymmetries) {
  const SimPartType tee = BuiltinSimPart("tee");
  const std::optional<PartSymmetries> known = KnownSymmetries(tee);
  ASSERT_TRUE(known);
  ASSERT_EQ(known->discrete.size(), 1u);
  EXPECT_TRUE(known->discrete[0].isApprox(BuiltinSymmetries("tee").discrete[0]));
  SimPartType renamed = tee;
  renamed.name = "tee.ply";
  EXPECT_FALSE(KnownSymmetries(renamed));
  SimPartType edited = tee;
  edited.mesh.vertices[0].x() += 0.5f;
  EXPECT_FALSE(KnownSymmetries(edited));
  const std::optional<PartSymmetries> ring = KnownSymmetries(BuiltinSimPart("ring"));
  ASSERT_TRUE(ring);
  EXPECT_EQ(ring->continuous.size(), 1u);
}

}  // namespace
}  // namespace binpick::sim

#include <gtest/gtest.h>

#include <random>

#include "model/ppf.hpp"
#include "model/ppf_table.hpp"

using namespace binpick;

namespace {

Vec3f RandomUnit(std::mt19937& rng) {
  std::normal_distribution<float> g(0, 1);
  Vec3f v;
  do v = Vec3f(g(rng), g(rng), g(rng));
  while (v.norm() < 1e-3f);
  return v.normalized();
}

Pose3f RandomPose(std::mt19937& rng) {
  std::uniform_real_distribution<float> t(-200, 200);
  Pose3f T = Pose3f::Identity();
  T.linear() = Eigen::AngleAxisf(std::uniform_real_distribution<float>(0, float(M_PI))(rng), RandomUnit(rng)).toRotationMatrix();
  T.translation() = Vec3f(t(rng), t(rng), t(rng));
  return T;
}

PointCloud RandomCloud(std::mt19937& rng, std::size_t n, float extent) {
  std::uniform_real_distribution<float> u(-extent, extent);
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.positions.emplace_back(u(rng), u(rng), u(rng));
    c.normals.push_back(RandomUnit(rng));
  }
  c.width = int(n);
  c.height = 1;
  return c;
}

}  // namespace

// Drost Eq. (1) is invariant under rigid motion, and the local coordinates
// (m_r, alpha) recover the motion: T = T_align(s_r)^-1 Rx(alpha_s - alpha_m) T_align(m_r).
TEST(Ppf, InvariantUnderRandomRigidMotions) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-50, 50);
  for (int trial = 0; trial < 500; ++trial) {
    const Vec3f p1(u(rng), u(rng), u(rng)), p2(u(rng), u(rng), u(rng));
    const Vec3f n1 = RandomUnit(rng), n2 = RandomUnit(rng);
    const Pose3f T = RandomPose(rng);
    const Vec3f q1 = T * p1, q2 = T * p2, m1 = T.linear() * n1, m2 = T.linear() * n2;
    const Eigen::Vector4f f = ComputePpf(p1, n1, p2, n2), g = ComputePpf(q1, m1, q2, m2);
    EXPECT_NEAR(f[0], g[0], 1e-3f);
    for (int k = 1; k < 4; ++k) EXPECT_NEAR(f[k], g[k], 2e-4f) << "trial " << trial << " component " << k;

    const Pose3f Tm = AlignToXAxis(p1, n1), Ts = AlignToXAxis(q1, m1);
    EXPECT_LT((Tm * p1).norm(), 1e-3f);
    EXPECT_LT((Tm.linear() * n1 - Vec3f::UnitX()).norm(), 1e-5f);
    const float am = PlaneAngle(Tm, p2), as = PlaneAngle(Ts, q2);
    const Pose3f recovered = Ts.inverse() * Eigen::AngleAxisf(as - am, Vec3f::UnitX()) * Tm;
    EXPECT_LT((recovered.linear() - T.linear()).norm(), 1e-3f) << "trial " << trial;
    EXPECT_LT((recovered.translation() - T.translation()).norm(), 2e-2f) << "trial " << trial;
  }
}

TEST(Ppf, AlignHandlesNormalsAlongMinusX) {
  const Pose3f T = AlignToXAxis(Vec3f(1, 2, 3), -Vec3f::UnitX());
  EXPECT_LT((T.linear() * -Vec3f::UnitX() - Vec3f::UnitX()).norm(), 1e-6f);
  EXPECT_LT((T * Vec3f(1, 2, 3)).norm(), 1e-5f);
}

// The CSR table against a brute-force list of every ordered pair.
TEST(PpfTable, MatchesBruteForceAndIsSorted) {
  std::mt19937 rng(11);
  const PointCloud cloud = RandomCloud(rng, 80, 20);
  PpfBuildConfig config;
  config.quantizer = PpfQuantizer::Make(50.0f, 2.0f, float(12 * M_PI / 180));
  config.threads = 3;
  const PpfTable t = BuildPpfTable(cloud, config);
  ASSERT_EQ(t.offsets.size(), std::size_t(config.quantizer.KeyCount()) + 1);
  std::size_t expected = 0;
  for (std::size_t r = 0; r < cloud.size(); ++r)
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      if (i == r) continue;
      const auto key = config.quantizer.Key(ComputePpf(cloud.positions[r], cloud.normals[r], cloud.positions[i], cloud.normals[i]));
      if (key == UINT32_MAX) continue;
      ++expected;
      const float alpha = PlaneAngle(AlignToXAxis(cloud.positions[r], cloud.normals[r]), cloud.positions[i]);
      bool found = false;
      for (std::uint32_t e = t.offsets[key]; e < t.offsets[key + 1]; ++e)
        found = found || (t.entries[e].model_point == r && t.entries[e].alpha_model == alpha);
      EXPECT_TRUE(found) << r << " " << i;
    }
  EXPECT_EQ(t.entries.size(), expected);
  for (std::size_t k = 0; k + 1 < t.offsets.size(); ++k)
    for (std::uint32_t e = t.offsets[k]; e + 1 < t.offsets[k + 1]; ++e) {
      const PpfEntry &a = t.entries[e], &b = t.entries[e + 1];
      EXPECT_TRUE(a.model_point < b.model_point || (a.model_point == b.model_point && a.alpha_model <= b.alpha_model));
    }
}

TEST(PpfTable, VisibilityFilterKeepsOnlyCoVisiblePairs) {
  std::mt19937 rng(5);
  const PointCloud cloud = RandomCloud(rng, 40, 10);
  // Two "views": points 0..19 seen in view 0, points 15..39 in view 1.
  std::vector<std::uint64_t> bits(cloud.size(), 0);
  for (std::size_t i = 0; i < cloud.size(); ++i) bits[i] = (i < 20 ? 1u : 0u) | (i >= 15 ? 2u : 0u);
  PpfBuildConfig config;
  config.quantizer = PpfQuantizer::Make(40.0f, 2.0f, float(12 * M_PI / 180));
  config.visibility = &bits;
  config.visibility_words = 1;
  const PpfTable t = BuildPpfTable(cloud, config);
  std::size_t expected = 0;
  for (std::size_t r = 0; r < cloud.size(); ++r)
    for (std::size_t i = 0; i < cloud.size(); ++i)
      if (i != r && (bits[r] & bits[i])) ++expected;
  EXPECT_EQ(t.entries.size(), expected);
  for (std::size_t k = 0; k + 1 < t.offsets.size(); ++k)
    for (std::uint32_t e = t.offsets[k]; e < t.offsets[k + 1]; ++e) EXPECT_LT(t.entries[e].model_point, cloud.size());
}

// References: only the flagged samples are m_r, every sample is still an
// m_i.
TEST(PpfTable, TheReferenceMaskLimitsTheEntries) {
  std::mt19937 rng(6);
  const PointCloud cloud = RandomCloud(rng, 40, 10);
  PpfBuildConfig config;
  config.quantizer = PpfQuantizer::Make(40.0f, 2.0f, float(12 * M_PI / 180));
  const std::size_t all = BuildPpfTable(cloud, config).entries.size();
  std::vector<std::uint8_t> refs(cloud.size(), 0);
  for (std::size_t i = 0; i < cloud.size(); ++i) refs[i] = i % 3 == 0;
  config.references = &refs;
  const PpfTable t = BuildPpfTable(cloud, config);
  std::vector<std::size_t> per_ref(cloud.size(), 0);
  for (const PpfEntry& e : t.entries) per_ref[e.model_point]++;
  std::size_t n_refs = 0;
  for (std::size_t r = 0; r < cloud.size(); ++r) {
    n_refs += refs[r];
    // Every other point lies within the quantiser's range: a reference has a pair with each.
    EXPECT_EQ(per_ref[r], refs[r] ? cloud.size() - 1 : 0u) << r;
  }
  EXPECT_EQ(t.entries.size(), all / cloud.size() * n_refs);
}

TEST(PpfTable, IdenticalForAnyThreadCount) {
  std::mt19937 rng(3);
  const PointCloud cloud = RandomCloud(rng, 300, 30);
  PpfBuildConfig config;
  config.quantizer = PpfQuantizer::Make(110.0f, 3.0f, float(12 * M_PI / 180));
  config.threads = 1;
  const PpfTable a = BuildPpfTable(cloud, config);
  config.threads = 4;
  const PpfTable b = BuildPpfTable(cloud, config);
  EXPECT_EQ(a.offsets, b.offsets);
  ASSERT_EQ(a.entries.size(), b.entries.size());
  for (std::size_t i = 0; i < a.entries.size(); ++i) {
    EXPECT_EQ(a.entries[i].model_point, b.entries[i].model_point);
    EXPECT_EQ(a.entries[i].alpha_model, b.entries[i].alpha_model);
  }
}

TEST(PpfTable, EmptyAndSinglePointGiveEmptyTables) {
  PpfBuildConfig config;
  config.quantizer = PpfQuantizer::Make(10.0f, 1.0f, float(12 * M_PI / 180));
  PointCloud one;
  one.positions.emplace_back(0, 0, 0);
  one.normals.emplace_back(0, 0, 1);
  const PpfTable t = BuildPpfTable(one, config);
  EXPECT_TRUE(t.entries.empty());
  EXPECT_EQ(t.offsets.size(), std::size_t(config.quantizer.KeyCount()) + 1);
}

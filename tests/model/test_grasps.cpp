#include <gtest/gtest.h>

#include "core/error.hpp"
#include "model/grasps.hpp"
#include "model/sampling.hpp"
#include "model/test_meshes.hpp"

using namespace binpick;
using namespace binpick::testing;

namespace {

struct Prepared {
  DenseSurface dense;
  PointCloud samples;
  GraspSurface surface;
};

std::unique_ptr<Prepared> Prepare(const TriangleMesh& m, double cup_radius) {
  auto p = std::make_unique<Prepared>();
  const double d = ComputeMeshStats(m).diameter;
  const double step = 0.04 * d;
  p->dense = SampleSurfaceDense(m, std::min(step / 4, cup_radius / 6), 1);
  p->samples = SubsampleUniform(p->dense.positions, p->dense.normals, step, 30.0 * M_PI / 180.0, 2);
  p->surface.dense_positions = &p->dense.positions;
  p->surface.dense_normals = &p->dense.normals;
  p->surface.dense_spacing = p->dense.spacing;
  p->surface.samples = &p->samples;
  p->surface.centre = SurfaceCentroid(m);
  p->surface.diameter = d;
  p->surface.sampling_step = step;
  return p;
}

}  // namespace

// Box 100 x 60 x 20: suction on faces, never within a cup radius of an edge.
TEST(Grasps, SuctionOnFlatFacesAwayFromEdges) {
  const TriangleMesh m = Box(100, 60, 20);
  const auto p = Prepare(m, 8.0);
  GraspConfig c;
  c.cup_radius_mm = 8.0;
  const Grasps g = GenerateGrasps(p->surface, c, 2);
  ASSERT_GT(g.suction.size(), 5u);
  EXPECT_LE(g.suction.size(), c.max_suction);
  const Vec3f half(50, 30, 10);
  for (const SuctionGrasp& s : g.suction) {
    // On a face: the approach is minus its outward normal, the point on its plane.
    int axis = 0;
    s.approach.cwiseAbs().maxCoeff(&axis);
    EXPECT_NEAR(std::abs(s.approach[axis]), 1.0f, 1e-3f);
    EXPECT_NEAR(s.position[axis] * -s.approach[axis], half[axis], 1e-3f);
    for (int k = 0; k < 3; ++k)
      if (k != axis) {
        EXPECT_GE(half[k] - std::abs(s.position[k]), 8.0f - 0.5f) << "too close to an edge";
      }
    EXPECT_GE(s.flat_radius_mm, 8.0f);
    EXPECT_GE(s.quality, 0.0f);
    EXPECT_LE(s.quality, 1.0f);
  }
  // Best first, and the best is on a large face near the centre.
  for (std::size_t i = 1; i < g.suction.size(); ++i) EXPECT_GE(g.suction[i - 1].quality, g.suction[i].quality);
  EXPECT_GT(std::abs(g.suction[0].approach.z()), 0.99f);
}

TEST(Grasps, NoSuctionOnANarrowCylinder) {
  const TriangleMesh m = Cylinder(6, 60, 64);
  const auto p = Prepare(m, 10.0);
  GraspConfig c;
  c.cup_radius_mm = 10.0;
  const Grasps g = GenerateGrasps(p->surface, c, 1);
  EXPECT_TRUE(g.suction.empty());
  // It can be pinched across its 12 mm diameter, or end to end (60 mm).
  ASSERT_FALSE(g.parallel.empty());
  std::size_t across = 0;
  for (const ParallelGrasp& q : g.parallel) {
    const bool end_to_end = std::abs(q.closing_axis.z()) > 0.96f;
    if (end_to_end) {
      EXPECT_GE(q.width_mm, 60.0f - 1e-3f);
      EXPECT_LE(q.width_mm, 60.0f / 0.96f);
    } else {
      ++across;
      EXPECT_LT(std::abs(q.closing_axis.z()), 0.27f);
      EXPECT_GE(q.width_mm, 12.0f * 0.96f);
      EXPECT_LE(q.width_mm, 12.0f / 0.96f);
    }
    EXPECT_LT(std::abs(q.approach.dot(q.closing_axis)), 1e-3f);
  }
  EXPECT_GT(across, 0u);
}

// A 12 mm bar 120 mm long: each spot along it has a dozen closing directions
// 15 deg apart, all of them distinct grasps. At most 4 are kept within 0.15 x
// the diameter of each other, and together they still cover the bar from end
// to end. (The tee, where ranking by quality alone left the run without a
// grasp, is in test_pick_sim.)
TEST(Grasps, ParallelGraspsAreSpreadOverThePart) {
  const TriangleMesh m = Cylinder(6, 120, 64);
  const auto p = Prepare(m, 10.0);
  GraspConfig c;
  const Grasps g = GenerateGrasps(p->surface, c, 2);
  ASSERT_GE(g.parallel.size(), 16u);  // about 6 spots of 4 along the bar
  ASSERT_LE(g.parallel.size(), c.max_parallel);
  const float region = float(c.parallel_region_rel * p->surface.diameter);
  float lo = 0, hi = 0;
  for (std::size_t i = 0; i < g.parallel.size(); ++i) {
    const ParallelGrasp& q = g.parallel[i];
    if (std::abs(q.closing_axis.z()) < 0.27f) lo = std::min(lo, q.center.z()), hi = std::max(hi, q.center.z());
    std::size_t better_nearby = 0;
    for (std::size_t j = 0; j < i; ++j) better_nearby += (g.parallel[j].center - q.center).norm() < region;
    EXPECT_LT(better_nearby, c.max_parallel_per_region) << "grasp " << i;
  }
  EXPECT_LT(lo, -40.0f);
  EXPECT_GT(hi, 40.0f);
}

TEST(Grasps, ParallelJawsRespectTheMaximumWidth) {
  const TriangleMesh m = Box(100, 60, 20);
  const auto p = Prepare(m, 10.0);
  GraspConfig c;
  c.max_jaw_width_mm = 80;
  const Grasps g = GenerateGrasps(p->surface, c, 2);
  ASSERT_FALSE(g.parallel.empty());
  for (const ParallelGrasp& q : g.parallel) {
    EXPECT_LE(q.width_mm, 80.0f);
    EXPECT_LT(std::abs(q.closing_axis.x()), 0.3f) << "100 mm is wider than the jaws";
    const bool across_z = std::abs(q.closing_axis.z()) > 0.96f, across_y = std::abs(q.closing_axis.y()) > 0.96f;
    EXPECT_TRUE(across_z || across_y);
    const float w = across_z ? 20.0f : 60.0f;  // up to 1 / cos(15 deg) longer when tilted
    EXPECT_GE(q.width_mm, w - 1e-3f);
    EXPECT_LE(q.width_mm, w / 0.96f);
    EXPECT_NEAR(std::abs(q.approach.norm()), 1.0f, 1e-4f);
  }
}

TEST(Grasps, UserFileParsesAndValidates) {
  const Grasps g = ParseGraspsJson(R"({"suction": [{"position": [1, 2, 3], "approach": [0, 0, -2]}],
    "parallel": [{"center": [0, 0, 0], "closing_axis": [1, 0, 0], "approach": [0, 0, -1], "width_mm": 30, "quality": 0.5}]})",
                                   "g.json");
  EXPECT_TRUE(g.user_defined);
  ASSERT_EQ(g.suction.size(), 1u);
  EXPECT_EQ(g.suction[0].position, Vec3f(1, 2, 3));
  EXPECT_EQ(g.suction[0].approach, Vec3f(0, 0, -1));
  EXPECT_EQ(g.suction[0].quality, 1.0f);
  ASSERT_EQ(g.parallel.size(), 1u);
  EXPECT_EQ(g.parallel[0].width_mm, 30.0f);
  const Grasps back = ParseGraspsJson(GraspsToJson(g).dump(), "round.json");
  EXPECT_EQ(back.parallel[0].closing_axis, g.parallel[0].closing_axis);

  auto message = [](const std::string& text) {
    try {
      ParseGraspsJson(text, "g.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("suction: []").find("YAML is not supported"), std::string::npos);
  EXPECT_NE(message(R"({"suction": [{"position": [1, 2]}]})").find("suction[0]: \"position\""), std::string::npos);
  EXPECT_NE(message(R"({"suction": [{"position": [1, 2, 3], "approach": [0, 0, 0]}]})").find("non-zero"), std::string::npos);
  EXPECT_NE(message(R"({"parallel": [{"center": [0,0,0], "closing_axis": [1,0,0], "approach": [1,0,0], "width_mm": 3}]})")
                .find("perpendicular"),
            std::string::npos);
  EXPECT_NE(message(R"({"grasps": []})").find("unknown key"), std::string::npos);
}

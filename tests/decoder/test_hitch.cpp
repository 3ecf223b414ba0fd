#include <gtest/gtest.h>

#include "furrow/common/error.hpp"
#include "furrow/decoder/hitch.hpp"
#include "support/doc_blocks.hpp"

using namespace furrow::decoder;
using nlohmann::json;

// docs/hitch.md's worked example, by hand: the numbers there are printed to 0.01 N, so
// 0.01 N is the tolerance.
TEST(Hitch, WorkedExampleFromDocs) {
  const auto g = HitchGeometry::from_json(json::parse(furrow::testing::doc_block("docs/hitch.md", "geometry-example")), "doc");
  const auto links = g.links_at(220);
  const Vec3 F = links.implement_force(-1500, 3100, 2900);
  EXPECT_NEAR(F.x, 4294.32, 0.01);
  EXPECT_NEAR(F.z, 1038.71, 0.01);
  EXPECT_NEAR(F.y, -33.97, 0.01);
}

TEST(Hitch, InterpolatesBetweenRowsAndHoldsOutside) {
  const auto& g = HitchGeometry::builtin_default();
  const auto r = g.at_depth(200);
  EXPECT_DOUBLE_EQ(r.top_link_angle_deg, 7.0);
  EXPECT_DOUBLE_EQ(r.lower_link_angle_deg, 10.5);
  EXPECT_DOUBLE_EQ(g.at_depth(100).top_link_angle_deg, 6.0);
  EXPECT_DOUBLE_EQ(g.at_depth(400).lower_link_angle_deg, 15.0);
}

TEST(Hitch, InverseReproducesForce) {
  const auto links = HitchGeometry::builtin_default().links_at(240);
  const Vec3 want{5000, -120, 1700};
  const auto T = links.link_forces_for(want);
  const Vec3 got = links.implement_force(T[0], T[1], T[2]);
  EXPECT_NEAR(got.x, want.x, 1e-9 * 5000);
  EXPECT_NEAR(got.y, want.y, 1e-9 * 5000);
  EXPECT_NEAR(got.z, want.z, 1e-9 * 5000);
  // With that much upward pull relative to draft, the top link is in compression.
  EXPECT_LT(T[0], 0);
}

TEST(Hitch, HorizontalLinksPullStraight) {
  HitchRow flat{200, 0, 0, 0};
  const auto links = HitchLinks::from_row(flat);
  const Vec3 F = links.implement_force(100, 200, 300);
  EXPECT_DOUBLE_EQ(F.x, 600);
  EXPECT_DOUBLE_EQ(F.z, 0);
}

TEST(Hitch, BadGeometryNamesRow) {
  auto msg = [](const char* t) {
    try {
      HitchGeometry::from_json(json::parse(t), "geom.json");
    } catch (const furrow::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(msg(R"({"rows":[{"depth_setpoint_mm":220,"top_link_angle_deg":8,"lower_link_angle_deg":12,"lower_link_convergence_deg":10},
                             {"depth_setpoint_mm":180,"top_link_angle_deg":8,"lower_link_angle_deg":12,"lower_link_convergence_deg":10}]})")
                .find("geom.json.rows[1]"), std::string::npos);
  // Same pitch for all three and no convergence: the links are coplanar.
  EXPECT_NE(msg(R"({"rows":[{"depth_setpoint_mm":220,"top_link_angle_deg":5,"lower_link_angle_deg":5,"lower_link_convergence_deg":0}]})")
                .find("coplanar"), std::string::npos);
  EXPECT_NE(msg(R"({"rows":[{"depth_setpoint_mm":220,"top_link_angle_deg":5,"lower_link_angle_deg":5}]})")
                .find("lower_link_convergence_deg"), std::string::npos);
}

// A job's parameters as a simulation request: preset, tool, overrides (a merge-patch whose
// every key must be a setting of the preset), result and checkpoint files. Nothing is run.
#include <gtest/gtest.h>

#include <fstream>

#include "furrow/campaign/sim_runner.hpp"
#include "furrow/common/error.hpp"
#include "support/temp_dir.hpp"

using namespace furrow;
using nlohmann::json;

namespace {
jobs::Job job(std::int64_t id, json overrides = json::object(), std::string tool = "") {
  jobs::Job j;
  j.id = id;
  j.params.depth_setpoint_mm = 260;
  j.params.speed_setpoint_mps = 0.8;
  j.params.preset = "test";
  j.params.tool = std::move(tool);
  j.params.overrides = std::move(overrides);
  return j;
}

std::string error_of(const jobs::Job& j) {
  try {
    campaign::job_preset(j);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(SimRunner, TheRequestCarriesTheJobAndItsFiles) {
  campaign::SimRunnerOptions o;
  o.result_dir = "/srv/results";
  o.bed_cache_dir = "/srv/beds";
  o.threads = 3;
  o.checkpoint_every_s = 7;
  const auto req = campaign::make_sim_request(job(42), o);
  EXPECT_DOUBLE_EQ(req.depth_mm, 260);
  EXPECT_DOUBLE_EQ(req.speed_mps, 0.8);
  EXPECT_EQ(req.preset.name, "test");
  EXPECT_EQ(req.out, "/srv/results/job-42.h5");
  EXPECT_EQ(req.checkpoint, "/srv/results/job-42.ckpt.h5");
  EXPECT_TRUE(req.resume_from.empty());
  EXPECT_EQ(req.bed_cache_dir, "/srv/beds");
  EXPECT_EQ(req.threads, 3);
  EXPECT_DOUBLE_EQ(req.checkpoint_every_s, 7);
}

TEST(SimRunner, OverridesArePatchedOntoThePreset) {
  const auto plain = campaign::job_preset(job(1));
  const auto patched = campaign::job_preset(job(1, {{"bed", {{"seed", 7}}}, {"travel_m", 0.25}}));
  EXPECT_EQ(patched.bed.seed, 7u);
  EXPECT_NE(plain.bed.seed, 7u);
  EXPECT_DOUBLE_EQ(patched.travel_m, 0.25);
  EXPECT_NE(plain.bed.hash(), patched.bed.hash()) << "another seed is another bed";
  // Everything not in the patch is the preset's.
  EXPECT_EQ(patched.bed.count, plain.bed.count);
  EXPECT_DOUBLE_EQ(patched.bed.radius_min_m, plain.bed.radius_min_m);
  EXPECT_EQ(patched.tool.to_json(), plain.tool.to_json());
  EXPECT_EQ(patched.name, "test");
  // An empty patch changes nothing.
  EXPECT_EQ(campaign::job_preset(job(1, json::object())).to_json(), plain.to_json());
  EXPECT_EQ(campaign::job_preset(job(1, nullptr)).to_json(), plain.to_json());
}

TEST(SimRunner, AnOverrideThatIsNotASettingIsAnErrorNamingIt) {
  EXPECT_NE(error_of(job(5, {{"bed", {{"sed", 7}}}})).find("job 5: field 'overrides.bed.sed'"), std::string::npos)
      << error_of(job(5, {{"bed", {{"sed", 7}}}}));
  EXPECT_NE(error_of(job(5, {{"travle_m", 1}})).find("'overrides.travle_m'"), std::string::npos);
  EXPECT_NE(error_of(job(5, {{"tool", {{"subsoiler", {{"arc_radius", 0.3}}}}}})).find("overrides.tool.subsoiler.arc_radius"),
            std::string::npos);
  EXPECT_NE(error_of(job(5, json::array({1, 2}))).find("must be an object"), std::string::npos);
  // A known key with a value of the wrong kind is refused by the preset's own reader.
  EXPECT_THROW(campaign::job_preset(job(5, {{"travel_m", "far"}})), std::exception);
}

TEST(SimRunner, AToolThatIsNotThereIsAnError) {
  furrow::testing::TempDir dir;
  EXPECT_NE(error_of(job(3, json::object(), dir.file("nope.stl"))).find("no such file"), std::string::npos);
}

TEST(SimRunner, AnStlToolReplacesThePresetsAndItsSettingsCanBeOverridden) {
  furrow::testing::TempDir dir;
  const std::string stl = dir.file("shank.stl");
  std::ofstream(stl) << "solid t\n"
                        "facet normal 0 0 -1\nouter loop\nvertex 0 0 0\nvertex 0 10 0\nvertex 10 0 0\nendloop\nendfacet\n"
                        "facet normal 0 -1 0\nouter loop\nvertex 0 0 0\nvertex 10 0 0\nvertex 0 0 10\nendloop\nendfacet\n"
                        "facet normal -1 0 0\nouter loop\nvertex 0 0 0\nvertex 0 0 10\nvertex 0 10 0\nendloop\nendfacet\n"
                        "facet normal 1 1 1\nouter loop\nvertex 10 0 0\nvertex 0 10 0\nvertex 0 0 10\nendloop\nendfacet\n"
                        "endsolid t\n";
  const auto p = campaign::job_preset(job(8, {{"tool", {{"stl_scale", 0.001}, {"stl_yaw_deg", 90}}}}, stl));
  ASSERT_TRUE(p.tool.stl);
  EXPECT_EQ(*p.tool.stl, std::filesystem::path(stl));
  EXPECT_DOUBLE_EQ(p.tool.stl_scale, 0.001);
  EXPECT_DOUBLE_EQ(p.tool.stl_yaw_deg, 90);
  EXPECT_EQ(p.tool.placed_triangles().size(), 4u);
  // The parametric shank's settings are not settings of an STL tool.
  EXPECT_NE(error_of(job(8, {{"tool", {{"subsoiler", {{"arc_radius_m", 0.3}}}}}}, stl)).find("overrides.tool.subsoiler"),
            std::string::npos);
  // A tool JSON is read as the tool.
  const std::string spec = dir.file("tool.json");
  std::ofstream(spec) << json{{"subsoiler", {{"arc_radius_m", 0.31}}}}.dump();
  EXPECT_DOUBLE_EQ(campaign::job_preset(job(9, json::object(), spec)).tool.subsoiler.arc_radius_m, 0.31);
}

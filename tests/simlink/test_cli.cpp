// `furrow dem run` end to end: runs the real binary (label: integration).
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "helpers.hpp"

namespace {

const std::string kFurrow = FURROW_EXE;
const std::filesystem::path kScenes = FURROW_SIMLINK_SCENES;

struct Result {
  int code;
  std::string out, err;
};

Result run(const std::string& args) {
  const auto err = furrow::simlink::test::temp_path("cli_stderr.txt");
  const std::string cmd = "'" + kFurrow + "' " + args + " 2>'" + err.string() + "'";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return {-1, "", "popen failed"};
  std::string out;
  std::array<char, 4096> buf;
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int status = pclose(p);
  std::ifstream e(err);
  std::stringstream ss;
  ss << e.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out, ss.str()};
}

}  // namespace

TEST(DemCli, RunsASceneAndPrintsTheSummary) {
  const auto out = furrow::simlink::test::temp_path("cli_impact.h5");
  const auto csv = furrow::simlink::test::temp_path("cli_impact_csv");
  const auto r = run("dem run '" + (kScenes / "two_spheres_impact.json").string() + "' --out '" + out.string() +
                     "' --csv '" + csv.string() + "' --threads 2");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["particles"], 2);
  EXPECT_GT(j["steps"].get<long>(), 0);
  for (const char* k : {"time_step_s", "contacts", "bonds", "wall_time_s", "particle_steps_per_s"})
    EXPECT_TRUE(j.contains(k)) << k;
  const std::string kernel = j.value("bond_kernel", "");
  EXPECT_TRUE(kernel == "avx" || kernel == "sse2" || kernel == "scalar") << kernel;
  EXPECT_TRUE(std::filesystem::exists(out));
  EXPECT_TRUE(std::filesystem::exists(csv / "particles.csv"));
}

TEST(DemCli, RestartFromAResultFile) {
  const auto first = furrow::simlink::test::temp_path("cli_first.h5");
  const auto second = furrow::simlink::test::temp_path("cli_second.h5");
  const auto scene = (kScenes / "two_spheres_impact.json").string();
  ASSERT_EQ(run("dem run '" + scene + "' --out '" + first.string() + "'").code, 0);
  // The first run reached the scene's duration, so the restart has nothing left to do.
  const auto r = run("dem run '" + scene + "' --out '" + second.string() + "' --restart '" + first.string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["steps"], 0);
}

TEST(DemCli, BadSceneIsAClearErrorBeforeAnyStep) {
  const auto bad = furrow::simlink::test::temp_path("cli_bad.json");
  {
    std::ofstream f(bad);
    f << R"({"duration_s": 1, "materials": [{"name": "s", "density_kg_per_m3": 1000}],
             "particles": [{"position_m": [0,0,0], "radius_m": -1}]})";
  }
  const auto r = run("dem run '" + bad.string() + "' --out '" + furrow::simlink::test::temp_path("cli_bad.h5").string() + "'");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("radius_m"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("particles[0]"), std::string::npos) << r.err;
}

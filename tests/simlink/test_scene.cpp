// Scenes: the examples run, bad input is refused before any step with a message naming the key
// or line, results are deterministic across thread counts, and restarts continue bit-identically.
#include <gtest/gtest.h>
#include <omp.h>

#include <fstream>

#include "furrow/common/error.hpp"
#include "furrow/common/json_file.hpp"
#include "furrow/dem/run.hpp"
#include "furrow/dem/scene.hpp"
#include "furrow/h5/h5.hpp"
#include "helpers.hpp"

using namespace furrow::simlink;
using namespace furrow::simlink::test;
using nlohmann::json;

namespace {

const std::filesystem::path kScenes = FURROW_SIMLINK_SCENES;

json minimal() {
  return json::parse(R"({
    "duration_s": 0.001, "time_step_s": 1e-5,
    "materials": [{"name": "soil", "density_kg_per_m3": 2760}],
    "contacts": [{"materials": ["soil", "soil"], "normal_stiffness_n_per_m": 4e5, "shear_stiffness_n_per_m": 3.5e5,
                  "friction": 0.93, "damping_ratio_normal": 0.8, "damping_ratio_shear": 0.6}],
    "particles": [{"position_m": [0, 0, 0], "radius_m": 0.01, "material": "soil"},
                  {"position_m": [0.0201, 0, 0], "radius_m": 0.01, "material": "soil"}]
  })");
}

std::string error_of(const json& j) {
  try {
    parse_scene(j, "scene.json", kScenes);
  } catch (const furrow::Error& e) {
    return e.what();
  }
  return "";
}

RunOptions quiet(const std::string& out) {
  RunOptions o;
  o.out = temp_path(out);
  o.progress = false;
  return o;
}

}  // namespace

TEST(Scene, MinimalParses) {
  auto sc = parse_scene(minimal(), "scene.json", kScenes);
  EXPECT_EQ(sc.world.num_particles(), 2u);
  EXPECT_DOUBLE_EQ(sc.world.time_step(), 1e-5);
  EXPECT_TRUE(sc.warnings.empty());
}

TEST(SceneErrors, UnknownKeyIsNamed) {
  auto j = minimal();
  j["gravty_m_per_s2"] = {0, 0, -9.81};
  EXPECT_NE(error_of(j).find("unknown key 'gravty_m_per_s2'"), std::string::npos) << error_of(j);
  auto k = minimal();
  k["particles"][1]["raduis_m"] = 0.01;
  const auto e = error_of(k);
  EXPECT_NE(e.find("particles[1]"), std::string::npos) << e;
  EXPECT_NE(e.find("raduis_m"), std::string::npos) << e;
}

TEST(SceneErrors, RuptureMoistureOutOfRangeIsNamed) {
  auto j = minimal();
  j["bond_models"] = json::parse(R"([{"materials": ["soil", "soil"], "normal_stiffness_pa_per_m": 1e6,
      "shear_stiffness_pa_per_m": 1e6, "normal_strength_pa": 1e6, "shear_strength_pa": 1e6,
      "rupture_moisture_by_mass": 1.5}])");
  const auto e = error_of(j);
  EXPECT_NE(e.find("bond_models[0]"), std::string::npos) << e;
  EXPECT_NE(e.find("rupture_moisture_by_mass"), std::string::npos) << e;
  j["bond_models"][0]["rupture_moisture_by_mass"] = 0.19;
  EXPECT_EQ(error_of(j), "");
}

TEST(SceneErrors, NegativeRadius) {
  auto j = minimal();
  j["particles"][0]["radius_m"] = -0.01;
  const auto e = error_of(j);
  EXPECT_NE(e.find("particles[0]"), std::string::npos) << e;
  EXPECT_NE(e.find("radius_m"), std::string::npos) << e;
  auto b = minimal();
  b["blocks"] = json::parse(R"([{"min_m":[0,0,1],"max_m":[1,1,2],"radius_min_m":-0.01,"radius_max_m":0.02}])");
  EXPECT_NE(error_of(b).find("radius_min_m"), std::string::npos) << error_of(b);
}

TEST(SceneErrors, OverlappingExplicitParticles) {
  auto j = minimal();
  j["particles"][1]["position_m"] = {0.015, 0, 0};  // 5 mm overlap of 10 mm spheres
  const auto e = error_of(j);
  EXPECT_NE(e.find("particles[0] and particles[1] overlap"), std::string::npos) << e;
  EXPECT_NE(e.find("overlap_tolerance"), std::string::npos) << e;
  j["overlap_tolerance"] = 0.6;  // allowed when asked for
  EXPECT_EQ(error_of(j), "");
}

TEST(SceneErrors, TimeStepAboveStableLimit) {
  auto j = minimal();
  j["time_step_s"] = 1e-3;
  const auto e = error_of(j);
  EXPECT_NE(e.find("time_step_s"), std::string::npos) << e;
  EXPECT_NE(e.find("stable limit"), std::string::npos) << e;
  j["allow_unstable_time_step"] = true;  // then it is a warning that says the limit
  auto sc = parse_scene(j, "scene.json", kScenes);
  ASSERT_EQ(sc.warnings.size(), 1u);
  EXPECT_NE(sc.warnings[0].find("stable limit"), std::string::npos);
  // The limit itself: sqrt(m_min / k) (sqrt(1 + b^2) - b), b = the largest damping ratio.
  const double m = sphere_mass(2760, 0.01);
  EXPECT_NEAR(sc.stable_time_step_s, std::sqrt(m / 4e5) * (std::sqrt(1 + 0.64) - 0.8), 1e-15);
}

TEST(SceneErrors, BadStlNamesTheLine) {
  const auto stl = temp_path("bad.stl");
  {
    std::ofstream f(stl);
    f << "solid bad\n  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vertex 1 0\n";
  }
  auto j = minimal();
  j["materials"].push_back({{"name", "steel"}, {"density_kg_per_m3", 7850}});
  j["meshes"] = json::array({{{"name", "tool"}, {"stl", stl.string()}, {"material", "steel"}}});
  const auto e = error_of(j);
  EXPECT_NE(e.find("bad.stl:5:"), std::string::npos) << e;
  EXPECT_NE(e.find("three numbers"), std::string::npos) << e;
  j["meshes"][0]["stl"] = (kScenes / "missing.stl").string();
  EXPECT_NE(error_of(j).find("missing.stl"), std::string::npos);
}

TEST(SceneErrors, UnknownMaterialAndWallType) {
  auto j = minimal();
  j["particles"][0]["material"] = "clay";
  EXPECT_NE(error_of(j).find("unknown material 'clay'"), std::string::npos) << error_of(j);
  auto k = minimal();
  k["walls"] = json::parse(R"([{"name":"w","type":"cylinder","material":"soil"}])");
  EXPECT_NE(error_of(k).find("unknown wall type 'cylinder'"), std::string::npos) << error_of(k);
}

TEST(SceneExamples, AllRunAndWriteResults) {
  for (const auto& entry : std::filesystem::directory_iterator(kScenes)) {
    if (entry.path().extension() != ".json") continue;
    SCOPED_TRACE(entry.path().string());
    auto j = furrow::read_json_file(entry.path());
    // Short runs here: the test is that every example loads, steps and writes; the physics is
    // checked by the closed-form tests.
    const double dt = j["time_step_s"].is_number() ? j["time_step_s"].get<double>() : 1e-5;
    j["duration_s"] = std::min(j["duration_s"].get<double>(), 300 * dt);
    if (j.contains("record") && j["record"].contains("snapshots")) j["record"]["snapshots"]["interval_s"] = 100 * dt;
    auto sc = parse_scene(j, entry.path().string(), kScenes);
    auto opt = quiet(entry.path().stem().string() + ".h5");
    opt.csv_dir = temp_path(entry.path().stem().string() + "_csv");
    const auto sum = run_scene(sc, opt);
    EXPECT_GT(sum.steps, 0);
    furrow::h5::File f(opt.out, furrow::h5::File::Mode::read_only);
    const auto root = f.root();
    EXPECT_TRUE(root.exists("series"));
    EXPECT_TRUE(root.exists("checkpoint"));
    EXPECT_GT(root.open_group("series").read_doubles("time_s").size(), 1u);
    EXPECT_TRUE(std::filesystem::exists(*opt.csv_dir / "contacts.csv"));
    if (j.contains("record") && j["record"].contains("snapshots")) {
      auto x = opt.out;
      x.replace_extension(".xdmf");
      EXPECT_TRUE(std::filesystem::exists(x));
      EXPECT_TRUE(root.exists("snapshots"));
    }
    const auto js = sum.to_json();
    for (const char* k : {"steps", "time_step_s", "particles", "contacts", "bonds", "wall_time_s", "particle_steps_per_s"})
      EXPECT_TRUE(js.contains(k)) << k;
  }
}

TEST(SceneExamples, CantileverBreaksBondsAndImpactRebounds) {
  {
    auto sc = load_scene(kScenes / "bonded_cantilever.json");
    EXPECT_EQ(sc.world.bonds().size(), 9u);
    sc.world.step(std::int64_t(0.05 / sc.world.time_step()));
    // The tip sags; the root bond carries the whole beam's moment.
    EXPECT_LT(sc.world.sphere(9).position.z, 0.0);
  }
  {
    auto sc = load_scene(kScenes / "two_spheres_impact.json");
    sc.world.step(std::int64_t(sc.duration_s / sc.world.time_step()));
    EXPECT_LT(sc.world.sphere(0).velocity.x, 0.0);  // bounced back
    EXPECT_GT(sc.world.sphere(1).velocity.x, 0.0);
  }
}

namespace {
// A scene big enough (> 2048 spheres) that the parallel loops really split across threads, with
// bonds, bin walls and a moving mesh, so every code path takes part.
json busy_scene(double duration) {
  auto j = furrow::read_json_file(kScenes / "tool_through_bonded_bed.json");
  j["blocks"][0]["max_m"] = {0.2, 0.1, 0.25};
  j["blocks"][0]["jitter"] = 0.4;
  j["blocks"][0]["radius_min_m"] = 0.003;
  j["blocks"][0]["radius_max_m"] = 0.006;
  j["duration_s"] = duration;
  j["record"] = json::parse(R"({"interval_s": 1e-4})");
  // Liquid-bridge rupture on, so its derived gaps take part in the thread and restart checks;
  // likewise the contact cohesion and the rolling resistance between soil spheres (the soil's
  // contact with the steel stays the plain linear one, so both paths are stepped).
  j["bond_models"][0]["rupture_moisture_by_mass"] = 0.19;
  j["contacts"][0]["cohesion_pa"] = 2e4;
  j["contacts"][0]["rolling_friction"] = 0.2;
  return j;
}
void expect_same_state(const World& a, const World& b) {
  const auto& p = a.particles();
  const auto& q = b.particles();
  ASSERT_EQ(p.size(), q.size());
  EXPECT_EQ(p.id, q.id);
  // Bit-for-bit (operator== on doubles), not approximately.
  EXPECT_TRUE(p.x == q.x && p.y == q.y && p.z == q.z);
  EXPECT_TRUE(p.vx == q.vx && p.vy == q.vy && p.vz == q.vz);
  EXPECT_TRUE(p.wx == q.wx && p.wy == q.wy && p.wz == q.wz);
  EXPECT_TRUE(p.fx == q.fx && p.fy == q.fy && p.fz == q.fz);
  for (std::size_t m = 0; m < a.boundaries().num_meshes(); ++m) {
    EXPECT_EQ(a.boundaries().mesh_load(int(m)).force.x, b.boundaries().mesh_load(int(m)).force.x);
    EXPECT_EQ(a.boundaries().mesh_load(int(m)).moment.y, b.boundaries().mesh_load(int(m)).moment.y);
  }
  EXPECT_EQ(a.bonds().counts().intact, b.bonds().counts().intact);
  EXPECT_EQ(a.bonds().counts().broken_tensile, b.bonds().counts().broken_tensile);
}
}  // namespace

TEST(Determinism, SameResultOnOneAndTwoThreads) {
  const int saved = omp_get_max_threads();
  auto run = [&](int threads) {
    omp_set_num_threads(threads);
    auto sc = parse_scene(busy_scene(0.004), "busy", kScenes);
    EXPECT_GT(sc.world.num_particles(), 2048u);
    sc.world.step(400);
    return sc;
  };
  auto one = run(1);
  auto two = run(2);
  auto again = run(2);
  auto three = run(3);  // uneven slab runs: the claiming hands slabs across three threads
  omp_set_num_threads(saved);
  // Enough interaction for the comparison to mean something.
  EXPECT_GT(one.world.contacts().spheres + one.world.contacts().boundaries + one.world.bonds().size(), 1000u);
  expect_same_state(one.world, two.world);
  expect_same_state(two.world, again.world);
  expect_same_state(one.world, three.world);
}

TEST(Checkpoint, RestartContinuesBitIdentically) {
  const auto ckpt = temp_path("restart_ckpt.h5");
  std::filesystem::remove(ckpt);
  // A1 runs 200 steps and writes its checkpoint at step 200; "full" runs 400 steps straight;
  // "resumed" starts from A1's checkpoint and runs steps 201-400.
  auto j = busy_scene(0.002);
  j["checkpoint"] = {{"interval_s", 0.002}, {"file", ckpt.string()}};
  {
    auto a1 = parse_scene(j, "busy", kScenes);
    run_scene(a1, quiet("restart_a1.h5"));
  }
  ASSERT_TRUE(std::filesystem::exists(ckpt));
  j.erase("checkpoint");
  j["duration_s"] = 0.004;
  auto full = parse_scene(j, "busy", kScenes);
  run_scene(full, quiet("restart_full.h5"));
  auto resumed = parse_scene(j, "busy", kScenes);
  auto opt = quiet("restart_resumed.h5");
  opt.restart = ckpt;
  const auto sum = run_scene(resumed, opt);
  EXPECT_EQ(sum.steps, 200);
  EXPECT_EQ(resumed.world.steps_done(), full.world.steps_done());
  expect_same_state(full.world, resumed.world);
  // The result file's final /checkpoint is itself a restart point.
  furrow::h5::File f(temp_path("restart_full.h5"), furrow::h5::File::Mode::read_only);
  auto again = parse_scene(j, "busy", kScenes);
  again.world.load_checkpoint(f.root().open_group("checkpoint"));
  expect_same_state(full.world, again.world);
}

TEST(Checkpoint, MismatchedSceneIsRefused) {
  auto j = minimal();
  auto sc = parse_scene(j, "a", kScenes);
  sc.world.step(10);
  const auto path = temp_path("mismatch.h5");
  {
    furrow::h5::File f(path, furrow::h5::File::Mode::create_truncate);
    sc.world.save_checkpoint(f.root().create_group("checkpoint"));
  }
  j["walls"] = json::parse(R"([{"name":"floor","type":"plane","point_m":[0,0,-1],"normal":[0,0,1],"material":"soil"}])");
  auto other = parse_scene(j, "b", kScenes);
  furrow::h5::File f(path, furrow::h5::File::Mode::read_only);
  try {
    other.world.load_checkpoint(f.root().open_group("checkpoint"));
    FAIL() << "expected an error";
  } catch (const furrow::Error& e) {
    EXPECT_NE(std::string(e.what()).find("walls"), std::string::npos) << e.what();
  }
}

// Inputs that set a size or a count are checked against what they would take before anything
// is allocated or stepped: each refusal names the file and field and says how much it would
// need. (Before, 1e12 spheres allocated until the machine gave out, a huge bin was a
// std::bad_alloc "internal error", and a step of 1e-300 wrapped the step counter.)
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "furrow/common/budget.hpp"
#include "furrow/common/error.hpp"
#include "furrow/dem/geometry.hpp"
#include "furrow/dem/scene.hpp"
#include "furrow/simlink/subsoiler.hpp"
#include "helpers.hpp"

using namespace furrow;
using namespace furrow::simlink;
using nlohmann::json;

namespace {

json block_scene() {
  return json::parse(R"({
    "duration_s": 0.001, "time_step_s": 1e-5,
    "materials": [{"name": "soil", "density_kg_per_m3": 2760}],
    "contacts": [{"materials": ["soil", "soil"], "normal_stiffness_n_per_m": 4e5}],
    "blocks": [{"min_m": [0, 0, 0], "max_m": [0.1, 0.1, 0.1], "radius_min_m": 0.01, "radius_max_m": 0.01}]
  })");
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}
std::string scene_error(const json& j) {
  return error_of([&] { parse_scene(j, "scene.json", "."); });
}

}  // namespace

TEST(Limits, ABlockOfTooManySpheresSaysWhatItWouldNeed) {
  auto j = block_scene();
  j["blocks"][0]["max_m"] = {1000, 1000, 1000};
  j["blocks"][0]["radius_min_m"] = 0.001;
  j["blocks"][0]["radius_max_m"] = 0.001;
  auto e = scene_error(j);
  EXPECT_NE(e.find("scene.json.blocks[0]: 1.25e+17 spheres would need"), std::string::npos) << e;
  EXPECT_NE(e.find("EiB"), std::string::npos) << e;
  // A count of 1e12 in a block that would hold them.
  j["blocks"][0]["count"] = 1000000000000;
  e = scene_error(j);
  EXPECT_NE(e.find("1e+12 spheres would need 1.8 PiB"), std::string::npos) << e;
}

TEST(Limits, TheBudgetFollowsFurrowMemoryLimit) {
  ::setenv("FURROW_MEMORY_LIMIT", "1M", 1);
  EXPECT_EQ(memory_budget_bytes(), 1u << 20);
  // 1000 spheres at 2 KiB each are 2 MiB: over a 1 MiB budget, refused.
  auto j = block_scene();
  j["blocks"][0]["max_m"] = {1, 1, 1};
  j["blocks"][0]["count"] = 1000;
  const auto e = scene_error(j);
  ::unsetenv("FURROW_MEMORY_LIMIT");
  EXPECT_NE(e.find("1000 spheres would need 2.0 MiB (at 2.0 KiB each); this machine allows 1.0 MiB (FURROW_MEMORY_LIMIT)"),
            std::string::npos)
      << e;
  EXPECT_TRUE(scene_error(j).empty()) << "and without the limit the same scene is fine";
}

TEST(Limits, ANegativeOrZeroBlockCountIsAnErrorNotAFill) {
  auto j = block_scene();
  j["blocks"][0]["count"] = -5;
  EXPECT_NE(scene_error(j).find("field 'count': -5 is outside 1.."), std::string::npos) << scene_error(j);
  j["blocks"][0]["count"] = 0;
  EXPECT_NE(scene_error(j).find("field 'count'"), std::string::npos);
  j["blocks"][0].erase("count");
  EXPECT_TRUE(scene_error(j).empty()) << "absent: fill the block";
}

TEST(Limits, AbsurdStepsAndDurationsAreRefusedBeforeAnyStep) {
  auto j = block_scene();
  j["time_step_s"] = 1e-300;
  auto e = scene_error(j);
  EXPECT_NE(e.find("scene.json: duration_s / time_step_s: would take 1e+297 time steps, more than the 1e+10 allowed"),
            std::string::npos)
      << e;
  j = block_scene();
  j["duration_s"] = 1e300;
  EXPECT_NE(scene_error(j).find("time steps, more than"), std::string::npos) << scene_error(j);
  j = block_scene();
  j["record"] = {{"snapshots", {{"interval_s", 1e-12}}}};
  EXPECT_NE(scene_error(j).find("snapshots"), std::string::npos) << scene_error(j);
  j = block_scene();
  j["record"] = {{"snapshots", {{"interval_s", -1}}}};
  EXPECT_NE(scene_error(j).find("interval_s"), std::string::npos) << scene_error(j);
}

TEST(Limits, DuplicateWallAndMeshNamesAreFoundBeforeTheRun) {
  auto j = block_scene();
  j["walls"] = json::array({
      {{"name", "floor"}, {"type", "plane"}, {"point_m", {0, 0, 0}}, {"normal", {0, 0, 1}}, {"material", "soil"}},
      {{"name", "floor"}, {"type", "plane"}, {"point_m", {0, 0, 1}}, {"normal", {0, 0, -1}}, {"material", "soil"}}});
  auto e = scene_error(j);
  EXPECT_NE(e.find("scene.json.walls[1]: field 'name': 'floor' is already the name of a wall or mesh"), std::string::npos)
      << e;
  // A soil bin's sides are walls too.
  j["walls"] = json::array({
      {{"name", "bin"}, {"type", "soil_bin"}, {"min_m", {0, 0, 0}}, {"max_m", {1, 1, 1}}, {"material", "soil"}},
      {{"name", "bin.floor"}, {"type", "plane"}, {"point_m", {0, 0, 0}}, {"normal", {0, 0, 1}}, {"material", "soil"}}});
  e = scene_error(j);
  EXPECT_NE(e.find("'bin.floor' is already the name"), std::string::npos) << e;
  j.erase("walls");
  j["meshes"] = json::array({{{"name", "tine"}, {"triangles", {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}}, {"material", "soil"}},
                             {{"name", "tine"}, {"triangles", {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}}, {"material", "soil"}}});
  EXPECT_NE(scene_error(j).find("'tine' is already the name"), std::string::npos) << scene_error(j);
}

TEST(Limits, ABedOfTooManySpheresOrInAVastBinIsRefusedWhenTheSpecIsRead) {
  auto bed = SimPreset::load("test").bed.to_json();
  bed["count"] = 1000000000000;
  auto e = error_of([&] { BedSpec::from_json(bed, "p.json: bed"); });
  EXPECT_NE(e.find("p.json: bed: count: 1e+12 spheres would need"), std::string::npos) << e;
  bed = SimPreset::load("test").bed.to_json();
  bed["bin_size_m"] = {1e6, 1e6, 0.5};
  e = error_of([&] { BedSpec::from_json(bed, "p.json: bed"); });
  EXPECT_NE(e.find("p.json: bed: bin_size_m:"), std::string::npos) << e;
  EXPECT_NE(e.find("cells of the bin's footprint"), std::string::npos) << e;
  bed = SimPreset::load("test").bed.to_json();
  bed["bin_size_m"] = {0.7, 0.24, 1e300};
  e = error_of([&] { BedSpec::from_json(bed, "p.json: bed"); });
  EXPECT_NE(e.find("sphere diameters of height"), std::string::npos) << e;
}

TEST(Limits, APresetTravelOrSnapshotOutOfRangeIsNamed) {
  auto p = SimPreset::load("test").to_json();
  p["travel_m"] = 1e300;
  auto e = error_of([&] { SimPreset::from_json(p, "p.json", "."); });
  EXPECT_NE(e.find("p.json: field 'travel_m': must be > 0 and no more than the bin's length"), std::string::npos) << e;
  p = SimPreset::load("test").to_json();
  p["snapshot_interval_s"] = -0.1;
  e = error_of([&] { SimPreset::from_json(p, "p.json", "."); });
  EXPECT_NE(e.find("field 'snapshot_interval_s'"), std::string::npos) << e;
  p = SimPreset::load("test").to_json();
  p["time_step_s"] = 1e-300;
  // Read fine (a step is a step), refused when the pass would count its steps.
  const auto preset = SimPreset::from_json(p, "p.json", ".");
  SimRequest rq;
  rq.preset = preset;
  rq.out = test::temp_path("limits.h5");
  rq.bed_cache_dir = test::temp_path("no-bed-needed");
  e = error_of([&] { run_subsoiler(rq); });
  EXPECT_NE(e.find("steps, more than the 1e+10 allowed"), std::string::npos) << e;
}

TEST(Limits, AnStlIsSizedFromItsHeaderBeforeItIsRead) {
  const auto dir = test::temp_path("stl-limits");
  std::filesystem::create_directories(dir);
  // A binary STL whose header claims 3e9 triangles and whose size matches it, without the
  // 150 GB on disk: a sparse file.
  const auto big = dir / "big.stl";
  {
    std::ofstream f(big, std::ios::binary);
    char head[84] = "binary";
    const std::uint32_t n = 3000000000u;
    std::memcpy(head + 80, &n, 4);
    f.write(head, 84);
  }
  std::filesystem::resize_file(big, 84 + 50ull * 3000000000ull);
  auto e = error_of([&] { read_stl(big); });
  EXPECT_NE(e.find("binary STL of 3000000000 triangles; furrow reads at most 2000000"), std::string::npos) << e;
  // An "ASCII STL" of 1 GB (sparse too): refused by its size, not read.
  const auto ascii = dir / "huge-ascii.stl";
  { std::ofstream(ascii) << "solid huge\n"; }
  std::filesystem::resize_file(ascii, 1ull << 30);
  e = error_of([&] { read_stl(ascii); });
  EXPECT_NE(e.find("ASCII STL of 1.0 GiB is larger than furrow reads"), std::string::npos) << e;
  std::filesystem::remove_all(dir);
}

// Found by fuzz_preset: a missing required object was a JSON library exception ("key 'bed'
// not found"), an internal error, instead of a message naming the field.
TEST(Limits, AMissingRequiredObjectIsNamedNotALibraryException) {
  auto p = SimPreset::load("test").to_json();
  p.erase("bed");
  const auto e = error_of([&] { SimPreset::from_json(p, "p.json", "."); });
  EXPECT_NE(e.find("p.json: field 'bed': missing"), std::string::npos) << e;
  auto j = block_scene();
  j.erase("blocks");
  j["particles"] = json::array({{{"radius_m", 0.01}}});
  EXPECT_NE(scene_error(j).find("field 'position_m': missing"), std::string::npos) << scene_error(j);
}

// Found by fuzz_scene: a particle 1e106 m away made the neighbour grid's cell count overflow an
// int (undefined behaviour); now the grid coarsens in doubles and the world steps.
TEST(Limits, AParticleFarAwayDoesNotOverflowTheNeighbourGrid) {
  auto j = json::parse(R"({
    "duration_s": 0.001, "time_step_s": 1e-5,
    "materials": [{"name": "soil", "density_kg_per_m3": 2760}],
    "contacts": [{"materials": ["soil", "soil"], "normal_stiffness_n_per_m": 4e5}],
    "particles": [{"position_m": [0, 0, 0], "radius_m": 0.01}, {"position_m": [0.0199, 0, 0], "radius_m": 0.01},
                  {"position_m": [3e106, 0, 0], "radius_m": 0.01}]
  })");
  auto sc = parse_scene(j, "scene.json", ".");
  sc.world.step(10);
  EXPECT_EQ(sc.world.contacts().spheres, 1u) << "the two near spheres still find each other";
}

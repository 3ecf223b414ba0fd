// The study's simulation: the parametric tool's mesh, the soil bed (porosity, rest, bonds,
// cache), and the draft curve of the `test` preset (rise, steady part, depth order, resume).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <unistd.h>
#include <tuple>

#include "../support/doc_blocks.hpp"
#include "furrow/analysis/steady_state.hpp"
#include "furrow/common/error.hpp"
#include "furrow/h5/h5.hpp"
#include "furrow/dem/scene.hpp"
#include "furrow/simlink/calibration.hpp"
#include "furrow/simlink/subsoiler.hpp"
#include "furrow/sim_result/pass_result.hpp"
#include "furrow/sim_result/result_check.hpp"
#include "xdmf_check.hpp"
#include "furrow/dem/world.hpp"

namespace furrow::simlink {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Beds are shared by every test of this run (CMake sets FURROW_BED_CACHE to one folder in the
// build tree), so the `test` bed is built once.
std::filesystem::path cache_dir() { return default_bed_cache_dir(); }

double signed_volume(const std::vector<Triangle>& tris) {
  double v = 0;
  for (const auto& t : tris) v += dot(t.a, cross(t.b, t.c)) / 6.0;
  return v;
}

using Key = std::tuple<double, double, double>;
Key key(Vec3 v) { return {v.x, v.y, v.z}; }

// ---------------------------------------------------------------- the tool

TEST(SubsoilerTool, MeshIsClosedAndEveryEdgeMeetsItsTwinReversed) {
  const SubsoilerSpec s;
  const auto tris = s.triangles();
  ASSERT_GT(tris.size(), 100u);
  // Each directed edge must appear exactly once and its reverse exactly once: closed (no
  // holes), manifold and consistently wound.
  std::map<std::pair<Key, Key>, int> directed;
  for (const auto& t : tris) {
    const Vec3 v[3] = {t.a, t.b, t.c};
    for (int k = 0; k < 3; ++k) ++directed[{key(v[k]), key(v[(k + 1) % 3])}];
  }
  for (const auto& [e, n] : directed) {
    EXPECT_EQ(n, 1) << "a directed edge is used twice (inconsistent winding)";
    const auto it = directed.find({e.second, e.first});
    ASSERT_NE(it, directed.end()) << "an edge without its reverse: the mesh has a hole";
    EXPECT_EQ(it->second, 1);
  }
}

TEST(SubsoilerTool, OutwardFacingVolumeMatchesTheDimensions) {
  const SubsoilerSpec s;
  const auto tris = s.triangles();
  // Closed-form volume: shank profile (straight part + annular sector of the arc) times its
  // thickness, plus the point's plate. The mesh replaces the arcs by 24 chords each, which
  // loses (dpsi^2 / 12) of the sector's area per unit: under 0.1 %; tolerance 0.5 %.
  const double a = s.point_rake_deg * kPi / 180, psi1 = kPi / 2 - a;
  const double R = s.arc_radius_m, c = s.shank_chord_m;
  const double straight = s.height_m - (R + s.point_thickness_m) * std::cos(a) - s.point_length_m * std::sin(a);
  const double shank_area = c * straight + 0.5 * psi1 * ((R + c) * (R + c) - R * R);
  const double expected = shank_area * s.shank_thickness_m + s.point_length_m * s.point_thickness_m * s.point_width_m;
  const double v = signed_volume(tris);
  // An inward-facing solid would give a negative volume (or, for one of the two, the
  // difference of the two instead of their sum).
  EXPECT_GT(v, 0);
  EXPECT_NEAR(v, expected, 0.005 * expected);
}

TEST(SubsoilerTool, WorkingPointIsTheLowestPointAndHeightIsAsGiven) {
  SubsoilerSpec s;
  s.height_m = 0.7;
  const auto tris = s.triangles();
  double zmin = 1e9, zmax = -1e9, xmax = -1e9, ymax = -1e9;
  for (const auto& t : tris)
    for (const Vec3& v : {t.a, t.b, t.c}) {
      zmin = std::min(zmin, v.z), zmax = std::max(zmax, v.z);
      xmax = std::max(xmax, v.x), ymax = std::max(ymax, v.y);
    }
  EXPECT_NEAR(zmin, 0, 1e-12);
  EXPECT_NEAR(zmax, 0.7, 1e-9);
  EXPECT_NEAR(ymax, 0.5 * s.point_width_m, 1e-12);  // the point is wider than the shank
  EXPECT_GT(xmax, 0);  // the point's upper front corner is ahead of its lowest corner
  EXPECT_LT(xmax, 0.02);
}

TEST(SubsoilerTool, TooShortForItsArcIsAnErrorNamingTheField) {
  SubsoilerSpec s;
  s.height_m = 0.2;
  try {
    s.triangles();
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("height_m"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SubsoilerSpec::from_json({{"shank_thickness_m", 0.02}, {"shank_width_m", 0.1}}, "tool.json"), Error);
}

TEST(SubsoilerTool, StlRoundTripPlacesTheLowestVertexAtTheOrigin) {
  const auto file = std::filesystem::temp_directory_path() / "furrow_subsoiler_tool.stl";
  auto tris = SubsoilerSpec{}.triangles();
  for (auto& t : tris) {  // in millimetres, lifted by 100 mm
    for (Vec3* v : {&t.a, &t.b, &t.c}) *v = 1000.0 * (*v + Vec3{0, 0, 0.1});
  }
  write_stl_binary(file, tris);
  ToolSpec ts;
  ts.stl = file;
  ts.stl_scale = 0.001;
  const auto placed = ts.placed_triangles();
  ASSERT_EQ(placed.size(), tris.size());
  double zmin = 1e9;
  for (const auto& t : placed) zmin = std::min({zmin, t.a.z, t.b.z, t.c.z});
  EXPECT_NEAR(zmin, 0, 1e-6);
  EXPECT_NEAR(signed_volume(placed), signed_volume(SubsoilerSpec{}.triangles()), 1e-6);
}

TEST(SubsoilerTool, DocumentedToolJsonParses) {
  const auto j = nlohmann::json::parse(testing::doc_block("docs/subsoiler.md", "tool-example"));
  const auto t = ToolSpec::from_json(j, "docs/subsoiler.md", ".");
  EXPECT_FALSE(t.stl.has_value());
  EXPECT_GT(t.placed_triangles().size(), 100u);
  const auto svg = tool_svg(t.placed_triangles());
  EXPECT_NE(svg.find("<path"), std::string::npos);
}

// ---------------------------------------------------------------- the bed

const Bed& test_bed() {
  static const Bed bed = build_bed(SimPreset::load("test").bed, cache_dir());
  return bed;
}

TEST(SoilBed, PorosityIsWithinOneHundredthOfTheTarget) {
  const auto spec = SimPreset::load("test").bed;
  const Bed& b = test_bed();
  EXPECT_NEAR(b.info.porosity, spec.porosity, 0.01);
  // An independent measurement: the fraction of 200 000 random points of the interior that
  // lie in no sphere (standard error sqrt(0.24 / 2e5) = 0.001).
  const double m = 2 * b.info.radius_max_m;
  const Vec3 lo{m, m, m}, hi{spec.bin_size_m.x - m, spec.bin_size_m.y - m, b.info.surface_height_m - m};
  std::mt19937_64 g(7);
  std::uniform_real_distribution<double> u(0, 1);
  int empty = 0;
  const int n = 200000;
  for (int k = 0; k < n; ++k) {
    const Vec3 p{lo.x + (hi.x - lo.x) * u(g), lo.y + (hi.y - lo.y) * u(g), lo.z + (hi.z - lo.z) * u(g)};
    bool in = false;
    for (std::size_t i = 0; i < b.x.size() && !in; ++i) {
      const double dx = p.x - b.x[i], dy = p.y - b.y[i], dz = p.z - b.z[i];
      in = dx * dx + dy * dy + dz * dz < b.radius[i] * b.radius[i];
    }
    empty += in ? 0 : 1;
  }
  EXPECT_NEAR(double(empty) / n, spec.porosity, 0.01);
}

TEST(SoilBed, RandomDepositReachesThePorosityAtRestToo) {
  // The `paper` preset starts its pour from spheres placed at random in a column (a shorter
  // fall than the lattice's); the same criteria hold for it on the test bed.
  auto spec = SimPreset::load("test").bed;
  spec.deposit = "random";
  EXPECT_NE(spec.hash(), SimPreset::load("test").bed.hash());
  const Bed b = build_bed(spec, cache_dir());
  EXPECT_NEAR(b.info.porosity, spec.porosity, 0.01);
  EXPECT_LT(b.info.unbalanced_force_ratio, spec.settle_force_ratio);
  EXPECT_GT(b.info.spheres, std::size_t(0.8 * double(spec.count)));
  EXPECT_EQ(b.bond_i.size(), b.info.contacts);
  for (std::size_t i = 0; i < b.x.size(); ++i) {
    ASSERT_GE(b.x[i], b.radius[i] * 0.9) << i;
    ASSERT_LE(b.x[i], spec.bin_size_m.x - b.radius[i] * 0.9) << i;
    ASSERT_LE(b.z[i], b.info.surface_height_m + 1e-12) << i;
  }
  auto bad = SimPreset::load("test").to_json();
  bad["bed"]["deposit"] = "rain";
  try {
    SimPreset::from_json(bad, "p.json", ".");
    ADD_FAILURE() << "an unknown deposit was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("deposit"), std::string::npos) << e.what();
  }
}

TEST(SoilBed, AtRestByTheCriterionBeforeBondingAndLevelled) {
  const auto spec = SimPreset::load("test").bed;
  const Bed& b = test_bed();
  EXPECT_LT(b.info.unbalanced_force_ratio, spec.settle_force_ratio);
  EXPECT_GT(b.info.settle_steps, 0);
  for (std::size_t i = 0; i < b.z.size(); ++i) ASSERT_LE(b.z[i], b.info.surface_height_m) << "sphere " << i;
  // And at rest in fact: put it back in a bin (bonded, as the run does) and let it go for
  // 2000 steps. The criterion is a mean, so a few loose spheres on the cut surface may still
  // roll: 99 % of the spheres must move less than a tenth of the smallest radius, and the mean
  // move must be under a fiftieth of it.
  World w;
  const int soil = w.add_material({"soil", spec.density_kg_per_m3});
  const int wall = w.add_material({"wall", 7850});
  w.set_contact(soil, soil, spec.soil);
  w.set_contact(soil, wall, spec.wall);
  w.set_bond_model(soil, soil, spec.bond);
  add_soil_bin(w, "bin", {0, 0, 0}, spec.bin_size_m, wall, true);
  for (std::size_t i = 0; i < b.x.size(); ++i) {
    SphereSpec s;
    s.position = {b.x[i], b.y[i], b.z[i]};
    s.radius = b.radius[i];
    s.material = soil;
    w.add_sphere(s);
  }
  for (std::size_t k = 0; k < b.bond_i.size(); ++k) w.add_bond(b.bond_i[k], b.bond_j[k]);
  w.set_gravity({0, 0, -9.81});
  w.set_time_step(0.35 * w.stable_time_step());
  w.step(2000);
  std::vector<double> moved;
  double mean = 0;
  for (std::size_t i = 0; i < b.x.size(); ++i) {
    moved.push_back(norm(w.sphere(std::int64_t(i)).position - Vec3{b.x[i], b.y[i], b.z[i]}));
    mean += moved.back() / double(b.x.size());
  }
  std::sort(moved.begin(), moved.end());
  EXPECT_LT(moved[moved.size() * 99 / 100], 0.1 * b.info.radius_min_m);
  EXPECT_LT(mean, 0.02 * b.info.radius_min_m);
}

TEST(SoilBed, BondsAreExactlyTheTouchingPairs) {
  const Bed& b = test_bed();
  std::set<std::pair<int, int>> touching;
  for (std::size_t i = 0; i < b.x.size(); ++i)
    for (std::size_t j = i + 1; j < b.x.size(); ++j) {
      const double dx = b.x[j] - b.x[i], dy = b.y[j] - b.y[i], dz = b.z[j] - b.z[i];
      const double rr = b.radius[i] + b.radius[j];
      if (dx * dx + dy * dy + dz * dz < rr * rr) touching.insert({int(i), int(j)});
    }
  ASSERT_GT(touching.size(), b.x.size());  // a settled bed has well over one contact per sphere
  std::set<std::pair<int, int>> bonded;
  for (std::size_t k = 0; k < b.bond_i.size(); ++k) bonded.insert({b.bond_i[k], b.bond_j[k]});
  EXPECT_EQ(bonded.size(), b.bond_i.size()) << "a pair bonded twice";
  EXPECT_EQ(bonded, touching);
  EXPECT_EQ(b.info.bonds, touching.size());
}

TEST(SoilBed, SecondBuildIsACacheHitWithTheSameSpheres) {
  const auto spec = SimPreset::load("test").bed;
  const Bed& first = test_bed();
  const Bed again = build_bed(spec, cache_dir());
  EXPECT_TRUE(again.info.from_cache);
  EXPECT_EQ(again.x, first.x);
  EXPECT_EQ(again.radius, first.radius);
  EXPECT_EQ(again.bond_i, first.bond_i);
  // Anything that places the spheres changes the hash.
  auto other = spec;
  other.seed += 1;
  EXPECT_NE(other.hash(), spec.hash());
  other = spec;
  other.soil.friction *= 0.5;
  EXPECT_NE(other.hash(), spec.hash());
  // The bond model does not: bonds go in after the last settle, between the same touching pairs.
  other = spec;
  other.bond.normal_strength_pa *= 2;
  other.bond.normal_stiffness_pa_per_m = 1e-6;
  EXPECT_EQ(other.hash(), spec.hash());
}

TEST(SoilBed, ABandOfFinerSpheresAlongThePathIsBuiltCachedAndMadeOfItsLevels) {
  // Today's beds keep their hash (and so their cached files): a spec without a band writes no
  // "band" key. The quick bed's hash is the one its cache file has carried since format 4.
  EXPECT_EQ(SimPreset::load("quick").bed.hash(), "346e627912ff99f1");
  auto spec = SimPreset::load("test").bed;
  EXPECT_FALSE(spec.to_json().contains("band"));
  // A band x0.8, 100 mm wide, on half the test bin (350 x 240 mm, spheres 16-48 mm across: a
  // short bin, so the bed settles in seconds).
  spec.bin_size_m.x = 0.35;
  spec.count /= 2;
  spec.band.radius_factor = 0.8;
  spec.band.half_width_m = 0.05;
  EXPECT_NE(spec.hash(), SimPreset::load("test").bed.hash());
  const auto again_spec = BedSpec::from_json(spec.to_json(), "bed");
  EXPECT_EQ(again_spec.hash(), spec.hash());
  const Bed b = build_bed(spec, cache_dir());
  EXPECT_NEAR(b.info.porosity, spec.porosity, 0.01);
  EXPECT_LT(b.info.unbalanced_force_ratio, spec.settle_force_ratio);
  ASSERT_EQ(b.level.size(), b.x.size());
  // The band's spheres are the factor finer (radii uniform: the means' ratio within 3 %), and
  // there are as many as the strips' shares / f^3 give: n1 / n0 = (0.10 / 0.512) / 0.14 = 1.40
  // (the levelling takes off the top of every strip alike; within 10 %).
  double r0 = 0, r1 = 0;
  std::size_t n0 = 0, n1 = 0, in_band = 0;
  const double c = 0.5 * spec.bin_size_m.y, d_max = 2 * b.info.radius_max_m;
  for (std::size_t i = 0; i < b.x.size(); ++i) {
    ASSERT_TRUE(b.level[i] == 0 || b.level[i] == 1) << i;
    if (b.level[i] == 0) r0 += b.radius[i], ++n0;
    if (b.level[i] == 1) {
      r1 += b.radius[i], ++n1;
      in_band += std::abs(b.y[i] - c) <= spec.band.half_width_m + d_max ? 1 : 0;
    }
  }
  ASSERT_GT(n0, 100u);
  ASSERT_GT(n1, 100u);
  EXPECT_NEAR((r1 / double(n1)) / (r0 / double(n0)), 0.8, 0.03);
  EXPECT_NEAR(double(n1) / double(n0), 1.40, 0.14);
  // The pour moves spheres, but not far across: nearly all stay within one largest sphere of
  // their strip.
  EXPECT_GT(double(in_band) / double(n1), 0.95);
  EXPECT_EQ(b.info.band_spheres, n1);
  EXPECT_NEAR(b.info.band_mean_diameter_m, 2 * r1 / double(n1), 1e-12);
  // Read back from the cache with its levels.
  const Bed cached = build_bed(spec, cache_dir());
  EXPECT_TRUE(cached.info.from_cache);
  EXPECT_EQ(cached.level, b.level);
  EXPECT_EQ(cached.info.band_spheres, n1);
  // In the pass each sphere is its level's material, and the band's contact with the tool is
  // the tool contact x 0.8.
  auto preset = SimPreset::load("test");
  preset.bed = spec;
  World w;
  const auto mat = add_pass_soil(w, preset, b);
  ASSERT_EQ(mat.soil_levels.size(), 2u);
  for (std::size_t i = 0; i < b.x.size(); i += 97)
    ASSERT_EQ(w.particles().material[w.index_of(std::int64_t(i))], mat.soil_levels[std::size_t(b.level[i])]) << i;
  const auto* tool = w.materials().contact(mat.soil_levels[1], mat.tool);
  ASSERT_NE(tool, nullptr);
  EXPECT_DOUBLE_EQ(tool->contact_normal_stiffness_n_per_m, 0.8 * preset.tool_contact.contact_normal_stiffness_n_per_m);
}

TEST(SoilBed, BadSpecNamesTheField) {
  auto j = SimPreset::load("test").bed.to_json();
  j["porosity"] = 0.9;
  try {
    BedSpec::from_json(j, "preset.json: bed");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("porosity"), std::string::npos) << e.what();
  }
  j = SimPreset::load("test").bed.to_json();
  j["radius_max_m"] = 0.02;
  EXPECT_THROW(BedSpec::from_json(j, "preset.json: bed"), Error);
}

// ---------------------------------------------------------------- the pass

struct Pass {
  SimSummary summary;
  DraftCurve curve;
};

const Pass& test_pass(double depth_mm) {
  static std::map<double, Pass> done;
  auto it = done.find(depth_mm);
  if (it != done.end()) return it->second;
  SimRequest rq;
  rq.depth_mm = depth_mm;
  rq.speed_mps = 1.0;
  rq.preset = SimPreset::load("test");
  rq.bed_cache_dir = cache_dir();
  rq.out = std::filesystem::temp_directory_path() /
           ("furrow_subsoiler_" + std::to_string(int(depth_mm)) + "_" + std::to_string(::getpid()) + ".h5");
  Pass p;
  p.summary = run_subsoiler(rq);
  p.curve = read_draft_curve(rq.out);
  std::filesystem::remove(rq.out);
  return done.emplace(depth_mm, std::move(p)).first->second;
}

double pass_mean(const DraftCurve& c) {
  double s = 0;
  for (double d : c.draft_n) s += d;
  return s / double(c.draft_n.size());
}

TEST(SubsoilerPass, DraftRisesFromZero) {
  const Pass& p = test_pass(220);
  const auto& c = p.curve;
  ASSERT_GE(c.time_s.size(), 400u);
  // Recorded at 1 kHz.
  EXPECT_NEAR(c.time_s[1] - c.time_s[0], 1e-3, 1e-4);
  // The point starts 20 mm outside the bin: no force until it gets there.
  EXPECT_EQ(c.draft_n[0], 0.0);
  EXPECT_LT(std::abs(c.draft_n[10]), 0.02 * pass_mean(c));
  // The first tenth of the pass is well below the pass's mean: it rises.
  double early = 0;
  const std::size_t n10 = c.draft_n.size() / 10;
  for (std::size_t i = 0; i < n10; ++i) early += c.draft_n[i];
  EXPECT_LT(early / double(n10), 0.4 * pass_mean(c));
  // The summary's steady mean is the mean of the curve after its steady start.
  double sum = 0;
  std::size_t cnt = 0;
  for (std::size_t i = 0; i < c.time_s.size(); ++i)
    if (c.time_s[i] >= p.summary.steady_start_s) sum += c.draft_n[i], ++cnt;
  EXPECT_NEAR(sum / double(cnt), p.summary.steady_mean_n, 1e-6 * std::abs(p.summary.steady_mean_n));
  EXPECT_NEAR(c.steady_mean_n, p.summary.steady_mean_n, 1e-9);
  // The tool moved at the speed set-point.
  EXPECT_NEAR(c.tool_x_m.back() - c.tool_x_m.front(), 1.0 * c.time_s.back(), 1e-9);
}

// Disabled because it fails today, and the closing note of the subsoiler issue says so: with the
// study's Table 1 the parallel bonds cannot break (strength / stiffness = 1e6 Pa / 1e6 Pa/m: a
// bond breaks only once stretched by 1 m), so the bed is an elastic net the tool cannot cut; it
// gathers the net ahead of it and the draft keeps rising to the end of the pass (MSER-5 finds no
// warm-up to cut, steady start 0). The same bed with the bonds' stiffness set to nothing holds a
// level draft of a few hundred newtons until the far wall comes near (docs/subsoiler.md,
// "Why the draft keeps rising"). With the liquid-bridge rupture (the -wet presets) the bonds do
// snap and the floor and side walls' share levels off (the test below), but on this 0.7 m bin
// the far wall's share still grows with the soil pushed against it, so the draft as a whole
// has no steady part here either. Run it with --gtest_also_run_disabled_tests.
TEST(SubsoilerPass, DISABLED_DraftHasASteadyPart) {
  const Pass& p = test_pass(220);
  EXPECT_TRUE(p.summary.levels_off) << "a straight-line rise makes " << p.summary.steady_trend_share
                                    << " of the steady window's variance";
  EXPECT_GT(p.summary.steady_start_s, 0.02);
  EXPECT_LT(p.summary.steady_start_s, 0.67 * p.summary.duration_s);
  EXPECT_LT(p.summary.steady_std_n, 0.5 * p.summary.steady_mean_n);
}

TEST(SubsoilerPass, TheSummarySaysWhenTheDraftDoesNotLevelOff) {
  // With Table 1 the test bed's draft rises to the end of the pass (above), and MSER-5 still
  // returns a window: the summary must say that this window is a rise, not a steady value. On
  // the passes measured so far a straight line makes 0.94 or more of the window's variance.
  const Pass& p = test_pass(220);
  EXPECT_FALSE(p.summary.levels_off);
  EXPECT_GT(p.summary.steady_trend_share, 0.5);
  EXPECT_GT(p.summary.steady_trend_n, p.summary.steady_std_n);
  // The reader computes the same from the curve in the file.
  EXPECT_EQ(p.curve.levels_off, p.summary.levels_off);
  EXPECT_NEAR(p.curve.steady_trend_share, p.summary.steady_trend_share, 1e-12);
  EXPECT_NEAR(p.curve.steady_trend_n, p.summary.steady_trend_n, 1e-9 * std::abs(p.summary.steady_trend_n));
  const auto j = p.summary.to_json();
  EXPECT_EQ(j.at("levels_off"), false);
  EXPECT_EQ(j.at("steady_trend_share"), p.summary.steady_trend_share);
}

TEST(SubsoilerPass, TheBinTakesTheToolsForce) {
  // Momentum along x: the tool pushes the soil, the soil pushes the bin's walls, so the mean
  // draft over the pass equals the mean x-force on the walls plus the soil's final momentum
  // over the pass time. That momentum is a few kg of soil at under 1 m/s over 0.5 s, a few
  // newtons against a mean draft of thousands; 2 % leaves room for sampling the two sides at
  // the same 1 ms instants only.
  const auto& c = test_pass(220).curve;
  ASSERT_EQ(c.far_wall_n.size(), c.draft_n.size());
  ASSERT_EQ(c.bin_drag_n.size(), c.draft_n.size());
  double walls = 0;
  for (std::size_t i = 0; i < c.draft_n.size(); ++i) walls += c.far_wall_n[i] + c.bin_drag_n[i];
  walls /= double(c.draft_n.size());
  const double draft = pass_mean(c);
  EXPECT_GT(draft, 100.0);
  EXPECT_NEAR(walls, draft, 0.02 * draft);
}

TEST(SubsoilerPass, LiquidBridgesSnapAndTheNetStopsGathering) {
  // The same bed and pass with the bonds' liquid-bridge rupture on (bench/sim/presets/test-wet.json:
  // Table 1 plus the study's 19 % moisture). Measured once: 11 % of the bonds snapped; the
  // floor and side walls' share of the draft was 1.12 x in the second half of the pass what it
  // was in the first (Table 1 alone: 2.8 x, growing with the net); the last tenth's draft was a
  // third of Table 1's. The bounds leave room for the ~30 % scatter between equivalent passes.
  SimRequest rq;
  rq.depth_mm = 220;
  rq.preset = SimPreset::load(std::string(FURROW_SOURCE_DIR) + "/bench/sim/presets/test-wet.json");
  rq.bed_cache_dir = cache_dir();
  rq.out = std::filesystem::temp_directory_path() / ("furrow_subsoiler_wet_" + std::to_string(::getpid()) + ".h5");
  const auto s = run_subsoiler(rq);
  const auto wet = read_draft_curve(rq.out);
  std::filesystem::remove(rq.out);
  EXPECT_TRUE(s.bed_info.from_cache) << "the wet preset shares the test bed";
  EXPECT_GT(double(s.bonds_broken), 0.05 * double(s.bonds_total));
  const auto& dry = test_pass(220).curve;
  ASSERT_EQ(wet.draft_n.size(), dry.draft_n.size());
  const std::size_t n = wet.draft_n.size(), entry = n / 10;
  auto mean = [](const std::vector<double>& v, std::size_t a, std::size_t b) {
    double t = 0;
    for (std::size_t i = a; i < b; ++i) t += v[i];
    return t / double(b - a);
  };
  const double drag_first = mean(wet.bin_drag_n, entry, (entry + n) / 2), drag_second = mean(wet.bin_drag_n, (entry + n) / 2, n);
  EXPECT_GT(drag_first, 100.0);
  EXPECT_LT(drag_second, 1.6 * drag_first);
  EXPECT_LT(mean(wet.draft_n, n - n / 10, n), 0.6 * mean(dry.draft_n, n - n / 10, n));
}

TEST(SubsoilerPass, DeeperIsMoreDraft) {
  // Compared on the mean draft over the whole pass (the work per metre of travel), which is
  // what the depth changes most robustly while the test bed's curve has no steady part (see
  // above); the steady means are ordered too in the runs we have seen, but by margins inside
  // their noise.
  const double d180 = pass_mean(test_pass(180).curve);
  const double d220 = pass_mean(test_pass(220).curve);
  const double d260 = pass_mean(test_pass(260).curve);
  EXPECT_LT(d180, d220);
  EXPECT_LT(d220, d260);
}

TEST(SubsoilerPass, TheCohesiveSoilHasNoBondsAndItsContactsPullMore) {
  // The cohesive soil (calibration.hpp cohesive_preset) on the test bed: no bond installed or
  // broken, the same bed (the cohesion is not in its hash), and the contact cohesion adds
  // draft over the cohesionless contact: the pass's mean at 1e5 Pa above the one at 1e3 Pa
  // (where the bridges' pull, 0.02-0.2 N, is nothing beside the soil's weight). Each pass on its
  // own would be noise at a few percent; the cohesion's effect is several times that.
  auto mean_at = [](double cohesion_pa) {
    SimRequest rq;
    rq.depth_mm = 220;
    rq.preset = cohesive_preset(SimPreset::load("test"), cohesion_pa);
    rq.preset.stop_rule.enabled = false;
    rq.bed_cache_dir = cache_dir();
    rq.out = std::filesystem::temp_directory_path() /
             ("furrow_subsoiler_cohesive_" + std::to_string(int(cohesion_pa)) + "_" + std::to_string(::getpid()) + ".h5");
    const PassSummary s = run_subsoiler(rq);
    const DraftCurve c = read_draft_curve(rq.out);
    std::filesystem::remove(rq.out);
    EXPECT_EQ(s.bonds_total, 0u);
    EXPECT_EQ(s.bonds_broken, 0u);
    EXPECT_EQ(rq.preset.bed.hash(), SimPreset::load("test").bed.hash());
    return pass_mean(c);
  };
  const double weak = mean_at(1e3), strong = mean_at(1e5);
  std::printf("test bed, 220 mm: pass mean %.0f N with a contact cohesion of 1e3 Pa, %.0f N with 1e5 Pa\n", weak, strong);
  EXPECT_GT(strong, 1.3 * weak);
}

TEST(SubsoilerPass, ResumedFromACheckpointGivesTheSameCurve) {
  const Pass& straight = test_pass(180);
  const auto dir = std::filesystem::temp_directory_path() / ("furrow_resume_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  SimRequest rq;
  rq.depth_mm = 180;
  rq.preset = SimPreset::load("test");
  rq.bed_cache_dir = cache_dir();
  rq.out = dir / "r.h5";
  rq.checkpoint = dir / "r.ckpt.h5";
  rq.checkpoint_every_s = 0;  // every record
  struct Stop {};
  rq.progress = [](double f, const std::string& stage) {
    if (stage == "checkpoint" && f > 0.6) throw Stop{};  // as if the worker died here
  };
  EXPECT_THROW(run_subsoiler(rq), Stop);
  ASSERT_TRUE(std::filesystem::exists(rq.checkpoint));
  EXPECT_FALSE(std::filesystem::exists(rq.out));
  rq.progress = {};
  rq.resume_from = rq.checkpoint;
  const auto s = run_subsoiler(rq);
  EXPECT_TRUE(s.resumed);
  const auto c = read_draft_curve(rq.out);
  ASSERT_EQ(c.draft_n.size(), straight.curve.draft_n.size());
  for (std::size_t i = 0; i < c.draft_n.size(); ++i) ASSERT_EQ(c.draft_n[i], straight.curve.draft_n[i]) << "sample " << i;
  EXPECT_EQ(s.steady_mean_n, straight.summary.steady_mean_n);
  EXPECT_FALSE(std::filesystem::exists(rq.checkpoint)) << "a finished run leaves no checkpoint behind";
  // A checkpoint of another simulation is refused, naming the file.
  rq.resume_from.clear();
  rq.progress = [](double f, const std::string& stage) {
    if (stage == "checkpoint" && f > 0.4) throw Stop{};
  };
  EXPECT_THROW(run_subsoiler(rq), Stop);
  rq.progress = {};
  rq.resume_from = rq.checkpoint;
  rq.depth_mm = 220;
  try {
    run_subsoiler(rq);
    FAIL() << "resumed another simulation's checkpoint";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("r.ckpt.h5"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

// The active window in a pass (docs/subsoiler.md, "The active window"): switched off in the
// preset, the pass is the plain one to the last bit; on, it holds part of the bed, and a pass
// resumed from a checkpoint still gives the straight pass's curve.
TEST(SubsoilerPass, TheWindowOffIsThePlainPassAndOnResumesExactly) {
  const Pass& plain = test_pass(220);
  const auto dir = std::filesystem::temp_directory_path() / ("furrow_window_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  SimRequest rq;
  rq.depth_mm = 220;
  rq.preset = SimPreset::load("test");
  rq.preset.active_window.enabled = false;
  rq.preset.active_window.reach_m = 0.05;
  rq.bed_cache_dir = cache_dir();
  rq.out = dir / "off.h5";
  const auto off = run_subsoiler(rq);
  const auto c_off = read_draft_curve(rq.out);
  ASSERT_EQ(c_off.draft_n.size(), plain.curve.draft_n.size());
  for (std::size_t i = 0; i < c_off.draft_n.size(); ++i) ASSERT_EQ(c_off.draft_n[i], plain.curve.draft_n[i]) << "sample " << i;
  EXPECT_EQ(off.window_held_share, 0.0);

  rq.preset.active_window.enabled = true;
  rq.preset.travel_m = 0.25;
  rq.out = dir / "on.h5";
  const auto on = run_subsoiler(rq);
  EXPECT_GT(on.window_held_share, 0.1);  // the test bed is 0.7 m long: most of it is far from the tool
  EXPECT_GT(on.window_activations, 0u);
  EXPECT_GT(on.window_holds, 0u);
  const auto c_on = read_draft_curve(rq.out);

  rq.out = dir / "resumed.h5";
  rq.checkpoint = dir / "on.ckpt.h5";
  rq.checkpoint_every_s = 0;  // every record
  struct Stop {};
  rq.progress = [](double f, const std::string& stage) {
    if (stage == "checkpoint" && f > 0.6) throw Stop{};
  };
  EXPECT_THROW(run_subsoiler(rq), Stop);
  rq.progress = {};
  rq.resume_from = rq.checkpoint;
  const auto again = run_subsoiler(rq);
  EXPECT_TRUE(again.resumed);
  const auto c_again = read_draft_curve(rq.out);
  ASSERT_EQ(c_again.draft_n.size(), c_on.draft_n.size());
  for (std::size_t i = 0; i < c_on.draft_n.size(); ++i) ASSERT_EQ(c_again.draft_n[i], c_on.draft_n[i]) << "sample " << i;
  EXPECT_EQ(again.window_activations, on.window_activations);
  std::filesystem::remove_all(dir);
}

// The stopping rule (docs/subsoiler.md, "Stopping when the mean is known"): with a target the
// pass can reach it ends early, after the whole tool is in the soil, says so, and its own curve
// shows the target met; with one it cannot reach it runs the whole travel and says that. On the
// test bed without its bonds, whose draft levels off within a few centimetres (Table 1's net
// rises for as long as the pass lasts, so no target is met there).
TEST(SubsoilerPass, StopsWhenItsMeanIsKnownAndSaysWhy) {
  const auto dir = std::filesystem::temp_directory_path() / ("furrow_stop_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  SimRequest rq;
  rq.depth_mm = 220;
  rq.preset = SimPreset::load("test");
  rq.preset.install_bonds = false;
  rq.preset.stop_rule.enabled = true;
  rq.preset.stop_rule.relative_sem = 0.15;  // loose: the unbonded pass's scatter reaches it early
  rq.preset.stop_rule.min_travel_m = 0.15;
  rq.bed_cache_dir = cache_dir();
  rq.out = dir / "stop.h5";
  const auto s = run_subsoiler(rq);
  EXPECT_EQ(s.ended_by, "target");
  EXPECT_GE(s.travel_done_m, std::max(0.15, s.engaged_travel_m) - 0.002);
  EXPECT_LT(s.travel_done_m, rq.preset.travel_m - 0.01);
  const auto c = read_draft_curve(rq.out);
  const auto st = analysis::mser5(c.draft_n);
  EXPECT_TRUE(st.levels_off());
  EXPECT_GE(st.count, rq.preset.stop_rule.min_steady_samples);
  EXPECT_LE(analysis::batch_means_sem(c.draft_n, st.start_index), 0.15 * std::abs(st.mean));

  rq.preset.stop_rule.relative_sem = 1e-6;  // never met
  rq.out = dir / "travel.h5";
  const auto t = run_subsoiler(rq);
  EXPECT_EQ(t.ended_by, "travel");
  EXPECT_NEAR(t.travel_done_m, rq.preset.travel_m, 0.002);
  // The stopped curve is the whole pass's, cut short: the rule only ends the pass.
  const auto whole = read_draft_curve(rq.out);
  ASSERT_LT(c.draft_n.size(), whole.draft_n.size());
  for (std::size_t i = 0; i < c.draft_n.size(); ++i) ASSERT_EQ(c.draft_n[i], whole.draft_n[i]) << "sample " << i;
  std::filesystem::remove_all(dir);
}

// The rule waits for the whole tool (docs/subsoiler.md, "Stopping when the mean is known"): the
// default subsoiler's shank leans back from its point, so the tool is wholly in the soil only
// once its rear at the surface has passed the bin's entry face. That travel is worked out from
// the arc here: the point rises L sin(rake) over L cos(rake); the leading edge then turns from
// the rake to vertical on radius R, so at height h above the tip (h on the arc) it is
// L cos(rake) + R (sin(theta) - sin(rake)) behind the tip, with cos(theta) = cos(rake) - (h -
// L sin(rake)) / R. The trailing edge is behind that, so this is a lower bound; the mesh is
// polygonal (24 segments), hence 1 cm of tolerance below it.
TEST(SubsoilerPass, TheStoppingRuleWaitsUntilTheWholeToolIsInTheSoil) {
  const SimPreset p = SimPreset::load("test");
  const Bed& bed = test_bed();
  const double L = 0.18, rake = 23 * kPi / 180, R = 0.4, clearance = p.start_clearance_m;
  double last = 0;
  for (const double depth_mm : {180.0, 220.0, 260.0}) {
    const PlacedTool t = place_tool(p, bed, depth_mm);
    const double h = depth_mm / 1000;
    const double theta = std::acos(std::cos(rake) - (h - L * std::sin(rake)) / R);
    const double leading = L * std::cos(rake) + R * (std::sin(theta) - std::sin(rake));
    EXPECT_GE(t.engaged_travel_m, clearance + leading - 0.01) << depth_mm << " mm";
    double lo = 1e300, hi = -1e300;
    for (const auto& tri : t.triangles) lo = std::min({lo, tri.a.x, tri.b.x, tri.c.x}), hi = std::max({hi, tri.a.x, tri.b.x, tri.c.x});
    EXPECT_LE(t.engaged_travel_m, clearance + (hi - lo)) << depth_mm << " mm";
    EXPECT_GT(t.engaged_travel_m, last) << "deeper, the surface meets the leaning shank farther back";
    last = t.engaged_travel_m;
  }
  // A target met at once (any levelled curve's error is within half its mean) and a least
  // travel of 5 cm: without the wait the pass would end in the first tenth of its travel.
  const auto dir = std::filesystem::temp_directory_path() / ("furrow_engaged_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  SimRequest rq;
  rq.depth_mm = 220;
  rq.preset = p;
  rq.preset.stop_rule.enabled = true;
  rq.preset.stop_rule.relative_sem = 0.5;
  rq.preset.stop_rule.min_travel_m = 0.05;
  rq.preset.stop_rule.min_steady_samples = 10;
  rq.bed_cache_dir = cache_dir();
  rq.out = dir / "engaged.h5";
  const auto s = run_subsoiler(rq);
  EXPECT_NEAR(s.engaged_travel_m, place_tool(p, bed, 220).engaged_travel_m, 1e-12);
  EXPECT_GE(s.travel_done_m, s.engaged_travel_m - 0.002);  // 2 mm: one record's travel, and the first record
  EXPECT_EQ(nlohmann::json::parse(s.to_json().dump()).at("engaged_travel_m").get<double>(), s.engaged_travel_m);
  std::filesystem::remove_all(dir);
}

// "steady_from": "engagement" counts the steady draft only once the whole tool is in the soil.
// The test preset at 220 mm is the case: over the whole curve its window starts at 0.23 m of
// travel, while the tool is in only from 0.43 m. The key changes the analysis, not the pass: the
// curve is the same record for record, the window starts at or after the engagement, its figures
// are the window's own, and the result file passes its own check (which recomputes them).
TEST(SubsoilerPass, CountingTheSteadyDraftFromTheEngagementChangesTheWindowNotThePass) {
  const auto dir = std::filesystem::temp_directory_path() / ("furrow_steady_from_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  SimRequest rq;
  rq.depth_mm = 220;
  rq.preset = SimPreset::load("test");
  rq.bed_cache_dir = cache_dir();
  rq.out = dir / "start.h5";
  const auto whole = run_subsoiler(rq);
  rq.preset.steady_from_engagement = true;
  rq.out = dir / "engaged.h5";
  const auto from = run_subsoiler(rq);
  const auto a = PassResult::read(dir / "start.h5"), b = PassResult::read(dir / "engaged.h5");
  ASSERT_EQ(a.draft_n, b.draft_n);
  ASSERT_EQ(a.tool_x_m, b.tool_x_m);
  ASSERT_LT(whole.steady_start_s * rq.speed_mps, whole.engaged_travel_m) << "the case this test is about";
  const std::size_t first = SteadyFigures::engagement_record(b.tool_x_m, from.engaged_travel_m);
  ASSERT_GT(first, 0u);
  ASSERT_LT(first, b.tool_x_m.size());
  EXPECT_GE(b.tool_x_m[first] - b.tool_x_m.front(), from.engaged_travel_m);
  EXPECT_LT(b.tool_x_m[first - 1] - b.tool_x_m.front(), from.engaged_travel_m);
  EXPECT_GE(from.steady_start_s, b.time_s[first]);
  const auto window = furrow::analysis::window_stats(b.draft_n, std::size_t(std::find(b.time_s.begin(), b.time_s.end(), from.steady_start_s) - b.time_s.begin()), b.draft_n.size());
  EXPECT_DOUBLE_EQ(from.steady_mean_n, window.mean);
  EXPECT_NE(from.steady_mean_n, whole.steady_mean_n);
  EXPECT_NO_THROW(check_pass_result(dir / "engaged.h5"));
  EXPECT_NO_THROW(check_pass_result(dir / "start.h5"));
  // The key round-trips, and only when set does it appear (the printed presets' files unchanged).
  EXPECT_EQ(rq.preset.to_json().at("steady_from"), "engagement");
  EXPECT_FALSE(SimPreset::load("test").to_json().contains("steady_from"));
  EXPECT_TRUE(SimPreset::from_json(rq.preset.to_json(), "round trip", {}).steady_from_engagement);
  auto bad = rq.preset.to_json();
  bad["steady_from"] = "tip";
  try {
    SimPreset::from_json(bad, "p.json", {});
    ADD_FAILURE() << "accepted steady_from tip";
  } catch (const furrow::Error& e) {
    EXPECT_NE(std::string(e.what()).find("steady_from"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(SubsoilerPass, SnapshotsComeWithAnXdmfIndex) {
  const auto dir = std::filesystem::temp_directory_path() / ("furrow_snap_" + std::to_string(::getpid()));
  SimRequest rq;
  rq.depth_mm = 180;
  rq.preset = SimPreset::load("test");
  rq.preset.travel_m = 0.05;  // 50 ms of travel, a snapshot every 10 ms
  rq.preset.snapshot_interval_s = 0.01;
  rq.bed_cache_dir = cache_dir();
  rq.out = dir / "s.h5";
  run_subsoiler(rq);
  std::ifstream x(dir / "s.xdmf");
  ASSERT_TRUE(x) << "no XDMF next to the result";
  const std::string xdmf((std::istreambuf_iterator<char>(x)), std::istreambuf_iterator<char>());
  std::size_t grids = 0;
  for (auto p = xdmf.find("<Time Value"); p != std::string::npos; p = xdmf.find("<Time Value", p + 1)) ++grids;
  EXPECT_GE(grids, 5u);  // t = 0, 10, 20, 30, 40 ms, and 50 ms unless rounding of the step count ends the run just short
  EXPECT_LE(grids, 6u);
  EXPECT_NE(xdmf.find("s.snapshots.h5:/snapshots/000004/position"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "s.snapshots.h5"));
  // Each snapshot: particles (5 items), bonds (3: the positions again), the tool (2); each names
  // a dataset of the stated shape.
  EXPECT_EQ(furrow::simlink::test::expect_xdmf_matches_h5(dir / "s.xdmf"), 10 * grids);
  {
    furrow::h5::File f(dir / "s.snapshots.h5", furrow::h5::File::Mode::read_only);
    const auto snaps = f.root().open_group("snapshots");
    const auto first = snaps.open_group("000000"), last = snaps.open_group("000004");
    // The tool moves at the pass's speed along x, and only along x.
    const auto v0 = first.open_group("mesh_0").read_doubles("vertices"), v4 = last.open_group("mesh_0").read_doubles("vertices");
    ASSERT_EQ(v0.size(), v4.size());
    const double dt = last.attr_double("time_s") - first.attr_double("time_s");
    for (std::size_t k = 0; k < v0.size(); ++k)
      EXPECT_NEAR(v4[k] - v0[k], k % 3 == 0 ? rq.speed_mps * dt : 0.0, 1e-9) << "vertex coordinate " << k;
    // Intact bonds join spheres that touch (within the bonding gap): the ends follow the
    // particles through the cell sort. Wrong indices would join spheres far apart.
    const auto pos = first.read_doubles("position"), rad = first.read_doubles("radius");
    const auto ends = first.open_group("bonds").read_int32("particles");
    const auto state = first.open_group("bonds").read_uint8("state");
    ASSERT_GT(state.size(), 1000u);
    std::size_t apart = 0;
    for (std::size_t b = 0; b < state.size(); ++b) {
      const auto i = std::size_t(ends[2 * b]), j = std::size_t(ends[2 * b + 1]);
      const double d = std::hypot(pos[3 * i] - pos[3 * j], pos[3 * i + 1] - pos[3 * j + 1], pos[3 * i + 2] - pos[3 * j + 2]);
      if (state[b] == 0 && d > 1.1 * (rad[i] + rad[j])) ++apart;
    }
    EXPECT_EQ(apart, 0u) << "intact bonds between spheres apart";
  }
  std::filesystem::remove_all(dir);
}

TEST(SubsoilerPreset, BundledPresetsLoadAndUnknownKeysAreNamed) {
  for (const char* name : {"paper", "quick", "test"}) {
    const auto p = SimPreset::load(name);
    EXPECT_EQ(p.name, name);
    EXPECT_NEAR(p.bed.soil.friction, 0.93, 1e-12);  // Table 1 in every preset
    EXPECT_NEAR(p.bed.bond.normal_strength_pa, 1e6, 1e-6);
  }
  EXPECT_EQ(SimPreset::load("paper").bed.count, 47832);
  auto j = SimPreset::load("test").to_json();
  j["travel_mm"] = 300;
  try {
    SimPreset::from_json(j, "my-preset.json", ".");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("travel_mm"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("my-preset.json"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SimPreset::load("no-such-preset"), Error);
}

TEST(SubsoilerPreset, TheBondsKeyIsBedOrNoneAndIsWrittenOnlyWhenNone) {
  const SimPreset base = SimPreset::load("test");
  EXPECT_TRUE(base.install_bonds);
  EXPECT_FALSE(base.to_json().contains("bonds"));  // the printed presets' JSON as it was
  auto j = base.to_json();
  j["bonds"] = "none";
  const SimPreset none = SimPreset::from_json(j, "p.json", {});
  EXPECT_FALSE(none.install_bonds);
  EXPECT_EQ(none.to_json()["bonds"], "none");
  j["bonds"] = "some";
  try {
    SimPreset::from_json(j, "p.json", {});
    FAIL() << "no error";
  } catch (const furrow::Error& e) {
    EXPECT_NE(std::string(e.what()).find("bonds"), std::string::npos) << e.what();
  }
}

TEST(SubsoilerPreset, DocumentedWindowAndStoppingRuleParse) {
  auto j = SimPreset::load("test").to_json();
  for (const char* block : {"active-window-example", "stop-rule-example"})
    j.update(nlohmann::json::parse(furrow::testing::doc_block("docs/subsoiler.md", block)));
  const SimPreset p = SimPreset::from_json(j, "doc", ".");
  EXPECT_TRUE(p.active_window.enabled);
  EXPECT_EQ(p.active_window.reach_m, 0.12);
  EXPECT_EQ(p.active_window.ahead_m, 0.2);
  EXPECT_TRUE(p.stop_rule.enabled);
  EXPECT_EQ(p.stop_rule.relative_sem, 0.02);
  EXPECT_EQ(p.stop_rule.min_steady_samples, 100u);
  // Written back as read (the request key of a checkpoint holds them).
  const SimPreset again = SimPreset::from_json(p.to_json(), "again", ".");
  EXPECT_EQ(again.to_json(), p.to_json());
  // Bad values name the key.
  j["active_window"]["update_m"] = 0.1;  // more than a quarter of the reach
  try {
    SimPreset::from_json(j, "doc", ".");
    FAIL() << "accepted an update longer than a quarter of the reach";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("update_m"), std::string::npos) << e.what();
  }
  j = SimPreset::load("test").to_json();
  j["stop_rule"] = {{"relative_sem", 2}};
  EXPECT_THROW(SimPreset::from_json(j, "doc", "."), Error);
  j = SimPreset::load("test").to_json();
  j["active_window"] = nlohmann::json::object();
  j["resting"] = nlohmann::json::object();
  EXPECT_THROW(SimPreset::from_json(j, "doc", "."), Error);  // both hold spheres
}

TEST(SubsoilerPreset, TheAutomaticStepIsTheSafetyTimesTheStableLimit) {
  // Every bundled preset leaves the step to the engine at 0.5 of the stable limit (the time step
  // study in docs/subsoiler.md), and a value outside (0, 1] is refused with the key named.
  for (const char* name : {"paper", "quick", "test"}) {
    const auto p = SimPreset::load(name);
    EXPECT_EQ(p.time_step_s, 0.0) << name;
    EXPECT_EQ(p.time_step_safety, 0.5) << name;
  }
  for (const double bad : {0.0, -0.5, 1.5}) {
    auto j = SimPreset::load("test").to_json();
    j["time_step_safety"] = bad;
    try {
      SimPreset::from_json(j, "my-preset.json", ".");
      FAIL() << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("time_step_safety"), std::string::npos) << e.what();
    }
  }
  // The pass uses it: short passes at 0.5 and 0.25 on the same bed (so the same stable limit)
  // record steps in the ratio 2 in their result files.
  auto dt_of = [](double safety) {
    SimRequest rq;
    rq.depth_mm = 220;
    rq.preset = SimPreset::load("test");
    rq.preset.travel_m = 0.03;
    rq.preset.time_step_safety = safety;
    rq.bed_cache_dir = cache_dir();
    rq.out = std::filesystem::temp_directory_path() /
             ("furrow_dt_" + std::to_string(int(safety * 100)) + "_" + std::to_string(::getpid()) + ".h5");
    run_subsoiler(rq);
    double dt = 0;
    {
      h5::File f(rq.out, h5::File::Mode::read_only);
      dt = f.root().attr_double("time_step_s");
      // Every curve carries its unit (docs/subsoiler.md, the result file).
      const auto draft = f.root().open_group("draft");
      EXPECT_EQ(draft.units("time_s"), "s");
      EXPECT_EQ(draft.units("draft_n"), "N");
      EXPECT_EQ(draft.units("tool_x_m"), "m");
      EXPECT_EQ(draft.units("bonds_broken"), "1");
      EXPECT_EQ(f.root().open_group("tool").units("triangles_m"), "m");
    }
    std::filesystem::remove(rq.out);
    return dt;
  };
  const double dt_half = dt_of(0.5), dt_quarter = dt_of(0.25);
  EXPECT_GT(dt_half, 0.0);
  EXPECT_NEAR(dt_half / dt_quarter, 2.0, 1e-12);  // one product each: exact to rounding
}

TEST(SubsoilerPreset, WetVariantsDifferOnlyInTheRuptureAndShareTheBed) {
  // bench/sim/presets/NAME-wet.json: Table 1 plus the liquid-bridge rupture at the study's 19 %
  // moisture. Anything else that differed would make their comparison with NAME meaningless.
  for (const std::string name : {"paper", "quick", "test"}) {
    const auto base = SimPreset::load(name);
    const auto wet = SimPreset::load(std::string(FURROW_SOURCE_DIR) + "/bench/sim/presets/" + name + "-wet.json");
    EXPECT_EQ(wet.bed.hash(), base.bed.hash()) << name;
    EXPECT_DOUBLE_EQ(wet.bed.bond.rupture_moisture_by_mass, 0.19) << name;
    EXPECT_EQ(base.bed.bond.rupture_moisture_by_mass, 0.0) << name;
    auto a = base.to_json(), b = wet.to_json();
    b["bed"]["bond"].erase("rupture_moisture_by_mass");
    for (auto* k : {"name", "description"}) a.erase(k), b.erase(k);
    EXPECT_EQ(a, b) << name;
  }
}

}  // namespace
}  // namespace furrow::simlink

// The soil laboratory's records (schema v7): add, list and newest_for on a real SQLite file,
// the migration from a v6 file, and the errors naming the field.
#include <gtest/gtest.h>

#include <string>

#include "furrow/store/run_store.hpp"
#include "furrow/store/soil_models.hpp"
#include "furrow/store/soil_tests.hpp"
#include "support/temp_dir.hpp"

using namespace furrow;
using namespace furrow::store;
using nlohmann::json;

namespace {

// A series as `furrow soiltest triaxial` prints it (TriaxialResult::to_json), two pressures.
json triaxial_summary(const std::string& preset, double c_kpa, double phi_deg) {
  return {{"kind", "triaxial"},
          {"preset", preset},
          {"spec", {{"spheres", 5000}, {"confining_kpa", {25, 50}}}},
          {"sample", {{"spheres", 5000}, {"bonds", 8639}, {"porosity", 0.405}, {"bulk_porosity", 0.417}}},
          {"tests",
           {{{"confining_kpa", 25}, {"peak_deviator_kpa", 357.9}, {"axial_strain_at_peak", 0.033}},
            {{"confining_kpa", 50}, {"peak_deviator_kpa", 420.0}, {"axial_strain_at_peak", 0.04}}}},
          {"mohr_coulomb", {{"cohesion_kpa", c_kpa}, {"friction_angle_deg", phi_deg}, {"residual_kpa", 0}, {"points", 2}}},
          {"wall_time_s", 347}};
}

json curves() {
  return {{"tests",
           {{{"confining_kpa", 25}, {"axial_strain", {0, 0.01, 0.02}}, {"volumetric_strain", {0, 0.001, -0.002}},
             {"deviator_kpa", {0, 200.5, 357.9}}},
            {{"confining_kpa", 50}, {"axial_strain", {0, 0.02}}, {"volumetric_strain", {0, 0.002}},
             {"deviator_kpa", {0, 420.0}}}}}};
}

SoilTestRecord record(const std::string& soil, double c_kpa, const std::string& kind = "triaxial") {
  SoilTestRecord r;
  r.soil = soil;
  r.kind = kind;
  r.preset_hash = "1a2b3c4d";
  r.summary = triaxial_summary(soil, c_kpa, 23.6);
  r.curves = curves();
  r.h5_path = "/tmp/" + soil + ".h5";
  return r;
}

// The message of the Error `f` throws ("" when it throws none).
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(SoilTests, AddListAndNewestForRoundTripThroughTheFile) {
  furrow::testing::TempDir dir;
  std::int64_t first = 0, second = 0, preset = 0;
  {
    RunStore st(dir.file("s.db"));
    SoilTests t(st.db());
    EXPECT_TRUE(t.list().empty());
    EXPECT_FALSE(t.newest_for("quick-cemented-2.1e+05-5eed0001"));
    first = t.add(record("quick-cemented-2.1e+05-5eed0001", 100.0));
    auto given = record("quick-cemented-2.1e+05-5eed0001", 107.4);
    given.created_at = "2026-12-20T08:00:00Z";
    second = t.add(given);
    auto printed = record("quick", 3.1);
    printed.preset_hash.clear();  // may be empty
    printed.h5_path.clear();
    printed.curves = nullptr;     // no curves kept
    preset = t.add(printed);
    EXPECT_LT(first, second);
    EXPECT_LT(second, preset);
  }
  // Another connection to the same file reads what the first wrote.
  RunStore st(dir.file("s.db"));
  SoilTests t(st.db());
  const auto all = t.list();
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[0].id, first);  // oldest first
  EXPECT_EQ(all[1].id, second);
  EXPECT_EQ(all[2].id, preset);
  EXPECT_EQ(all[0].soil, "quick-cemented-2.1e+05-5eed0001");
  EXPECT_EQ(all[0].kind, "triaxial");
  EXPECT_EQ(all[0].preset_hash, "1a2b3c4d");
  EXPECT_EQ(all[0].h5_path, "/tmp/quick-cemented-2.1e+05-5eed0001.h5");
  EXPECT_EQ(all[0].summary, triaxial_summary("quick-cemented-2.1e+05-5eed0001", 100.0, 23.6));
  EXPECT_EQ(all[0].curves, curves());
  EXPECT_EQ(all[0].created_at.size(), std::string("2026-12-20T08:00:00Z").size()) << all[0].created_at;  // now, UTC
  EXPECT_EQ(all[0].created_at.back(), 'Z');
  EXPECT_EQ(all[1].created_at, "2026-12-20T08:00:00Z");  // kept as given
  EXPECT_TRUE(all[2].curves.is_null());
  EXPECT_EQ(all[2].preset_hash, "");
  EXPECT_EQ(all[2].h5_path, "");

  // The newest of a soil and kind; other soils and kinds are apart.
  const auto newest = t.newest_for("quick-cemented-2.1e+05-5eed0001");
  ASSERT_TRUE(newest);
  EXPECT_EQ(newest->id, second);
  EXPECT_EQ(newest->summary["mohr_coulomb"]["cohesion_kpa"], 107.4);
  EXPECT_EQ(t.newest_for("quick", "triaxial")->id, preset);
  EXPECT_FALSE(t.newest_for("quick", "shear"));
  EXPECT_FALSE(t.newest_for("paper"));
  const auto shear = t.add(record("quick", 4.0, "shear"));
  EXPECT_EQ(t.newest_for("quick", "shear")->id, shear);
  EXPECT_EQ(t.newest_for("quick")->id, preset);

  // to_json: the curves only when asked.
  const auto j = newest->to_json();
  for (const char* k : {"id", "soil", "kind", "preset_hash", "h5_path", "created_at", "summary"}) EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_FALSE(j.contains("curves"));
  EXPECT_EQ(j["summary"]["sample"]["porosity"], 0.405);
  EXPECT_EQ(newest->to_json(true)["curves"], curves());
}

TEST(SoilTests, BadFieldsAreErrorsNamingTheField) {
  furrow::testing::TempDir dir;
  RunStore st(dir.file("s.db"));
  SoilTests t(st.db());
  auto r = record("quick", 3.0);
  r.kind = "oedometer";
  EXPECT_NE(error_of([&] { t.add(r); }).find("kind must be 'triaxial' or 'shear' (got 'oedometer')"), std::string::npos)
      << error_of([&] { t.add(r); });
  r = record("", 3.0);
  EXPECT_NE(error_of([&] { t.add(r); }).find("soil must name"), std::string::npos);
  r = record("quick", 3.0);
  r.summary = json::array({1, 2});
  EXPECT_NE(error_of([&] { t.add(r); }).find("summary must be an object"), std::string::npos);
  r.summary = nullptr;
  EXPECT_NE(error_of([&] { t.add(r); }).find("summary must be an object"), std::string::npos);
  r = record("quick", 3.0);
  r.curves = json::array();
  EXPECT_NE(error_of([&] { t.add(r); }).find("curves must be an object"), std::string::npos);
  EXPECT_NE(error_of([&] { t.newest_for("quick", "Triaxial"); }).find("kind must be"), std::string::npos);
  // The message names the file too, and nothing was stored.
  EXPECT_NE(error_of([&] { t.add(record("", 1)); }).find(dir.file("s.db")), std::string::npos);
  EXPECT_TRUE(t.list().empty());
  // The table's own checks hold even for SQL that bypasses add().
  EXPECT_THROW(st.db().exec("INSERT INTO soil_tests (soil, kind, summary_json, curves_json, created_at) "
                            "VALUES ('quick', 'uniaxial', '{}', '{}', 'x')"),
               Error);
  EXPECT_THROW(st.db().exec("INSERT INTO soil_tests (soil, kind, summary_json, curves_json, created_at) "
                            "VALUES ('', 'triaxial', '{}', '{}', 'x')"),
               Error);
}

// A v6 file (runs and a soil model) gains the table; its rows stay. A store still at v6 (opened
// without the migrations) is refused with the version it needs.
TEST(SoilTests, MigrationFromVersion6KeepsTheRows) {
  furrow::testing::TempDir dir;
  {
    sql::Database db(dir.file("v6.db"));
    std::vector<std::string_view> v6(migrations().begin(), migrations().begin() + 6);
    db.migrate(v6);
    ASSERT_EQ(db.user_version(), 6);
    db.exec("INSERT INTO runs (id, name, state, started_at, source, depth_setpoint_mm, speed_setpoint_mps, layout_json, "
            "calibration_json, geometry_json, mean_draft_n, steady_start_s) VALUES (1, '220 mm #1', 'complete', 'x', 's', 220, 1, "
            "'{}', '{}', '{}', 4268, 0.5)");
    SoilModel m;
    m.name = "quick-cemented-2.1e+05-5eed0001";
    m.base_preset = "quick";
    m.preset = {{"name", m.name}};
    m.run_ids = {1};
    m.strength_pa = 2.1e5;
    m.calibration = json::object();
    SoilModels(db).add(m);
    const auto msg = error_of([&] { SoilTests t(db); });
    EXPECT_NE(msg.find("the run store has no soil tests (schema older than v7)"), std::string::npos) << msg;
  }
  RunStore st(dir.file("v6.db"));
  EXPECT_EQ(st.db().user_version(), static_cast<int>(migrations().size()));
  ASSERT_TRUE(st.get_run(1));
  EXPECT_EQ(st.get_run(1)->info.name, "220 mm #1");
  const auto models = SoilModels(st.db()).list();
  ASSERT_EQ(models.size(), 1u);
  EXPECT_EQ(models[0].name, "quick-cemented-2.1e+05-5eed0001");
  SoilTests t(st.db());
  EXPECT_TRUE(t.list().empty());
  const auto id = t.add(record(models[0].name, 107.4));
  EXPECT_EQ(t.newest_for(models[0].name)->id, id);
}

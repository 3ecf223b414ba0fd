// The furrow binary end to end: collector-sim -> decode / replay -> runs / export.
#include <gtest/gtest.h>

#include <cstdio>
#include <ctime>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "support/run_command.hpp"

using namespace furrow::testing;
using nlohmann::json;

namespace {
const std::string F = furrow_exe();
}

TEST(Cli, SimulatedRecordingWithFaultsThroughStdinReplay) {
  TempDir dir;
  const std::string truth = dir.file("truth.json"), db = dir.file("f.db");
  auto r = run_command(F + " collector-sim --depth-mm 180 --duration-s 30 --noise-bursts 30 --crc-errors 15 --drop 10 "
                           "--duplicate 8 --seed 42 --truth " + truth + " | " + F + " replay - --db " + db +
                           " --depth-mm 180 --speed-mps 1 --repeat 2 --moisture-pct 19 --porosity 0.4 --json",
                       dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto run = json::parse(r.out);
  const auto t = json::parse(slurp(truth));
  for (const char* k : {"samples", "crc_failures", "bytes_skipped", "frames_lost", "duplicates"})
    EXPECT_EQ(run["counters"][k], t["expected_counters"][k]) << k;
  EXPECT_EQ(run["repeat"], 2);
  EXPECT_EQ(run["soil"]["moisture_pct"], 19.0);
  const double want = t["mean_draft_steady_n"];
  EXPECT_NEAR(run["mean_draft_n"].get<double>(), want, 0.01 * want);  // the issue's 1 % bound

  r = run_command(F + " runs --db " + db + " --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(json::parse(r.out).size(), 1u);
  r = run_command(F + " runs --db " + db, dir);
  EXPECT_NE(r.out.find("180 mm #2"), std::string::npos) << r.out;
}

TEST(Cli, DecodePrintsFramesAndStats) {
  TempDir dir;
  auto r = run_command(F + " collector-sim --duration-s 2 --rate-hz 50 --crc-errors 3 --out " + dir.file("r.bin") +
                           " && " + F + " decode --stats " + dir.file("r.bin"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  std::istringstream lines(r.out);
  std::string line;
  int n = 0;
  std::uint64_t last_seq = 0;
  while (std::getline(lines, line)) {
    const auto j = json::parse(line);
    ASSERT_EQ(j["counts"].size(), 3u);
    last_seq = j["seq"];
    ++n;
  }
  EXPECT_EQ(n, 97);
  EXPECT_EQ(last_seq, 99u);
  const auto stats = json::parse(r.err);
  EXPECT_EQ(stats["frames_lost"], 3);
  EXPECT_EQ(stats["samples"], 97);
}

TEST(Cli, BadLayoutIsAClearErrorAndStoresNothing) {
  TempDir dir;
  {
    std::ofstream f(dir.file("bad-layout.json"));
    f << R"({"sync":"AA 55","frame_length":23,"fields":[
      {"name":"seq","offset":3,"type":"u16","role":"sequence"},
      {"name":"clock","offset":5,"type":"u32","role":"clock"},
      {"name":"top","offset":9,"type":"i32","role":"load","channel":0},
      {"name":"left","offset":13,"type":"i32","role":"load","channel":1},
      {"name":"right","offset":21,"type":"i32","role":"load","channel":2}],
      "crc":{"kind":"crc16-modbus","first":2,"last":20,"offset":21}})";
  }
  const std::string db = dir.file("f.db");
  auto r = run_command(F + " collector-sim --duration-s 1 | " + F + " replay - --db " + db +
                           " --depth-mm 220 --speed-mps 1 --layout " + dir.file("bad-layout.json"), dir);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("bad-layout.json.fields[4]"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("'right'"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(db)) << "no database is created for a run that was refused";
}

TEST(Cli, MissingInputAndMissingCalibrationChannel) {
  TempDir dir;
  const std::string db = dir.file("f.db");
  auto r = run_command(F + " replay " + dir.file("nope.bin") + " --db " + db + " --depth-mm 220 --speed-mps 1", dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("nope.bin"), std::string::npos) << r.err;
  {
    std::ofstream f(dir.file("cal2.json"));
    f << R"({"name":"two","channels":[{"newtons_per_count":1},{"newtons_per_count":1}]})";
  }
  r = run_command(F + " collector-sim --duration-s 1 --out " + dir.file("r.bin") + " && " + F + " replay " +
                      dir.file("r.bin") + " --db " + db + " --depth-mm 220 --speed-mps 1 --calibration " +
                      dir.file("cal2.json"), dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("field 'channels'"), std::string::npos) << r.err;
  r = run_command(F + " runs --db " + db + " --json", dir);
  EXPECT_EQ(json::parse(r.out).size(), 0u);
}

TEST(Cli, ExportH5AndCsv) {
  TempDir dir;
  const std::string db = dir.file("f.db");
  auto r = run_command(F + " collector-sim --duration-s 3 | " + F + " replay - --db " + db + " --depth-mm 260 --speed-mps 1", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string id = r.out.substr(0, r.out.find('\n'));
  r = run_command(F + " export " + id + " --db " + db + " --format h5 --out " + dir.file("run.h5"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_GT(std::filesystem::file_size(dir.file("run.h5")), 1000u);
  r = run_command(F + " export " + id + " --db " + db + " --format csv", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 301);
  r = run_command(F + " export 99 --db " + db, dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("no run with id 99"), std::string::npos);
}

TEST(Cli, ReplaysQueueOneSimulationPerDepth) {
  TempDir dir;
  const std::string db = dir.file("f.db");
  for (const auto& [depth, rep] : std::vector<std::pair<int, int>>{{180, 1}, {260, 1}, {180, 2}}) {
    auto r = run_command(F + " collector-sim --duration-s 3 --depth-mm " + std::to_string(depth) + " | " + F + " replay - --db " + db +
                             " --depth-mm " + std::to_string(depth) + " --speed-mps 1 --repeat " + std::to_string(rep) +
                             " --sim-preset test", dir);
    ASSERT_EQ(r.status, 0) << r.err;
  }
  auto r = run_command(F + " jobs --db " + db + " --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto jobs = json::parse(r.out);
  ASSERT_EQ(jobs.size(), 2u) << "two depths, two jobs; the second 180 mm run adds none";
  EXPECT_EQ(jobs[0]["params"]["depth_setpoint_mm"], 180.0);
  EXPECT_EQ(jobs[1]["params"]["depth_setpoint_mm"], 260.0);
  EXPECT_EQ(jobs[0]["state"], "queued");
  EXPECT_EQ(jobs[0]["params"]["preset"], "test");
  r = run_command(F + " jobs --db " + db + " cancel 2", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("job 2: cancelled"), std::string::npos) << r.out;
  r = run_command(F + " jobs --db " + db + " retry 2", dir);
  EXPECT_NE(r.out.find("job 2: queued"), std::string::npos) << r.out;
  r = run_command(F + " jobs --db " + db + " retry 2", dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("only failed or cancelled"), std::string::npos) << r.err;
}

TEST(Cli, AnArgumentThatIsNotUtf8IsRefusedBeforeAnythingIsStored) {
  TempDir dir;
  auto r = run_command(F + " collector-sim --duration-s 2 --out " + dir.file("r.bin"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  // run_command goes through /bin/sh: printf makes the raw byte.
  r = run_command(F + " replay " + dir.file("r.bin") + " --db " + dir.file("f.db") +
                      " --depth-mm 220 --speed-mps 1 --notes \"$(printf 'wet \\377 clay')\"",
                  dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("argument 10: not valid UTF-8 (byte 0xFF at offset 4)"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir.file("f.db"))) << "refused before the database was opened";
}

TEST(Cli, AbsurdDurationsAreRefusedNotWrapped) {
  TempDir dir;
  auto r = run_command(F + " collector-sim --duration-s 1e300 --out " + dir.file("r.bin"), dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("would be more than 1e9 frames"), std::string::npos) << r.err;
  r = run_command(F + " collector-sim --duration-s 10 --restart-at-s 1e300 --out " + dir.file("r.bin"), dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("--restart-at-s"), std::string::npos) << r.err;
}

TEST(Cli, StatusFramesNumberedApartDecodeWithoutRestartsOrLostSamples) {
  TempDir dir;
  const std::string truth = dir.file("t.json");
  auto r = run_command(F + " collector-sim --duration-s 30 --unknown-type 40 --status-numbered-apart --drop 4 --truth " +
                           truth + " --out " + dir.file("r.bin") + " && " + F + " decode --stats " + dir.file("r.bin") +
                           " >/dev/null",
                       dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto got = json::parse(r.err);
  const auto want = json::parse(slurp(truth))["expected_counters"];
  for (const char* k : {"samples", "frames_lost", "restarts", "unknown_type", "numbered_apart"})
    EXPECT_EQ(got[k], want[k]) << k;
  EXPECT_EQ(got["restarts"], 0);
  EXPECT_EQ(got["numbered_apart"], 40);
}

// `furrow tine` (docs/tine-theory.md): both models at the study's point, JSON and text, the
// cohesion fit, and errors that name the option.
TEST(Cli, TineTheoryPrintsBothModelsFitsCohesionAndNamesBadOptions) {
  TempDir dir;
  auto r = run_command(F + " tine --c-kpa 20 --phi-deg 35 --delta-deg 23 --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  auto j = json::parse(r.out);
  EXPECT_EQ(j["soil"]["soil_tool_friction_angle_deg"], 23.0);
  EXPECT_EQ(j["tine"]["width_m"], 0.06);
  EXPECT_EQ(j["tine"]["rake_deg"], 23.0);
  for (const char* model : {"mckyes-ali", "godwin-spoor"}) {
    const auto& rows = j["models"][model];
    ASSERT_EQ(rows.size(), 3u) << model;
    double last = 0;
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_NEAR(rows[i]["depth_m"].get<double>(), 0.18 + 0.04 * double(i), 1e-12);
      const double h = rows[i]["draft_n"];
      EXPECT_GT(h, last) << model;
      EXPECT_GT(h, 1000) << model;  // the field's 2834-5428 N, within a factor of three
      EXPECT_LT(h, 15000) << model;
      last = h;
    }
  }
  // Godwin-Spoor's critical depth lies below the study's depths at c = 20 kPa: crescent only.
  EXPECT_GT(j["models"]["godwin-spoor"][2]["critical_depth_m"].get<double>(), 0.26);
  EXPECT_EQ(j["models"]["godwin-spoor"][2]["lateral_share"], 0.0);

  r = run_command(F + " tine --c-kpa 20 --phi-deg 30 --model mckyes-ali --json", dir);  // delta defaults to 2/3 phi
  ASSERT_EQ(r.status, 0) << r.err;
  j = json::parse(r.out);
  EXPECT_NEAR(j["soil"]["soil_tool_friction_angle_deg"].get<double>(), 20, 1e-12);
  EXPECT_FALSE(j["models"].contains("godwin-spoor"));

  r = run_command(F + " tine --c-kpa 20 --phi-deg 35", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* s : {"McKyes & Ali (1977)", "Godwin & Spoor (1977), critical depth", "depth/mm", "     220  "})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;

  // The cohesion each field draft needs, fed back as --c-kpa, gives that draft.
  r = run_command(F + " tine --phi-deg 35 --target-n 2834,4268,5428 --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  j = json::parse(r.out);
  const auto& fit = j["fit"]["godwin-spoor"];
  const double c220 = fit["per_depth_cohesion_pa"][1];
  EXPECT_GT(c220, 5e3);
  EXPECT_LT(c220, 100e3);
  EXPECT_LT(fit["worst_relative_misfit"].get<double>(), 0.2);
  char c_kpa[32];
  std::snprintf(c_kpa, sizeof c_kpa, "%.9g", c220 / 1e3);
  r = run_command(F + " tine --phi-deg 35 --c-kpa " + c_kpa + " --depths-mm 220 --model godwin-spoor --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NEAR(json::parse(r.out)["models"]["godwin-spoor"][0]["draft_n"].get<double>(), 4268, 1e-4 * 4268);

  for (const auto& [args, option] : std::vector<std::pair<std::string, std::string>>{
           {"--c-kpa 20 --phi-deg 70", "--phi-deg"},
           {"--c-kpa 20 --phi-deg 35 --delta-deg 40", "--delta-deg"},
           {"--c-kpa -1 --phi-deg 35", "--c-kpa"},
           {"--phi-deg 35", "--c-kpa"},
           {"--c-kpa 20 --phi-deg 35 --depths-mm 180,-5", "--depths-mm"},
           {"--c-kpa 20 --phi-deg 35 --width-mm 0", "--width-mm"},
           {"--c-kpa 20 --phi-deg 35 --rake-deg 120", "--rake-deg"},
           {"--c-kpa 20 --phi-deg 35 --model fem", "--model"},
           {"--phi-deg 35 --target-n 1,2", "--target-n"},
           {"--c-kpa 20 --phi-deg 50 --delta-deg 45 --rake-deg 90", "--rake-deg, --delta-deg, --phi-deg"}}) {
    r = run_command(F + " tine " + args, dir);
    EXPECT_EQ(r.status, 1) << args;
    EXPECT_NE(r.err.find("furrow: error: " + option), std::string::npos) << args << ": " << r.err;
  }
}

TEST(Cli, ImportCsvReadsACatmanExportThroughAMappingAndABadMappingStoresNothing) {
  TempDir dir;
  const std::string db = dir.file("f.db");
  {
    std::ofstream f(dir.file("drive.csv"));
    f << "\"catman Export\"\n\"Time\";\"Top link\";\"Pin left\";\"Pin right\"\n\"s\";\"kN\";\"kN\";\"kN\"\n";
    for (int i = 0; i < 50; ++i) f << "12," << 50 + i << ";-1,5;3,1;2,9\n";
  }
  std::ofstream(dir.file("map.json")) << R"({"time": {"column": "Time"}, "top_link": {"column": "Top link"},
                                             "left_pin": {"column": "Pin left"}, "right_pin": {"column": "Pin right"}})";
  std::ofstream(dir.file("bad.json")) << R"({"time": {"column": "Time"}, "top_link": {"column": "Top link", "scael": -1},
                                             "left_pin": {"column": "Pin left"}, "right_pin": {"column": "Pin right"}})";
  const std::string args = " --depth-mm 220 --speed-mps 1 --no-queue --db " + db;
  auto r = run_command(F + " import-csv " + dir.file("drive.csv") + " --mapping " + dir.file("bad.json") + args, dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("bad.json.top_link: unknown key 'scael'"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(db)) << "a bad mapping is refused before the database is opened";
  r = run_command(F + " import-csv " + dir.file("drive.csv") + args, dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("no line names all of 't_s'"), std::string::npos) << r.err;
  r = run_command(F + " import-csv " + dir.file("drive.csv") + " --mapping " + dir.file("map.json") + args + " --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto run = json::parse(r.out);
  EXPECT_EQ(run["sample_count"], 50);
  EXPECT_NEAR(run["mean_draft_n"].get<double>(), 4294.32, 0.01);  // docs/hitch.md's worked example
}

// Issue 40: --started-at sets an import's start (the export's t_utc follows it), the import says
// where its start came from and whether it queued a simulation, and a failed import into a new
// database leaves no file behind, into an existing one nothing.
TEST(Cli, ImportCsvStartedAtSaysWhatItQueuedAndAFailureLeavesNoDatabase) {
  TempDir dir;
  const std::string db = dir.file("f.db");
  {
    std::ofstream f(dir.file("drive.csv"));
    f << "t_s,top_link_n,left_pin_n,right_pin_n\n0,-1500,3100,2900\n0.25,-1510,3120,2890\n";
    std::ofstream(dir.file("comma.csv")) << "t_s,top_link_n,left_pin_n,right_pin_n\n0,0,-1500,3100,2900\n";
  }
  const std::string args = " --depth-mm 220 --speed-mps 1 --sim-preset test --db " + db;
  auto r = run_command(F + " import-csv " + dir.file("comma.csv") + args, dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("a decimal comma with ',' as delimiter?"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(db)) << "a failed import into a new database leaves none behind";
  r = run_command(F + " import-csv " + dir.file("drive.csv") + args + " --started-at 2026-04-14T10:31:02.5+02:00 --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  auto run = json::parse(r.out);
  EXPECT_EQ(run["started_at"], "2026-04-14T08:31:02.500Z");
  EXPECT_EQ(run["started_from"], "--started-at");
  EXPECT_EQ(run["simulation_job"]["queued"], true);
  EXPECT_NE(r.err.find("started at 2026-04-14T08:31:02.500Z, from --started-at"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("furrow: queued simulation job 1 (220 mm, 1 m/s, preset test)"), std::string::npos) << r.err;
  r = run_command(F + " import-csv " + dir.file("drive.csv") + args, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("no simulation queued: job 1 for 220 mm at 1 m/s (preset test) is queued or done already"),
            std::string::npos) << r.err;
  EXPECT_NE(r.err.find("from the time of the import"), std::string::npos) << r.err;
  r = run_command(F + " import-csv " + dir.file("drive.csv") + args + " --no-queue --started-at 2026-04-14T10:31:02", dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("--started-at: '2026-04-14T10:31:02' is not an ISO 8601 time with a zone"), std::string::npos) << r.err;
  r = run_command(F + " import-csv " + dir.file("comma.csv") + args, dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(std::filesystem::exists(db)) << "an existing database stays";
  r = run_command(F + " runs --db " + db + " --json", dir);
  EXPECT_EQ(json::parse(r.out).size(), 2u) << "nothing of the failed import is stored";
  // The export's absolute time: the start given plus t_s.
  r = run_command(F + " export " + std::to_string(run["id"].get<int>()) + " --db " + db + " --format csv", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("\n1,0.250000,2026-04-14T08:31:02.750000Z,"), std::string::npos) << r.out;
  // furrow's own export imported again keeps its start: its t_utc column says it.
  std::ofstream(dir.file("export.csv")) << r.out;
  r = run_command(F + " import-csv " + dir.file("export.csv") + args + " --no-queue --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  run = json::parse(r.out);
  EXPECT_EQ(run["started_at"], "2026-04-14T08:31:02.500Z");
  EXPECT_EQ(run["started_from"], "column 3 ('t_utc') of line 2");
  EXPECT_EQ(run["simulation_job"]["id"], nullptr);
  EXPECT_NE(r.err.find("furrow: no simulation queued (--no-queue)"), std::string::npos) << r.err;
}

TEST(Cli, SweepQueuesTheGridOnceAndNamesABadOption) {
  TempDir dir;
  const std::string db = dir.file("s.db");
  auto r = run_command(F + " sweep --db " + db + " --depths 150:300:30 --speeds 0.8,1.0,1.2 --preset test", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("sweep 1 (sweep 1): 18 points, 18 new jobs queued, 0 already in the queue"), std::string::npos) << r.out;
  r = run_command(F + " sweep --db " + db + " --depths 180,210 --speeds 1.0 --preset test --name again --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["name"], "again");
  r = run_command(F + " jobs --db " + db + " --json", dir);
  EXPECT_EQ(json::parse(r.out).size(), 18u) << "the second sweep's points were all queued already";
  r = run_command(F + " sweep --db " + db + " --depths 300:150:30", dir);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("--depths: '300:150:30': TO is below FROM"), std::string::npos) << r.err;
  r = run_command(F + " sweep --db " + db + " --depths 220 --soil clay-2026", dir);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("--soil: no soil model named 'clay-2026'"), std::string::npos) << r.err;
}

// `furrow runs` has each run's start in the local time zone (TZ): here a zone 3 h east of UTC,
// so the column is the JSON's UTC `started_at` plus three hours, to the second.
TEST(Cli, RunsShowEachRunsStartInLocalTime) {
  TempDir dir;
  const std::string db = dir.file("f.db");
  auto r = run_command(F + " collector-sim --duration-s 2 | " + F + " replay - --db " + db + " --depth-mm 220 --speed-mps 1 --no-queue", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = run_command(F + " runs --db " + db + " --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string utc = json::parse(r.out)[0]["started_at"];
  std::tm tm{};
  ASSERT_EQ(std::sscanf(utc.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour, &tm.tm_min,
                        &tm.tm_sec), 6) << utc;
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  const std::time_t east = timegm(&tm) + 3 * 3600;
  std::tm local{};
  gmtime_r(&east, &local);
  char want[32];
  std::strftime(want, sizeof want, "%Y-%m-%d %H:%M:%S", &local);
  r = run_command("TZ=XYZ-3 " + F + " runs --db " + db, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("started_local"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(std::string(" ") + want + " "), std::string::npos) << want << " in\n" << r.out;
}

// `jobs`' options before the action or after it, `--json` included.
TEST(Cli, JobsTakeTheirOptionsBeforeOrAfterTheAction) {
  TempDir dir;
  const std::string db = dir.file("j.db");
  for (const char* depth : {"180", "220"}) {
    auto r = run_command(F + " sim --depth-mm " + depth + " --preset test --enqueue --db " + db, dir);
    ASSERT_EQ(r.status, 0) << r.err;
  }
  auto r = run_command(F + " jobs cancel --db " + db + " 1", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("job 1: cancelled"), std::string::npos) << r.out;
  r = run_command(F + " jobs --db " + db + " cancel 2", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("job 2: cancelled"), std::string::npos) << r.out;
  r = run_command(F + " jobs retry 1 --db " + db + " --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["state"], "queued") << r.out;
  r = run_command(F + " jobs --json --db " + db + " retry 2", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["state"], "queued") << r.out;
  r = run_command(F + " jobs cancel --db " + db, dir);  // the job is still required
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("JOB"), std::string::npos) << r.err;
}

// The furrow binary end to end: collector-sim -> decode / replay -> runs / export.
#include <gtest/gtest.h>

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

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "furrow/daq/collector_sim.hpp"
#include "furrow/store/export.hpp"
#include "furrow/common/utc_time.hpp"
#include "furrow/h5/h5.hpp"
#include "furrow/fieldlog/replay.hpp"
#include "support/doc_blocks.hpp"
#include "support/h5_text.hpp"
#include "support/temp_dir.hpp"

using namespace furrow;
using namespace furrow::store;
using namespace furrow::fieldlog;

namespace {
ReplayOptions defaults(double depth, int repeat = 1) {
  ReplayOptions o{.info = {}, .layout = decoder::FrameLayout::builtin_default(),
                  .calibration = decoder::Calibration::builtin_default(),
                  .geometry = decoder::HitchGeometry::builtin_default()};
  o.info.name = "test";
  o.info.depth_setpoint_mm = depth;
  o.info.speed_setpoint_mps = 1.0;
  o.info.repeat = repeat;
  return o;
}

std::string write_recording(const furrow::testing::TempDir& dir, daq::CollectorSimOptions so, nlohmann::json* truth) {
  daq::CollectorSim sim(so, decoder::Calibration::builtin_default(), decoder::HitchGeometry::builtin_default());
  std::vector<std::uint8_t> bytes;
  while (sim.next(bytes)) {}
  const std::string path = dir.file("rec.bin");
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (truth) *truth = sim.truth();
  return path;
}
}  // namespace

TEST(RunStore, ReplayWithInjectedFaultsStoresWhatWasSent) {
  furrow::testing::TempDir dir;
  daq::CollectorSimOptions so;
  so.depth_setpoint_mm = 260;
  so.noise_bursts = 25;
  so.crc_errors = 12;
  so.drops = 9;
  so.duplicates = 6;
  so.unknown_type = 4;
  nlohmann::json truth;
  const auto rec = write_recording(dir, so, &truth);
  RunStore st(dir.file("r.db"));
  const auto r = replay_recording(st, rec, defaults(260));
  const auto run = st.get_run(r.run_id);
  ASSERT_TRUE(run);
  const auto& c = run->summary.counters;
  const auto& want = truth["expected_counters"];
  EXPECT_EQ(c.samples, want["samples"].get<std::uint64_t>());
  EXPECT_EQ(c.crc_failures, want["crc_failures"].get<std::uint64_t>());
  EXPECT_EQ(c.bytes_skipped, want["bytes_skipped"].get<std::uint64_t>());
  EXPECT_EQ(c.frames_lost, want["frames_lost"].get<std::uint64_t>());
  EXPECT_EQ(c.duplicates, want["duplicates"].get<std::uint64_t>());
  EXPECT_EQ(c.unknown_type, want["unknown_type"].get<std::uint64_t>());
  EXPECT_EQ(run->summary.sample_count, want["samples"].get<std::int64_t>());
  EXPECT_EQ(st.samples(r.run_id).size(), want["samples"].get<std::size_t>());
  // The acceptance bound is 1 %; the stored mean is over the MSER-5 window, the truth over
  // the samples after the tool reached depth.
  const double truth_mean = truth["mean_draft_steady_n"];
  ASSERT_TRUE(run->summary.mean_draft_n);
  EXPECT_NEAR(*run->summary.mean_draft_n, truth_mean, 0.01 * truth_mean);
  EXPECT_NEAR(*run->summary.steady_start_s, truth["steady_start_s"].get<double>(), 1.0);
  EXPECT_EQ(run->info.calibration["name"], "hitch-sensors-default");
  // The tare found the collector's zero counts (ADC noise is +/-2 counts).
  EXPECT_NEAR(run->summary.tare_zero_counts[0], 1200, 0.5);
}

TEST(RunStore, FailedReplayLeavesNoRun) {
  furrow::testing::TempDir dir;
  RunStore st(dir.file("r.db"));
  EXPECT_THROW(replay_recording(st, dir.file("missing.bin"), defaults(220)), furrow::Error);
  auto two = defaults(220);
  two.calibration.channels.pop_back();
  std::ofstream(dir.file("x.bin")) << "x";
  EXPECT_THROW(replay_recording(st, dir.file("x.bin"), two), furrow::Error);
  EXPECT_TRUE(st.list_runs().empty());
}

TEST(RunStore, DeleteCascadesToSamples) {
  furrow::testing::TempDir dir;
  daq::CollectorSimOptions so;
  so.duration_s = 3;
  const auto rec = write_recording(dir, so, nullptr);
  RunStore st(dir.file("r.db"));
  const auto id = replay_recording(st, rec, defaults(220)).run_id;
  EXPECT_EQ(st.samples(id).size(), 300u);
  st.delete_run(id);
  auto q = st.db().prepare("SELECT count(*) FROM samples");
  ASSERT_TRUE(q.step());
  EXPECT_EQ(q.column_int(0), 0);
}

TEST(RunStore, ImportCsvAndItsErrors) {
  furrow::testing::TempDir dir;
  RunStore st(dir.file("r.db"));
  {
    std::ofstream f(dir.file("ok.csv"));
    f << "# exported by another logger\n t_s, left_pin_n,right_pin_n,top_link_n\n";
    for (int i = 0; i < 100; ++i) f << 0.01 * i << ",3100,2900,-1500\n";
  }
  const auto r = import_csv(st, dir.file("ok.csv"), defaults(220));
  const auto s = st.samples(r.run_id);
  ASSERT_EQ(s.size(), 100u);
  EXPECT_NEAR(s[5].draft_n, 4294.32, 0.01);  // docs/hitch.md's worked example
  EXPECT_TRUE(std::isnan(s[5].counts[0]));
  {
    std::ofstream f(dir.file("bad.csv"));
    f << "t_s,top_link_n,left_pin_n,right_pin_n\n0,1,2,3\n0.01,1,x12,3\n";
  }
  try {
    import_csv(st, dir.file("bad.csv"), defaults(220));
    FAIL();
  } catch (const furrow::Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:3: column 3 (left_pin_n): 'x12'"), std::string::npos) << e.what();
  }
  {
    std::ofstream f(dir.file("nohdr.csv"));
    f << "time,a,b,c\n";
  }
  EXPECT_THROW(import_csv(st, dir.file("nohdr.csv"), defaults(220)), furrow::Error);
  EXPECT_EQ(st.list_runs().size(), 1u);
}

TEST(RunStore, ExportCsvAndH5RoundTrip) {
  furrow::testing::TempDir dir;
  daq::CollectorSimOptions so;
  so.duration_s = 5;
  const auto rec = write_recording(dir, so, nullptr);
  RunStore st(dir.file("r.db"));
  auto opts = defaults(180, 2);
  opts.info.soil.moisture_pct = 19;
  opts.info.soil.texture = "silty clay loam";
  opts.info.soil.notes = "Stoppelfeld, nass: µ-Test";  // not ASCII: UTF-8 in, str out
  const auto id = replay_recording(st, rec, opts).run_id;
  st.add_gap(id, {.id = 0, .started_at = "", .ended_at = "", .duration_s = 1.25, .frames_lost = 125, .reason = "silence"});
  const auto samples = st.samples(id);
  const std::int64_t start_us = furrow::utc_iso8601_to_unix_us(st.get_run(id)->started_at);

  std::ostringstream csv;
  export_csv(st, id, csv);
  std::istringstream in(csv.str());
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("seq,t_s,t_utc,segment,", 0), 0u);
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    // t_utc: the run's start plus t_s, ISO 8601 to the microsecond.
    if (rows == 123) {
      std::vector<std::string> cells;
      std::istringstream cs(line);
      for (std::string c; std::getline(cs, c, ',');) cells.push_back(c);
      ASSERT_GE(cells.size(), 3u);
      EXPECT_EQ(cells[2].size(), std::string("2026-12-21T15:20:07.123456Z").size()) << cells[2];
      EXPECT_EQ(furrow::utc_iso8601_to_unix_us(cells[2]), start_us + std::llround(samples[123].t_s * 1e6)) << cells[2];
    }
    ++rows;
  }
  EXPECT_EQ(rows, samples.size());

  export_h5(st, id, dir.file("run.h5"));
  // Opened as h5py would, through the C library (support/h5_text.hpp): the text is variable-length.
  const h5::Group root = furrow::testing::open_export(dir.file("run.h5"));
  const auto run = root.open_group("run");
  EXPECT_EQ(run.attr_double("depth_setpoint_mm"), 180);
  EXPECT_EQ(run.attr_int("repeat"), 2);
  const auto sg = run.open_group("samples");
  const auto draft = sg.read_doubles("draft_n");
  ASSERT_EQ(draft.size(), samples.size());
  EXPECT_EQ(draft[123], samples[123].draft_n);
  EXPECT_EQ(sg.dims("force_n"), (std::vector<hsize_t>{samples.size(), 3}));
  EXPECT_EQ(nlohmann::json::parse(furrow::testing::text_attr(run.id(), "calibration_json"))["name"], "hitch-sensors-default");
  // Issue 40: the soil notes, the tare zeros, the steady window's both ends, the gaps; text as str.
  EXPECT_EQ(furrow::testing::text_attr(root.id(), "format"), "furrow-run-export");
  EXPECT_EQ(furrow::testing::text_attr(run.id(), "notes"), "Stoppelfeld, nass: µ-Test");
  EXPECT_EQ(furrow::testing::text_attr(run.id(), "soil_texture"), "silty clay loam");
  EXPECT_EQ(run.attr_double("soil_moisture_pct"), 19);
  const auto summary = st.get_run(id)->summary;
  ASSERT_TRUE(summary.steady_end_s);
  EXPECT_EQ(run.attr_double("steady_start_s"), *summary.steady_start_s);
  EXPECT_EQ(run.attr_double("steady_end_s"), *summary.steady_end_s);
  EXPECT_EQ(run.read_doubles("tare_zero_counts"),
            std::vector<double>(summary.tare_zero_counts.begin(), summary.tare_zero_counts.end()));
  EXPECT_NE(summary.tare_zero_counts[0], 0) << "a replayed run has a tare";
  const auto gaps = run.open_group("gaps");
  EXPECT_EQ(furrow::testing::texts(gaps, "reason"), std::vector<std::string>{"silence"});
  EXPECT_EQ(gaps.read_doubles("duration_s"), std::vector<double>{1.25});
  EXPECT_EQ(gaps.read_int64("frames_lost"), std::vector<std::int64_t>{125});

  // Every dataset and attribute that docs/export-format.md lists is in the file.
  std::istringstream doc(furrow::testing::doc_block("docs/export-format.md", "h5-layout"));
  std::string group = "/";
  int datasets = 0, attrs = 0;
  while (std::getline(doc, line)) {
    std::istringstream words(line);
    std::string w;
    words >> w;
    for (const auto& [prefix, group_of] : {std::pair<std::string, const h5::Group*>{"/run/samples/", &sg},
                                           {"/run/gaps/", &gaps}, {"/run/", &run}}) {
      if (w.rfind(prefix, 0) != 0 || w.find('/', prefix.size()) != std::string::npos) continue;
      const std::string name = w.substr(prefix.size());
      EXPECT_TRUE(group_of->exists(name)) << w;
      // units "X": the dataset's units attribute says X; text datasets have none.
      const auto at = line.find("units \"");
      EXPECT_TRUE(at != std::string::npos || line.find(" text ") != std::string::npos) << w << ": the doc gives no units";
      if (at != std::string::npos) {
        const auto open = at + 7, close = line.find('"', open);
        EXPECT_EQ(furrow::testing::units_of(*group_of, name), line.substr(open, close - open)) << w;
      }
      ++datasets;
      w.clear();
      break;
    }
    if (w.empty()) continue;
    if (w == "/" || w == "/run") group = w;  // lines that start with @ continue the group
    const std::string& rest = line;
    for (std::size_t at = rest.find('@'); at != std::string::npos; at = rest.find('@', at + 1)) {
      std::size_t end = at + 1;
      while (end < rest.size() && (std::isalnum(static_cast<unsigned char>(rest[end])) || rest[end] == '_')) ++end;
      const std::string name = rest.substr(at + 1, end - at - 1);
      EXPECT_TRUE(group == "/" ? root.has_attr(name) : run.has_attr(name)) << group << " @" << name;
      ++attrs;
    }
  }
  EXPECT_EQ(datasets, 14);
  // Absolute time: the start to the millisecond, plus each sample's t_s.
  const std::string started = furrow::testing::text_attr(run.id(), "started_at");
  EXPECT_EQ(started.size(), std::string("2026-12-21T15:20:07.123Z").size()) << started;
  const std::int64_t h5_start_us = furrow::utc_iso8601_to_unix_us(started);
  EXPECT_EQ(h5_start_us, start_us);
  EXPECT_GT(h5_start_us, 1'700'000'000'000'000);
  const auto t_utc = sg.read_int64("t_utc_us");
  ASSERT_EQ(t_utc.size(), samples.size());
  EXPECT_EQ(t_utc[123], h5_start_us + std::llround(samples[123].t_s * 1e6));
  EXPECT_GE(attrs, 21);
}

TEST(RunStore, ReopenKeepsRuns) {
  furrow::testing::TempDir dir;
  std::int64_t id;
  {
    RunStore st(dir.file("r.db"));
    RunInfo info;
    info.name = "manual";
    info.source = "test";
    info.depth_setpoint_mm = 220;
    info.speed_setpoint_mps = 1;
    info.layout = info.calibration = info.geometry = nlohmann::json::object();
    info.soil.moisture_pct = 19;
    info.soil.texture = "silty clay loam";
    id = st.create_run(info);
  }
  RunStore st(dir.file("r.db"));
  EXPECT_EQ(st.db().user_version(), static_cast<int>(migrations().size()));
  const auto r = st.get_run(id);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->state, "open");
  EXPECT_EQ(*r->info.soil.moisture_pct, 19);
  EXPECT_EQ(*r->info.soil.texture, "silty clay loam");
  EXPECT_FALSE(r->info.soil.porosity);
}

// Schema v4: a steady window set by hand recomputes the run's mean over exactly that window,
// survives a redecode (finish_run with a new summary), and goes back to MSER-5 on reset.
TEST(RunStore, SteadyWindowSetByHandAndReset) {
  furrow::testing::TempDir dir;
  RunStore st(dir.file("w.db"));
  RunInfo info;
  info.name = "w";
  info.source = "test";
  info.depth_setpoint_mm = 220;
  info.speed_setpoint_mps = 1;
  info.layout = info.calibration = info.geometry = nlohmann::json::object();
  const auto id = st.create_run(info);
  // 0..1 s: 0 N; 1..3 s: 1000 N; 3..5 s: 3000 N (100 Hz).
  std::vector<decoder::Sample> s(500);
  for (std::size_t i = 0; i < s.size(); ++i) {
    s[i].seq = i;
    s[i].t_s = 0.01 * double(i);
    s[i].draft_n = i < 100 ? 0.0 : i < 300 ? 1000.0 : 3000.0;
  }
  st.append_samples(id, s);
  const auto auto_summary = summarise(s, {}, {});
  st.finish_run(id, auto_summary);
  auto r = st.get_run(id);
  ASSERT_TRUE(r && r->summary.steady_end_s);
  EXPECT_FALSE(r->summary.steady_manual);
  EXPECT_DOUBLE_EQ(*r->summary.steady_end_s, 4.99);
  const double auto_mean = *r->summary.mean_draft_n;

  st.set_steady_window(id, SteadyWindow{1.2, 2.8});
  r = st.get_run(id);
  EXPECT_TRUE(r->summary.steady_manual);
  EXPECT_DOUBLE_EQ(*r->summary.mean_draft_n, 1000.0);
  EXPECT_DOUBLE_EQ(*r->summary.draft_peak_to_peak_n, 0.0);
  EXPECT_DOUBLE_EQ(*r->summary.steady_start_s, 1.2);
  EXPECT_DOUBLE_EQ(*r->summary.steady_end_s, 2.8);
  EXPECT_EQ(r->to_json()["steady_manual"], true);

  // Straddling the step: 1000 N from 2.5 to 2.99 s (50 samples), 3000 N from 3.0 to 3.49 (50).
  st.set_steady_window(id, SteadyWindow{2.5, 3.49});
  EXPECT_NEAR(*st.get_run(id)->summary.mean_draft_n, 2000.0, 1e-9);
  EXPECT_NEAR(*st.get_run(id)->summary.draft_peak_to_peak_n, 2000.0, 1e-9);

  // A redecode writes a new automatic summary; the hand-set window is applied again.
  st.finish_run(id, auto_summary);
  r = st.get_run(id);
  EXPECT_TRUE(r->summary.steady_manual);
  EXPECT_NEAR(*r->summary.mean_draft_n, 2000.0, 1e-9);

  EXPECT_THROW(st.set_steady_window(id, SteadyWindow{3.0, 3.05}), Error);  // 6 samples
  EXPECT_THROW(st.set_steady_window(id, SteadyWindow{3.0, 2.0}), Error);
  st.set_steady_window(id, std::nullopt);
  r = st.get_run(id);
  EXPECT_FALSE(r->summary.steady_manual);
  EXPECT_DOUBLE_EQ(*r->summary.mean_draft_n, auto_mean);
  EXPECT_DOUBLE_EQ(*r->summary.steady_end_s, 4.99);

  std::vector<double> t, d;
  st.draft_series(id, t, d);
  ASSERT_EQ(t.size(), 500u);
  EXPECT_DOUBLE_EQ(t[250], 2.5);
  EXPECT_DOUBLE_EQ(d[350], 3000.0);
}

// A version-3 database gains the window columns; its finished runs get the window's end.
TEST(RunStore, MigrationToVersion4FillsTheWindowEnd) {
  furrow::testing::TempDir dir;
  {
    sql::Database db(dir.file("old.db"));
    std::vector<std::string_view> v3(migrations().begin(), migrations().begin() + 3);
    db.migrate(v3);
    db.exec("INSERT INTO runs (id, name, state, started_at, source, depth_setpoint_mm, speed_setpoint_mps, layout_json, "
            "calibration_json, geometry_json, mean_draft_n, steady_start_s) VALUES (1, 'r', 'complete', 'x', 's', 220, 1, "
            "'{}', '{}', '{}', 5, 0.5)");
    db.exec("INSERT INTO samples VALUES (1, 0, 0.0, 0, NULL, NULL, NULL, 0, 0, 0, 5, 0), (1, 1, 0.75, 0, NULL, NULL, NULL, 0, 0, 0, 5, 0)");
    EXPECT_EQ(db.user_version(), 3);
  }
  RunStore st(dir.file("old.db"));
  EXPECT_EQ(st.db().user_version(), static_cast<int>(migrations().size()));
  const auto r = st.get_run(1);
  ASSERT_TRUE(r && r->summary.steady_end_s);
  EXPECT_DOUBLE_EQ(*r->summary.steady_end_s, 0.75);
  EXPECT_FALSE(r->summary.steady_manual);
}

// The streamed summary (batch means in memory, the window read back from the store) is the
// in-memory one to the last bit, for lengths that do and do not fill the last batch of five.
TEST(RunStore, TheStreamedSummaryIsSummariseToTheLastBit) {
  furrow::testing::TempDir dir;
  RunStore st(dir.file("r.db"));
  for (const std::size_t n : {3u, 19u, 20u, 2003u, 20000u}) {
    std::vector<decoder::Sample> samples(n);
    std::uint64_t h = 0x9E3779B97F4A7C15ull;
    for (std::size_t i = 0; i < n; ++i) {
      h ^= h << 13, h ^= h >> 7, h ^= h << 17;
      samples[i].seq = 3 * i + 1;  // sequence numbers with gaps, as after lost frames
      samples[i].t_s = 0.01 * double(i);
      samples[i].draft_n = 4000.0 * (1 - std::exp(-double(i) / 300.0)) + double(h % 1000) / 7.0;
    }
    auto info = RunInfo{};
    info.name = "streamed";
    info.layout = info.calibration = info.geometry = nlohmann::json::object();
    const auto id = st.create_run(info, RunState::open);
    SampleAppender out(st, id, 97);  // a batch that does not divide the length
    for (const auto& s : samples) {
      out.pending().push_back(s);
      out.flush_if_full();
    }
    const auto streamed = out.summary({}, {0, 0, 0});
    const auto whole = summarise(samples, {}, {0, 0, 0});
    EXPECT_EQ(streamed.sample_count, whole.sample_count) << n;
    EXPECT_EQ(streamed.duration_s, whole.duration_s) << n;
    EXPECT_EQ(streamed.mean_draft_n, whole.mean_draft_n) << n;
    EXPECT_EQ(streamed.steady_start_s, whole.steady_start_s) << n;
    EXPECT_EQ(streamed.steady_end_s, whole.steady_end_s) << n;
    EXPECT_EQ(streamed.draft_stddev_n, whole.draft_stddev_n) << n;
    EXPECT_EQ(streamed.draft_peak_to_peak_n, whole.draft_peak_to_peak_n) << n;
    EXPECT_EQ(st.samples(id).size(), n);
  }
}

// The live logger's way in: commits of a few samples each, written inside a transaction and
// counted once it is committed, and the drafts kept in memory: the summary is still
// summarise()'s of the whole run, to the last bit, without reading the run back.
TEST(SampleAppender, KeptDraftsGiveTheWholeRunsSummaryToTheBit) {
  furrow::testing::TempDir dir;
  RunStore st(dir.file("r.db"));
  for (const std::size_t n : {0u, 3u, 19u, 20u, 2003u, 20000u}) {
    std::vector<decoder::Sample> samples(n);
    std::uint64_t h = 0x2545F4914F6CDD1Dull;
    for (std::size_t i = 0; i < n; ++i) {
      h ^= h << 13, h ^= h >> 7, h ^= h << 17;
      samples[i].seq = 2 * i + 5;
      samples[i].t_s = 0.01 * double(i) + 0.003;
      samples[i].draft_n = 3000.0 * (1 - std::exp(-double(i) / 200.0)) + double(h % 1000) / 3.0;
    }
    auto info = RunInfo{};
    info.name = "live";
    info.layout = info.calibration = info.geometry = nlohmann::json::object();
    const auto id = st.create_run(info, RunState::open);
    SampleAppender out(st, id, 1024, true);
    for (std::size_t i = 0; i < n; ++i) {
      out.pending().push_back(samples[i]);
      if (i % 37 != 36) continue;
      {
        sql::Transaction tx(st.db());
        out.write();
        EXPECT_EQ(out.appended() + std::int64_t(out.pending().size()), std::int64_t(i + 1));
      }  // rolled back: the samples stay pending and are written again
      sql::Transaction tx(st.db());
      out.write();
      tx.commit();
      out.written();
      EXPECT_EQ(out.appended(), std::int64_t(i + 1));
    }
    const auto live = out.summary({}, {0, 0, 0});
    const auto whole = summarise(samples, {}, {0, 0, 0});
    EXPECT_EQ(live.sample_count, whole.sample_count) << n;
    EXPECT_EQ(live.duration_s, whole.duration_s) << n;
    EXPECT_EQ(live.mean_draft_n, whole.mean_draft_n) << n;
    EXPECT_EQ(live.steady_start_s, whole.steady_start_s) << n;
    EXPECT_EQ(live.steady_end_s, whole.steady_end_s) << n;
    EXPECT_EQ(live.draft_stddev_n, whole.draft_stddev_n) << n;
    EXPECT_EQ(live.draft_peak_to_peak_n, whole.draft_peak_to_peak_n) << n;
    EXPECT_EQ(st.samples(id).size(), n);
  }
}

TEST(UtcTime, IsoTextBackToMicrosecondsSinceTheEpoch) {
  EXPECT_EQ(furrow::utc_iso8601_to_unix_us("1970-01-01T00:00:00Z"), 0);
  EXPECT_EQ(furrow::utc_iso8601_to_unix_us("2026-12-21T15:20:07Z"), 1'797'866'407'000'000);
  EXPECT_EQ(furrow::utc_iso8601_to_unix_us("2026-12-21T15:20:07.123Z"), 1'797'866'407'123'000);
  // What the writer writes comes back to the millisecond.
  const auto now = std::chrono::system_clock::now();
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(now.time_since_epoch()).count();
  EXPECT_EQ(furrow::utc_iso8601_to_unix_us(furrow::utc_iso8601(now, furrow::TimeFormat::millis)), us / 1000 * 1000);
  for (const char* bad : {"", "2026-12-21", "2026-12-21T15:20:07", "2026-12-21T15:20:07.1Zx", "yesterday"})
    EXPECT_EQ(furrow::utc_iso8601_to_unix_us(bad), -1) << bad;
}

// Offline ingestion against what a bad input does: junk, empty files and header-only CSVs store
// nothing; the daemon's own journals replay as the file source reads them; a journal that gives
// fewer samples than a run holds is not silently taken for the run.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "furrow/daq/collector_sim.hpp"
#include "furrow/daq/journal.hpp"
#include "furrow/daq/recording.hpp"
#include "furrow/fieldlog/rebuild.hpp"
#include "furrow/fieldlog/replay.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "support/temp_dir.hpp"
#include "fieldlog/replay_helpers.hpp"

using namespace furrow;
using namespace furrow::fieldlog;
using furrow::testing::TempDir;

namespace {

ReplayOptions defaults() { return furrow::testing::replay_defaults(); }

std::vector<std::uint8_t> collector_bytes(double duration_s, nlohmann::json* truth = nullptr) {
  daq::CollectorSimOptions so;
  so.duration_s = duration_s;
  so.noise_bursts = 5;
  so.drops = 3;
  daq::CollectorSim sim(so, decoder::Calibration::builtin_default(), decoder::HitchGeometry::builtin_default());
  std::vector<std::uint8_t> bytes;
  while (sim.next(bytes)) {
  }
  if (truth) *truth = sim.truth();
  return bytes;
}

void write_file(const std::string& path, const std::vector<std::uint8_t>& b) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// The bytes as the daemon journals them: chunks of irregular sizes that split frames anywhere.
void write_journal(const std::string& path, const std::vector<std::uint8_t>& b, std::uint64_t seed = 3) {
  daq::JournalWriter w(path);
  std::mt19937 gen(static_cast<unsigned>(seed));
  std::int64_t t = 1797120000000000;
  for (std::size_t at = 0; at < b.size();) {
    const std::size_t n = std::min<std::size_t>(b.size() - at, 1 + gen() % 61);
    w.append(t, std::span<const std::uint8_t>(b.data() + at, n));
    at += n;
    t += 10000;
  }
  w.flush();
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Replay, JunkAnEmptyFileAndAHeaderOnlyCsvStoreNothingAndQueueNothing) {
  TempDir dir;
  store::RunStore st(dir.file("r.db"));
  std::vector<std::uint8_t> junk(20000);
  std::mt19937 gen(5);
  for (auto& b : junk) b = static_cast<std::uint8_t>(gen());
  write_file(dir.file("junk.bin"), junk);
  write_file(dir.file("empty.bin"), {});
  std::ofstream(dir.file("hdr.csv")) << "t_s,top_link_n,left_pin_n,right_pin_n\n# nothing else\n";
  auto e = error_of([&] { replay_recording(st, dir.file("junk.bin"), defaults()); });
  EXPECT_NE(e.find(dir.file("junk.bin") + ": no sample frame in it (20000 bytes"), std::string::npos) << e;
  EXPECT_NE(e.find("nothing stored"), std::string::npos);
  e = error_of([&] { replay_recording(st, dir.file("empty.bin"), defaults()); });
  EXPECT_NE(e.find("no sample frame in it (0 bytes"), std::string::npos) << e;
  e = error_of([&] { import_csv(st, dir.file("hdr.csv"), defaults()); });
  EXPECT_NE(e.find(dir.file("hdr.csv") + ": a header but no data rows; nothing stored"), std::string::npos) << e;
  EXPECT_TRUE(st.list_runs().empty());
  jobs::JobQueue q(st.db());
  EXPECT_TRUE(q.list().empty());
}

TEST(Replay, ACsvLineThatIsNotUtf8IsNamed) {
  TempDir dir;
  store::RunStore st(dir.file("r.db"));
  std::ofstream(dir.file("bad.csv")) << "t_s,top_link_n,left_pin_n,right_pin_n\n0,1,2,3\n0.01,1,\xff,3\n";
  const auto e = error_of([&] { import_csv(st, dir.file("bad.csv"), defaults()); });
  EXPECT_NE(e.find(dir.file("bad.csv") + ":3: not valid UTF-8 (byte 0xFF at offset 7)"), std::string::npos) << e;
  EXPECT_TRUE(st.list_runs().empty());
}

TEST(Replay, TheDaemonsJournalReplaysLikeThePlainRecording) {
  TempDir dir;
  nlohmann::json truth;
  const auto bytes = collector_bytes(20, &truth);
  write_file(dir.file("rec.bin"), bytes);
  write_journal(dir.file("rec.frj"), bytes);
  store::RunStore st(dir.file("r.db"));
  const auto plain = replay_recording(st, dir.file("rec.bin"), defaults());
  const auto journal = replay_recording(st, dir.file("rec.frj"), defaults());
  EXPECT_EQ(journal.summary.sample_count, truth["expected_counters"]["samples"].get<std::int64_t>());
  EXPECT_EQ(journal.summary.counters, plain.summary.counters);
  EXPECT_EQ(journal.summary.counters.crc_failures, truth["expected_counters"]["crc_failures"].get<std::uint64_t>());
  ASSERT_TRUE(journal.summary.mean_draft_n && plain.summary.mean_draft_n);
  EXPECT_EQ(*journal.summary.mean_draft_n, *plain.summary.mean_draft_n);
  EXPECT_TRUE(journal.warning.empty()) << journal.warning;
  // And the file source reads the same journal record by record, bytes unchanged.
  daq::RecordingReader rd(dir.file("rec.frj"));
  EXPECT_TRUE(rd.is_journal());
  std::vector<std::uint8_t> back;
  daq::RecordingChunk ch;
  while (rd.next(ch)) back.insert(back.end(), ch.bytes.begin(), ch.bytes.end());
  EXPECT_EQ(back, bytes);
}

TEST(Replay, AJournalEndingInADamagedRecordIsReadToItAndSaysSo) {
  TempDir dir;
  const auto bytes = collector_bytes(5);
  write_journal(dir.file("rec.frj"), bytes);
  std::ofstream(dir.file("rec.frj"), std::ios::binary | std::ios::app) << std::string(100, '\x5a');
  store::RunStore st(dir.file("r.db"));
  const auto r = replay_recording(st, dir.file("rec.frj"), defaults());
  EXPECT_GT(r.summary.sample_count, 400);
  EXPECT_NE(r.warning.find("ends in a torn or damaged record"), std::string::npos) << r.warning;
  EXPECT_NE(r.warning.find("the 100 bytes after it were not read"), std::string::npos) << r.warning;
}

TEST(Rebuild, AJournalThatGivesFewerSamplesThanTheRunHoldsIsRefusedUnlessForced) {
  TempDir dir;
  const auto bytes = collector_bytes(10);
  const std::string jpath = dir.file("j.frj");
  write_journal(jpath, bytes);
  const auto full_size = static_cast<std::int64_t>(std::filesystem::file_size(jpath));
  store::RunStore st(dir.file("r.db"));
  auto o = defaults();
  o.info.layout = o.layout.to_json();
  o.info.calibration = o.calibration.to_json();
  o.info.geometry = o.geometry.to_json();
  const auto id = st.create_run(o.info, store::RunState::open);
  st.set_journal(id, {jpath, 16, full_size});
  const auto first = rebuild_run_from_journal(st, id);
  EXPECT_GT(first.samples, 900);
  // The journal loses its second half (as a full disk makes it), the run keeps its samples.
  std::filesystem::resize_file(jpath, static_cast<std::uintmax_t>(full_size / 2));
  const auto e = error_of([&] { rebuild_run_from_journal(st, id); });
  EXPECT_NE(e.find("run " + std::to_string(id) + ": its journal span gives "), std::string::npos) << e;
  EXPECT_NE(e.find("nothing was replaced"), std::string::npos) << e;
  EXPECT_EQ(st.get_run(id)->summary.sample_count, first.samples);
  EXPECT_EQ(static_cast<std::int64_t>(st.samples(id).size()), first.samples) << "the refusal rolled back the deletion";
  RebuildOverrides force;
  force.allow_fewer_samples = true;
  const auto forced = rebuild_run_from_journal(st, id, force);
  EXPECT_LT(forced.samples, first.samples);
  EXPECT_EQ(static_cast<std::int64_t>(st.samples(id).size()), forced.samples);
}

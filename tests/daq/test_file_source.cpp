// The file source: journals replayed with their timing, plain recordings in chunks, at rate
// max or realtime; a missing file goes down and comes up when it appears; stop() silences.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "daq/io_helpers.hpp"
#include "furrow/daq/collector_sim.hpp"
#include "furrow/daq/journal.hpp"
#include "furrow/daq/source.hpp"
#include "support/temp_dir.hpp"

using namespace furrow;
using namespace furrow::daq;
using namespace std::chrono_literals;
using furrow::testing::Collected;
using furrow::testing::fast_policy;
using furrow::testing::random_bytes;
using furrow::testing::run_until;
using furrow::testing::TempDir;

namespace {

std::vector<std::uint8_t> collector_bytes(double seconds) {
  CollectorSimOptions o;
  o.duration_s = seconds;
  o.tare_s = 0.1;
  CollectorSim sim(o, decoder::Calibration::builtin_default(), decoder::HitchGeometry::builtin_default());
  std::vector<std::uint8_t> out;
  while (sim.next(out)) {
  }
  return out;
}

void write_file(const std::filesystem::path& p, const std::vector<std::uint8_t>& b) {
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// A journal of `bytes` cut into chunks of `chunk`, arrivals `gap_us` apart.
std::vector<std::int64_t> write_journal(const std::filesystem::path& p, const std::vector<std::uint8_t>& bytes,
                                        std::size_t chunk, std::int64_t gap_us) {
  JournalWriter w(p);
  std::vector<std::int64_t> t;
  for (std::size_t i = 0; i < bytes.size(); i += chunk) {
    t.push_back(1'797'120'000'000'000 + static_cast<std::int64_t>(t.size()) * gap_us);
    w.append(t.back(), std::span(bytes).subspan(i, std::min(chunk, bytes.size() - i)));
  }
  return t;
}

bool finished(const Source& s) { return s.status().state == LinkState::finished; }

}  // namespace

TEST(FileSource, JournalRealtimeKeepsOrderAndTiming) {
  TempDir dir;
  const auto path = dir.path() / "run.journal";
  const auto bytes = collector_bytes(0.5);  // 50 frames
  const auto times = write_journal(path, bytes, 57, 20'000);
  const auto span = std::chrono::microseconds(times.back() - times.front());
  ASSERT_GE(span, 300ms);
  boost::asio::io_context io;
  Collected got;
  auto src = make_source(io, "file://" + path.string() + "?rate=realtime");
  const auto t0 = std::chrono::steady_clock::now();
  got.start(*src);
  ASSERT_TRUE(run_until(io, [&] { return finished(*src); }, 20s));
  const auto took = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(took, span * 8 / 10);
  EXPECT_LT(took, span * 10 + 5s);  // generous: only that it did not hang
  EXPECT_EQ(got.bytes, bytes);
  EXPECT_EQ(got.chunk_sizes.size(), times.size());
  EXPECT_EQ(src->status().chunks, times.size());
  EXPECT_EQ(src->status().bytes, bytes.size());
  EXPECT_TRUE(std::is_sorted(got.arrivals.begin(), got.arrivals.end()));
  // Chunks are the journal's records.
  for (std::size_t i = 0; i + 1 < got.chunk_sizes.size(); ++i) EXPECT_EQ(got.chunk_sizes[i], 57u);
  ASSERT_FALSE(got.statuses.empty());
  EXPECT_EQ(got.statuses.back().state, LinkState::finished);
}

TEST(FileSource, JournalOriginalClockAndGapCap) {
  TempDir dir;
  const auto path = dir.path() / "run.journal";
  const auto bytes = random_bytes(1000, 9);
  const auto times = write_journal(path, bytes, 100, 3'600'000'000LL);  // an hour between records
  boost::asio::io_context io;
  Collected got;
  auto src = make_source(io, "file://" + path.string() + "?rate=realtime&max_gap_ms=10&clock=original");
  got.start(*src);
  ASSERT_TRUE(run_until(io, [&] { return finished(*src); }, 10s));
  EXPECT_EQ(got.bytes, bytes);
  ASSERT_EQ(got.arrivals.size(), times.size());
  for (std::size_t i = 0; i < times.size(); ++i)
    EXPECT_EQ(std::chrono::duration_cast<std::chrono::microseconds>(got.arrivals[i].time_since_epoch()).count(),
              times[i]);
}

TEST(FileSource, PlainRecordingAtMaxRate) {
  TempDir dir;
  const auto path = dir.path() / "capture.bin";
  auto bytes = collector_bytes(5);
  const auto noise = random_bytes(100'000, 3);
  bytes.insert(bytes.end(), noise.begin(), noise.end());
  write_file(path, bytes);
  boost::asio::io_context io;
  Collected got;
  auto src = make_source(io, "file:" + path.string() + "?rate=max");
  got.start(*src);
  ASSERT_TRUE(run_until(io, [&] { return finished(*src); }, 20s));
  EXPECT_EQ(got.bytes, bytes);
  EXPECT_GT(got.chunk_sizes.size(), 1u);
  for (auto n : got.chunk_sizes) EXPECT_LE(n, 4096u);
  EXPECT_EQ(src->status().bytes, bytes.size());
}

TEST(FileSource, PlainRecordingRealtimeIsPaced) {
  TempDir dir;
  const auto path = dir.path() / "capture.bin";
  const auto bytes = random_bytes(4000, 4);
  write_file(path, bytes);
  boost::asio::io_context io;
  Collected got;
  auto src = make_source(io, "file://" + path.string() + "?bytes_per_s=20000");  // realtime is the default
  const auto t0 = std::chrono::steady_clock::now();
  got.start(*src);
  ASSERT_TRUE(run_until(io, [&] { return finished(*src); }, 20s));
  const auto took = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(took, 150ms);  // the last chunk is due at 0.19 s
  EXPECT_EQ(got.bytes, bytes);
  for (auto n : got.chunk_sizes) EXPECT_EQ(n, 200u);  // a hundredth of a second at 20000 B/s
}

TEST(FileSource, MissingFileIsDownThenComesUp) {
  TempDir dir;
  const auto path = dir.path() / "later.bin";
  boost::asio::io_context io;
  Collected got;
  auto src = make_source(io, "file://" + path.string() + "?rate=max", fast_policy());
  got.start(*src);
  ASSERT_TRUE(run_until(io, [&] { return src->status().attempts >= 3; }));
  EXPECT_EQ(src->status().state, LinkState::down);
  EXPECT_NE(src->status().last_error.find(path.string()), std::string::npos) << src->status().last_error;
  EXPECT_NE(src->status().last_error.find("No such file"), std::string::npos) << src->status().last_error;
  EXPECT_GE(got.statuses.size(), 3u);  // one per failed attempt
  const auto bytes = random_bytes(5000, 5);
  write_file(path, bytes);
  ASSERT_TRUE(run_until(io, [&] { return finished(*src); }));
  EXPECT_EQ(got.bytes, bytes);
  EXPECT_EQ(src->status().reconnects, 0u);  // the first time it came up
}

TEST(FileSource, NoHandlerAfterStop) {
  TempDir dir;
  const auto path = dir.path() / "capture.bin";
  write_file(path, random_bytes(100'000, 6));
  boost::asio::io_context io;
  int chunks = 0, statuses_after = 0;
  bool stopped = false;
  auto src = make_source(io, "file://" + path.string() + "?rate=max");
  src->start(
      [&](std::span<const std::uint8_t>, Clock::time_point) {
        EXPECT_FALSE(stopped);
        if (++chunks == 3) {
          src->stop();  // from inside a handler
          stopped = true;
        }
      },
      [&](const SourceStatus&) {
        if (stopped) ++statuses_after;
      });
  furrow::testing::run_for(io, 200ms);
  EXPECT_EQ(chunks, 3);
  EXPECT_EQ(statuses_after, 0);

  // Destroyed right after stop() with work pending: nothing runs later, nothing crashes.
  int late = 0;
  auto src2 = make_source(io, "file://" + path.string() + "?rate=realtime");
  src2->start([&](auto, auto) { ++late; }, [&](const SourceStatus&) { ++late; });
  furrow::testing::run_until(io, [&] { return late > 0; });
  src2->stop();
  const int at_stop = late;
  src2.reset();
  furrow::testing::run_for(io, 100ms);
  EXPECT_EQ(late, at_stop);
}

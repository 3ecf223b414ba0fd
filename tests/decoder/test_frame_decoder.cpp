#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "furrow/decoder/frame_decoder.hpp"
#include "furrow/decoder/frame_encoder.hpp"

using namespace furrow::decoder;

namespace {

const FrameLayout& L() { return FrameLayout::builtin_default(); }

struct Stream {
  std::vector<std::uint8_t> bytes;
  void frame(std::uint64_t seq, std::uint64_t clock_us, std::vector<double> counts = {1, 2, 3},
             std::uint32_t type = 1) {
    encode_frame(L(), {type, seq, clock_us, std::move(counts)}, bytes);
  }
  void frames(std::uint64_t first_seq, std::size_t n, std::uint64_t clock0 = 0, std::uint64_t dt = 10000) {
    for (std::size_t i = 0; i < n; ++i)
      frame(first_seq + i, clock0 + i * dt, {double(i), -double(i), double(i) * 7});
  }
};

std::vector<Frame> decode_all(const std::vector<std::uint8_t>& b, FrameDecoder& dec) {
  std::vector<Frame> out;
  dec.feed(b, out);
  dec.finish(out);
  return out;
}

}  // namespace

TEST(FrameDecoder, CleanStream) {
  Stream s;
  s.frames(0, 100);
  FrameDecoder dec(L());
  const auto out = decode_all(s.bytes, dec);
  ASSERT_EQ(out.size(), 100u);
  EXPECT_EQ(out[42].seq, 42u);
  EXPECT_EQ(out[42].clock_us, 420000);
  EXPECT_EQ(out[42].counts[2], 42 * 7);
  const auto& c = dec.counters();
  EXPECT_EQ(c.good_frames, 100u);
  EXPECT_EQ(c.bytes_skipped, 0u);
  EXPECT_EQ(c.frames_lost, 0u);
  EXPECT_EQ(c.bytes_in, 2300u);
}

TEST(FrameDecoder, EverySplitPointAcrossTwoChunks) {
  // Three frames; cut the stream at every byte offset of the middle one (and around it).
  Stream s;
  s.frames(0, 3);
  for (std::size_t cut = 0; cut <= s.bytes.size(); ++cut) {
    FrameDecoder dec(L());
    std::vector<Frame> out;
    dec.feed({s.bytes.data(), cut}, out);
    dec.feed({s.bytes.data() + cut, s.bytes.size() - cut}, out);
    dec.finish(out);
    ASSERT_EQ(out.size(), 3u) << "cut at " << cut;
    for (std::uint64_t i = 0; i < 3; ++i) ASSERT_EQ(out[i].seq, i) << "cut at " << cut;
    ASSERT_EQ(dec.counters().bytes_skipped, 0u) << "cut at " << cut;
  }
}

TEST(FrameDecoder, ByteAtATimeAndRandomChunks) {
  Stream s;
  s.frames(0, 500);
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    FrameDecoder dec(L());
    std::vector<Frame> out;
    std::size_t p = 0;
    while (p < s.bytes.size()) {
      const std::size_t n = std::min<std::size_t>(s.bytes.size() - p, trial == 0 ? 1 : rng() % 97 + 1);
      dec.feed({s.bytes.data() + p, n}, out);
      p += n;
    }
    dec.finish(out);
    ASSERT_EQ(out.size(), 500u) << "trial " << trial;
    ASSERT_EQ(out.back().seq, 499u);
  }
}

TEST(FrameDecoder, FalseSyncInNoiseDoesNotSwallowRealFrame) {
  // Noise ending in a sync pattern followed by 5 junk bytes: the false candidate frame
  // overlaps the real frame's start, fails its CRC, and the decoder must step one byte on.
  Stream s;
  s.frames(0, 1);
  const std::vector<std::uint8_t> noise = {0x13, 0xAA, 0x55, 0x01, 0x02, 0x03, 0x04, 0x05};
  s.bytes.insert(s.bytes.end(), noise.begin(), noise.end());
  s.frames(1, 2, 10000);
  FrameDecoder dec(L());
  const auto out = decode_all(s.bytes, dec);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[1].seq, 1u);
  EXPECT_EQ(dec.counters().crc_failures, 1u);
  EXPECT_EQ(dec.counters().bytes_skipped, noise.size());
  EXPECT_EQ(dec.counters().frames_lost, 0u);
}

TEST(FrameDecoder, EveryBitFlipIsCaughtAndNextFrameSurvives) {
  Stream clean;
  clean.frames(0, 3);
  for (std::size_t byte = 2; byte <= 22; ++byte) {  // everything after the sync
    for (int bit = 0; bit < 8; ++bit) {
      auto b = clean.bytes;
      b[23 + byte] ^= static_cast<std::uint8_t>(1u << bit);  // corrupt the middle frame
      FrameDecoder dec(L());
      const auto out = decode_all(b, dec);
      ASSERT_EQ(out.size(), 2u) << "byte " << byte << " bit " << bit;
      EXPECT_EQ(out[1].seq, 2u);
      EXPECT_EQ(dec.counters().frames_lost, 1u);
      EXPECT_GE(dec.counters().crc_failures, 1u);
      EXPECT_EQ(dec.counters().bytes_skipped, 23u);
    }
  }
}

TEST(FrameDecoder, DroppedDuplicatedAndReorderedFrames) {
  Stream s;
  s.frame(0, 0);
  s.frame(1, 10000);
  s.frame(1, 10000);      // duplicate
  s.frame(3, 30000);      // 2 dropped...
  s.frame(2, 20000);      // ...and arrives late
  s.frame(4, 40000);
  s.frame(8, 80000);      // 5, 6, 7 lost
  s.frame(9, 90000);
  FrameDecoder dec(L());
  const auto out = decode_all(s.bytes, dec);
  std::vector<std::uint64_t> seqs;
  for (const auto& f : out) seqs.push_back(f.seq);
  EXPECT_EQ(seqs, (std::vector<std::uint64_t>{0, 1, 3, 4, 8, 9}));
  EXPECT_EQ(dec.counters().duplicates, 1u);
  EXPECT_EQ(dec.counters().out_of_order, 1u);
  EXPECT_EQ(dec.counters().frames_lost, 4u);
  EXPECT_EQ(dec.counters().restarts, 0u);
}

TEST(FrameDecoder, SequenceAndClockWrap) {
  Stream s;
  const std::uint64_t clock0 = 4294967296ull - 25000;  // clock wraps after 2.5 frames
  for (std::uint64_t i = 0; i < 10; ++i) s.frame(65530 + i, clock0 + i * 10000);
  s.frame(65530 + 12, clock0 + 12 * 10000);  // 2 lost right after the wrap
  FrameDecoder dec(L());
  const auto out = decode_all(s.bytes, dec);
  ASSERT_EQ(out.size(), 11u);
  for (std::size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(out[i].seq, 65530 + i);
    EXPECT_EQ(out[i].clock_us, static_cast<std::int64_t>(i) * 10000);
    EXPECT_EQ(out[i].segment, 0u);
  }
  EXPECT_EQ(out[10].seq, 65542u);
  EXPECT_EQ(out[10].clock_us, 120000);
  EXPECT_EQ(dec.counters().frames_lost, 2u);
  EXPECT_EQ(dec.counters().restarts, 0u);
}

TEST(FrameDecoder, CollectorRestartStartsNewSegment) {
  Stream s;
  s.frames(1000, 50, 5'000'000);
  s.frames(0, 20, 1000);  // power cycle: counter and clock start again
  FrameDecoder dec(L());
  const auto out = decode_all(s.bytes, dec);
  ASSERT_EQ(out.size(), 70u);
  EXPECT_EQ(dec.counters().restarts, 1u);
  EXPECT_EQ(dec.counters().frames_lost, 0u);
  EXPECT_EQ(dec.counters().out_of_order, 0u);
  EXPECT_EQ(out[49].segment, 0u);
  EXPECT_EQ(out[50].segment, 1u);
  for (std::size_t i = 1; i < out.size(); ++i) {
    ASSERT_GT(out[i].seq, out[i - 1].seq);
    ASSERT_GT(out[i].clock_us, out[i - 1].clock_us);  // time keeps going forward
  }
  EXPECT_EQ(out[50].clock_us - out[49].clock_us, 10000);  // one nominal interval
}

TEST(FrameDecoder, RestartSoonAfterPowerOnIsNotMistakenForLateFrames) {
  // After the restart the sequence is only 10 behind (inside the reorder window), but the
  // clock went back 50 s, far more than a 10-frame lag explains: a restart, not late frames.
  Stream t;
  t.frames(0, 10, 50'000'000);
  t.frames(0, 10, 500);
  FrameDecoder dec(L());
  const auto out = decode_all(t.bytes, dec);
  EXPECT_EQ(out.size(), 20u);
  EXPECT_EQ(dec.counters().restarts, 1u);
  EXPECT_EQ(dec.counters().out_of_order, 0u);
}

TEST(FrameDecoder, UnknownTypesSkippedButNumbered) {
  Stream s;
  s.frame(0, 0);
  s.frame(1, 5000, {0, 0, 0}, 0x02);  // a status frame takes sequence number 1
  s.frame(2, 10000);
  FrameDecoder dec(L());
  const auto out = decode_all(s.bytes, dec);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(dec.counters().unknown_type, 1u);
  EXPECT_EQ(dec.counters().frames_lost, 0u);
  EXPECT_EQ(dec.counters().good_frames, 3u);
}

TEST(FrameDecoder, TruncatedTailCountedAtFinish) {
  Stream s;
  s.frames(0, 2);
  s.bytes.resize(s.bytes.size() - 5);
  FrameDecoder dec(L());
  std::vector<Frame> out;
  dec.feed(s.bytes, out);
  EXPECT_EQ(out.size(), 1u);
  EXPECT_EQ(dec.pending_bytes(), 18u);
  dec.finish(out);
  EXPECT_EQ(out.size(), 1u);
  EXPECT_EQ(dec.counters().bytes_skipped, 18u);
  EXPECT_EQ(dec.pending_bytes(), 0u);
}

TEST(FrameDecoder, PureNoiseIsCountedNeverFatal) {
  std::mt19937 rng(11);
  std::vector<std::uint8_t> noise(100000);
  for (auto& b : noise) b = static_cast<std::uint8_t>(rng());
  FrameDecoder dec(L());
  const auto out = decode_all(noise, dec);
  EXPECT_EQ(dec.counters().bytes_skipped + 23 * dec.counters().good_frames, noise.size());
  EXPECT_LE(out.size(), 1u);  // a chance CRC match is possible, more is not credible
}

// A collector that numbers its status frames apart from its samples (seq 0 in each): before,
// every status frame looked like a collector restart, and the sample after it like a jump of
// thousands of lost frames, stretching the run's time axis.
TEST(FrameDecoder, StatusFramesWithACounterOfTheirOwnNeverMoveTheSampleTracking) {
  Stream s;
  std::uint64_t clock = 0;
  for (std::uint64_t seq = 0; seq < 3000; ++seq, clock += 10000) {
    if (seq == 1500) continue;  // one sample genuinely lost
    s.frame(seq, clock);
    if (seq % 100 == 50) s.frame(0, clock + 5000, {0, 0, 0}, 0x02);
  }
  // The worst coincidence: a status frame numbered exactly as the next sample would be.
  s.frame(3000, clock + 5000, {0, 0, 0}, 0x02);
  s.frame(3000, clock + 10000);
  FrameDecoder dec(L());
  const auto out = decode_all(s.bytes, dec);
  const auto& c = dec.counters();
  EXPECT_EQ(c.samples, 3000u);
  EXPECT_EQ(c.restarts, 0u);
  EXPECT_EQ(c.frames_lost, 1u) << "only the sample that was really lost";
  EXPECT_EQ(c.unknown_type, 31u);
  EXPECT_EQ(c.numbered_apart, 31u);
  ASSERT_EQ(out.size(), 3000u);
  EXPECT_EQ(out.back().segment, 0u);
  EXPECT_EQ(out.back().seq, 3000u);
  EXPECT_EQ(out.back().clock_us, 30010000) << "the time axis is the samples' own";
}

TEST(FrameDecoder, StatusFramesThatShareTheCounterStillDo) {
  // The collector simulator's status frames take the next number of the samples' counter.
  Stream s;
  std::uint64_t seq = 0, clock = 0;
  for (int i = 0; i < 500; ++i, clock += 10000) {
    s.frame(seq++, clock);
    if (i % 50 == 25) s.frame(seq++, clock + 5000, {0, 0, 0}, 0x02);
  }
  FrameDecoder dec(L());
  decode_all(s.bytes, dec);
  EXPECT_EQ(dec.counters().samples, 500u);
  EXPECT_EQ(dec.counters().frames_lost, 0u) << "the status frames' numbers are not counted as lost samples";
  EXPECT_EQ(dec.counters().numbered_apart, 0u);
  EXPECT_EQ(dec.counters().unknown_type, 10u);
}

TEST(FrameDecoder, TheLayoutCanSayWhichTypesShareTheCounter) {
  // Type 2 shares the counter, type 3 does not; said outright, no guessing from the numbers.
  auto j = nlohmann::json::parse(FrameLayout::builtin_default_json());
  for (auto& f : j["fields"])
    if (f["role"] == "frame_type") f["sequence_shared_by"] = {2};
  const FrameLayout layout = FrameLayout::from_json(j, "test");
  ASSERT_TRUE(layout.sequence_shared_by);
  EXPECT_EQ(FrameLayout::from_json(layout.to_json(), "round trip").sequence_shared_by, layout.sequence_shared_by);
  std::vector<std::uint8_t> b;
  encode_frame(layout, {1, 0, 0, {1, 2, 3}}, b);
  encode_frame(layout, {2, 1, 5000, {0, 0, 0}}, b);  // shares: takes number 1
  encode_frame(layout, {3, 1, 6000, {0, 0, 0}}, b);  // apart, even with the right-looking number
  encode_frame(layout, {1, 2, 10000, {1, 2, 3}}, b);
  FrameDecoder dec(layout);
  decode_all(b, dec);
  EXPECT_EQ(dec.counters().samples, 2u);
  EXPECT_EQ(dec.counters().frames_lost, 0u);
  EXPECT_EQ(dec.counters().numbered_apart, 1u);
  EXPECT_EQ(dec.counters().restarts, 0u);
}

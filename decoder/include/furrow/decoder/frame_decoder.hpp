#pragma once
// The streaming frame decoder: bytes in chunks of any size -> sample frames, with the
// per-stream counters that tell the operator how good the radio link was.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/decoder/frame_layout.hpp"

namespace furrow::decoder {

struct Frame {
  std::uint64_t seq = 0;       // unwrapped, monotonic across wraps and collector restarts
  std::int64_t clock_us = 0;   // unwrapped collector clock, monotonic across segments
  std::uint32_t segment = 0;   // 0 for the first power-on seen, +1 per collector restart
  std::uint8_t n_channels = 0;
  std::array<double, kMaxChannels> counts{};
};

struct DecodeCounters {
  std::uint64_t bytes_in = 0;
  std::uint64_t good_frames = 0;     // CRC-good frames of any type
  std::uint64_t samples = 0;         // sample frames delivered
  std::uint64_t crc_failures = 0;
  std::uint64_t bytes_skipped = 0;   // bytes that were not part of a CRC-good frame
  std::uint64_t frames_lost = 0;     // sequence numbers never seen (gaps)
  std::uint64_t duplicates = 0;      // exact repeats of the previous frame, dropped
  std::uint64_t out_of_order = 0;    // late frames (sequence behind), dropped
  std::uint64_t unknown_type = 0;    // CRC-good frames whose type is not a sample
  // Of those, the ones numbered apart from the samples (their own counter): kept out of the
  // sequence and clock tracking, so they never count samples lost nor start a segment.
  std::uint64_t numbered_apart = 0;
  std::uint64_t restarts = 0;        // collector restarts (clock jumped back): new segments

  nlohmann::json to_json() const;
  static DecodeCounters from_json(const nlohmann::json& j);
  DecodeCounters& operator+=(const DecodeCounters& o);
  bool operator==(const DecodeCounters&) const = default;
};

struct DecoderOptions {
  // A frame whose sequence is behind the last by at most this many is a late frame; a
  // backwards clock with a sequence further off is a collector restart.
  unsigned reorder_window = 64;
};

class FrameDecoder {
 public:
  explicit FrameDecoder(FrameLayout layout, DecoderOptions opts = {});

  // Decodes what `chunk` completes and appends the sample frames to `out`.
  void feed(std::span<const std::uint8_t> chunk, std::vector<Frame>& out);
  // End of stream: bytes still held (a truncated frame) are counted as skipped.
  void finish(std::vector<Frame>& out);

  const DecodeCounters& counters() const { return counters_; }
  const FrameLayout& layout() const { return layout_; }
  // Bytes held back waiting for the rest of a frame.
  std::size_t pending_bytes() const { return carry_.size(); }

 private:
  // Scans buf[0, n) and returns how many bytes were consumed; stops where a frame might
  // still be completed by later bytes unless `final`.
  std::size_t scan(const std::uint8_t* buf, std::size_t n, bool final, std::vector<Frame>& out);
  bool crc_ok(const std::uint8_t* f) const;
  void accept(const std::uint8_t* f, std::vector<Frame>& out);
  // Whether a frame of another type is numbered by the samples' counter (so it may move the
  // tracking on); `dseq`, `dclk` are its steps from the last tracked frame.
  bool shares_sample_counter(std::uint32_t type, std::uint64_t dseq, std::uint64_t dclk);

  FrameLayout layout_;
  DecoderOptions opts_;
  const Crc16* crc_ = nullptr;
  std::vector<std::uint8_t> carry_;
  DecodeCounters counters_;

  // Sequence and clock tracking.
  bool have_prev_ = false;
  std::uint64_t prev_raw_seq_ = 0, prev_raw_clock_ = 0;
  std::uint64_t seq64_ = 0;
  std::uint64_t ticks64_ = 0;          // unwrapped clock ticks since the first frame
  std::uint64_t last_interval_ticks_ = 0;
  std::uint32_t segment_ = 0;
  std::uint64_t seq_mask_, clock_mask_;
  std::uint64_t seq_half_, clock_half_;
  // Per other frame type (without the layout's word on it): how often its number continued
  // the samples' counter, and how often it did not.
  struct TypeEvidence {
    std::uint32_t type;
    std::uint64_t continued = 0, did_not = 0;
  };
  std::vector<TypeEvidence> evidence_;
};

}  // namespace furrow::decoder

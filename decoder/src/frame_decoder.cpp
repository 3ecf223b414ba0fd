#include "furrow/decoder/frame_decoder.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace furrow::decoder {

nlohmann::json DecodeCounters::to_json() const {
  return {{"bytes_in", bytes_in},         {"good_frames", good_frames},
          {"samples", samples},           {"crc_failures", crc_failures},
          {"bytes_skipped", bytes_skipped}, {"frames_lost", frames_lost},
          {"duplicates", duplicates},     {"out_of_order", out_of_order},
          {"unknown_type", unknown_type}, {"numbered_apart", numbered_apart}, {"restarts", restarts}};
}

DecodeCounters DecodeCounters::from_json(const nlohmann::json& j) {
  DecodeCounters c;
  auto get = [&](const char* k, std::uint64_t& v) { v = j.value(k, std::uint64_t{0}); };
  get("bytes_in", c.bytes_in);
  get("good_frames", c.good_frames);
  get("samples", c.samples);
  get("crc_failures", c.crc_failures);
  get("bytes_skipped", c.bytes_skipped);
  get("frames_lost", c.frames_lost);
  get("duplicates", c.duplicates);
  get("out_of_order", c.out_of_order);
  get("unknown_type", c.unknown_type);
  get("numbered_apart", c.numbered_apart);
  get("restarts", c.restarts);
  return c;
}

DecodeCounters& DecodeCounters::operator+=(const DecodeCounters& o) {
  bytes_in += o.bytes_in;
  good_frames += o.good_frames;
  samples += o.samples;
  crc_failures += o.crc_failures;
  bytes_skipped += o.bytes_skipped;
  frames_lost += o.frames_lost;
  duplicates += o.duplicates;
  out_of_order += o.out_of_order;
  unknown_type += o.unknown_type;
  numbered_apart += o.numbered_apart;
  restarts += o.restarts;
  return *this;
}

FrameDecoder::FrameDecoder(FrameLayout layout, DecoderOptions opts)
    : layout_(std::move(layout)), opts_(opts) {
  if (layout_.crc != CrcKind::none) crc_ = &Crc16::for_kind(layout_.crc);
  seq_mask_ = (layout_.sequence_bits >= 64) ? ~0ull : ((1ull << layout_.sequence_bits) - 1);
  clock_mask_ = (layout_.clock_bits >= 64) ? ~0ull : ((1ull << layout_.clock_bits) - 1);
  seq_half_ = (seq_mask_ >> 1) + 1;
  clock_half_ = (clock_mask_ >> 1) + 1;
  carry_.reserve(layout_.frame_length * 4);
}

bool FrameDecoder::crc_ok(const std::uint8_t* f) const {
  if (!crc_) return true;
  const std::uint16_t want =
      crc_->compute(f + layout_.crc_first, std::size_t{layout_.crc_last} - layout_.crc_first + 1u);
  const std::uint8_t* c = f + layout_.crc_offset;
  const std::uint16_t got = layout_.crc_big_endian ? static_cast<std::uint16_t>((c[0] << 8) | c[1])
                                                   : static_cast<std::uint16_t>(c[0] | (c[1] << 8));
  return want == got;
}

bool FrameDecoder::shares_sample_counter(std::uint32_t type, std::uint64_t dseq, std::uint64_t dclk) {
  if (layout_.sequence_shared_by) {
    const auto& v = *layout_.sequence_shared_by;
    return std::find(v.begin(), v.end(), type) != v.end();
  }
  // Without the layout's word, a frame of another type moves the tracking on only forward,
  // and only once its type has more often than not continued the samples' counter exactly:
  // a collector that numbers its status frames apart (seq 0 in each, say) never gets a say,
  // even when one of them happens to land on the next sample number.
  if (!have_prev_) return false;
  auto it = std::find_if(evidence_.begin(), evidence_.end(), [&](const TypeEvidence& e) { return e.type == type; });
  if (it == evidence_.end()) it = evidence_.insert(evidence_.end(), TypeEvidence{type});
  const bool clock_forward = dclk < clock_half_;
  const bool continues = dseq == 1 && clock_forward;
  if (continues) ++it->continued;
  else ++it->did_not;
  const bool forward = dseq >= 1 && dseq <= opts_.reorder_window && clock_forward;
  return forward && it->continued > it->did_not;
}

void FrameDecoder::accept(const std::uint8_t* f, std::vector<Frame>& out) {
  ++counters_.good_frames;
  const std::uint64_t raw_seq = read_field_unsigned(layout_.sequence, f) & seq_mask_;
  const std::uint64_t raw_clock = read_field_unsigned(layout_.clock, f) & clock_mask_;
  const bool sample = !layout_.frame_type || read_field_unsigned(*layout_.frame_type, f) == layout_.sample_type_value;
  if (!sample) {
    ++counters_.unknown_type;
    const auto type = static_cast<std::uint32_t>(read_field_unsigned(*layout_.frame_type, f));
    const std::uint64_t dseq = (raw_seq - prev_raw_seq_) & seq_mask_;
    const std::uint64_t dclk = (raw_clock - prev_raw_clock_) & clock_mask_;
    if (!shares_sample_counter(type, dseq, dclk)) {
      ++counters_.numbered_apart;
      return;
    }
  }
  // Frames numbered by the samples' counter, whatever their type, advance the sequence and
  // clock tracking.
  if (!have_prev_) {
    have_prev_ = true;
    seq64_ = raw_seq;
    ticks64_ = 0;
  } else {
    const std::uint64_t dseq = (raw_seq - prev_raw_seq_) & seq_mask_;
    const std::uint64_t dclk = (raw_clock - prev_raw_clock_) & clock_mask_;
    const bool clock_back = dclk >= clock_half_;
    const bool seq_back = dseq >= seq_half_;
    const std::uint64_t seq_behind = seq_back ? (seq_mask_ + 1 - dseq) & seq_mask_ : 0;
    // A late frame is a little behind in sequence and its clock is behind by about as much;
    // a clock far further back than the sequence lag explains is a collector restart.
    const std::uint64_t clock_behind = clock_back ? (clock_mask_ + 1 - dclk) & clock_mask_ : 0;
    const bool clock_fits_lag =
        last_interval_ticks_ == 0 || clock_behind <= 4 * (seq_behind + 1) * last_interval_ticks_;
    const bool late = seq_back && seq_behind <= opts_.reorder_window && clock_fits_lag;
    if (dseq == 0 && dclk == 0) {
      ++counters_.duplicates;
      return;
    }
    if (late) {
      ++counters_.out_of_order;
      return;
    }
    if (clock_back || seq_back || dseq == 0) {
      // Collector restart: a new segment that continues the time axis one nominal interval on.
      ++counters_.restarts;
      ++segment_;
      seq64_ += 1;
      ticks64_ += last_interval_ticks_ ? last_interval_ticks_ : 1;
    } else {
      counters_.frames_lost += dseq - 1;
      seq64_ += dseq;
      ticks64_ += dclk;
      if (dseq == 1) last_interval_ticks_ = dclk;
    }
  }
  prev_raw_seq_ = raw_seq;
  prev_raw_clock_ = raw_clock;
  if (!sample) return;

  Frame& fr = out.emplace_back();
  fr.seq = seq64_;
  fr.clock_us = static_cast<std::int64_t>(std::llround(static_cast<double>(ticks64_) * layout_.clock_tick_us));
  fr.segment = segment_;
  fr.n_channels = static_cast<std::uint8_t>(layout_.channels.size());
  for (std::size_t i = 0; i < layout_.channels.size(); ++i)
    fr.counts[i] = read_field_value(layout_.channels[i], f);
  ++counters_.samples;
}

std::size_t FrameDecoder::scan(const std::uint8_t* buf, std::size_t n, bool final,
                               std::vector<Frame>& out) {
  const std::size_t L = layout_.frame_length;
  const std::size_t S = layout_.sync.size();
  const std::uint8_t s0 = layout_.sync[0];
  std::size_t p = 0;
  while (p < n) {
    if (buf[p] != s0) {
      // Noise: jump to the next possible sync start.
      const void* hit = std::memchr(buf + p, s0, n - p);
      const std::size_t next = hit ? static_cast<std::size_t>(static_cast<const std::uint8_t*>(hit) - buf) : n;
      counters_.bytes_skipped += next - p;
      p = next;
      continue;
    }
    if (n - p < L) {
      // Might be a frame that the next chunk completes; a partial sync mismatch can be
      // decided now.
      const std::size_t have = std::min(S, n - p);
      if (std::memcmp(buf + p, layout_.sync.data(), have) == 0 && !final) break;
      ++counters_.bytes_skipped;
      ++p;
      continue;
    }
    if (std::memcmp(buf + p, layout_.sync.data(), S) != 0) {
      ++counters_.bytes_skipped;
      ++p;
      continue;
    }
    if (!crc_ok(buf + p)) {
      // Resynchronise one byte on, so a false sync inside noise cannot swallow the real
      // frame that starts within it.
      ++counters_.crc_failures;
      ++counters_.bytes_skipped;
      ++p;
      continue;
    }
    accept(buf + p, out);
    p += L;
  }
  return p;
}

void FrameDecoder::feed(std::span<const std::uint8_t> chunk, std::vector<Frame>& out) {
  counters_.bytes_in += chunk.size();
  const std::uint8_t* data = chunk.data();
  std::size_t n = chunk.size();
  if (!carry_.empty()) {
    // Complete the held-back frame with at most two frames' worth of the new chunk, then go
    // on decoding the chunk in place: the common path copies no more than that.
    const std::size_t old = carry_.size();
    const std::size_t take = std::min(n, 2 * layout_.frame_length);
    carry_.insert(carry_.end(), data, data + take);
    const std::size_t used = scan(carry_.data(), carry_.size(), false, out);
    if (used < old || take == n) {
      // Everything in the chunk went through the carry buffer.
      carry_.erase(carry_.begin(), carry_.begin() + static_cast<std::ptrdiff_t>(used));
      return;
    }
    carry_.clear();
    data += used - old;
    n -= used - old;
  }
  const std::size_t used = scan(data, n, false, out);
  carry_.assign(data + used, data + n);
}

void FrameDecoder::finish(std::vector<Frame>& out) {
  if (carry_.empty()) return;
  const std::size_t used = scan(carry_.data(), carry_.size(), true, out);
  counters_.bytes_skipped += carry_.size() - used;
  carry_.clear();
}

}  // namespace furrow::decoder

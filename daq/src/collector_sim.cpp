#include "furrow/daq/collector_sim.hpp"

#include <cmath>
#include <numbers>

#include "furrow/common/error.hpp"
#include "furrow/decoder/frame_encoder.hpp"

namespace furrow::daq {

double field_mean_draft_n(double d) {
  // The study's Table 2 field means (two repeats averaged), linear between and beyond.
  static constexpr double depth[3] = {180, 220, 260}, draft[3] = {2834, 4268, 5428};
  const int k = d <= 220 ? 0 : 1;
  const double w = (d - depth[k]) / (depth[k + 1] - depth[k]);
  return std::max(0.0, draft[k] + w * (draft[k + 1] - draft[k]));
}

CollectorSim::CollectorSim(CollectorSimOptions o, decoder::Calibration cal, decoder::HitchGeometry geom,
                           decoder::FrameLayout layout)
    : opts_(o), cal_(std::move(cal)), links_(geom.links_at(o.depth_setpoint_mm)), layout_(std::move(layout)),
      rng_(o.seed) {
  if (opts_.rate_hz <= 0 || opts_.rate_hz > 100000) throw Error("collector-sim: --rate-hz must be in (0, 100000]");
  if (!(opts_.duration_s > 0)) throw Error("collector-sim: --duration-s must be positive");
  // Frames are counted in size_t and numbered in 64 bits: a ratio out of range is refused
  // before it is rounded, not wrapped into a negative or a tiny run.
  constexpr double kMaxFrames = 1e9;  // 115 days at 100 Hz
  if (!(opts_.duration_s * opts_.rate_hz <= kMaxFrames))
    throw Error("collector-sim: --duration-s " + std::to_string(opts_.duration_s) + " at " +
                std::to_string(opts_.rate_hz) + " Hz would be more than 1e9 frames");
  if (opts_.restart_at_s && !(*opts_.restart_at_s >= 0 && *opts_.restart_at_s < opts_.duration_s))
    throw Error("collector-sim: --restart-at-s must be inside the recording [0, duration)");
  if (cal_.channels.size() != 3 || layout_.channels.size() != 3)
    throw Error("collector-sim: needs a 3-channel calibration and layout");
  n_frames_ = static_cast<std::size_t>(std::llround(opts_.duration_s * opts_.rate_hz));
  mean_ = opts_.mean_draft_n ? *opts_.mean_draft_n : field_mean_draft_n(opts_.depth_setpoint_mm);
  std::uniform_real_distribution<double> ph(0, 2 * std::numbers::pi);
  for (auto& p : phase_) p = ph(rng_);
  const unsigned faults = o.noise_bursts + o.crc_errors + o.drops + o.duplicates + o.unknown_type;
  if (n_frames_ < 16 || faults > n_frames_ / 4)
    throw Error("collector-sim: too many faults for " + std::to_string(n_frames_) + " frames (at most a quarter)");
  std::set<std::size_t> taken;
  noise_at_ = pick(o.noise_bursts, taken);
  crc_at_ = pick(o.crc_errors, taken);
  drop_at_ = pick(o.drops, taken);
  dup_at_ = pick(o.duplicates, taken);
  unknown_at_ = pick(o.unknown_type, taken);
}

std::set<std::size_t> CollectorSim::pick(unsigned n, std::set<std::size_t>& taken) {
  // Faults stay off the first frame (it sets the baseline) and the last three (so every
  // junk byte is followed by a whole frame), and off each other's frames.
  std::uniform_int_distribution<std::size_t> d(1, n_frames_ - 4);
  std::set<std::size_t> out;
  while (out.size() < n) {
    const std::size_t i = d(rng_);
    if (taken.count(i) || taken.count(i - 1) || taken.count(i + 1)) continue;
    taken.insert(i);
    out.insert(i);
  }
  return out;
}

double CollectorSim::true_draft_n(double t) const {
  if (t < opts_.tare_s) return 0.0;
  const double u = std::min(1.0, (t - opts_.tare_s) / opts_.entry_s);
  const double entry = u * u * (3 - 2 * u);  // smoothstep: the point works down to depth
  const double pp = opts_.peak_to_peak_at_220_n * mean_ / field_mean_draft_n(220.0);
  // Soil strength and roots vary along the row: a few slow components, scaled so their
  // sum spans about pp.
  const double two_pi = 2 * std::numbers::pi;
  const double fl = 0.5 * (0.5 * std::sin(two_pi * 0.37 * t + phase_[0]) +
                           0.3 * std::sin(two_pi * 1.30 * t + phase_[1]) +
                           0.2 * std::sin(two_pi * 3.10 * t + phase_[2]));
  return entry * (mean_ + pp * fl);
}

void CollectorSim::count_false_syncs(const std::vector<std::uint8_t>& out, std::size_t b, std::size_t e) {
  const auto& s = layout_.sync;
  for (std::size_t p = b; p < e; ++p) {
    if (p + s.size() > out.size()) break;
    if (std::equal(s.begin(), s.end(), out.begin() + static_cast<std::ptrdiff_t>(p))) ++false_syncs_;
  }
}

bool CollectorSim::next(std::vector<std::uint8_t>& out) {
  if (i_ >= n_frames_) return false;
  const std::size_t i = i_++;
  const double t = static_cast<double>(i) / opts_.rate_hz;
  const double draft = true_draft_n(t);
  const auto T = links_.link_forces_for({draft, 0.0, opts_.vertical_per_draft * draft});

  std::uint64_t seq = opts_.seq_start + i + extra_seq_;
  double clock_us = static_cast<double>(opts_.clock_start_us) + t * 1e6;
  if (opts_.restart_at_s && t >= *opts_.restart_at_s) {
    const double t0 = std::ceil(*opts_.restart_at_s * opts_.rate_hz) / opts_.rate_hz;
    const std::size_t i0 = static_cast<std::size_t>(std::llround(t0 * opts_.rate_hz));
    if (i == i0) extra_at_restart_ = extra_seq_;
    seq = i - i0 + (extra_seq_ - extra_at_restart_);
    clock_us = (t - t0) * 1e6 + 1000.0;  // boots, then the first sample 1 ms later
    if (i == i0) ++restarts_;
  }

  decoder::FrameValues v;
  v.frame_type = layout_.frame_type ? layout_.sample_type_value : 0;
  v.seq = seq;
  v.clock_ticks = static_cast<std::uint64_t>(std::llround(clock_us / layout_.clock_tick_us));
  std::uniform_real_distribution<double> noise(-opts_.count_noise, opts_.count_noise);
  for (std::size_t k = 0; k < 3; ++k)
    v.counts.push_back(cal_.channels[k].zero_counts + T[k] / cal_.channels[k].newtons_per_count + noise(rng_));

  if (noise_at_.count(i)) {
    // A burst of radio garbage before this frame; every other burst carries a false sync so
    // the resynchronisation path is exercised.
    std::uniform_int_distribution<int> len(5, 60), byte(0, 255);
    const std::size_t b = out.size();
    const int n = len(rng_);
    for (int k = 0; k < n; ++k) out.push_back(static_cast<std::uint8_t>(byte(rng_)));
    if (noise_at_.size() > 1 && (std::distance(noise_at_.begin(), noise_at_.find(i)) % 2 == 0) && n > 10) {
      std::copy(layout_.sync.begin(), layout_.sync.end(), out.begin() + static_cast<std::ptrdiff_t>(b + 3));
    }
    // The burst must not run into the frame's own sync as a longer pattern.
    if (out.back() == layout_.sync[0]) out.back() = static_cast<std::uint8_t>(layout_.sync[0] ^ 0x0F);
    noise_bytes_ += out.size() - b;
    count_false_syncs(out, b, out.size());
  }
  if (unknown_at_.count(i)) {
    // A status frame between samples: it takes the next number of the samples' counter, or
    // one of its own.
    decoder::FrameValues st = v;
    st.frame_type = 0x02;
    if (opts_.status_numbered_apart) {
      st.seq = status_sent_;
      decoder::encode_frame(layout_, st, out);
    } else {
      decoder::encode_frame(layout_, st, out);
      ++extra_seq_;
      v.seq = seq + 1;
    }
    ++status_sent_;
  }
  if (drop_at_.count(i)) return true;  // the radio lost it
  const std::size_t b = out.size();
  decoder::encode_frame(layout_, v, out);
  if (crc_at_.count(i)) {
    std::uniform_int_distribution<std::size_t> pos(layout_.crc_first, layout_.crc_last);
    std::uniform_int_distribution<int> bit(0, 7);
    out[b + pos(rng_)] ^= static_cast<std::uint8_t>(1u << bit(rng_));
    count_false_syncs(out, b, out.size());
    return true;
  }
  ++delivered_;
  if (t >= opts_.tare_s) {
    sum_loaded_ += draft;
    ++n_loaded_;
  }
  if (t >= opts_.tare_s + opts_.entry_s) {
    sum_steady_ += draft;
    ++n_steady_;
  }
  if (dup_at_.count(i)) decoder::encode_frame(layout_, v, out);
  return true;
}

nlohmann::json CollectorSim::truth() const {
  // Injected status frames are numbered too, so they shift the sequence of what follows.
  return {{"frames_generated", n_frames_},
          {"samples_delivered", delivered_},
          {"rate_hz", opts_.rate_hz},
          {"depth_setpoint_mm", opts_.depth_setpoint_mm},
          {"mean_draft_setpoint_n", mean_},
          {"mean_draft_loaded_n", n_loaded_ ? sum_loaded_ / static_cast<double>(n_loaded_) : 0.0},
          {"mean_draft_steady_n", n_steady_ ? sum_steady_ / static_cast<double>(n_steady_) : 0.0},
          {"steady_start_s", opts_.tare_s + opts_.entry_s},
          {"injected",
           {{"noise_bursts", noise_at_.size()}, {"noise_bytes", noise_bytes_},
            {"crc_errors", crc_at_.size()}, {"drops", drop_at_.size()},
            {"duplicates", dup_at_.size()}, {"unknown_type", unknown_at_.size()},
            {"restarts", restarts_}}},
          {"expected_counters",
           {{"samples", delivered_},
            {"crc_failures", false_syncs_},
            {"bytes_skipped", noise_bytes_ + crc_at_.size() * layout_.frame_length},
            {"frames_lost", drop_at_.size() + crc_at_.size()},
            {"duplicates", dup_at_.size()},
            {"unknown_type", unknown_at_.size()},
            {"numbered_apart", opts_.status_numbered_apart ? unknown_at_.size() : 0},
            {"restarts", restarts_}}}};
}

}  // namespace furrow::daq

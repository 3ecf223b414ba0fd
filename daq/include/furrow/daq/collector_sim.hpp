#pragma once
// A synthetic hitch data collector: the draft of a subsoiler that enters the soil and then
// fluctuates about a depth-dependent mean, turned into the three link loads through the hitch
// geometry, into counts through the calibration, and into frames, with faults injected on
// request. It keeps the truth so tests can check what the decoder and the store make of it.
#include <cstdint>
#include <random>
#include <set>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/decoder/calibration.hpp"
#include "furrow/decoder/frame_layout.hpp"
#include "furrow/decoder/hitch.hpp"

namespace furrow::daq {

struct CollectorSimOptions {
  double rate_hz = 100.0;
  double duration_s = 30.0;
  double depth_setpoint_mm = 220.0;
  double speed_mps = 1.0;
  double tare_s = 2.0;          // implement lifted, no load
  double entry_s = 1.0;         // the tool goes from the surface to the set depth
  std::optional<double> mean_draft_n;  // default: from depth, through the study's field means
  double peak_to_peak_at_220_n = 2000.0;
  double vertical_per_draft = 0.3;     // upward hitch force per newton of draft
  double count_noise = 2.0;            // ADC noise, counts (uniform +/-)
  std::uint64_t seed = 1;
  std::uint64_t seq_start = 0;
  std::uint64_t clock_start_us = 0;
  std::optional<double> restart_at_s;  // collector power-cycles: seq and clock restart at 0
  // Faults.
  unsigned noise_bursts = 0;     // bursts of random bytes between frames (some hold a false sync)
  unsigned crc_errors = 0;       // frames with one bit flipped
  unsigned drops = 0;            // frames never sent
  unsigned duplicates = 0;       // frames sent twice in a row
  unsigned unknown_type = 0;     // extra status frames of type 0x02
  // The status frames carry a counter of their own (0, 1, 2, ...) instead of taking the next
  // number of the samples' counter, as some collectors do.
  bool status_numbered_apart = false;
};

// Field mean draft at a depth: linear through the study's Table 2 field values.
double field_mean_draft_n(double depth_setpoint_mm);

class CollectorSim {
 public:
  CollectorSim(CollectorSimOptions opts, decoder::Calibration cal, decoder::HitchGeometry geom,
               decoder::FrameLayout layout = decoder::FrameLayout::builtin_default());

  std::size_t frame_count() const { return n_frames_; }
  double period_s() const { return 1.0 / opts_.rate_hz; }
  // Appends the bytes for frame i (with its faults); returns false after the last frame.
  bool next(std::vector<std::uint8_t>& out);
  // True draft at time t, N.
  double true_draft_n(double t) const;
  // What a correct decoder and store must find; complete once next() has returned false.
  nlohmann::json truth() const;

 private:
  std::set<std::size_t> pick(unsigned n, std::set<std::size_t>& taken);
  void count_false_syncs(const std::vector<std::uint8_t>& out, std::size_t junk_begin, std::size_t junk_end);

  CollectorSimOptions opts_;
  decoder::Calibration cal_;
  decoder::HitchLinks links_;
  decoder::FrameLayout layout_;
  std::mt19937_64 rng_;
  std::size_t n_frames_;
  std::size_t i_ = 0;
  double mean_;
  std::array<double, 3> phase_{};
  std::set<std::size_t> noise_at_, crc_at_, drop_at_, dup_at_, unknown_at_;
  // Truth accumulated as frames are sent.
  std::uint64_t delivered_ = 0, noise_bytes_ = 0, false_syncs_ = 0;
  std::uint64_t restarts_ = 0;
  std::uint64_t extra_seq_ = 0, extra_at_restart_ = 0;  // sequence numbers taken by status frames
  std::uint64_t status_sent_ = 0;
  double sum_loaded_ = 0, sum_steady_ = 0;
  std::uint64_t n_loaded_ = 0, n_steady_ = 0;
  std::vector<std::uint8_t> pending_junk_;  // bytes of the last junk region, to look for syncs
};

}  // namespace furrow::daq

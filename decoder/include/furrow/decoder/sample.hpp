#pragma once
// The calibration stage: frames (counts) in, samples (newtons, draft) out.
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "furrow/decoder/calibration.hpp"
#include "furrow/decoder/frame_decoder.hpp"
#include "furrow/decoder/hitch.hpp"

namespace furrow::decoder {

struct Sample {
  std::uint64_t seq = 0;
  double t_s = 0;                        // from the run's first sample
  std::uint32_t segment = 0;
  std::array<double, 3> counts{};        // top link, left pin, right pin
  std::array<double, 3> force_n{};       // axial link forces, + tension
  double draft_n = 0;                    // + when the soil resists forward motion
  double vertical_n = 0;                 // + upward on the implement
  double lateral_n = 0;                  // + to the left
};

// Holds samples back during a tare window (the zero offsets are not known until it ends),
// then converts every frame as it comes.
class SampleBuilder {
 public:
  SampleBuilder(Calibration cal, HitchLinks links);

  void push(const Frame& f, std::vector<Sample>& out);
  // End of the run: a tare window that never completed is taken from what arrived.
  void finish(std::vector<Sample>& out);

  bool tare_done() const { return tare_done_; }
  const std::array<double, 3>& zero_counts() const { return zero_; }
  const Calibration& calibration() const { return cal_; }

 private:
  Sample convert(const Frame& f) const;
  void complete_tare(std::vector<Sample>& out);

  Calibration cal_;
  HitchLinks links_;
  std::array<double, 3> zero_{};
  bool tare_done_ = false;
  std::optional<std::int64_t> first_clock_us_;
  std::vector<Frame> held_;
};

}  // namespace furrow::decoder

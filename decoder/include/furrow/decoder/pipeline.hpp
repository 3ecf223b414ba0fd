#pragma once
// Bytes -> frames -> samples: the one chain every way in uses (the field logger's live stream
// and its open run, replay of a recording, the rebuild of a run from its journal), so a frame
// is decoded, calibrated and turned into draft the same way whichever door it came through.
#include <array>
#include <span>
#include <vector>

#include "furrow/decoder/frame_decoder.hpp"
#include "furrow/decoder/sample.hpp"

namespace furrow::decoder {

class Pipeline {
 public:
  Pipeline(FrameLayout layout, Calibration calibration, HitchLinks links, DecoderOptions opts = {});

  // Decodes what `bytes` completes and appends its samples to `out` (held back while a tare
  // window is open, then all at once).
  void feed(std::span<const std::uint8_t> bytes, std::vector<Sample>& out);
  // End of the stream: a truncated frame is counted, and a tare window that never completed is
  // taken from what arrived.
  void finish(std::vector<Sample>& out);

  const DecodeCounters& counters() const { return decoder_.counters(); }
  const std::array<double, 3>& zero_counts() const { return builder_.zero_counts(); }
  bool tare_done() const { return builder_.tare_done(); }

 private:
  FrameDecoder decoder_;
  SampleBuilder builder_;
  std::vector<Frame> frames_;  // scratch, reused
};

}  // namespace furrow::decoder

#include "furrow/decoder/pipeline.hpp"

namespace furrow::decoder {

Pipeline::Pipeline(FrameLayout layout, Calibration calibration, HitchLinks links, DecoderOptions opts)
    : decoder_(std::move(layout), opts), builder_(std::move(calibration), links) {}

void Pipeline::feed(std::span<const std::uint8_t> bytes, std::vector<Sample>& out) {
  frames_.clear();
  decoder_.feed(bytes, frames_);
  for (const auto& f : frames_) builder_.push(f, out);
}

void Pipeline::finish(std::vector<Sample>& out) {
  frames_.clear();
  decoder_.finish(frames_);
  for (const auto& f : frames_) builder_.push(f, out);
  builder_.finish(out);
}

}  // namespace furrow::decoder

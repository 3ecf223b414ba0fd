#include "furrow/decoder/sample.hpp"

#include "furrow/common/error.hpp"

namespace furrow::decoder {

SampleBuilder::SampleBuilder(Calibration cal, HitchLinks links)
    : cal_(std::move(cal)), links_(links) {
  if (cal_.channels.size() != 3)
    throw Error("calibration '" + cal_.name + "': the hitch needs 3 load channels, got " +
                std::to_string(cal_.channels.size()));
  for (std::size_t i = 0; i < 3; ++i) zero_[i] = cal_.channels[i].zero_counts;
  switch (cal_.tare.mode) {
    case TareMode::none: tare_done_ = true; break;
    case TareMode::explicit_offsets:
      for (std::size_t i = 0; i < 3; ++i) zero_[i] = cal_.tare.zero_counts[i];
      tare_done_ = true;
      break;
    case TareMode::window: tare_done_ = false; break;
  }
}

Sample SampleBuilder::convert(const Frame& f) const {
  Sample s;
  s.seq = f.seq;
  s.t_s = static_cast<double>(f.clock_us - *first_clock_us_) * 1e-6;
  s.segment = f.segment;
  for (std::size_t i = 0; i < 3; ++i) {
    s.counts[i] = f.counts[i];
    s.force_n[i] = cal_.channels[i].newtons(f.counts[i], zero_[i]);
  }
  const Vec3 F = links_.implement_force(s.force_n[0], s.force_n[1], s.force_n[2]);
  s.draft_n = F.x;
  s.vertical_n = F.z;
  s.lateral_n = F.y;
  return s;
}

void SampleBuilder::complete_tare(std::vector<Sample>& out) {
  if (!held_.empty()) {
    std::array<double, 3> sum{};
    for (const auto& f : held_)
      for (std::size_t i = 0; i < 3; ++i) sum[i] += f.counts[i];
    for (std::size_t i = 0; i < 3; ++i) zero_[i] = sum[i] / static_cast<double>(held_.size());
  }
  tare_done_ = true;
  for (const auto& f : held_) out.push_back(convert(f));
  held_.clear();
}

void SampleBuilder::push(const Frame& f, std::vector<Sample>& out) {
  if (f.n_channels < 3) throw Error("frame has " + std::to_string(f.n_channels) + " channels, the hitch needs 3");
  if (!first_clock_us_) first_clock_us_ = f.clock_us;
  if (!tare_done_) {
    const double t = static_cast<double>(f.clock_us - *first_clock_us_) * 1e-6;
    if (t < cal_.tare.window_s) {
      held_.push_back(f);
      return;
    }
    complete_tare(out);
  }
  out.push_back(convert(f));
}

void SampleBuilder::finish(std::vector<Sample>& out) {
  if (!tare_done_) complete_tare(out);
}

}  // namespace furrow::decoder

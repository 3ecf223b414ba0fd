#pragma once
// The decoder's inverse, for the collector simulator and the tests: values -> frame bytes
// in any layout, CRC included.
#include <cstdint>
#include <vector>

#include "furrow/decoder/frame_layout.hpp"

namespace furrow::decoder {

struct FrameValues {
  std::uint32_t frame_type = 0;  // ignored when the layout has no frame_type field
  std::uint64_t seq = 0;         // masked to the layout's width
  std::uint64_t clock_ticks = 0; // masked to the layout's width
  std::vector<double> counts;    // one per load channel; rounded for integer types
};

// Appends one frame to `out`. Bytes not covered by any field are zero.
void encode_frame(const FrameLayout& layout, const FrameValues& v, std::vector<std::uint8_t>& out);

}  // namespace furrow::decoder

// Arbitrary bytes into the streaming decoder, cut into chunks whose sizes also come from the
// input. Besides "no crash, no sanitizer report", it checks the byte accounting: every byte
// received is either part of a good frame or counted as skipped.
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "furrow/decoder/frame_decoder.hpp"

using namespace furrow::decoder;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  FrameDecoder dec(FrameLayout::builtin_default());
  std::vector<Frame> out;
  const std::size_t chunk_seed = data[0];
  std::size_t p = 1, k = 0;
  while (p < size) {
    const std::size_t n = std::min(size - p, (chunk_seed * 31 + k * 17) % 64 + 1);
    dec.feed({data + p, n}, out);
    p += n;
    ++k;
  }
  dec.finish(out);
  const auto& c = dec.counters();
  if (c.bytes_in != size - 1) std::abort();
  if (c.bytes_skipped + c.good_frames * dec.layout().frame_length != c.bytes_in) std::abort();
  if (c.samples != out.size()) std::abort();
  for (std::size_t i = 1; i < out.size(); ++i)
    if (out[i].seq <= out[i - 1].seq || out[i].clock_us < out[i - 1].clock_us) std::abort();
  return 0;
}

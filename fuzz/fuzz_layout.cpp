// Arbitrary text into the layout parser. A layout it accepts must be safe to decode with:
// the input's own bytes are then decoded with it, so a layout that passed validation but
// lets a field read past the frame would show up under ASan.
#include <cstdint>
#include <string>
#include <vector>

#include "furrow/common/error.hpp"
#include "furrow/common/json_file.hpp"
#include "furrow/decoder/frame_decoder.hpp"

using namespace furrow::decoder;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    // As a layout file is read: the nesting limit and the field naming of a number out of
    // range are part of what is fuzzed.
    const FrameLayout layout = FrameLayout::from_json(furrow::parse_json_text(text, "fuzz"), "fuzz");
    FrameDecoder dec(layout);
    std::vector<Frame> out;
    dec.feed({data, size}, out);
    dec.finish(out);
    (void)FrameLayout::from_json(layout.to_json(), "round trip");
  } catch (const furrow::Error&) {
    // A clear rejection is the expected outcome for most inputs.
  }
  return 0;
}

// Arbitrary text into the layout parser. A layout it accepts must be safe to decode with:
// the input's own bytes are then decoded with it, so a layout that passed validation but
// lets a field read past the frame would show up under ASan.
#include <cstdint>
#include <string>
#include <vector>

#include "furrow/common/error.hpp"
#include "furrow/decoder/frame_decoder.hpp"

using namespace furrow::decoder;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const auto j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return 0;
  try {
    const FrameLayout layout = FrameLayout::from_json(j, "fuzz");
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

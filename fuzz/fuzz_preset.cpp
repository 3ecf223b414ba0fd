// Arbitrary text as a simulation preset (bed, tool, contact, pass): a preset it accepts must
// give a tool mesh and write itself back into a preset that reads the same.
#include <cstdint>
#include <string>

#include "furrow/common/json_file.hpp"
#include "furrow/simlink/subsoiler.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  furrow::fuzz::small_memory_budget();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto p = furrow::simlink::SimPreset::from_json(furrow::parse_json_text(text, "preset.json"), "preset.json",
                                                         furrow::fuzz::scratch_dir());
    if (p.tool.placed_triangles().empty()) furrow::fuzz::fail("an accepted tool without triangles");
    const auto again = furrow::simlink::SimPreset::from_json(p.to_json(), "round trip", furrow::fuzz::scratch_dir());
    if (again.bed.hash() != p.bed.hash()) furrow::fuzz::fail("the bed changed in a round trip");
  } catch (const furrow::Error&) {
  }
  return 0;
}

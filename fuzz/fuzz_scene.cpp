// Arbitrary text as a DEM scene. A scene it accepts is built (its spheres, bonds, walls and
// meshes are in the world) and must take a few steps without the engine reading or writing
// out of bounds (ASan) or failing a check.
#include <cstdint>
#include <string>

#include "furrow/common/json_file.hpp"
#include "furrow/dem/scene.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  furrow::fuzz::small_memory_budget();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    auto sc = furrow::simlink::parse_scene(furrow::parse_json_text(text, "scene.json"), "scene.json",
                                           furrow::fuzz::scratch_dir());
    // A few steps, not the scene's duration: the fuzzer looks for memory errors, not physics.
    if (sc.world.num_particles() <= 2000) sc.world.step(3);
  } catch (const furrow::Error&) {
  }
  return 0;
}

// Arbitrary bytes as an uploaded pass result: the validator (simlink::check_pass_result, the
// one every result and checkpoint passes before it is stored) and the report's reader either
// refuse them with a furrow::Error or accept a result that is what it says. The seeds are real
// results (tests/support/pass_files.hpp's shape) and the hostile ones the tests make; libFuzzer
// mutates their bytes. Under the 64 MiB budget nothing may allocate past it, which libFuzzer's
// -malloc_limit_mb (scripts/test.sh) turns into a crash.
#include <cmath>
#include <cstdint>
#include <fstream>
#include <string>

#include "furrow/common/error.hpp"
#include "furrow/simlink/result_check.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  furrow::fuzz::small_memory_budget();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = furrow::fuzz::scratch_dir() / "upload.h5";
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  }
  try {
    const auto r = furrow::simlink::check_pass_result(path);
    // Accepted: what the report then reads is the same, and it is a curve.
    const auto again = furrow::simlink::PassResult::read(path);
    if (again.steady_mean_n != r.steady_mean_n || again.draft_n.size() != r.draft_n.size())
      furrow::fuzz::fail("the reader disagrees with the validator");
    for (double v : r.draft_n)
      if (!std::isfinite(v)) furrow::fuzz::fail("an accepted result with a non-finite draft");
  } catch (const furrow::Error&) {
  }
  try {
    furrow::simlink::check_pass_checkpoint(path);
  } catch (const furrow::Error&) {
  }
  return 0;
}

#pragma once
// What the fuzz targets share: a scratch folder of their own for the files a target needs (a
// real SQLite database), and a memory budget small enough that an input asking for a lot is
// refused by furrow's own checks before libFuzzer's RSS limit would call it a crash.
#include <stdlib.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace furrow::fuzz {

inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    std::string tmpl = (std::filesystem::temp_directory_path() / "furrow-fuzz-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) std::abort();
    return std::filesystem::path(tmpl);
  }();
  return dir;
}

inline void small_memory_budget() {
  ::setenv("FURROW_MEMORY_LIMIT", "64M", 1);
  ::setenv("OMP_NUM_THREADS", "1", 1);  // one fuzzing process per core, no thread pool to leak
}

// A crash the fuzzer should report, with what was wrong.
[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz invariant broken: %s\n", what.c_str());
  std::abort();
}

}  // namespace furrow::fuzz

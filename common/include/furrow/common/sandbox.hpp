#pragma once
// A program run in a child process with limits, for work on input that may bring a library
// down: HDF5 1.10 overflows its heap on crafted files (fuzz_result found it in seconds), so the
// daemon checks an uploaded file in a child (`furrow check-result`) and only ever opens, in its
// own process, files that child has passed. What the child does to itself stays in the child.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace furrow {

struct SandboxLimits {
  std::uint64_t address_space_bytes = std::uint64_t(4) << 30;  // RLIMIT_AS (not under ASan)
  int cpu_seconds = 60;                                         // RLIMIT_CPU
  std::chrono::milliseconds wall{std::chrono::seconds(60)};     // then SIGKILL
  std::vector<std::pair<std::string, std::string>> environment;  // set in the child, beside the parent's
};

struct SandboxOutcome {
  int exit_code = -1;   // the child's, when it exited
  int signal = 0;       // what ended it otherwise (SIGSEGV, SIGABRT, SIGKILL on time or memory)
  bool timed_out = false;
  std::string out, err;  // its standard output and error, each cut at 64 KiB
  bool ok() const { return exit_code == 0; }
  // "exit status 1", "signal 11 (Segmentation fault)", "killed after 60 s".
  std::string how_it_ended() const;
};

// Runs argv[0] (a path) with argv, standard input from /dev/null, no other descriptor of the
// parent, no core file. Throws furrow::Error only when the child cannot be started.
SandboxOutcome run_sandboxed(const std::vector<std::string>& argv, const SandboxLimits& limits = {});

// This process's executable (/proc/self/exe).
std::filesystem::path self_executable();

}  // namespace furrow

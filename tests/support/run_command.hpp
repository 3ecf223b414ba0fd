#pragma once
// Runs a shell command line and captures its exit status, stdout and stderr, for tests that
// drive the real `furrow` binary.
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "support/temp_dir.hpp"

namespace furrow::testing {

struct CommandResult {
  int status = -1;
  std::string out, err;
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline CommandResult run_command(const std::string& cmdline, const TempDir& dir) {
  const std::string out = dir.file("cmd.out"), err = dir.file("cmd.err");
  const std::string full = "(" + cmdline + ") >" + out + " 2>" + err;
  const int rc = std::system(full.c_str());
  CommandResult r;
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

inline std::string furrow_exe() { return FURROW_EXE; }

}  // namespace furrow::testing

// The child process that uploaded files are checked in (common/sandbox.hpp), and the daemon's
// checker on top of it (web::checker_in_child): what the child does ends in the child, and
// comes back as an answer.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/stat.h>

#include <fstream>

#include "furrow/common/error.hpp"
#include "furrow/common/sandbox.hpp"
#include "furrow/web/jobs_api.hpp"
#include "support/temp_dir.hpp"

using furrow::run_sandboxed;
using furrow::SandboxLimits;

namespace {
std::string script(const furrow::testing::TempDir& dir, const std::string& name, const std::string& body) {
  const std::string path = dir.file(name);
  std::ofstream(path) << "#!/bin/sh\n" << body << "\n";
  ::chmod(path.c_str(), 0755);
  return path;
}
}  // namespace

TEST(Sandbox, TheChildsExitOutputAndSignalComeBack) {
  auto o = run_sandboxed({"/bin/sh", "-c", "echo out; echo err >&2; exit 3"});
  EXPECT_EQ(o.exit_code, 3);
  EXPECT_EQ(o.out, "out\n");
  EXPECT_EQ(o.err, "err\n");
  EXPECT_FALSE(o.ok());
  o = run_sandboxed({"/bin/sh", "-c", "kill -SEGV $$"});
  EXPECT_EQ(o.signal, SIGSEGV);
  EXPECT_NE(o.how_it_ended().find("signal 11"), std::string::npos) << o.how_it_ended();
}

TEST(Sandbox, AChildPastItsTimeIsKilledAndNothingOfTheParentIsOpenInIt) {
  SandboxLimits l;
  l.wall = std::chrono::milliseconds(300);
  const auto start = std::chrono::steady_clock::now();
  auto o = run_sandboxed({"/bin/sleep", "20"}, l);
  EXPECT_TRUE(o.timed_out);
  EXPECT_EQ(o.signal, SIGKILL);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
  // The parent's descriptors (this test's, gtest's) stay out of the child: it has 0, 1, 2 and
  // the one ls opens to list them.
  std::ofstream keep_one_open("/dev/null");
  o = run_sandboxed({"/bin/ls", "/proc/self/fd"});
  EXPECT_EQ(o.out, "0\n1\n2\n3\n") << o.out;
  // Standard input is /dev/null, and the environment is the parent's with the limits' own.
  l = {};
  l.environment = {{"FURROW_SANDBOX_TEST", "child"}};
  o = run_sandboxed({"/bin/sh", "-c", "cat; echo $FURROW_SANDBOX_TEST; echo $PATH"}, l);
  EXPECT_EQ(o.out.substr(0, 6), "child\n") << o.out;
  EXPECT_GT(o.out.size(), 7u) << "PATH came along";
}

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define FURROW_TEST_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define FURROW_TEST_ASAN 1
#endif
#ifndef FURROW_TEST_ASAN
TEST(Sandbox, AChildPastItsAddressSpaceFailsToAllocateAlone) {
  SandboxLimits l;
  l.address_space_bytes = std::uint64_t(256) << 20;
  // 1 GiB asked for under a 256 MiB limit: Python's MemoryError, exit 1, in the child only.
  const auto o = run_sandboxed({"/usr/bin/python3", "-c", "bytearray(1 << 30)"}, l);
  EXPECT_EQ(o.exit_code, 1) << o.how_it_ended() << ": " << o.err;
  EXPECT_NE(o.err.find("MemoryError"), std::string::npos) << o.err;
}
#endif

TEST(ResultChecker, TheChildsRefusalIsItsMessageAndItsDeathAnError) {
  furrow::testing::TempDir dir;
  const auto refuses = furrow::web::checker_in_child(
      script(dir, "refuses", "echo \"furrow: error: $2: not a valid pass result: attribute 'format' is missing\" >&2; exit 1"));
  try {
    refuses("/tmp/x.h5", 220, 1, false);
    ADD_FAILURE() << "no error";
  } catch (const furrow::Error& e) {
    EXPECT_STREQ(e.what(), "/tmp/x.h5: not a valid pass result: attribute 'format' is missing");
  }
  const auto dies = furrow::web::checker_in_child(script(dir, "dies", "kill -SEGV $$"));
  try {
    dies("/tmp/y.h5", 220, 1, false);
    ADD_FAILURE() << "no error";
  } catch (const furrow::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/tmp/y.h5: not a file furrow can read: the check of it ended with signal 11"),
              std::string::npos)
        << e.what();
  }
  // The arguments it is given: the file, the job's depth and speed to the last digit.
  const auto passes = furrow::web::checker_in_child(script(dir, "passes", "echo \"$@\" > " + dir.file("args")));
  passes("/tmp/z.h5", 220, 0.1, false);
  std::ifstream in(dir.file("args"));
  std::string args;
  std::getline(in, args);
  EXPECT_EQ(args, "check-result /tmp/z.h5 --depth-mm 220 --speed-mps 0.10000000000000001");
}

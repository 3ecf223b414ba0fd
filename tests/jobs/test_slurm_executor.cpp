// The Slurm executor against fake `sbatch`, `squeue` and `scancel` scripts put first on PATH (no
// cluster): sbatch's standard output alone is the recorded id, whatever it warns on standard
// error; an answer that is no id is counted and fails the job once, never resubmitted at every
// poll; a failing sbatch is backed off; and the --wrap script reaches sbatch as written,
// quotes, $() and backticks included.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "furrow/campaign/slurm_executor.hpp"
#include "queue_helpers.hpp"
#include "support/temp_dir.hpp"

using namespace std::chrono_literals;
using furrow::testing::job_in;
using furrow::testing::wait_for;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Counts the lines of `path` (0 when it does not exist).
int lines_in(const std::string& path) {
  std::ifstream in(path);
  int n = 0;
  for (std::string l; std::getline(in, l);) ++n;
  return n;
}

// bin/sbatch runs `sbatch_body` (after logging its call and its last argument, the --wrap
// script); bin/squeue prints the lines of `queue`; PATH starts with bin while it lives.
struct FakeSlurm {
  const furrow::testing::TempDir& dir;
  std::string bin = dir.file("bin"), calls = dir.file("sbatch-calls"), wrap = dir.file("last-wrap"), queue = dir.file("queue");
  std::string old_path = std::getenv("PATH") ? std::getenv("PATH") : "/usr/bin:/bin";
  FakeSlurm(const furrow::testing::TempDir& d, const std::string& sbatch_body) : dir(d) {
    std::filesystem::create_directories(bin);
    write(bin + "/sbatch", "echo call >> '" + calls + "'\nfor a; do last=$a; done\nprintf '%s' \"$last\" > '" + wrap + "'\n" +
                               "n=$(wc -l < '" + calls + "')\n" + sbatch_body);
    write(bin + "/squeue", "cat '" + queue + "' 2>/dev/null\nexit 0\n");
    write(bin + "/scancel", "exit 0\n");
    setenv("PATH", (bin + ":" + old_path).c_str(), 1);
  }
  ~FakeSlurm() { setenv("PATH", old_path.c_str(), 1); }
  static void write(const std::string& path, const std::string& body) {
    std::ofstream(path) << "#!/bin/sh\n" << body;
    std::filesystem::permissions(path, std::filesystem::perms::owner_all);
  }
  int sbatch_calls() const { return lines_in(calls); }
};

furrow::campaign::SlurmExecutorConfig slurm_config(const furrow::testing::TempDir& dir) {
  furrow::campaign::SlurmExecutorConfig cfg;
  cfg.database = dir.file("d.db");
  cfg.result_dir = dir.file("results");
  cfg.executor.type = "slurm";
  cfg.executor.max_jobs = 2;
  cfg.executor.poll_interval_s = 0.2;
  cfg.executor.furrow_path = "/opt/furrow";
  { furrow::store::RunStore st(cfg.database); }
  return cfg;
}

}  // namespace

TEST(SlurmExecutorFake, AWarningOnStandardErrorIsLoggedNotRecordedAndTheJobIsSubmittedOnce) {
  furrow::testing::TempDir dir;
  // A warning first, as sbatch gives for options a partition ignores; then the id, with the
  // cluster as --parsable writes it on a federation; the job then pending in squeue.
  FakeSlurm slurm(dir, "echo 'sbatch: warning: can'\\''t honor --ntasks-per-node set to 1' >&2\n"
                       "id=$((4100 + n))\necho \"$id|furrow-$n|PENDING\" >> '" + dir.file("queue") + "'\n"
                       "echo \"$id;furrowtest\"\n");
  const auto cfg = slurm_config(dir);
  const auto id = furrow::testing::enqueue_pass(cfg.database, 220, 1.0);
  ASSERT_EQ(id, 1);
  furrow::campaign::SlurmExecutor ex(cfg, "http://127.0.0.1:1");
  ASSERT_TRUE(wait_for([&] { return !job_in(cfg.database, id).executor_job.empty(); }, 5s)) << ex.status().dump();
  std::this_thread::sleep_for(2s);  // ten polls
  EXPECT_EQ(slurm.sbatch_calls(), 1) << "submitted again: " << ex.status().dump();
  EXPECT_EQ(job_in(cfg.database, id).executor_job, "slurm:4101");
  const auto st = ex.status();
  EXPECT_EQ(st["submitted"], 1) << st.dump();
  EXPECT_EQ(st["submit_errors"], 0) << st.dump();
  EXPECT_EQ(st["last_error"], nullptr) << st.dump();
  EXPECT_EQ(st["slurm_jobs"], (nlohmann::json{{"4101", "PENDING"}})) << st.dump();
  EXPECT_EQ(job_in(cfg.database, id).state, "queued");
}

TEST(SlurmExecutorFake, AnAnswerThatIsNoJobIdIsCountedFailsTheJobAndIsNotSubmittedAgain) {
  furrow::testing::TempDir dir;
  // A site wrapper that drops --parsable: sbatch's human answer, exit status 0.
  FakeSlurm slurm(dir, "echo \"Submitted batch job $((4100 + n))\"\n");
  const auto cfg = slurm_config(dir);
  const auto id = furrow::testing::enqueue_pass(cfg.database, 220, 1.0);
  furrow::campaign::SlurmExecutor ex(cfg, "http://127.0.0.1:1");
  std::this_thread::sleep_for(4s);  // twenty polls
  EXPECT_EQ(slurm.sbatch_calls(), 1) << ex.status().dump();
  const auto j = job_in(cfg.database, id);
  EXPECT_EQ(j.executor_job, "") << "recorded as a submission";
  EXPECT_EQ(j.state, "failed");
  EXPECT_NE(j.error.find("sbatch for job 1: its answer is not a Slurm job id"), std::string::npos) << j.error;
  EXPECT_NE(j.error.find("'Submitted batch job 4101'"), std::string::npos) << j.error;
  const auto st = ex.status();
  EXPECT_EQ(st["submitted"], 0) << st.dump();
  EXPECT_EQ(st["submit_errors"], 1) << st.dump();
  EXPECT_NE(st["last_error"].dump().find("not a Slurm job id"), std::string::npos) << st.dump();
}

TEST(SlurmExecutorFake, AFailingSbatchIsBackedOffAndItsStandardErrorIsTheError) {
  furrow::testing::TempDir dir;
  FakeSlurm slurm(dir, "echo 'sbatch: error: Batch job submission failed: Invalid partition name specified' >&2\nexit 1\n");
  const auto cfg = slurm_config(dir);
  const auto id = furrow::testing::enqueue_pass(cfg.database, 220, 1.0);
  furrow::campaign::SlurmExecutor ex(cfg, "http://127.0.0.1:1");
  std::this_thread::sleep_for(4s);
  // At 0, 1 and 3 s (1 s doubling), where the poll would have tried twenty times.
  EXPECT_GE(slurm.sbatch_calls(), 2);
  EXPECT_LE(slurm.sbatch_calls(), 3);
  const auto j = job_in(cfg.database, id);
  EXPECT_EQ(j.state, "queued") << "nothing was submitted: it may go when sbatch works";
  EXPECT_EQ(j.executor_job, "");
  const auto st = ex.status();
  EXPECT_EQ(st["submitted"], 0) << st.dump();
  EXPECT_EQ(st["submit_errors"].get<int>(), slurm.sbatch_calls()) << st.dump();
  EXPECT_EQ(st["last_error"], "sbatch for job 1: exit status 1: sbatch: error: Batch job submission failed: Invalid partition name specified")
      << st.dump();
}

TEST(SlurmExecutorFake, TheWrapScriptReachesSbatchAsWrittenQuotesDollarsAndBackticksIncluded) {
  furrow::testing::TempDir dir;
  FakeSlurm slurm(dir, "echo 7\n");
  auto cfg = slurm_config(dir);
  cfg.executor.furrow_path = "/opt/it's $(touch " + dir.file("pwned") + ") `touch " + dir.file("pwned2") + "`/furrow";
  cfg.executor.worker_args = {"--bed-cache", "/srv/beds/o'hara $HOME"};
  const auto id = furrow::testing::enqueue_pass(cfg.database, 220, 1.0);
  furrow::campaign::SlurmExecutor ex(cfg, "http://127.0.0.1:1");
  ASSERT_TRUE(wait_for([&] { return slurm.sbatch_calls() >= 1; }, 5s));
  ASSERT_TRUE(wait_for([&] { return !job_in(cfg.database, id).executor_job.empty(); }, 5s));
  const std::string wrap = slurp(slurm.wrap);
  EXPECT_NE(wrap.find("'/opt/it'\\''s $(touch " + dir.file("pwned") + ") `touch " + dir.file("pwned2") + "`/furrow' worker --url"),
            std::string::npos) << wrap;
  EXPECT_NE(wrap.find("'--bed-cache' '/srv/beds/o'\\''hara $HOME'"), std::string::npos) << wrap;
  EXPECT_FALSE(std::filesystem::exists(dir.file("pwned")));
  EXPECT_FALSE(std::filesystem::exists(dir.file("pwned2")));
}

TEST(SlurmExecutorFake, ParsableJobIds) {
  using furrow::campaign::parsable_job_id;
  EXPECT_EQ(parsable_job_id("4101\n"), "4101");
  EXPECT_EQ(parsable_job_id("4101;furrowtest\n"), "4101");
  for (const char* bad : {"", "\n", "Submitted batch job 4101", "sbatch: warning: x\n4101", "4101;", "4101;a b", "-1", "41x"})
    EXPECT_FALSE(parsable_job_id(bad)) << bad;
}

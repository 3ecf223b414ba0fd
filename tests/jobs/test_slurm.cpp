// The Slurm executor against a real single-node Slurm cluster (Debian's slurmctld, slurmd and
// munge, started here with a generated slurm.conf: one node with this machine's cores, no
// cgroups, its own ports and folders; stopped at the end). Jobs queued at the daemon run as
// sbatch jobs of `furrow worker --url ... --once --job ID`; a Slurm job killed mid-pass (as a
// node failure or a time limit would) leaves its furrow job to the heartbeat rule, which gives
// it back to the executor: submitted again, finished exactly once from its checkpoint; a job
// cancelled through the API has its Slurm job scancel'ed.
#include <gtest/gtest.h>
#include <pwd.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "bed_cache.hpp"
#include "queue_helpers.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/web/http_client.hpp"
#include "support/child_process.hpp"
#include "support/daemon.hpp"
#include "support/run_command.hpp"
#include "support/temp_dir.hpp"

using namespace std::chrono_literals;
using furrow::testing::ChildProcess;
using furrow::testing::run_command;
using furrow::testing::slurp;
using nlohmann::json;
using furrow::testing::job_in;
using furrow::testing::wait_for;

namespace {

const std::string F = FURROW_EXE;

// munged, slurmctld and slurmd in the foreground, on their own socket, ports and folders.
struct SlurmCluster {
  const furrow::testing::TempDir& dir;
  std::unique_ptr<ChildProcess> munged, ctld, slurmd;
  std::string user;
  explicit SlurmCluster(const furrow::testing::TempDir& d) : dir(d) {
    const std::string root = dir.file("slurm");
    for (const char* sub : {"munge", "state", "spool", "log"}) std::filesystem::create_directories(root + "/" + sub);
    std::filesystem::permissions(root + "/munge", std::filesystem::perms::owner_all);
    {
      std::ofstream key(root + "/munge.key", std::ios::binary);
      std::ifstream random("/dev/urandom", std::ios::binary);
      char b[1024];
      random.read(b, sizeof b);
      key.write(b, sizeof b);
    }
    std::filesystem::permissions(root + "/munge.key", std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
    const std::string sock = root + "/munge/munge.sock";
    munged = std::make_unique<ChildProcess>(
        "/usr/sbin/munged",
        std::vector<std::string>{"-F", "--force", "--socket=" + sock, "--key-file=" + root + "/munge.key",
                                 "--pid-file=" + root + "/munge/munged.pid", "--seed-file=" + root + "/munge/seed",
                                 "--log-file=" + root + "/log/munged.log"},
        root + "/log/munged.out");
    EXPECT_TRUE(wait_for([&] { return std::filesystem::exists(sock); }, 10s)) << "munged did not start";
    char host[256] = {};
    gethostname(host, sizeof host - 1);
    const std::string node = std::string(host).substr(0, std::string(host).find('.'));
    const auto ctld_port = furrow::testing::free_tcp_port(), slurmd_port = furrow::testing::free_tcp_port();
    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    // The daemons run as whoever runs the test (root on CI; a user's own cluster otherwise).
    const passwd* pw = getpwuid(getuid());
    user = pw ? pw->pw_name : "root";
    std::ofstream(root + "/slurm.conf")
        << "ClusterName=furrowtest\nSlurmctldHost=" << node << "(127.0.0.1)\nSlurmctldPort=" << ctld_port
        << "\nSlurmdPort=" << slurmd_port << "\nAuthType=auth/munge\nAuthInfo=socket=" << sock
        << "\nCredType=cred/munge\nSlurmUser=" << user << "\nSlurmdUser=" << user << "\nStateSaveLocation=" << root
        << "/state\nSlurmdSpoolDir=" << root << "/spool\nSlurmctldPidFile=" << root << "/slurmctld.pid\nSlurmdPidFile=" << root
        << "/slurmd.pid\nSlurmctldLogFile=" << root << "/log/slurmctld.log\nSlurmdLogFile=" << root
        << "/log/slurmd.log\nProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nSelectType=select/cons_tres\n"
        << "SelectTypeParameters=CR_Core\nJobAcctGatherType=jobacct_gather/none\nAccountingStorageType=accounting_storage/none\n"
        << "JobCompType=jobcomp/none\nMpiDefault=none\nReturnToService=2\nKillWait=2\n"
        << "NodeName=" << node << " NodeAddr=127.0.0.1 CPUs=" << cores << " State=UNKNOWN\n"
        << "PartitionName=furrow Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n";
    setenv("SLURM_CONF", (root + "/slurm.conf").c_str(), 1);  // for sbatch, squeue, scancel here and in the daemon
    ctld = std::make_unique<ChildProcess>("/usr/sbin/slurmctld", std::vector<std::string>{"-D", "-i", "-f", root + "/slurm.conf"},
                                          root + "/log/slurmctld.out");
    slurmd = std::make_unique<ChildProcess>("/usr/sbin/slurmd", std::vector<std::string>{"-D", "-f", root + "/slurm.conf"},
                                            root + "/log/slurmd.out");
    const bool idle = wait_for([&] { return run_command("sinfo -h -o %t", dir).out.find("idle") != std::string::npos; }, 30s, 500ms);
    EXPECT_TRUE(idle) << slurp(root + "/log/slurmctld.log") << slurp(root + "/log/slurmd.log");
  }
  ~SlurmCluster() {
    run_command("scancel --full -u " + user, dir);
    slurmd->stop(SIGTERM);
    ctld->stop(SIGTERM);
    munged->stop(SIGTERM);
    unsetenv("SLURM_CONF");
  }
  // The Slurm job's state as squeue says ("" once it has left the queue).
  std::string state(const std::string& id) const {
    auto s = run_command("squeue -h -j " + id + " -o %T", dir).out;
    while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
    return s;
  }
};

std::string slurm_id(const furrow::jobs::Job& j) { return j.executor_job.rfind("slurm:", 0) == 0 ? j.executor_job.substr(6) : ""; }

}  // namespace

TEST(SlurmExecutor, JobsRunThroughSlurmAKilledOneIsTakenBackAndFinishedOnceAndACancelIsScancelled) {
  furrow::testing::TempDir dir;
  SlurmCluster cluster(dir);
  ASSERT_FALSE(testing::Test::HasFailure()) << "no Slurm cluster";
  const std::string db = dir.file("d.db"), results = dir.file("results");
  { furrow::store::RunStore st(db); }
  std::ofstream(dir.file("serve.json")) << json{
      {"database", db},
      {"journal_dir", dir.file("journal")},
      {"result_dir", results},
      {"worker_stale_after_s", 3},
      {"http", {{"port", 0}}},
      {"executor",
       {{"type", "slurm"},
        {"max_jobs", 1},
        {"furrow_path", F},
        {"poll_interval_s", 0.5},
        {"worker_args", {"--bed-cache", furrow::testing::bed_cache(), "--threads", "1", "--checkpoint-every-s", "0.5",
                         "--progress-every-s", "1"}}}}}
                                               .dump();
  furrow::testing::Daemon d(F, {"--config", dir.file("serve.json"), "--no-worker", "--soil-calibration", "off"}, dir.file("serve.log"));

  // A slow pass (long enough to be killed mid-way) and a short one after it.
  const auto slow = furrow::testing::enqueue_pass(db, 220, 0.25), quick = furrow::testing::enqueue_pass(db, 180, 1.0, {{"travel_m", 0.02}});
  std::string first_slurm;
  ASSERT_TRUE(wait_for([&] {
    const auto j = job_in(db, slow);
    first_slurm = slurm_id(j);
    return j.state != "queued" && (j.state != "running" || (!j.checkpoint_path.empty() && j.progress > 0.3));
  }, 300s, 50ms)) << slurp(dir.file("serve.log"));
  ASSERT_EQ(job_in(db, slow).state, "running") << "the pass ended before it could be killed: " << job_in(db, slow).to_json().dump()
                                               << run_command("cat " + results + "/slurm/*.out", dir).out;
  ASSERT_FALSE(first_slurm.empty());
  EXPECT_EQ(job_in(db, quick).state, "queued") << "max_jobs 1: the second waits";
  // As a node failure would: the worker is killed, nobody tells the daemon.
  ASSERT_EQ(run_command("scancel --signal=KILL --full " + first_slurm, dir).status, 0);
  ASSERT_TRUE(wait_for([&] { return job_in(db, slow).state == "done"; }, 240s, 200ms))
      << slurp(dir.file("serve.log")) << run_command("cat " + results + "/slurm/*.out", dir).out;
  const auto done = job_in(db, slow);
  EXPECT_EQ(done.completions, 1);
  EXPECT_EQ(done.attempts, 2);
  EXPECT_NE(slurm_id(done), first_slurm) << "submitted again";
  EXPECT_EQ(done.summary["resumed"], true) << "the second Slurm job went on from the checkpoint: " << done.summary.dump();
  EXPECT_EQ(done.result_path, results + "/job-" + std::to_string(slow) + ".h5");
  ASSERT_TRUE(wait_for([&] { return job_in(db, quick).state == "done"; }, 120s, 200ms)) << slurp(dir.file("serve.log"));
  EXPECT_EQ(job_in(db, quick).completions, 1);
  EXPECT_EQ(job_in(db, quick).attempts, 1);
  // `furrow jobs` shows the Slurm job.
  const auto listing = run_command(F + " jobs --db " + db, dir).out;
  EXPECT_NE(listing.find("(slurm:" + slurm_id(done) + ")"), std::string::npos) << listing;

  // A cancel through the API: the Slurm job goes too.
  const auto third = furrow::testing::enqueue_pass(db, 260, 0.25);
  std::string sid;
  ASSERT_TRUE(wait_for([&] {
    const auto j = job_in(db, third);
    sid = slurm_id(j);
    return j.state == "running" && !sid.empty();
  }, 120s, 100ms)) << slurp(dir.file("serve.log"));
  const auto r = furrow::web::http_request(d.endpoint(), "POST", "/api/jobs/" + std::to_string(third) + "/cancel", "");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_TRUE(wait_for([&] { return job_in(db, third).state == "cancelled"; }, 30s)) << job_in(db, third).to_json().dump();
  EXPECT_TRUE(wait_for([&] { return cluster.state(sid).empty(); }, 30s)) << "Slurm job " << sid << " still " << cluster.state(sid);
  const auto status = json::parse(furrow::web::http_request(d.endpoint(), "GET", "/api/executor", "").body);
  EXPECT_EQ(status["type"], "slurm");
  EXPECT_GE(status["submitted"].get<int>(), 4) << status.dump();
  EXPECT_EQ(status["cancelled"], 1) << "one scancel for one cancelled job: " << status.dump();
  EXPECT_EQ(status["last_error"], nullptr) << status.dump();
}

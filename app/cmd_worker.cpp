// furrow worker: runs queued simulation jobs one at a time until SIGINT or SIGTERM.
//
// A stop signal stops the running job at its next progress report and puts it back in the
// queue with its checkpoint (jobs::JobQueue::release), so the next worker resumes it at once;
// a second signal exits immediately, and the job is then taken back once its heartbeat is
// older than the stale limit, as after a crash.
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "commands.hpp"
#include "furrow/campaign/sim_worker.hpp"
#include "furrow/common/secret.hpp"
#include "furrow/common/error.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/web/http_client.hpp"

namespace furrow::app {
namespace {

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void on_stop_signal(int sig) {
  if (g_stop.exchange(true)) _exit(128 + sig);
  static const char msg[] = "furrow worker: stopping after the running job's next progress report\n";
  const ssize_t n = write(STDERR_FILENO, msg, sizeof msg - 1);
  (void)n;
}

}  // namespace

void register_worker(CLI::App& app) {
  auto* cmd = app.add_subcommand("worker", "Run queued simulation jobs until SIGINT/SIGTERM");
  struct Args {
    std::string db = "furrow.db", result_dir = "results", bed_cache, name, url, token_file;
    std::int64_t job = 0;
    int threads = 0, stale_after_s = 15, soil_test_spheres = 3000;
    double checkpoint_every_s = 30, progress_every_s = 5;
    bool once = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--db", a->db, "SQLite database (on this machine)")->capture_default_str();
  cmd->add_option("--url", a->url, "A daemon's URL (http://HOST:PORT): take its jobs over HTTP instead of from --db");
  cmd->add_option("--token-file", a->token_file,
                  "File whose first line is the daemon's API token (else $FURROW_TOKEN; never on the command line)");
  cmd->add_option("--result-dir", a->result_dir, "Where results go (job-ID.h5) and checkpoints (job-ID.ckpt.h5)")
      ->capture_default_str();
  cmd->add_option("--bed-cache", a->bed_cache, "Soil bed cache (default $FURROW_BED_CACHE, else ~/.cache/furrow/beds)");
  cmd->add_option("--threads", a->threads, "Threads for the DEM (0: every core)")->capture_default_str()->check(CLI::Range(0, 1024));
  cmd->add_option("--stale-after-s", a->stale_after_s, "Take back a running job whose heartbeat is older than this")
      ->capture_default_str()->check(CLI::Range(1, 86400));
  cmd->add_option("--checkpoint-every-s", a->checkpoint_every_s, "Wall time between checkpoints of a running job")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--progress-every-s", a->progress_every_s, "At most one progress line per this many seconds per stage")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--name", a->name, "Worker name recorded on its jobs (default host:pid:n)");
  cmd->add_option("--soil-test-spheres", a->soil_test_spheres,
                  "Spheres of the triaxial test a calibration job queues of its model (0: none)")
      ->capture_default_str()->check(CLI::Range(0, 200000));
  cmd->add_option("--job", a->job, "Claim this job only (a batch system's job runs one furrow job)")->check(CLI::PositiveNumber);
  cmd->add_flag("--once", a->once, "Exit when no job is left to claim instead of waiting for more");
  cmd->callback([a] {
    campaign::SimWorkerSetup s;
    if (a->url.empty()) {
      store::RunStore st(a->db);  // creates or migrates the store, as every command does
    } else {
      s.url = a->url;
      (void)web::Endpoint::parse(a->url);  // a bad URL is an error now, not at the first claim
      s.token = read_secret(a->token_file, "FURROW_TOKEN", "the daemon's API token (--token-file)");
    }
    s.db = a->db;
    s.only_job = a->job;
    s.name = a->name;
    s.runner.result_dir = a->result_dir;
    s.runner.bed_cache_dir = a->bed_cache;
    s.runner.threads = a->threads;
    s.runner.checkpoint_every_s = a->checkpoint_every_s;
    s.runner.db_path = a->db;
    s.runner.soil_test_spheres = a->soil_test_spheres;
    s.stale_after = std::chrono::seconds(a->stale_after_s);
    s.progress_every_s = a->progress_every_s;
    jobs::Worker w = campaign::make_sim_worker(s);

    struct sigaction sa{};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);

    std::printf("furrow worker %s: %s %s, results in %s%s\n", w.name().c_str(), a->url.empty() ? "database" : "daemon",
                a->url.empty() ? a->db.c_str() : a->url.c_str(),
                a->result_dir.c_str(), a->once ? ", until the queue is empty" : "");
    std::fflush(stdout);
    w.run(g_stop, a->once);
    std::printf("furrow worker %s: %s\n", w.name().c_str(), g_stop ? "stopped" : "queue empty");
    std::fflush(stdout);
  });
}

}  // namespace furrow::app

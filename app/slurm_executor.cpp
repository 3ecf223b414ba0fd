#include "slurm_executor.hpp"

#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <set>
#include <sstream>

#include "furrow/common/error.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/store/sqlite.hpp"

namespace furrow::app {

std::string shell_quoted(const std::string& word) {
  std::string out;
  out.reserve(word.size() + 2);
  out.push_back('\'');
  for (char c : word) {
    if (c == '\'') out.append("'\\''");
    else out.push_back(c);
  }
  out.push_back('\'');
  return out;
}

std::string run_shell(const std::string& command, int& status) {
  std::FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) {
    status = -1;
    return "cannot run: " + command;
  }
  std::string out;
  char buf[4096];
  while (const std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int w = pclose(p);
  status = WIFEXITED(w) ? WEXITSTATUS(w) : -1;
  return out;
}

namespace {
constexpr const char* kSlurmPrefix = "slurm:";
std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}
}  // namespace

SlurmExecutor::SlurmExecutor(const fieldlog::ServeConfig& cfg, std::string daemon_url)
    : cfg_(cfg), url_(cfg.executor.url.empty() ? std::move(daemon_url) : cfg.executor.url),
      log_dir_(std::filesystem::absolute(cfg.result_dir) / "slurm") {
  std::filesystem::create_directories(log_dir_);
  thread_ = std::thread([this] { loop(); });
}

SlurmExecutor::~SlurmExecutor() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

std::string SlurmExecutor::sbatch_command(std::int64_t id) const {
  const auto& e = cfg_.executor;
  const std::string n = std::to_string(id);
  // Appended piece by piece (GCC 12 warns falsely about chains of operator+ here).
  // The worker writes in a folder of its own on the node, removed when it ends: everything it
  // keeps is uploaded to the daemon, and Slurm job ids start again with a new cluster.
  std::string worker = "d=$(mktemp -d \"${TMPDIR:-/tmp}/furrow-slurm-$SLURM_JOB_ID.XXXXXX\") || exit 1; ";
  worker.append(shell_quoted(e.furrow_path));
  worker.append(" worker --url ").append(shell_quoted(url_)).append(" --once --job ").append(n);
  worker.append(" --name \"slurm-$SLURM_JOB_ID\" --result-dir \"$d\"");
  if (!e.token_file.empty()) worker.append(" --token-file ").append(shell_quoted(e.token_file));
  for (const auto& a : e.worker_args) worker.append(" ").append(shell_quoted(a));
  worker.append("; s=$?; rm -rf \"$d\"; exit $s");
  std::string cmd = "sbatch --parsable --job-name=furrow-";
  cmd.append(n).append(" --output=").append(shell_quoted((log_dir_ / ("job-" + n + "-%j.out")).string()));
  for (const auto& a : e.sbatch_args) cmd.append(" ").append(shell_quoted(a));
  return cmd.append(" --wrap ").append(shell_quoted(worker));
}

std::map<std::string, std::string> SlurmExecutor::slurm_jobs() const {
  int status = 0;
  const std::string out = run_shell("squeue -h -o '%i|%j|%T'", status);
  std::map<std::string, std::string> jobs;
  if (status != 0) throw Error("squeue: " + trimmed(out));
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) {
    const auto a = line.find('|'), b = line.rfind('|');
    if (a == std::string::npos || b == a) continue;
    if (line.compare(a + 1, 7, "furrow-") != 0) continue;  // not ours
    jobs[line.substr(0, a)] = trimmed(line.substr(b + 1));
  }
  return jobs;
}

void SlurmExecutor::poll_once() {
  const auto alive = slurm_jobs();
  std::string error;  // of this round's submissions
  sql::Database db(cfg_.database);
  jobs::JobQueue q(db, std::chrono::seconds(cfg_.worker_stale_after_s));
  auto slurm_id = [](const jobs::Job& j) {
    return j.executor_job.rfind(kSlurmPrefix, 0) == 0 ? j.executor_job.substr(6) : std::string();
  };
  std::set<std::int64_t> covered;  // furrow jobs with a live Slurm job
  for (const auto& j : q.list()) {
    const std::string sid = slurm_id(j);
    if (sid.empty() || !alive.count(sid)) continue;
    if (jobs::finished(j.state)) continue;  // its worker is on its way out
    if (j.cancel_requested) {
      // Cancelled through the API: the node's worker would stop at its next heartbeat anyway;
      // scancel frees the node now (once: Slurm takes a moment to let the job go).
      if (scancelled_.insert(sid).second) {
        int status = 0;
        run_shell("scancel " + shell_quoted(sid), status);
        std::lock_guard lk(mutex_);
        ++cancelled_;
      }
      continue;
    }
    covered.insert(j.id);
  }
  std::size_t running = covered.size();
  for (const auto id : q.claimable("pass")) {
    if (running >= std::size_t(cfg_.executor.max_jobs)) break;
    if (covered.count(id)) continue;  // its Slurm job is pending or running: not twice
    int status = 0;
    const std::string out = trimmed(run_shell(sbatch_command(id), status));
    if (status != 0) {
      error = "sbatch for job " + std::to_string(id) + ": " + out;
      std::fprintf(stderr, "furrow serve: slurm: %s\n", error.c_str());
      break;
    }
    const std::string sid = out.substr(0, out.find(';'));  // --parsable: ID or ID;CLUSTER
    q.set_executor_job(id, std::string(kSlurmPrefix).append(sid));
    std::fprintf(stderr, "furrow serve: slurm: job %lld submitted as Slurm job %s\n", static_cast<long long>(id), sid.c_str());
    ++running;
    std::lock_guard lk(mutex_);
    ++submitted_;
  }
  std::lock_guard lk(mutex_);
  alive_ = alive;
  last_error_ = error;
}

void SlurmExecutor::loop() {
  const auto every = std::chrono::duration<double>(cfg_.executor.poll_interval_s);
  while (!stop_) {
    try {
      poll_once();
    } catch (const std::exception& e) {
      std::lock_guard lk(mutex_);
      if (last_error_ != e.what()) std::fprintf(stderr, "furrow serve: slurm: %s\n", e.what());
      last_error_ = e.what();
    }
    const auto until = std::chrono::steady_clock::now() + every;
    while (!stop_ && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

nlohmann::json SlurmExecutor::status() const {
  std::lock_guard lk(mutex_);
  nlohmann::json alive = nlohmann::json::object();
  for (const auto& [id, state] : alive_) alive[id] = state;
  return {{"type", "slurm"},
          {"url", url_},
          {"max_jobs", cfg_.executor.max_jobs},
          {"submitted", submitted_},
          {"cancelled", cancelled_},
          {"slurm_jobs", alive},
          {"last_error", last_error_.empty() ? nlohmann::json(nullptr) : nlohmann::json(last_error_)}};
}

}  // namespace furrow::app

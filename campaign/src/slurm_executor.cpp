#include "furrow/campaign/slurm_executor.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <set>
#include <sstream>

#include "furrow/common/error.hpp"
#include "furrow/common/text.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/store/sqlite.hpp"

namespace furrow::campaign {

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

ShellResult run_shell(const std::string& command) {
  ShellResult r;
  // Standard error into a file of its own: a warning must never become part of what the
  // command answers on standard output (an sbatch warning became the recorded job id).
  char err_path[] = "/tmp/furrow-shell-stderr.XXXXXX";
  const int fd = mkstemp(err_path);
  if (fd < 0) {
    r.err = "cannot make a file for the standard error of: " + command;
    return r;
  }
  close(fd);
  std::FILE* p = popen(("( " + command + " ) 2>" + shell_quoted(err_path)).c_str(), "r");
  if (!p) {
    unlink(err_path);
    r.err = "cannot run: " + command;
    return r;
  }
  char buf[4096];
  while (const std::size_t n = std::fread(buf, 1, sizeof buf, p)) r.out.append(buf, n);
  const int w = pclose(p);
  r.status = WIFEXITED(w) ? WEXITSTATUS(w) : -1;
  if (std::FILE* e = std::fopen(err_path, "r")) {
    while (const std::size_t n = std::fread(buf, 1, sizeof buf, e)) r.err.append(buf, n);
    std::fclose(e);
  }
  unlink(err_path);
  return r;
}

namespace {
constexpr const char* kSlurmPrefix = "slurm:";
std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}
// Each line of a command's standard error, for the daemon's log.
void log_stderr(const std::string& what, const std::string& err) {
  std::istringstream in(err);
  for (std::string line; std::getline(in, line);)
    if (!trimmed(line).empty()) std::fprintf(stderr, "furrow serve: slurm: %s said: %s\n", what.c_str(), printable_text(trimmed(line)).c_str());
}
}  // namespace

std::optional<std::string> parsable_job_id(const std::string& stdout_text) {
  const std::string s = trimmed(stdout_text);
  const auto semi = s.find(';');
  const std::string id = s.substr(0, semi), cluster = semi == std::string::npos ? "" : s.substr(semi + 1);
  if (id.empty() || id.size() > 18) return std::nullopt;
  for (const char c : id)
    if (c < '0' || c > '9') return std::nullopt;
  if (semi != std::string::npos) {
    if (cluster.empty()) return std::nullopt;
    for (const char c : cluster)
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) return std::nullopt;
  }
  return id;
}

ExecutorConfig ExecutorConfig::from_json(const JsonObject& x) {
  x.only({"type", "max_jobs", "sbatch_args", "furrow_path", "url", "token_file", "worker_args", "poll_interval_s"});
  ExecutorConfig e;
  e.type = x.string_or("type", e.type);
  if (e.type != "local" && e.type != "slurm") x.fail("type", "must be \"local\" or \"slurm\"");
  e.max_jobs = static_cast<int>(x.integer_in("max_jobs", e.max_jobs, 1, 100000));
  auto strings = [&](const char* key) {
    std::vector<std::string> out;
    if (!x.raw().contains(key)) return out;
    const auto& arr = x.raw().at(key);
    if (!arr.is_array()) x.fail(key, "must be an array of strings");
    for (const auto& v : arr) {
      if (!v.is_string()) x.fail(key, "must be an array of strings");
      out.push_back(v.get<std::string>());
    }
    return out;
  };
  e.sbatch_args = strings("sbatch_args");
  e.worker_args = strings("worker_args");
  e.furrow_path = x.string_or("furrow_path", e.furrow_path);
  if (e.furrow_path.empty()) x.fail("furrow_path", "must not be empty");
  e.url = x.string_or("url", "");
  if (!e.url.empty() && e.url.rfind("http://", 0) != 0) x.fail("url", "expected http://HOST:PORT");
  e.token_file = x.string_or("token_file", "");
  e.poll_interval_s = x.number_or("poll_interval_s", e.poll_interval_s);
  if (!(e.poll_interval_s >= 0.1 && e.poll_interval_s <= 3600)) x.fail("poll_interval_s", "must be 0.1..3600");
  return e;
}

nlohmann::json ExecutorConfig::to_json() const {
  return {{"type", type}, {"max_jobs", max_jobs}, {"sbatch_args", sbatch_args}, {"furrow_path", furrow_path},
          {"url", url}, {"token_file", token_file}, {"worker_args", worker_args}, {"poll_interval_s", poll_interval_s}};
}

SlurmExecutor::SlurmExecutor(SlurmExecutorConfig cfg, std::string daemon_url)
    : cfg_(std::move(cfg)), url_(cfg_.executor.url.empty() ? std::move(daemon_url) : cfg_.executor.url),
      log_dir_(std::filesystem::absolute(cfg_.result_dir) / "slurm") {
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
  const auto r = run_shell("squeue -h -o '%i|%j|%T'");
  std::map<std::string, std::string> jobs;
  if (r.status != 0) throw Error("squeue: exit status " + std::to_string(r.status) + ": " + printable_text(trimmed(r.err + r.out).substr(0, 500)));
  std::istringstream in(r.out);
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
        log_stderr("scancel " + sid, run_shell("scancel " + shell_quoted(sid)).err);
        std::lock_guard lk(mutex_);
        ++cancelled_;
      }
      continue;
    }
    covered.insert(j.id);
  }
  std::size_t running = covered.size();
  const auto now = std::chrono::steady_clock::now();
  for (const auto id : q.claimable(jobs::JobKind::pass)) {
    if (running >= std::size_t(cfg_.executor.max_jobs)) break;
    if (covered.count(id)) continue;  // its Slurm job is pending or running: not twice
    if (now < sbatch_retry_at_) break;  // backing off after a failed sbatch
    if (submit(q, id, error)) ++running;
    else break;
  }
  std::lock_guard lk(mutex_);
  alive_ = alive;
  // A failed sbatch stays the error until one succeeds (the job it failed may be gone by now).
  last_error_ = error.empty() ? sbatch_error_ : error;
}

bool SlurmExecutor::submit(jobs::JobQueue& q, std::int64_t id, std::string& error) {
  const auto r = run_shell(sbatch_command(id));
  const std::string what = "sbatch for job " + std::to_string(id);
  log_stderr(what, r.err);
  const auto sid = r.status == 0 ? parsable_job_id(r.out) : std::nullopt;
  if (sid) {
    q.set_executor_job(id, std::string(kSlurmPrefix).append(*sid));
    std::fprintf(stderr, "furrow serve: slurm: job %lld submitted as Slurm job %s\n", static_cast<long long>(id), sid->c_str());
    sbatch_backoff_s_ = 0;
    sbatch_error_.clear();
    std::lock_guard lk(mutex_);
    ++submitted_;
    return true;
  }
  {
    std::lock_guard lk(mutex_);
    ++submit_errors_;
  }
  if (r.status != 0) {
    // sbatch refused (the controller down, a bad partition): nothing was submitted; tried
    // again after 1 s, doubling to 5 min, so that a broken cluster is not asked at every poll.
    error = what + ": exit status " + std::to_string(r.status) + ": " + printable_text(trimmed(r.err.empty() ? r.out : r.err).substr(0, 500));
    sbatch_backoff_s_ = std::min(300.0, std::max(1.0, sbatch_backoff_s_ * 2));
    sbatch_retry_at_ = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                              std::chrono::duration<double>(sbatch_backoff_s_));
  } else {
    // sbatch says it succeeded but its answer is no job id: a Slurm job may be queued that
    // squeue cannot be matched with, and a second sbatch could run the pass twice. The job
    // fails with the answer; `furrow jobs retry ID` queues it again.
    error = what + ": its answer is not a Slurm job id (sbatch --parsable prints ID or ID;CLUSTER): '" +
            printable_text(trimmed(r.out).substr(0, 200)) + "'; not submitted again (a Slurm job may be queued: check squeue)";
    const std::string lease = "slurm-executor";
    if (q.claim(lease, jobs::JobKind::pass, id)) q.fail(id, lease, error);
  }
  std::fprintf(stderr, "furrow serve: slurm: %s\n", error.c_str());
  sbatch_error_ = error;
  return false;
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
          {"submit_errors", submit_errors_},
          {"slurm_jobs", alive},
          {"last_error", last_error_.empty() ? nlohmann::json(nullptr) : nlohmann::json(last_error_)}};
}

}  // namespace furrow::campaign

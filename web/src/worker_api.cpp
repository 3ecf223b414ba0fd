// Workers over HTTP (docs/api.md, "Workers"): the daemon owns the database and the result
// folder; a worker anywhere claims a pass job, beats, uploads its checkpoints and results, and
// completes or fails it. A claim's lease is its fencing token: it is the job's `worker` in the
// queue, so the queue's own rules (one holder at a time, a stale holder taken back, a cancel
// flag) fence every later call, and an upload is checked against it before a byte is written.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "furrow/analysis/steady_state.hpp"
#include "furrow/common/error.hpp"
#include "furrow/common/budget.hpp"
#include "furrow/common/json_file.hpp"
#include "furrow/common/sandbox.hpp"
#include "furrow/common/text.hpp"
#include "furrow/jobs/job_files.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/sim_result/result_check.hpp"
#include "furrow/web/jobs_api.hpp"
#include "furrow/web/logger_api.hpp"

namespace furrow::web {
namespace {

namespace fs = std::filesystem;

std::string new_lease(const std::string& worker) {
  static std::mt19937_64 rng{std::random_device{}()};
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(rng()));
  return worker + "#" + hex;
}

std::string checked_worker_name(const nlohmann::json& body) {
  const std::string w = body.is_object() && body.contains("worker") && body["worker"].is_string() ? body["worker"].get<std::string>() : "";
  if (w.empty() || w.size() > 100) throw HttpError(400, "body: field 'worker': a name of 1 to 100 characters is needed");
  for (unsigned char c : w)
    if (c < 0x20 || c == '#') throw HttpError(400, "body: field 'worker': no control characters or '#'");
  return w;
}

std::string lease_of(const Request& req, const nlohmann::json* body) {
  std::string lease;
  if (body && body->is_object() && body->contains("lease") && (*body)["lease"].is_string()) lease = (*body)["lease"];
  else if (auto it = req.query.find("lease"); it != req.query.end()) lease = it->second;
  if (lease.empty()) throw HttpError(400, "the claim's lease is needed (field 'lease', or ?lease= for files)");
  return lease;
}

// The job, held by this lease: else 404 (no such job) or 409 (taken back, cancelled, finished).
jobs::Job held(jobs::JobQueue& q, std::int64_t id, const std::string& lease) {
  const auto j = q.get(id);
  if (!j) throw HttpError(404, "no job with id " + std::to_string(id));
  if (j->state != jobs::JobState::running || j->worker != lease || j->cancel_requested) {
    // A lease that is not the holder's may be one taken back or one never given: the daemon
    // keeps only the current one, so it says no more than that.
    const std::string why = j->cancel_requested || j->state == jobs::JobState::cancelled ? "it was cancelled"
                            : j->state == jobs::JobState::running ? "it runs under another lease (this one was taken back, or is wrong)"
                                                                  : "it is " + std::string(job_state_name(j->state));
    throw HttpError(409, "job " + std::to_string(id) + " is not held by this lease: " + why);
  }
  return *j;
}

using jobs::is_job_file;

// A job's files: job-ID.h5 (the result), job-ID-rK.h5 (replicas), and their .ckpt.h5
// checkpoints (jobs/job_files.hpp), and only replicas the job has.
std::string checked_file_name(const Request& req, std::int64_t id, const jobs::Job* job = nullptr) {
  const std::string name = req.params.at("name");
  jobs::JobFileName f;
  if (!jobs::parse_job_file_name(name, f) || f.job_id != id)
    throw HttpError(400, "file '" + to_valid_utf8(name.substr(0, 80)) + "': not a file of job " + std::to_string(id) +
                             " (job-ID.h5, job-ID-rK.h5, or their .ckpt.h5)");
  if (job && f.replica >= job->params.replicas)
    throw HttpError(400, "file '" + name + "': job " + std::to_string(id) + " has " + std::to_string(job->params.replicas) +
                             " replica(s)");
  return name;
}

// The upload's header, before its body is read: its name one of the job's, and its lease the
// job's holder. Anyone else's body is refused unread.
void check_upload_header(store::RunStore& st, const WorkerApiOptions& opt, const Request& req) {
  Request r = req;
  // The header check runs before routing fills the path parameters.
  const auto segs = [&] {
    std::vector<std::string> out;
    std::string cur;
    for (char c : r.path + "/")
      if (c == '/') {
        if (!cur.empty()) out.push_back(cur);
        cur.clear();
      } else {
        cur += c;
      }
    return out;
  }();
  if (segs.size() != 5) throw HttpError(404, "not found: " + r.path);
  r.params["id"] = segs[2];
  r.params["name"] = segs[4];
  const auto id = parse_id(r, "id");
  jobs::JobQueue q(st.db(), opt.stale_after);
  const auto job = held(q, id, lease_of(r, nullptr));
  checked_file_name(r, id, &job);
}

std::vector<std::string> files_of(const fs::path& dir, std::int64_t id) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && is_job_file(id, e.path().filename().string())) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

// What an uploaded file must be before it is kept: a pass result of the job's depth and speed
// (simlink::check_pass_result), or a pass checkpoint. The message names the upload, not the
// temporary file it was checked in.
void check_upload(const fs::path& tmp, const std::string& name, const jobs::Job& job, const WorkerApiOptions& opt) {
  jobs::JobFileName f;
  jobs::parse_job_file_name(name, f);
  try {
    if (opt.check_file) opt.check_file(tmp, job.params.depth_setpoint_mm, job.params.speed_setpoint_mps, f.checkpoint);
    else if (f.checkpoint) simlink::check_pass_checkpoint(tmp);
    else simlink::check_pass_result(tmp, {job.params.depth_setpoint_mm, job.params.speed_setpoint_mps});
  } catch (const Error& e) {
    std::string msg = e.what();
    for (auto at = msg.find(tmp.string()); at != std::string::npos; at = msg.find(tmp.string()))
      msg.replace(at, tmp.string().size(), name);
    throw HttpError(422, to_valid_utf8(msg));
  }
}

// Writes the bytes beside their place, checks them (check_upload), syncs, and renames them into
// place: a reader sees the old file or the whole new one, never a part, and never one that
// failed its check.
void write_hdf5_atomically(const fs::path& path, const std::string& bytes, const jobs::Job& job, const WorkerApiOptions& opt) {
  static const char signature[8] = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
  if (bytes.size() < 8 || std::memcmp(bytes.data(), signature, 8) != 0)
    throw HttpError(422, path.filename().string() + ": not an HDF5 file (no HDF5 signature at its start)");
  const fs::path tmp = path.parent_path() / ("." + path.filename().string() + ".upload-" + std::to_string(getpid()));
  {
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw Error(tmp.string() + ": cannot write: " + std::strerror(errno));
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
      if (n <= 0) {
        const int err = errno;
        ::close(fd);
        fs::remove(tmp);
        throw Error(tmp.string() + ": write failed: " + std::strerror(err));
      }
      done += std::size_t(n);
    }
    const bool synced = ::fsync(fd) == 0;
    ::close(fd);
    if (!synced) {
      fs::remove(tmp);
      throw Error(tmp.string() + ": fsync failed");
    }
  }
  try {
    check_upload(tmp, path.filename().string(), job, opt);
  } catch (...) {
    fs::remove(tmp);
    throw;
  }
  fs::rename(tmp, path);
}

double number_or(const nlohmann::json& j, const char* key, double fallback) {
  return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : fallback;
}

// The job's summary made from its files, as a local worker makes it (each replica's own
// summary with its file, then their mean and spread): every file the job has must have been
// uploaded and pass its check again, and no figure the worker posted is taken.
nlohmann::json summary_from_files(const fs::path& dir, const jobs::Job& job) {
  std::vector<simlink::PassSummary> passes;
  for (int k = 0; k < job.params.replicas; ++k) {
    const std::string name = jobs::replica_file_name(job.id, k);
    if (!fs::is_regular_file(dir / name))
      throw HttpError(422, "job " + std::to_string(job.id) + ": replica " + std::to_string(k + 1) + " of " +
                               std::to_string(job.params.replicas) + " (" + name + ") has not been uploaded");
    simlink::PassResult r;
    try {
      r = simlink::check_pass_result(dir / name, {job.params.depth_setpoint_mm, job.params.speed_setpoint_mps});
    } catch (const Error& e) {
      throw HttpError(422, to_valid_utf8(e.what()));
    }
    simlink::PassSummary p;
    try {
      p = simlink::PassSummary::from_json(parse_json_text(r.summary_json, name + "@summary_json"), name);
    } catch (const Error& e) {
      throw HttpError(422, to_valid_utf8(e.what()));
    }
    p.file = (dir / name).string();
    passes.push_back(std::move(p));
  }
  return simlink::PassJobSummary::of_replicas(std::move(passes)).to_json();
}

}  // namespace

std::function<void(const fs::path&, double, double, bool)> checker_in_child(fs::path exe) {
  return [exe = std::move(exe)](const fs::path& file, double depth_mm, double speed_mps, bool checkpoint) {
    auto number = [](double v) {
      char b[40];
      std::snprintf(b, sizeof b, "%.17g", v);
      return std::string(b);
    };
    std::vector<std::string> argv{exe.string(), "check-result", file.string()};
    if (checkpoint) argv.push_back("--checkpoint");
    else argv.insert(argv.end(), {"--depth-mm", number(depth_mm), "--speed-mps", number(speed_mps)});
    SandboxLimits limits;
    // A real result or checkpoint is checked in well under a second (the structure walk reads no
    // data of a checkpoint); the request waits for the child, so its time is kept short.
    limits.cpu_seconds = 10;
    limits.wall = std::chrono::seconds(15);
    // The child's own budget (what its checks refuse) below its address-space limit (4 GiB).
    const std::uint64_t budget = std::min<std::uint64_t>(memory_budget_bytes(), std::uint64_t(2) << 30);
    limits.environment = {{"FURROW_MEMORY_LIMIT", std::to_string(budget)}, {"JOURNAL_STREAM", ""}};
    const SandboxOutcome o = run_sandboxed(argv, limits);
    if (o.ok()) return;
    if (o.exit_code == 1) {  // refused: its message, as furrow prints errors
      std::string why = o.err;
      if (const auto at = why.find("furrow: error: "); at != std::string::npos) why = why.substr(at + 15);
      while (!why.empty() && (why.back() == '\n' || why.back() == '\r')) why.pop_back();
      throw Error(why.empty() ? file.string() + ": refused by the check" : why);
    }
    throw Error(file.string() + ": not a file furrow can read: the check of it ended with " + o.how_it_ended());
  };
}

void add_worker_routes(Router& router, store::RunStore& st, const WorkerApiOptions& opt) {
  const fs::path dir = fs::absolute(opt.result_dir);
  router.add(http::verb::post, "/api/jobs/claim", [&st, dir, opt](const Request& req) {
    const auto body = req.json_body();
    const std::string lease = new_lease(checked_worker_name(body));
    std::int64_t only = 0;
    if (body.contains("job")) {
      if (!body["job"].is_number_integer() || body["job"].get<std::int64_t>() <= 0)
        throw HttpError(400, "body: field 'job': a job id (a positive integer)");
      only = body["job"].get<std::int64_t>();
    }
    jobs::JobQueue q(st.db(), opt.stale_after);
    // Calibrations and soil tests read and write the run store: they stay with the daemon's
    // own worker (or one on its database); a worker over HTTP takes passes.
    const auto job = q.claim(lease, jobs::JobKind::pass, only);
    if (!job) return Response::text("", "application/json", 204);
    fs::create_directories(dir);
    nlohmann::json preset = nullptr;
    const auto& p = job->params.preset;
    if ((p.find('/') != std::string::npos || fs::path(p).extension() == ".json") && fs::is_regular_file(p)) {
      std::ifstream in(p);
      preset = nlohmann::json::parse(in, nullptr, false);
      if (preset.is_discarded()) preset = nullptr;
    }
    return Response::json({{"job", public_job_json(*job)}, {"lease", lease}, {"files", files_of(dir, job->id)}, {"preset_json", preset}});
  });
  router.add(http::verb::post, "/api/jobs/{id}/heartbeat", [&st, dir, opt](const Request& req) {
    const auto id = parse_id(req, "id");
    const auto body = req.json_body();
    const std::string lease = lease_of(req, &body);
    jobs::JobQueue q(st.db(), opt.stale_after);
    const auto j = held(q, id, lease);
    std::string checkpoint;
    if (body.contains("checkpoint") && body["checkpoint"].is_string()) {
      const std::string name = body["checkpoint"];
      if (!is_job_file(id, name) || !fs::is_regular_file(dir / name))
        throw HttpError(422, "checkpoint '" + name.substr(0, 80) + "' has not been uploaded for job " + std::to_string(id));
      checkpoint = (dir / name).string();
    }
    const double progress = std::min(1.0, std::max(0.0, number_or(body, "progress", j.progress)));
    if (!q.heartbeat(id, lease, progress, checkpoint)) held(q, id, lease);  // says why
    return Response::json({{"id", id}, {"state", "running"}, {"progress", progress}});
  });
  router.add(
      http::verb::put, "/api/jobs/{id}/files/{name}",
      [&st, dir, opt](const Request& req) {
        const auto id = parse_id(req, "id");
        jobs::JobQueue q(st.db(), opt.stale_after);
        const auto job = held(q, id, lease_of(req, nullptr));  // fenced before a byte is written
        const std::string name = checked_file_name(req, id, &job);
        fs::create_directories(dir);
        write_hdf5_atomically(dir / name, req.body, job, opt);
        return Response::json({{"name", name}, {"bytes", req.body.size()}}, 201);
      },
      opt.upload_limit_bytes, [&st, opt](const Request& req) { check_upload_header(st, opt, req); });
  router.add(http::verb::get, "/api/jobs/{id}/files/{name}", [&st, dir, opt](const Request& req) {
    const auto id = parse_id(req, "id");
    const std::string name = checked_file_name(req, id);
    jobs::JobQueue q(st.db(), opt.stale_after);
    held(q, id, lease_of(req, nullptr));
    std::ifstream in(dir / name, std::ios::binary);
    if (!in) throw HttpError(404, "job " + std::to_string(id) + " has no file " + name);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return Response::text(std::move(bytes), "application/x-hdf5");
  });
  router.add(http::verb::post, "/api/jobs/{id}/complete", [&st, dir, opt](const Request& req) {
    const auto id = parse_id(req, "id");
    const auto body = req.json_body();
    const std::string lease = lease_of(req, &body);
    jobs::JobQueue q(st.db(), opt.stale_after);
    const auto job = held(q, id, lease);
    const std::string result = body.is_object() && body.contains("result") && body["result"].is_string() ? body["result"].get<std::string>() : "";
    if (result != jobs::replica_file_name(id))
      throw HttpError(422, "result '" + to_valid_utf8(result.substr(0, 80)) + "': a job's result is " + jobs::replica_file_name(id));
    // Every figure of the summary comes from the files the daemon holds and has checked.
    nlohmann::json summary = summary_from_files(dir, job);
    if (!job.params.soil_model.empty()) summary["soil_model"] = job.params.soil_model;
    if (!q.complete(id, lease, (dir / result).string(), summary)) held(q, id, lease);
    for (const auto& f : files_of(dir, id))  // the result has everything now
      if (f.find(".ckpt.") != std::string::npos) fs::remove(dir / f);
    return Response::json(public_job_json(*q.get(id)));
  });
  router.add(http::verb::post, "/api/jobs/{id}/fail", [&st, opt](const Request& req) {
    const auto id = parse_id(req, "id");
    const auto body = req.json_body();
    const std::string lease = lease_of(req, &body);
    jobs::JobQueue q(st.db(), opt.stale_after);
    // Not fenced on the cancel flag: a cancelled job's worker stops and fails it, which is what
    // makes it cancelled.
    if (!q.fail(id, lease, body.value("error", std::string("failed on a worker")))) held(q, id, lease);
    return Response::json(public_job_json(*q.get(id)));
  });
  router.add(http::verb::post, "/api/jobs/{id}/release", [&st, opt](const Request& req) {
    const auto id = parse_id(req, "id");
    const auto body = req.json_body();
    const std::string lease = lease_of(req, &body);
    jobs::JobQueue q(st.db(), opt.stale_after);
    held(q, id, lease);
    if (!q.release(id, lease)) held(q, id, lease);
    return Response::json(public_job_json(*q.get(id)));
  });
}

}  // namespace furrow::web

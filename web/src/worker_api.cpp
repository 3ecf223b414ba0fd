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
#include <regex>

#include "furrow/common/error.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/store/h5.hpp"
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
    const std::string why = j->cancel_requested || j->state == jobs::JobState::cancelled ? "cancelled"
                            : j->state == jobs::JobState::running                        ? "taken back by another worker"
                                                                                         : std::string(job_state_name(j->state));
    throw HttpError(409, "job " + std::to_string(id) + " is not held by this lease: " + why);
  }
  return *j;
}

// A job's files: job-ID.h5 (the result), job-ID-rK.h5 (replicas), and their .ckpt.h5 checkpoints.
bool is_job_file(std::int64_t id, const std::string& name) {
  static const std::regex re(R"(job-(\d+)(-r\d{1,3})?(\.ckpt)?\.h5)");
  std::smatch m;
  return std::regex_match(name, m, re) && m[1] == std::to_string(id);
}

std::string checked_file_name(const Request& req, std::int64_t id) {
  const std::string name = req.params.at("name");
  if (!is_job_file(id, name))
    throw HttpError(400, "file '" + name.substr(0, 80) + "': not a file of job " + std::to_string(id) +
                             " (job-ID.h5, job-ID-rK.h5, or their .ckpt.h5)");
  return name;
}

std::vector<std::string> files_of(const fs::path& dir, std::int64_t id) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && is_job_file(id, e.path().filename().string())) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

// Writes the bytes beside their place, checks they are a readable HDF5 file, syncs, and renames
// them into place: a reader sees the old file or the whole new one, never a part.
void write_hdf5_atomically(const fs::path& path, const std::string& bytes) {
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
    h5::File check(tmp, h5::File::Mode::read_only);  // a truncated file does not open
  } catch (const Error& e) {
    fs::remove(tmp);
    throw HttpError(422, path.filename().string() + ": not a readable HDF5 file (truncated?)");
  }
  fs::rename(tmp, path);
}

double number_or(const nlohmann::json& j, const char* key, double fallback) {
  return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : fallback;
}

}  // namespace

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
    const auto job = q.claim(lease, "pass", only);
    if (!job) return Response::text("", "application/json", 204);
    fs::create_directories(dir);
    nlohmann::json preset = nullptr;
    const auto& p = job->params.preset;
    if ((p.find('/') != std::string::npos || fs::path(p).extension() == ".json") && fs::is_regular_file(p)) {
      std::ifstream in(p);
      preset = nlohmann::json::parse(in, nullptr, false);
      if (preset.is_discarded()) preset = nullptr;
    }
    return Response::json({{"job", job->to_json()}, {"lease", lease}, {"files", files_of(dir, job->id)}, {"preset_json", preset}});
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
        const std::string name = checked_file_name(req, id);
        jobs::JobQueue q(st.db(), opt.stale_after);
        held(q, id, lease_of(req, nullptr));  // fenced before a byte is written
        fs::create_directories(dir);
        write_hdf5_atomically(dir / name, req.body);
        return Response::json({{"name", name}, {"bytes", req.body.size()}}, 201);
      },
      opt.upload_limit_bytes);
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
    held(q, id, lease);
    const std::string result = body.value("result", std::string());
    if (!is_job_file(id, result) || result.find(".ckpt") != std::string::npos || !fs::is_regular_file(dir / result))
      throw HttpError(422, "result '" + result.substr(0, 80) + "' has not been uploaded for job " + std::to_string(id));
    nlohmann::json summary = body.contains("summary") ? body["summary"] : nlohmann::json::object();
    // The replicas' files as the daemon has them (the worker named its own paths).
    if (summary.is_object() && summary.contains("replicas") && summary["replicas"].is_array())
      for (auto& r : summary["replicas"])
        if (r.is_object() && r.contains("file") && r["file"].is_string()) {
          const std::string name = fs::path(r["file"].get<std::string>()).filename().string();
          r["file"] = is_job_file(id, name) && fs::is_regular_file(dir / name) ? (dir / name).string() : "";
        }
    if (!q.complete(id, lease, (dir / result).string(), summary)) held(q, id, lease);
    for (const auto& f : files_of(dir, id))  // the result has everything now
      if (f.find(".ckpt.") != std::string::npos) fs::remove(dir / f);
    return Response::json(q.get(id)->to_json());
  });
  router.add(http::verb::post, "/api/jobs/{id}/fail", [&st, opt](const Request& req) {
    const auto id = parse_id(req, "id");
    const auto body = req.json_body();
    const std::string lease = lease_of(req, &body);
    jobs::JobQueue q(st.db(), opt.stale_after);
    // Not fenced on the cancel flag: a cancelled job's worker stops and fails it, which is what
    // makes it cancelled.
    if (!q.fail(id, lease, body.value("error", std::string("failed on a worker")))) held(q, id, lease);
    return Response::json(q.get(id)->to_json());
  });
  router.add(http::verb::post, "/api/jobs/{id}/release", [&st, opt](const Request& req) {
    const auto id = parse_id(req, "id");
    const auto body = req.json_body();
    const std::string lease = lease_of(req, &body);
    jobs::JobQueue q(st.db(), opt.stale_after);
    held(q, id, lease);
    if (!q.release(id, lease)) held(q, id, lease);
    return Response::json(q.get(id)->to_json());
  });
}

}  // namespace furrow::web

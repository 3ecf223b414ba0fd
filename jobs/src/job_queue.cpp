#include "furrow/store/depth_setpoint.hpp"
#include "furrow/jobs/job_queue.hpp"

#include <cstdio>
#include <ostream>

#include "furrow/common/error.hpp"
#include "furrow/common/hash.hpp"
#include "furrow/common/utc_time.hpp"
#include "furrow/store/run_store.hpp"

namespace furrow::jobs {

const char* job_state_name(JobState s) {
  switch (s) {
    case JobState::queued: return "queued";
    case JobState::running: return "running";
    case JobState::done: return "done";
    case JobState::failed: return "failed";
    case JobState::cancelled: return "cancelled";
  }
  return "queued";
}

JobState job_state_from_name(std::string_view name) {
  for (const JobState s : {JobState::queued, JobState::running, JobState::done, JobState::failed, JobState::cancelled})
    if (name == job_state_name(s)) return s;
  throw Error("unknown job state '" + std::string(name) + "' (expected queued, running, done, failed or cancelled)");
}

std::ostream& operator<<(std::ostream& os, JobState s) { return os << job_state_name(s); }
namespace {

double now_unix_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

constexpr const char* kColumns =
    "id, params_json, params_hash, state, progress, created_at, ifnull(started_at, ''), ifnull(finished_at, ''), "
    "attempts, completions, ifnull(worker, ''), heartbeat_unix_s, cancel_requested, ifnull(checkpoint_path, ''), "
    "ifnull(result_path, ''), ifnull(summary_json, 'null'), ifnull(error, ''), ifnull(executor_job, '')";

Job read_job(sql::Statement& st) {
  Job j;
  j.id = st.column_int(0);
  j.params = SimParams::from_json(nlohmann::json::parse(st.column_text(1)));
  j.params_hash = st.column_text(2);
  j.state = job_state_from_name(st.column_text(3));
  j.progress = st.column_double(4);
  j.created_at = st.column_text(5);
  j.started_at = st.column_text(6);
  j.finished_at = st.column_text(7);
  j.attempts = static_cast<int>(st.column_int(8));
  j.completions = static_cast<int>(st.column_int(9));
  j.worker = st.column_text(10);
  j.heartbeat_unix_s = st.column_opt_double(11);
  j.cancel_requested = st.column_int(12) != 0;
  j.checkpoint_path = st.column_text(13);
  j.result_path = st.column_text(14);
  j.summary = nlohmann::json::parse(st.column_text(15));
  j.error = st.column_text(16);
  j.executor_job = st.column_text(17);
  return j;
}

}  // namespace

const char* job_kind_name(JobKind k) {
  switch (k) {
    case JobKind::pass: return "pass";
    case JobKind::calibration: return "calibration";
    case JobKind::soil_test: return "soiltest";
  }
  return "pass";
}

std::optional<JobKind> job_kind_from_name(std::string_view name) {
  for (JobKind k : {JobKind::pass, JobKind::calibration, JobKind::soil_test})
    if (name == job_kind_name(k)) return k;
  return std::nullopt;
}

namespace {
// A job's kind in SQL: its parameters' "kind", or a pass (written only when not the default).
constexpr const char* kKindSql = "ifnull(json_extract(params_json, '$.kind'), 'pass')";
}  // namespace

nlohmann::json SimParams::to_json() const {
  nlohmann::json j = {{"depth_setpoint_mm", depth_setpoint_mm}, {"speed_setpoint_mps", speed_setpoint_mps},
                      {"preset", preset}, {"tool", tool}, {"overrides", overrides}};
  // Written only when not the default, so jobs queued before these keys keep their hash.
  if (kind != JobKind::pass) j["kind"] = job_kind_name(kind);
  if (replicas != 1) j["replicas"] = replicas;
  if (!soil_model.empty()) j["soil_model"] = soil_model;
  return j;
}

SimParams SimParams::from_json(const nlohmann::json& j) {
  SimParams p;
  p.depth_setpoint_mm = j.at("depth_setpoint_mm").get<double>();
  p.speed_setpoint_mps = j.at("speed_setpoint_mps").get<double>();
  p.preset = j.value("preset", "quick");
  p.tool = j.value("tool", "");
  p.overrides = j.value("overrides", nlohmann::json::object());
  const std::string kind = j.value("kind", job_kind_name(JobKind::pass));
  const auto k = job_kind_from_name(kind);
  if (!k) throw Error("job parameters: field 'kind': '" + kind + "' is not a job kind (pass, calibration or soiltest)");
  p.kind = *k;
  p.replicas = j.value("replicas", 1);
  if (p.replicas < 1 || p.replicas > 16) throw Error("job parameters: field 'replicas': must be in 1..16");
  p.soil_model = j.value("soil_model", "");
  return p;
}

std::string SimParams::hash() const {
  // FNV-1a over the canonical dump (nlohmann sorts object keys), so equal parameters hash
  // alike whatever order they were written in.
  return fnv1a_hex(to_json().dump());
}

nlohmann::json Job::to_json() const {
  auto opt = [](const std::string& s) { return s.empty() ? nlohmann::json(nullptr) : nlohmann::json(s); };
  return {{"id", id}, {"params", params.to_json()}, {"params_hash", params_hash}, {"state", job_state_name(state)},
          {"progress", progress}, {"percent", 100.0 * progress}, {"created_at", created_at},
          {"started_at", opt(started_at)}, {"finished_at", opt(finished_at)}, {"attempts", attempts},
          {"completions", completions}, {"worker", opt(worker)},
          {"heartbeat_unix_s", heartbeat_unix_s ? nlohmann::json(*heartbeat_unix_s) : nlohmann::json(nullptr)},
          {"cancel_requested", cancel_requested}, {"checkpoint_path", opt(checkpoint_path)},
          {"result_path", opt(result_path)}, {"summary", summary}, {"error", opt(error)},
          {"executor_job", opt(executor_job)}};
}

JobQueue::JobQueue(sql::Database& db, std::chrono::seconds stale_after) : db_(db), stale_after_(stale_after) {
  if (db_.user_version() < 3) throw Error(db_.path() + ": the run store has no job queue (schema older than v3)");
}

std::pair<std::int64_t, bool> JobQueue::enqueue(const SimParams& p) {
  const std::string h = p.hash();
  sql::Transaction tx(db_);
  auto ins = db_.prepare(
      "INSERT OR IGNORE INTO jobs (params_json, params_hash, depth_setpoint_mm, speed_setpoint_mps, preset, state, "
      "created_at) VALUES (?1, ?2, ?3, ?4, ?5, 'queued', ?6)");
  ins.bind(1, std::string_view(p.to_json().dump())).bind(2, std::string_view(h)).bind(3, p.depth_setpoint_mm)
      .bind(4, p.speed_setpoint_mps).bind(5, std::string_view(p.preset)).bind(6, std::string_view(utc_now_iso8601()));
  ins.step();
  const bool added = sqlite3_changes(db_.handle()) > 0;
  std::int64_t id = db_.last_insert_rowid();
  if (!added) {
    auto q = db_.prepare("SELECT id FROM jobs WHERE params_hash = ?1 AND state IN ('queued', 'running', 'done')");
    q.bind(1, std::string_view(h));
    q.step();
    id = q.column_int(0);
  }
  tx.commit();
  return {id, added};
}

std::optional<Job> JobQueue::get(std::int64_t id) {
  auto st = db_.prepare(std::string("SELECT ") + kColumns + " FROM jobs WHERE id = ?1");
  st.bind(1, id);
  if (!st.step()) return std::nullopt;
  return read_job(st);
}

std::vector<Job> JobQueue::list() {
  auto st = db_.prepare(std::string("SELECT ") + kColumns + " FROM jobs ORDER BY id");
  std::vector<Job> out;
  while (st.step()) out.push_back(read_job(st));
  return out;
}

std::optional<Job> JobQueue::for_depth(double depth, std::optional<double> speed) {
  auto st = db_.prepare(std::string("SELECT ") + kColumns +
                        " FROM jobs WHERE abs(depth_setpoint_mm - ?1) < ?3 AND (?2 IS NULL OR abs(speed_setpoint_mps - ?2) < 1e-6) "
                        "AND " + kKindSql + " = ?4 "
                        "ORDER BY state = 'done' DESC, id DESC LIMIT 1");
  st.bind(1, depth);
  if (speed) st.bind(2, *speed); else st.bind(2, std::nullopt);
  st.bind(3, store::kSameDepthMm).bind(4, std::string_view(job_kind_name(JobKind::pass)));
  if (!st.step()) return std::nullopt;
  return read_job(st);
}

namespace {
// The filter as the claim's SQL takes it: '' any, "pass" that kind, "!pass" every other kind.
std::string kind_filter_sql(const KindFilter& f) {
  if (f.only) return job_kind_name(*f.only);
  if (f.except) return std::string("!") + job_kind_name(*f.except);
  return "";
}
}  // namespace

std::optional<Job> JobQueue::claim(const std::string& worker, KindFilter kinds, std::int64_t only_id) {
  const std::string only_kind = kind_filter_sql(kinds);
  // BEGIN IMMEDIATE takes SQLite's write lock before reading: no other worker can pick the
  // same row between our SELECT and UPDATE.
  sql::Transaction tx(db_);
  const double now = now_unix_s();
  auto pick = db_.prepare(
      "SELECT id FROM jobs WHERE cancel_requested = 0 AND (state = 'queued' OR (state = 'running' AND "
      "(heartbeat_unix_s IS NULL OR heartbeat_unix_s < ?1))) "
      "AND (?2 = '' OR " + std::string(kKindSql) + " = ?2 OR "
      "     (substr(?2, 1, 1) = '!' AND " + kKindSql + " <> substr(?2, 2))) "
      "AND (?3 = 0 OR id = ?3) "
      "ORDER BY id LIMIT 1");
  pick.bind(1, now - static_cast<double>(stale_after_.count())).bind(2, std::string_view(only_kind)).bind(3, only_id);
  if (!pick.step()) {
    tx.commit();
    return std::nullopt;
  }
  const std::int64_t id = pick.column_int(0);
  pick.reset();
  auto upd = db_.prepare(
      "UPDATE jobs SET state = 'running', worker = ?2, heartbeat_unix_s = ?3, attempts = attempts + 1, "
      "started_at = ifnull(started_at, ?4) WHERE id = ?1");
  upd.bind(1, id).bind(2, std::string_view(worker)).bind(3, now).bind(4, std::string_view(utc_now_iso8601())).run();
  tx.commit();
  return get(id);
}

void JobQueue::set_executor_job(std::int64_t id, const std::string& executor_job) {
  auto st = db_.prepare("UPDATE jobs SET executor_job = nullif(?2, '') WHERE id = ?1");
  st.bind(1, id).bind(2, std::string_view(executor_job)).run();
}

std::vector<std::int64_t> JobQueue::claimable(KindFilter kinds) {
  const std::string only_kind = kind_filter_sql(kinds);
  auto st = db_.prepare(
      "SELECT id FROM jobs WHERE cancel_requested = 0 AND (state = 'queued' OR (state = 'running' AND "
      "(heartbeat_unix_s IS NULL OR heartbeat_unix_s < ?1))) "
      "AND (?2 = '' OR " + std::string(kKindSql) + " = ?2 OR "
      "     (substr(?2, 1, 1) = '!' AND " + kKindSql + " <> substr(?2, 2))) ORDER BY id");
  st.bind(1, now_unix_s() - static_cast<double>(stale_after_.count())).bind(2, std::string_view(only_kind));
  std::vector<std::int64_t> ids;
  while (st.step()) ids.push_back(st.column_int(0));
  return ids;
}

std::optional<Job> JobQueue::newest_with(const SimParams& p) {
  auto st = db_.prepare(std::string("SELECT ") + kColumns + " FROM jobs WHERE params_hash = ?1 ORDER BY id DESC LIMIT 1");
  st.bind(1, std::string_view(p.hash()));
  if (!st.step()) return std::nullopt;
  return read_job(st);
}

bool JobQueue::heartbeat(std::int64_t id, const std::string& worker, double progress, const std::string& checkpoint) {
  auto st = db_.prepare(
      "UPDATE jobs SET heartbeat_unix_s = ?3, progress = ?4, checkpoint_path = CASE WHEN ?5 = '' THEN checkpoint_path ELSE ?5 END "
      "WHERE id = ?1 AND worker = ?2 AND state = 'running' AND cancel_requested = 0");
  st.bind(1, id).bind(2, std::string_view(worker)).bind(3, now_unix_s()).bind(4, progress).bind(5, std::string_view(checkpoint));
  st.run();
  return sqlite3_changes(db_.handle()) > 0;
}

bool JobQueue::complete(std::int64_t id, const std::string& worker, const std::string& result_path, const nlohmann::json& summary) {
  auto st = db_.prepare(
      "UPDATE jobs SET state = 'done', progress = 1, finished_at = ?3, result_path = ?4, summary_json = ?5, "
      "completions = completions + 1, error = NULL, checkpoint_path = NULL WHERE id = ?1 AND worker = ?2 AND state = 'running' AND cancel_requested = 0");
  st.bind(1, id).bind(2, std::string_view(worker)).bind(3, std::string_view(utc_now_iso8601()))
      .bind(4, std::string_view(result_path)).bind(5, std::string_view(summary.dump()));
  st.run();
  return sqlite3_changes(db_.handle()) > 0;
}

bool JobQueue::fail(std::int64_t id, const std::string& worker, const std::string& error) {
  sql::Transaction tx(db_);
  // A cancelled job that stops with an error is cancelled, not failed.
  auto st = db_.prepare(
      "UPDATE jobs SET state = CASE WHEN cancel_requested THEN 'cancelled' ELSE 'failed' END, finished_at = ?3, "
      "error = ?4 WHERE id = ?1 AND worker = ?2 AND state = 'running'");
  st.bind(1, id).bind(2, std::string_view(worker)).bind(3, std::string_view(utc_now_iso8601())).bind(4, std::string_view(error));
  st.run();
  const bool ok = sqlite3_changes(db_.handle()) > 0;
  tx.commit();
  return ok;
}

bool JobQueue::release(std::int64_t id, const std::string& worker) {
  auto st = db_.prepare(
      "UPDATE jobs SET state = 'queued', worker = NULL, heartbeat_unix_s = NULL "
      "WHERE id = ?1 AND worker = ?2 AND state = 'running' AND cancel_requested = 0");
  st.bind(1, id).bind(2, std::string_view(worker)).run();
  return sqlite3_changes(db_.handle()) > 0;
}

Job JobQueue::cancel(std::int64_t id) {
  {
    sql::Transaction tx(db_);
    const auto j = get(id);
    if (!j) throw Error("no job with id " + std::to_string(id));
    if (finished(j->state)) throw Error("job " + std::to_string(id) + " is already " + job_state_name(j->state));
    auto st = db_.prepare(
        "UPDATE jobs SET cancel_requested = 1, state = CASE WHEN state = 'queued' THEN 'cancelled' ELSE state END, "
        "finished_at = CASE WHEN state = 'queued' THEN ?2 ELSE finished_at END WHERE id = ?1");
    st.bind(1, id).bind(2, std::string_view(utc_now_iso8601())).run();
    tx.commit();
  }
  return *get(id);
}

Job JobQueue::retry(std::int64_t id) {
  {
    sql::Transaction tx(db_);
    const auto j = get(id);
    if (!j) throw Error("no job with id " + std::to_string(id));
    if (j->state != JobState::failed && j->state != JobState::cancelled)
      throw Error("job " + std::to_string(id) + " is " + job_state_name(j->state) +
                  "; only failed or cancelled jobs can be retried");
    auto live = db_.prepare("SELECT id FROM jobs WHERE params_hash = ?1 AND state IN ('queued', 'running', 'done') AND id != ?2");
    live.bind(1, std::string_view(j->params_hash)).bind(2, id);
    if (live.step())
      throw Error("job " + std::to_string(id) + ": job " + std::to_string(live.column_int(0)) + " with the same parameters is live");
    live.reset();
    auto st = db_.prepare(
        "UPDATE jobs SET state = 'queued', cancel_requested = 0, worker = NULL, heartbeat_unix_s = NULL, progress = 0, "
        "finished_at = NULL WHERE id = ?1");
    st.bind(1, id).run();
    tx.commit();
  }
  return *get(id);
}

}  // namespace furrow::jobs

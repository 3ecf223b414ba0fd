#include "furrow/store/sqlite.hpp"

#include <atomic>

namespace furrow::sql {

namespace {
std::atomic<bool> persist_wal{false};
}

void Database::keep_wal_files_on_close() { persist_wal = true; }

Database::Database(const std::filesystem::path& path, int busy_timeout_ms) : path_(path.string()) {
  const int rc = sqlite3_open_v2(path_.c_str(), &db_,
                                 SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX,
                                 nullptr);
  if (rc != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close(db_);
    db_ = nullptr;
    throw Error(path_ + ": cannot open database: " + msg);
  }
  sqlite3_busy_timeout(db_, busy_timeout_ms);
  sqlite3_extended_result_codes(db_, 1);
  if (persist_wal) {
    int on = 1;
    sqlite3_file_control(db_, "main", SQLITE_FCNTL_PERSIST_WAL, &on);
  }
  exec("PRAGMA foreign_keys = ON");
  exec("PRAGMA journal_mode = WAL");
  // WAL with synchronous=NORMAL is durable across application crashes; a power cut can lose
  // the last transactions, which the raw journal covers.
  exec("PRAGMA synchronous = NORMAL");
}

Database::~Database() { sqlite3_close_v2(db_); }

void Database::fail(const std::string& what) const {
  throw Error(path_ + ": " + what + ": " + sqlite3_errmsg(db_));
}

void Database::exec(std::string_view sql) {
  char* err = nullptr;
  const std::string s(sql);
  if (sqlite3_exec(db_, s.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    throw Error(path_ + ": SQL failed (" + msg + "): " + s.substr(0, 120));
  }
}

std::vector<std::string> Database::check_integrity(bool full, int max_problems) {
  std::vector<std::string> problems;
  const std::string sql = std::string(full ? "PRAGMA integrity_check(" : "PRAGMA quick_check(") +
                          std::to_string(max_problems) + ")";
  sqlite3_stmt* st = nullptr;
  int rc = sqlite3_prepare_v2(db_, sql.c_str(), -1, &st, nullptr);
  if (rc == SQLITE_OK) {
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
      const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
      const std::string line = text ? text : "";
      if (line != "ok") problems.push_back(line);
    }
  }
  if (rc != SQLITE_DONE) problems.push_back(sqlite3_errmsg(db_));
  sqlite3_finalize(st);
  return problems;
}

int Database::user_version() {
  Statement st(*this, "PRAGMA user_version");
  st.step();
  return static_cast<int>(st.column_int(0));
}

void Database::migrate(const std::vector<std::string_view>& migrations) {
  for (;;) {
    Transaction tx(*this);
    // Read the version inside the write transaction: two processes opening a fresh file at
    // once must not both apply the same migration.
    const int v = user_version();
    if (v > static_cast<int>(migrations.size()))
      throw Error(path_ + ": schema version " + std::to_string(v) +
                  " is newer than this furrow knows (" + std::to_string(migrations.size()) + ")");
    if (v == static_cast<int>(migrations.size())) {
      tx.commit();
      return;
    }
    exec(migrations[static_cast<std::size_t>(v)]);
    exec("PRAGMA user_version = " + std::to_string(v + 1));
    tx.commit();
  }
}

Statement::Statement(Database& db, std::string_view sql) : db_(&db) {
  if (sqlite3_prepare_v3(db.handle(), sql.data(), static_cast<int>(sql.size()),
                         SQLITE_PREPARE_PERSISTENT, &st_, nullptr) != SQLITE_OK)
    db.fail("cannot prepare '" + std::string(sql.substr(0, 80)) + "'");
}

Statement& Statement::operator=(Statement&& o) noexcept {
  if (this != &o) {
    sqlite3_finalize(st_);
    db_ = o.db_;
    st_ = o.st_;
    o.st_ = nullptr;
  }
  return *this;
}

Statement::~Statement() { sqlite3_finalize(st_); }

void Statement::check(int rc, const char* what) {
  if (rc != SQLITE_OK) db_->fail(std::string(what) + " in '" + std::string(sqlite3_sql(st_)).substr(0, 80) + "'");
}

Statement& Statement::bind(int i, double v) { check(sqlite3_bind_double(st_, i, v), "bind"); return *this; }
Statement& Statement::bind(int i, std::int64_t v) { check(sqlite3_bind_int64(st_, i, v), "bind"); return *this; }
Statement& Statement::bind(int i, std::string_view v) {
  check(sqlite3_bind_text(st_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT), "bind");
  return *this;
}
Statement& Statement::bind(int i, std::nullopt_t) { check(sqlite3_bind_null(st_, i), "bind"); return *this; }

bool Statement::step() {
  const int rc = sqlite3_step(st_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  const std::string sql = sqlite3_sql(st_);
  sqlite3_reset(st_);
  db_->fail("step failed in '" + sql.substr(0, 80) + "'");
}

void Statement::reset() { sqlite3_reset(st_); }

bool Statement::is_null(int c) const { return sqlite3_column_type(st_, c) == SQLITE_NULL; }
double Statement::column_double(int c) const { return sqlite3_column_double(st_, c); }
std::int64_t Statement::column_int(int c) const { return sqlite3_column_int64(st_, c); }
std::string Statement::column_text(int c) const {
  const auto* p = sqlite3_column_text(st_, c);
  return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(st_, c))) : std::string();
}
std::optional<double> Statement::column_opt_double(int c) const {
  if (is_null(c)) return std::nullopt;
  return column_double(c);
}

Transaction::Transaction(Database& db, bool immediate) : db_(db) {
  db_.exec(immediate ? "BEGIN IMMEDIATE" : "BEGIN");
}
Transaction::~Transaction() {
  if (open_) {
    try { db_.exec("ROLLBACK"); } catch (...) {}
  }
}
void Transaction::commit() {
  db_.exec("COMMIT");
  open_ = false;
}

}  // namespace furrow::sql

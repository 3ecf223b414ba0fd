#pragma once
// A thin RAII layer over SQLite: a connection, move-only prepared statements, and
// transactions that roll back unless committed. Errors are furrow::Error with the SQL and
// the database file named.
#include <sqlite3.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "furrow/common/error.hpp"

namespace furrow::sql {

class Database;

class Statement {
 public:
  Statement() = default;
  Statement(Database& db, std::string_view sql);
  Statement(Statement&& o) noexcept : db_(o.db_), st_(o.st_) { o.st_ = nullptr; }
  Statement& operator=(Statement&& o) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement();

  // Binding is 1-based, as in SQLite.
  Statement& bind(int i, double v);
  Statement& bind(int i, std::int64_t v);
  Statement& bind(int i, int v) { return bind(i, static_cast<std::int64_t>(v)); }
  Statement& bind(int i, std::string_view v);
  Statement& bind(int i, std::nullopt_t);
  Statement& bind(int i, const std::optional<double>& v) { return v ? bind(i, *v) : bind(i, std::nullopt); }
  Statement& bind(int i, const std::optional<std::string>& v) {
    return v ? bind(i, std::string_view(*v)) : bind(i, std::nullopt);
  }

  // Returns true while a row is available; false when done.
  bool step();
  void reset();  // ready to run again; bindings kept
  void run() { step(); reset(); }

  bool is_null(int col) const;
  double column_double(int col) const;
  std::int64_t column_int(int col) const;
  std::string column_text(int col) const;
  std::optional<double> column_opt_double(int col) const;

 private:
  void check(int rc, const char* what);
  Database* db_ = nullptr;
  sqlite3_stmt* st_ = nullptr;
};

class Database {
 public:
  // Opens (creating if needed) with WAL, foreign keys, a busy timeout, and the migrations.
  explicit Database(const std::filesystem::path& path, int busy_timeout_ms = 5000);
  // From now on, every connection this process opens keeps the -wal and -shm files when it
  // closes (SQLITE_FCNTL_PERSIST_WAL). `furrow serve` asks for it: a reader in the database's
  // group, who may not create files in its folder, can then open the WAL database while the
  // daemon is stopped too (SQLite gives -wal and -shm the database file's mode).
  static void keep_wal_files_on_close();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;
  ~Database();

  void exec(std::string_view sql);
  Statement prepare(std::string_view sql) { return Statement(*this, sql); }
  std::int64_t last_insert_rowid() const { return sqlite3_last_insert_rowid(db_); }
  int user_version();
  sqlite3* handle() const { return db_; }
  const std::string& path() const { return path_; }
  [[noreturn]] void fail(const std::string& what) const;

  // PRAGMA quick_check (or, with `full`, integrity_check: also every index against its table;
  // slower): the problems found, at most `max_problems`; empty when the file is sound. A file
  // too damaged to run the check at all gives that error as its one problem.
  std::vector<std::string> check_integrity(bool full, int max_problems = 10);

  // Each migration takes the schema from version i to i + 1, in its own transaction.
  void migrate(const std::vector<std::string_view>& migrations);

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
};

class Transaction {
 public:
  explicit Transaction(Database& db, bool immediate = true);
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction();
  void commit();

 private:
  Database& db_;
  bool open_ = true;
};

}  // namespace furrow::sql

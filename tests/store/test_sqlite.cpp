#include <gtest/gtest.h>

#include "furrow/store/sqlite.hpp"
#include "support/temp_dir.hpp"

using namespace furrow::sql;

TEST(Sqlite, PragmasAreSet) {
  furrow::testing::TempDir dir;
  Database db(dir.file("a.db"));
  auto jm = db.prepare("PRAGMA journal_mode");
  ASSERT_TRUE(jm.step());
  EXPECT_EQ(jm.column_text(0), "wal");
  auto fk = db.prepare("PRAGMA foreign_keys");
  ASSERT_TRUE(fk.step());
  EXPECT_EQ(fk.column_int(0), 1);
}

TEST(Sqlite, MigrationsRunOnceEachInOrder) {
  furrow::testing::TempDir dir;
  const std::vector<std::string_view> v1 = {"CREATE TABLE a (x INTEGER)"};
  const std::vector<std::string_view> v2 = {"CREATE TABLE a (x INTEGER)", "ALTER TABLE a ADD COLUMN y TEXT"};
  {
    Database db(dir.file("m.db"));
    db.migrate(v1);
    EXPECT_EQ(db.user_version(), 1);
    db.migrate(v1);  // idempotent
    EXPECT_EQ(db.user_version(), 1);
  }
  Database db(dir.file("m.db"));
  db.migrate(v2);
  EXPECT_EQ(db.user_version(), 2);
  db.exec("INSERT INTO a (x, y) VALUES (1, 'ok')");
  // A database from a newer furrow is refused, not damaged.
  EXPECT_THROW(db.migrate(v1), furrow::Error);
}

TEST(Sqlite, FailedMigrationLeavesPreviousVersion) {
  furrow::testing::TempDir dir;
  Database db(dir.file("f.db"));
  const std::vector<std::string_view> bad = {"CREATE TABLE a (x INTEGER)", "CREATE TABLE b (x INTEGER); SELECT nonsense FROM nowhere"};
  EXPECT_THROW(db.migrate(bad), furrow::Error);
  EXPECT_EQ(db.user_version(), 1);
  auto st = db.prepare("SELECT count(*) FROM sqlite_master WHERE name = 'b'");
  ASSERT_TRUE(st.step());
  EXPECT_EQ(st.column_int(0), 0) << "the failed migration's table was rolled back";
}

TEST(Sqlite, TransactionRollsBackUnlessCommitted) {
  furrow::testing::TempDir dir;
  Database db(dir.file("t.db"));
  db.exec("CREATE TABLE a (x INTEGER)");
  {
    Transaction tx(db);
    db.exec("INSERT INTO a VALUES (1)");
  }
  {
    Transaction tx(db);
    db.exec("INSERT INTO a VALUES (2)");
    tx.commit();
  }
  auto st = db.prepare("SELECT group_concat(x) FROM a");
  ASSERT_TRUE(st.step());
  EXPECT_EQ(st.column_text(0), "2");
}

TEST(Sqlite, StatementsAreMoveOnlyAndReusable) {
  static_assert(!std::is_copy_constructible_v<Statement>);
  static_assert(std::is_move_constructible_v<Statement>);
  furrow::testing::TempDir dir;
  Database db(dir.file("s.db"));
  db.exec("CREATE TABLE a (x REAL, s TEXT)");
  Statement ins = db.prepare("INSERT INTO a VALUES (?1, ?2)");
  Statement moved = std::move(ins);
  for (int i = 0; i < 3; ++i) moved.bind(1, i * 1.5).bind(2, std::string_view("v")).run();
  auto st = db.prepare("SELECT sum(x) FROM a");
  ASSERT_TRUE(st.step());
  EXPECT_DOUBLE_EQ(st.column_double(0), 4.5);
}

TEST(Sqlite, UnwritableLocationNamesFile) {
  try {
    Database db("/nonexistent-dir/x.db");
    FAIL();
  } catch (const furrow::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.db"), std::string::npos);
  }
}

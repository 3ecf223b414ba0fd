// The raw journal: round trip, offsets and ranges, torn tails cut on reopen, damage in the
// middle left alone, write failures, and the example in docs/journal.md.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "daq/io_helpers.hpp"
#include "furrow/common/error.hpp"
#include "furrow/daq/journal.hpp"
#include "support/doc_blocks.hpp"
#include "support/temp_dir.hpp"

using namespace furrow;
using namespace furrow::daq;
using furrow::testing::random_bytes;
using furrow::testing::TempDir;

namespace {

struct Rec {
  std::int64_t t;
  std::vector<std::uint8_t> b;
};

std::vector<JournalRecord> read_all(const std::filesystem::path& p, std::uint64_t* end = nullptr,
                                    std::uint64_t from = 0, std::uint64_t to = UINT64_MAX) {
  std::vector<JournalRecord> out;
  JournalReader r(p);
  const auto e = r.for_each([&](const JournalRecord& rec) { out.push_back(rec); }, from, to);
  if (end) *end = e;
  return out;
}

std::vector<Rec> make_records(std::size_t n, std::uint64_t seed) {
  std::vector<Rec> v;
  std::mt19937_64 rng(seed);
  for (std::size_t i = 0; i < n; ++i)
    v.push_back({1'797'120'000'000'000 + static_cast<std::int64_t>(i) * 10'000 - 5,
                 random_bytes(i % 7 == 3 ? 0 : rng() % 300, seed + i)});
  return v;
}

std::vector<std::uint8_t> file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void append_raw(const std::filesystem::path& p, const std::vector<std::uint8_t>& b) {
  std::ofstream out(p, std::ios::binary | std::ios::app);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

std::vector<std::uint8_t> parse_hex_block(const std::string& text) {
  std::vector<std::uint8_t> out;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    line = line.substr(0, line.find('#'));
    std::istringstream tok(line);
    std::string h;
    while (tok >> h) out.push_back(static_cast<std::uint8_t>(std::stoul(h, nullptr, 16)));
  }
  return out;
}

}  // namespace

TEST(JournalCrc, CheckValue) {
  const std::string s = "123456789";
  EXPECT_EQ(journal_crc32({reinterpret_cast<const std::uint8_t*>(s.data()), s.size()}), 0xCBF43926u);
  // Continuing a CRC over pieces gives the CRC of the whole.
  const auto a = journal_crc32({reinterpret_cast<const std::uint8_t*>(s.data()), 4});
  EXPECT_EQ(journal_crc32({reinterpret_cast<const std::uint8_t*>(s.data()) + 4, 5}, a), 0xCBF43926u);
}

TEST(Journal, RoundTripWithOffsets) {
  TempDir dir;
  const auto path = dir.path() / "run.journal";
  const auto recs = make_records(200, 1);
  std::vector<std::uint64_t> offsets;
  {
    JournalWriter w(path);
    EXPECT_EQ(w.size(), kJournalHeaderSize);
    for (const auto& r : recs) {
      const auto before = w.size();
      offsets.push_back(w.append(r.t, r.b));
      EXPECT_EQ(offsets.back(), before);
      EXPECT_EQ(w.size(), before + kJournalRecordOverhead + r.b.size());
    }
    w.flush();
    EXPECT_EQ(std::filesystem::file_size(path), w.size());
  }
  EXPECT_TRUE(is_journal_file(path));
  std::uint64_t end = 0;
  const auto got = read_all(path, &end);
  ASSERT_EQ(got.size(), recs.size());
  for (std::size_t i = 0; i < recs.size(); ++i) {
    EXPECT_EQ(got[i].arrival_unix_us, recs[i].t);
    EXPECT_EQ(got[i].offset, offsets[i]);
    EXPECT_EQ(got[i].bytes, recs[i].b);
  }
  EXPECT_EQ(end, std::filesystem::file_size(path));
}

TEST(Journal, ReopenAppendsAfterExistingRecords) {
  TempDir dir;
  const auto path = dir.path() / "run.journal";
  const auto recs = make_records(20, 2);
  std::uint64_t mid = 0;
  {
    JournalWriter w(path);
    for (std::size_t i = 0; i < 10; ++i) w.append(recs[i].t, recs[i].b);
    mid = w.size();
  }
  {
    JournalWriter w(path);
    EXPECT_EQ(w.size(), mid);
    EXPECT_EQ(w.append(recs[10].t, recs[10].b), mid);
    for (std::size_t i = 11; i < 20; ++i) w.append(recs[i].t, recs[i].b);
  }
  const auto got = read_all(path);
  ASSERT_EQ(got.size(), 20u);
  for (std::size_t i = 0; i < 20; ++i) EXPECT_EQ(got[i].bytes, recs[i].b) << i;
}

TEST(Journal, RangesByOffset) {
  TempDir dir;
  const auto path = dir.path() / "run.journal";
  const auto recs = make_records(10, 3);
  std::vector<std::uint64_t> off;
  {
    JournalWriter w(path);
    for (const auto& r : recs) off.push_back(w.append(r.t, r.b));
  }
  std::uint64_t end = 0;
  auto got = read_all(path, &end, off[3], off[7]);
  ASSERT_EQ(got.size(), 4u);
  EXPECT_EQ(got.front().offset, off[3]);
  EXPECT_EQ(got.back().offset, off[6]);
  EXPECT_EQ(end, off[7]);  // where to continue
  // Continuing from the returned offset reads the rest.
  got = read_all(path, &end, end);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got.front().offset, off[7]);
  EXPECT_EQ(end, std::filesystem::file_size(path));
  // `to` inside a record still includes the record starting before it; from past the end: none.
  EXPECT_EQ(read_all(path, nullptr, 0, off[0] + 1).size(), 1u);
  got = read_all(path, &end, end);
  EXPECT_TRUE(got.empty());
  EXPECT_EQ(end, std::filesystem::file_size(path));
  // An empty journal reads nothing and returns the header size.
  JournalWriter(dir.path() / "empty.journal");
  EXPECT_TRUE(read_all(dir.path() / "empty.journal", &end).empty());
  EXPECT_EQ(end, kJournalHeaderSize);
}

TEST(Journal, TornTailIsIgnoredByReaderAndCutByWriter) {
  TempDir dir;
  const auto path = dir.path() / "run.journal";
  const auto recs = make_records(10, 4);
  std::vector<std::uint64_t> off;
  {
    JournalWriter w(path);
    for (const auto& r : recs) off.push_back(w.append(r.t, r.b));
  }
  ASSERT_GT(recs[9].b.size(), 5u);
  const auto full = std::filesystem::file_size(path);
  // Power lost in the middle of the last record.
  std::filesystem::resize_file(path, full - 5);
  std::uint64_t end = 0;
  EXPECT_EQ(read_all(path, &end).size(), 9u);
  EXPECT_EQ(end, off[9]);
  {
    JournalWriter w(path);  // cuts the torn record
    EXPECT_EQ(w.size(), off[9]);
    EXPECT_EQ(std::filesystem::file_size(path), off[9]);
    EXPECT_EQ(w.append(42, recs[0].b), off[9]);
  }
  auto got = read_all(path, &end);
  ASSERT_EQ(got.size(), 10u);
  EXPECT_EQ(got[9].arrival_unix_us, 42);
  EXPECT_EQ(got[9].bytes, recs[0].b);
  EXPECT_EQ(end, std::filesystem::file_size(path));

  // Zeros after the records (the size grew but the data never reached the disk), and a
  // record whose CRC does not match: both torn tails.
  const auto good = std::filesystem::file_size(path);
  append_raw(path, std::vector<std::uint8_t>(700, 0));
  EXPECT_EQ(read_all(path).size(), 10u);
  { JournalWriter w(path); EXPECT_EQ(w.size(), good); }
  {
    JournalWriter w(path);
    w.append(7, recs[1].b);
  }
  auto bytes = file_bytes(path);
  bytes[good + 13] ^= 0x01;  // a flipped bit in the new record
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(bytes.data()),
                                                                static_cast<std::streamsize>(bytes.size()));
  EXPECT_EQ(read_all(path, &end).size(), 10u);
  EXPECT_EQ(end, good);
  { JournalWriter w(path); EXPECT_EQ(w.size(), good); }
  // A header cut short by a crash at creation is rewritten.
  std::filesystem::resize_file(path, 5);
  { JournalWriter w(path); EXPECT_EQ(w.size(), kJournalHeaderSize); }
  EXPECT_TRUE(read_all(path).empty());
}

TEST(Journal, DamageInTheMiddleIsNotCut) {
  TempDir dir;
  const auto path = dir.path() / "run.journal";
  std::vector<std::uint64_t> off;
  {
    JournalWriter w(path);
    const auto chunk = random_bytes(4000, 5);
    for (int i = 0; i < 400; ++i) off.push_back(w.append(i, chunk));  // 1.6 MB
  }
  auto bytes = file_bytes(path);
  bytes[off[2] + 20] ^= 0x10;
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(bytes.data()),
                                                                static_cast<std::streamsize>(bytes.size()));
  std::uint64_t end = 0;
  EXPECT_EQ(read_all(path, &end).size(), 2u);  // stops at the damage
  EXPECT_EQ(end, off[2]);
  try {
    JournalWriter w(path);
    FAIL() << "opened a journal damaged in the middle";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("offset " + std::to_string(off[2])), std::string::npos) << e.what();
  }
  EXPECT_EQ(std::filesystem::file_size(path), bytes.size());  // nothing cut
}

TEST(Journal, ErrorsNameTheFile) {
  TempDir dir;
  const auto missing = dir.path() / "no-such.journal";
  try {
    JournalReader r(missing);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(missing.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
  }
  const auto text = dir.path() / "notes.txt";
  std::ofstream(text) << "not a journal at all, just some text\n";
  EXPECT_FALSE(is_journal_file(text));
  for (int writer = 0; writer < 2; ++writer) {
    try {
      if (writer) JournalWriter w(text); else JournalReader r(text);
      FAIL();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(text.string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("not a furrow journal"), std::string::npos) << e.what();
    }
  }
  const auto in_missing_dir = dir.path() / "no-dir" / "run.journal";
  try {
    JournalWriter w(in_missing_dir);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(in_missing_dir.string()), std::string::npos) << e.what();
  }
  // One writer at a time.
  const auto path = dir.path() / "run.journal";
  JournalWriter first(path);
  try {
    JournalWriter second(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("in use"), std::string::npos) << e.what();
  }
  if (::geteuid() != 0) {
    const auto ro = dir.path() / "ro.journal";
    { JournalWriter w(ro); }
    std::filesystem::permissions(ro, std::filesystem::perms::owner_read);
    try {
      JournalWriter w(ro);
      FAIL();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("Permission denied"), std::string::npos) << e.what();
    }
  }
}

TEST(Journal, FullDiskThrowsNamingTheFile) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  try {
    JournalWriter w("/dev/full");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/full"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No space left on device"), std::string::npos) << e.what();
  }
}

// A write failure in the middle of appending (the file size limit stands in for a full disk,
// which needs no root to arrange): Error naming the file, the file cut back to whole records,
// and appending carries on once there is room.
TEST(Journal, WriteFailureLeavesWholeRecords) {
  TempDir dir;
  const auto path = dir.path() / "run.journal";
  const auto chunk = random_bytes(1000, 6);
  std::signal(SIGXFSZ, SIG_IGN);
  rlimit old{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  JournalWriter w(path);
  for (int i = 0; i < 10; ++i) w.append(i, chunk);
  w.flush();
  const auto synced = w.size();
  rlimit lim = old;
  lim.rlim_cur = synced + 100'000 + 500;  // room for 98 more records and half of one
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &lim), 0);
  bool failed = false;
  try {
    for (int i = 0; i < 1000; ++i) w.append(100 + i, chunk);
    w.flush();
  } catch (const Error& e) {
    failed = true;
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("File too large"), std::string::npos) << e.what();
  }
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &old), 0);
  ASSERT_TRUE(failed);
  // Whatever is in the file now is whole records, and size() is its end.
  EXPECT_EQ(std::filesystem::file_size(path), w.size());
  std::uint64_t end = 0;
  auto got = read_all(path, &end);
  EXPECT_EQ(end, w.size());
  EXPECT_GE(got.size(), 10u);
  EXPECT_LE(got.size(), 10u + 98u);
  // Room again: the next records follow.
  const auto off = w.append(9999, chunk);
  EXPECT_EQ(off, end);
  w.flush();
  got = read_all(path, &end);
  EXPECT_EQ(got.back().arrival_unix_us, 9999);
  EXPECT_EQ(got.back().offset, off);
  EXPECT_EQ(end, std::filesystem::file_size(path));
}

TEST(Journal, DocExample) {
  const auto doc = parse_hex_block(furrow::testing::doc_block("docs/journal.md", "journal-example"));
  ASSERT_EQ(doc.size(), 71u);
  const std::vector<std::uint8_t> frame = {0xAA, 0x55, 0x01, 0x07, 0x00, 0x40, 0x42, 0x0F, 0x00, 0xB0, 0x04, 0x00,
                                           0x00, 0xE0, 0xFC, 0xFF, 0xFF, 0x5E, 0x01, 0x00, 0x00, 0x73, 0x19};
  TempDir dir;
  const auto path = dir.path() / "example.journal";
  {
    JournalWriter w(path);
    EXPECT_EQ(w.append(1'797'120'000'000'000, std::span(frame).first(10)), 16u);
    EXPECT_EQ(w.append(1'797'120'000'010'250, std::span(frame).subspan(10)), 42u);
  }
  EXPECT_EQ(file_bytes(path), doc);
  // And the doc's bytes read back as the two records.
  const auto docfile = dir.path() / "doc.journal";
  std::ofstream(docfile, std::ios::binary).write(reinterpret_cast<const char*>(doc.data()),
                                                 static_cast<std::streamsize>(doc.size()));
  std::uint64_t end = 0;
  const auto got = read_all(docfile, &end);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].offset, 16u);
  EXPECT_EQ(got[0].arrival_unix_us, 1'797'120'000'000'000);
  EXPECT_EQ(got[1].offset, 42u);
  EXPECT_EQ(got[1].arrival_unix_us, 1'797'120'000'010'250);
  std::vector<std::uint8_t> joined = got[0].bytes;
  joined.insert(joined.end(), got[1].bytes.begin(), got[1].bytes.end());
  EXPECT_EQ(joined, frame);
  EXPECT_EQ(end, 71u);
}

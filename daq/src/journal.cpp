// The raw journal (docs/journal.md): a 16-byte header, then records of
// [i64 arrival_unix_us][u32 length][bytes][u32 CRC-32 of the 12 header bytes and the bytes],
// all little-endian.
#include "furrow/daq/journal.hpp"

#include <fcntl.h>
#include <stdio_ext.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>

#include "furrow/common/error.hpp"

namespace furrow::daq {
namespace {

constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'F', 'R', 'J', '\r', '\n', 0x1A, '\n'};
constexpr std::uint32_t kVersion = 1;
// A damaged record with more than this after it, some of it whole records, is not a torn tail.
constexpr std::uint64_t kMaxTornTail = 1u << 20;

std::array<std::uint8_t, kJournalHeaderSize> header_bytes() {
  std::array<std::uint8_t, kJournalHeaderSize> h{};
  std::copy(kMagic.begin(), kMagic.end(), h.begin());
  h[8] = kVersion & 0xFF;
  return h;
}

void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_i64(std::uint8_t* p, std::int64_t s) {
  const auto v = static_cast<std::uint64_t>(s);
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
std::int64_t get_i64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return static_cast<std::int64_t>(v);
}

const std::array<std::uint32_t, 256>& crc_table() {
  static const auto t = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  return t;
}

std::string errtext(int e) { return std::strerror(e); }

// Checks a header; returns an empty string or what is wrong with it.
std::string header_problem(const std::uint8_t* h, std::size_t n) {
  if (n < kJournalHeaderSize || !std::equal(kMagic.begin(), kMagic.end(), h)) return "not a furrow journal (bad magic)";
  const std::uint32_t version = get_u32(h + 8);
  if (version != kVersion)
    return "journal format version " + std::to_string(version) + " is not supported (this build reads version " +
           std::to_string(kVersion) + ")";
  if (get_u32(h + 12) != 0) return "journal header: reserved field is not zero";
  return {};
}

// Reads records from a descriptor through a read-ahead window (pread, so the descriptor's
// position is left alone). read_at() returns 0 at a torn or damaged record; throws on a read
// error.
class RecordScanner {
 public:
  RecordScanner(int fd, const std::filesystem::path& path) : fd_(fd), path_(path) {}

  // Reads the record at `off` into rec (if given); returns its end offset or 0 if there is
  // no whole, valid record there (file size `size`).
  std::uint64_t read_at(std::uint64_t off, std::uint64_t size, JournalRecord* rec) {
    if (size < off + kJournalRecordOverhead) return 0;
    const std::uint8_t* p = fetch(off, 12);
    if (!p) return 0;
    std::uint8_t h[12];
    std::copy(p, p + 12, h);
    const std::uint32_t len = get_u32(h + 8);
    if (len > kJournalMaxRecord || size - off - kJournalRecordOverhead < len) return 0;
    const std::uint8_t* body = fetch(off + 12, len + 4);
    if (!body) return 0;
    std::uint32_t crc = journal_crc32(std::span<const std::uint8_t>(h, 12));
    crc = journal_crc32(std::span<const std::uint8_t>(body, len), crc);
    if (crc != get_u32(body + len)) return 0;
    if (rec) {
      rec->arrival_unix_us = get_i64(h);
      rec->offset = off;
      rec->bytes.assign(body, body + len);
    }
    return off + kJournalRecordOverhead + len;
  }

  // End of the run of whole records starting at `off`.
  std::uint64_t valid_end(std::uint64_t off, std::uint64_t size) {
    while (const auto next = read_at(off, size, nullptr)) off = next;
    return off;
  }

  // Is there any whole record starting in (off, size)? (byte-by-byte resync)
  bool any_record_after(std::uint64_t off, std::uint64_t size) {
    for (std::uint64_t p = off + 1; p + kJournalRecordOverhead <= size; ++p)
      if (read_at(p, size, nullptr)) return true;
    return false;
  }

 private:
  static constexpr std::size_t kWindow = 256 * 1024;

  // The n bytes at `off`, or nullptr if the file ends first. Valid until the next fetch.
  const std::uint8_t* fetch(std::uint64_t off, std::size_t n) {
    if (off >= win_off_ && off + n <= win_off_ + win_len_) return win_.data() + (off - win_off_);
    win_.resize(std::max(n, kWindow));
    win_off_ = off;
    win_len_ = 0;
    while (win_len_ < win_.size()) {
      const ssize_t r = ::pread(fd_, win_.data() + win_len_, win_.size() - win_len_, static_cast<off_t>(off + win_len_));
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) throw Error(path_.string() + ": cannot read journal: " + errtext(errno));
      if (r == 0) break;
      win_len_ += static_cast<std::size_t>(r);
    }
    return win_len_ >= n ? win_.data() : nullptr;
  }

  int fd_;
  const std::filesystem::path& path_;
  std::vector<std::uint8_t> win_;
  std::uint64_t win_off_ = 0;
  std::size_t win_len_ = 0;
};

bool write_all(int fd, const std::uint8_t* p, std::size_t n, std::uint64_t off) {
  while (n > 0) {
    const ssize_t r = ::pwrite(fd, p, n, static_cast<off_t>(off));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= static_cast<std::size_t>(r);
    off += static_cast<std::uint64_t>(r);
  }
  return true;
}

struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

std::uint32_t journal_crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc) {
  const auto& t = crc_table();
  std::uint32_t c = ~crc;
  for (const std::uint8_t b : bytes) c = t[(c ^ b) & 0xFF] ^ (c >> 8);
  return ~c;
}

bool is_journal_file(const std::filesystem::path& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return false;
  std::array<std::uint8_t, 8> m{};
  const bool ok = std::fread(m.data(), 1, m.size(), f) == m.size() && m == kMagic;
  std::fclose(f);
  return ok;
}

JournalWriter::JournalWriter(const std::filesystem::path& path) : path_(path) {
  const std::string name = path.string();
  Fd fd{::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644)};
  if (fd.fd < 0) throw Error(name + ": cannot open journal for writing: " + errtext(errno));
  if (::flock(fd.fd, LOCK_EX | LOCK_NB) != 0)
    throw Error(name + ": journal is in use by another writer (" + errtext(errno) + ")");
  struct stat st{};
  if (::fstat(fd.fd, &st) != 0) throw Error(name + ": cannot stat journal: " + errtext(errno));
  auto size = static_cast<std::uint64_t>(st.st_size);
  const auto hdr = header_bytes();
  if (size < kJournalHeaderSize) {
    // New, or created by a writer that crashed before its header reached the disk.
    std::uint8_t have[kJournalHeaderSize]{};
    const ssize_t r = size ? ::pread(fd.fd, have, size, 0) : 0;
    if (r < 0 || static_cast<std::uint64_t>(r) != size || !std::equal(have, have + size, hdr.begin()))
      throw Error(name + ": not a furrow journal (bad magic)");
    if ((size > 0 && ::ftruncate(fd.fd, 0) != 0) || !write_all(fd.fd, hdr.data(), hdr.size(), 0) ||
        ::fdatasync(fd.fd) != 0)
      throw Error(name + ": cannot write journal header: " + errtext(errno));
    // Make the new directory entry durable too.
    const auto dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
    if (const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dfd >= 0) {
      ::fsync(dfd);
      ::close(dfd);
    }
    size = kJournalHeaderSize;
  } else {
    std::uint8_t have[kJournalHeaderSize];
    if (::pread(fd.fd, have, sizeof have, 0) != static_cast<ssize_t>(sizeof have))
      throw Error(name + ": cannot read journal header: " + errtext(errno));
    if (const auto p = header_problem(have, sizeof have); !p.empty()) throw Error(name + ": " + p);
    RecordScanner scan(fd.fd, path_);
    const std::uint64_t end = scan.valid_end(kJournalHeaderSize, size);
    if (end < size) {
      if (size - end > kMaxTornTail && scan.any_record_after(end, size))
        throw Error(name + ": damaged record at offset " + std::to_string(end) + " followed by " +
                    std::to_string(size - end) +
                    " bytes holding whole records; not a torn tail, so nothing is cut and nothing appended "
                    "(the records before it read fine; move the file aside to record)");
      if (::ftruncate(fd.fd, static_cast<off_t>(end)) != 0 || ::fdatasync(fd.fd) != 0)
        throw Error(name + ": cannot cut the torn tail at offset " + std::to_string(end) + ": " + errtext(errno));
      size = end;
    }
  }
  f_ = ::fdopen(fd.fd, "r+b");
  if (!f_) throw Error(name + ": cannot open journal stream: " + errtext(errno));
  fd.fd = -1;  // owned by f_ now
  std::setvbuf(f_, nullptr, _IOFBF, 64 * 1024);
  if (std::fseek(f_, static_cast<long>(size), SEEK_SET) != 0) {
    const int e = errno;
    std::fclose(f_);
    f_ = nullptr;
    throw Error(name + ": cannot seek journal: " + errtext(e));
  }
  size_ = synced_ = size;
}

JournalWriter::~JournalWriter() {
  if (!f_) return;
  if (std::fflush(f_) == 0) ::fdatasync(fileno(f_));
  std::fclose(f_);
}

void JournalWriter::write_failed(int err, const char* what) {
  // Drop what stdio still holds and cut the file back to the records that are whole on disk,
  // so the next append follows a whole record.
  const int fd = fileno(f_);
  __fpurge(f_);
  std::clearerr(f_);
  std::uint64_t good = synced_;
  struct stat st{};
  if (::fstat(fd, &st) == 0) {
    try {
      RecordScanner scan(fd, path_);
      good = scan.valid_end(synced_, std::min<std::uint64_t>(static_cast<std::uint64_t>(st.st_size), size_));
    } catch (const Error&) {
    }
  }
  if (::ftruncate(fd, static_cast<off_t>(good)) != 0) { /* the next append will fail and retry */ }
  std::fseek(f_, static_cast<long>(good), SEEK_SET);
  // What was appended but is not whole in the file any more.
  std::uint64_t records = 0, bytes = 0;
  std::vector<Unsynced> kept;
  for (const auto& u : unsynced_) {
    if (u.offset >= good) {
      ++records;
      bytes += u.payload;
    } else {
      kept.push_back(u);
    }
  }
  unsynced_ = std::move(kept);
  const bool lost = good < size_;
  size_ = good;
  throw JournalWriteError(path_.string() + ": cannot " + what + " journal: " + errtext(err) +
                              (lost ? "; " + std::to_string(records) + " records from offset " + std::to_string(good) +
                                          " on were not written"
                                    : ""),
                          good, records, bytes);
}

std::uint64_t JournalWriter::append(std::int64_t arrival_unix_us, std::span<const std::uint8_t> bytes) {
  if (bytes.size() > kJournalMaxRecord)
    throw JournalWriteError(path_.string() + ": chunk of " + std::to_string(bytes.size()) +
                                " bytes is longer than a journal record holds (" + std::to_string(kJournalMaxRecord) + ")",
                            size_, 1, bytes.size());
  std::uint8_t h[12], c[4];
  put_i64(h, arrival_unix_us);
  put_u32(h + 8, static_cast<std::uint32_t>(bytes.size()));
  put_u32(c, journal_crc32(bytes, journal_crc32(std::span<const std::uint8_t>(h, 12))));
  const std::uint64_t off = size_;
  unsynced_.push_back({off, bytes.size()});
  size_ = off + kJournalRecordOverhead + bytes.size();  // a failure below counts this record as lost too
  errno = 0;
  if (std::fwrite(h, 1, 12, f_) != 12 || (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), f_) != bytes.size()) ||
      std::fwrite(c, 1, 4, f_) != 4)
    write_failed(errno ? errno : EIO, "append to");
  return off;
}

void JournalWriter::flush() {
  errno = 0;
  if (std::fflush(f_) != 0) write_failed(errno ? errno : EIO, "write");
  if (::fdatasync(fileno(f_)) != 0) write_failed(errno, "sync");
  synced_ = size_;
  unsynced_.clear();
}

JournalReader::JournalReader(const std::filesystem::path& path) : path_(path) {
  Fd fd{::open(path.c_str(), O_RDONLY | O_CLOEXEC)};
  if (fd.fd < 0) throw Error(path.string() + ": cannot open journal: " + errtext(errno));
  std::uint8_t h[kJournalHeaderSize];
  const ssize_t r = ::pread(fd.fd, h, sizeof h, 0);
  if (r < 0) throw Error(path.string() + ": cannot read journal: " + errtext(errno));
  if (const auto p = header_problem(h, static_cast<std::size_t>(r)); !p.empty()) throw Error(path.string() + ": " + p);
}

std::uint64_t JournalReader::for_each(const std::function<void(const JournalRecord&)>& fn, std::uint64_t from,
                                      std::uint64_t to) {
  Fd fd{::open(path_.c_str(), O_RDONLY | O_CLOEXEC)};
  if (fd.fd < 0) throw Error(path_.string() + ": cannot open journal: " + errtext(errno));
  struct stat st{};
  if (::fstat(fd.fd, &st) != 0) throw Error(path_.string() + ": cannot stat journal: " + errtext(errno));
  const auto size = static_cast<std::uint64_t>(st.st_size);
  RecordScanner scan(fd.fd, path_);
  JournalRecord rec;
  std::uint64_t off = std::max(from, kJournalHeaderSize);
  while (off < to) {
    const std::uint64_t next = scan.read_at(off, size, &rec);
    if (!next) break;
    fn(rec);
    off = next;
  }
  return off;
}

}  // namespace furrow::daq

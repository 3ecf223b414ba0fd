#pragma once
// A thin RAII layer over the HDF5 C API: files, groups, whole-array datasets and scalar
// attributes. Every failure is a furrow::Error naming the file and the object.
#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "furrow/common/error.hpp"

namespace furrow::h5 {

// Owns one hid_t and closes it with the matching H5*close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(Handle&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) { reset(); id_ = o.id_; closer_ = o.closer_; o.id_ = H5I_INVALID_HID; }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { reset(); }
  hid_t get() const { return id_; }
  explicit operator bool() const { return id_ >= 0; }
  void reset() {
    if (id_ >= 0 && closer_) closer_(id_);
    id_ = H5I_INVALID_HID;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// A group (or the file's root group) that datasets and attributes are written into.
class Group {
 public:
  Group(Handle h, std::string where) : h_(std::move(h)), where_(std::move(where)) {}
  hid_t id() const { return h_.get(); }
  const std::string& where() const { return where_; }

  Group create_group(const std::string& name) const;
  Group open_group(const std::string& name) const;
  bool exists(const std::string& name) const;

  // Datasets: data is row-major with the given dims (product of dims == data.size()).
  void write(const std::string& name, const std::vector<double>& data,
             std::vector<hsize_t> dims = {}) const;
  void write(const std::string& name, const std::vector<std::int64_t>& data,
             std::vector<hsize_t> dims = {}) const;
  void write(const std::string& name, const std::vector<std::int32_t>& data,
             std::vector<hsize_t> dims = {}) const;
  void write(const std::string& name, const std::vector<std::uint8_t>& data,
             std::vector<hsize_t> dims = {}) const;
  std::vector<double> read_doubles(const std::string& name) const;
  std::vector<std::int64_t> read_int64(const std::string& name) const;
  std::vector<std::int32_t> read_int32(const std::string& name) const;
  std::vector<std::uint8_t> read_uint8(const std::string& name) const;
  std::vector<hsize_t> dims(const std::string& name) const;

  void set_attr(const std::string& name, double v) const;
  void set_attr(const std::string& name, std::int64_t v) const;
  void set_attr(const std::string& name, const std::string& v) const;
  double attr_double(const std::string& name) const;
  std::int64_t attr_int(const std::string& name) const;
  std::string attr_string(const std::string& name) const;
  bool has_attr(const std::string& name) const;
  // The "units" attribute of a dataset of this group: SI text as UDUNITS writes it ("N", "s",
  // "m", "m s-1", "kPa"), "1" for counts, strains and ratios (docs/export-format.md).
  void set_units(const std::string& dataset, const std::string& units) const;
  std::string units(const std::string& dataset) const;
  // Several at once: {{"time_s", "s"}, {"draft_n", "N"}}.
  void set_units(std::initializer_list<std::pair<const char*, const char*>> dataset_units) const {
    for (const auto& [d, u] : dataset_units) set_units(d, u);
  }

  // Text for readers elsewhere (h5py reads it as str, not bytes): variable-length UTF-8. Only
  // written: furrow's own readers take fixed-length text, whose size is known before a read.
  void set_text(const std::string& name, const std::string& v) const;
  void set_text_units(const std::string& dataset, const std::string& units) const;
  void set_text_units(std::initializer_list<std::pair<const char*, const char*>> dataset_units) const {
    for (const auto& [d, u] : dataset_units) set_text_units(d, u);
  }
  // A one-dimensional dataset of such text (no rows: an empty dataset).
  void write_texts(const std::string& name, const std::vector<std::string>& rows) const;

 private:
  Handle h_;
  std::string where_;
};

// What a file that came from elsewhere may hold before anything in it is read. Opening a file
// for reading checks it whole against these (check_structure): HDF5 can make a read fetch
// another file's bytes (external storage, external links, virtual datasets), and a few bytes
// can declare arrays of any size, so neither is left to the caller to think of.
struct ReadLimits {
  std::uint64_t max_total_bytes = 0;    // all datasets and attributes together; 0: the memory budget
  std::uint64_t max_object_bytes = 0;   // any one dataset or attribute; 0: a quarter of the budget
  std::uint64_t max_objects = 100000;   // links, datasets, groups and attributes counted
};

// Throws furrow::Error naming the file and the object unless every link in the file is a hard
// link, no dataset keeps its data outside the file (external storage) or in other datasets
// (a virtual layout), and every dataset's and attribute's declared size (elements x element
// size) is within `limits`. Reads no data.
void check_structure(hid_t file, const std::string& path, const ReadLimits& limits = {});

class File {
 public:
  enum class Mode { create_truncate, read_only, read_write };
  // A file opened to read must be a regular file (not a FIFO or a device) and pass
  // check_structure.
  File(const std::filesystem::path& path, Mode mode, const ReadLimits& limits = {});
  Group root() const;
  hid_t id() const { return h_.get(); }
  const std::string& path() const { return path_; }
  void flush() const;

 private:
  Handle h_;
  std::string path_;
};

}  // namespace furrow::h5

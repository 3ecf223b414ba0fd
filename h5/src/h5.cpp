#include "furrow/h5/h5.hpp"

#include <sys/stat.h>

#include <numeric>

#include "furrow/common/budget.hpp"

namespace furrow::h5 {
namespace {

// HDF5 prints its own error stack by default; we report through exceptions instead. In its
// thread-safe build (Debian's) the setting is each thread's own, so every thread that opens a
// file turns it off for itself (the replicas of a pass run side by side in threads of their own).
struct SilenceHdf5 {
  SilenceHdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }
};
const SilenceHdf5 silence_once;
void silence_this_thread() { thread_local const SilenceHdf5 silenced; }

template <class T> hid_t native_type();
template <> hid_t native_type<double>() { return H5T_NATIVE_DOUBLE; }
template <> hid_t native_type<std::int64_t>() { return H5T_NATIVE_INT64; }
template <> hid_t native_type<std::int32_t>() { return H5T_NATIVE_INT32; }
template <> hid_t native_type<std::uint8_t>() { return H5T_NATIVE_UINT8; }

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw Error(where + ": HDF5: " + what);
}

template <class T>
void write_dataset(const Group& g, const std::string& name, const std::vector<T>& data,
                   std::vector<hsize_t> dims) {
  if (dims.empty()) dims = {static_cast<hsize_t>(data.size())};
  const hsize_t n = std::accumulate(dims.begin(), dims.end(), hsize_t{1}, std::multiplies<>());
  if (n != data.size()) fail(g.where() + "/" + name, "dims do not match data size");
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Handle plist(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  // Chunked + deflate keeps long sample series small; tiny datasets stay contiguous.
  if (n >= 4096) {
    std::vector<hsize_t> chunk = dims;
    chunk[0] = std::min<hsize_t>(dims[0], 65536 / std::max<hsize_t>(1, n / dims[0]) + 1);
    H5Pset_chunk(plist.get(), static_cast<int>(chunk.size()), chunk.data());
    H5Pset_deflate(plist.get(), 4);
  }
  Handle ds(H5Dcreate2(g.id(), name.c_str(), native_type<T>(), space.get(), H5P_DEFAULT,
                       plist.get(), H5P_DEFAULT),
            H5Dclose);
  if (!ds) fail(g.where() + "/" + name, "cannot create dataset");
  if (n > 0 &&
      H5Dwrite(ds.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0)
    fail(g.where() + "/" + name, "write failed");
}

const char* link_kind(H5L_type_t t) {
  switch (t) {
    case H5L_TYPE_SOFT: return "a soft link";
    case H5L_TYPE_EXTERNAL: return "an external link (to another file)";
    case H5L_TYPE_HARD: return "a hard link";
    default: return "a user-defined link";
  }
}

// Why a dataset's data would not come from this file's own bytes, or "" when it does.
std::string foreign_storage(hid_t dataset) {
  Handle dcpl(H5Dget_create_plist(dataset), H5Pclose);
  if (!dcpl) return "its creation properties cannot be read";
  if (H5Pget_layout(dcpl.get()) == H5D_VIRTUAL) return "a virtual dataset (its data is other datasets')";
  if (H5Pget_external_count(dcpl.get()) > 0) return "external storage (its data is in other files)";
  return "";
}

// Elements x element size of a dataset's or attribute's declared extent; variable-length
// types are refused (their real size is not declared anywhere; furrow writes them only in run
// exports, for h5py, and reads none back).
double declared_bytes(hid_t space, hid_t type, const std::string& where) {
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  if (n < 0) fail(where, "cannot read its extent");
  if (H5Tis_variable_str(type) > 0 || H5Tdetect_class(type, H5T_VLEN) > 0)
    fail(where, "variable-length data is not read");
  return double(n) * double(H5Tget_size(type));
}

// A dataset of `g` by name, through a hard link only, with its data in this file.
Handle open_own_dataset(const Group& g, const std::string& name) {
  const std::string where = g.where() + "/" + name;
  H5L_info_t info;
  if (H5Lget_info(g.id(), name.c_str(), &info, H5P_DEFAULT) < 0) fail(where, "no such dataset");
  if (info.type != H5L_TYPE_HARD) fail(where, std::string("is ") + link_kind(info.type) + "; only hard links are read");
  Handle ds(H5Dopen2(g.id(), name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds) fail(where, "no such dataset");
  if (const std::string why = foreign_storage(ds.get()); !why.empty()) fail(where, "is " + why + "; not read");
  return ds;
}

template <class T>
std::vector<T> read_dataset(const Group& g, const std::string& name) {
  Handle ds = open_own_dataset(g, name);
  Handle space(H5Dget_space(ds.get()), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) fail(g.where() + "/" + name, "cannot read its extent");
  check_allocation(g.where() + "/" + name, "values", double(n), double(sizeof(T)));
  std::vector<T> out(static_cast<std::size_t>(n));
  if (n > 0 &&
      H5Dread(ds.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    fail(g.where() + "/" + name, "read failed");
  return out;
}

template <class T>
void write_attr(const Group& g, const std::string& name, const T& v) {
  if (H5Aexists(g.id(), name.c_str()) > 0) H5Adelete(g.id(), name.c_str());
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a(H5Acreate2(g.id(), name.c_str(), native_type<T>(), space.get(), H5P_DEFAULT,
                      H5P_DEFAULT),
           H5Aclose);
  if (!a || H5Awrite(a.get(), native_type<T>(), &v) < 0)
    fail(g.where() + "@" + name, "cannot write attribute");
}

// An attribute read into one value must hold one value: H5Aread writes its whole extent.
void check_single_value(hid_t attr, const std::string& where) {
  Handle space(H5Aget_space(attr), H5Sclose);
  if (H5Sget_simple_extent_npoints(space.get()) != 1) fail(where, "holds more than one value");
}

template <class T>
T read_attr(const Group& g, const std::string& name) {
  Handle a(H5Aopen(g.id(), name.c_str(), H5P_DEFAULT), H5Aclose);
  if (!a) fail(g.where() + "@" + name, "no such attribute");
  check_single_value(a.get(), g.where() + "@" + name);
  T v{};
  if (H5Aread(a.get(), native_type<T>(), &v) < 0) fail(g.where() + "@" + name, "read failed");
  return v;
}

// The walk of check_structure: what it has counted, and the first thing found wrong.
struct StructureWalk {
  const std::string& path;
  ReadLimits limits;
  std::uint64_t objects = 0;
  double total_bytes = 0;
  std::string error;

  bool count_object(const std::string& where) {
    if (++objects <= limits.max_objects) return true;
    error = path + ":" + where + ": more than " + std::to_string(limits.max_objects) + " objects and attributes";
    return false;
  }
  bool add_bytes(double bytes, const std::string& where) {
    total_bytes += bytes;
    if (bytes > double(limits.max_object_bytes)) {
      error = path + ":" + where + ": declares " + format_bytes(bytes) + ", more than the " +
              format_bytes(double(limits.max_object_bytes)) + " one object may hold";
      return false;
    }
    if (total_bytes > double(limits.max_total_bytes)) {
      error = path + ":" + where + ": the file declares more than " + format_bytes(double(limits.max_total_bytes)) +
              " of data in all";
      return false;
    }
    return true;
  }
};

herr_t check_attribute(hid_t obj, const char* name, const H5A_info_t*, void* data) {
  auto& w = *static_cast<StructureWalk*>(data);
  std::string where;
  {
    char objname[512] = "";
    H5Iget_name(obj, objname, sizeof objname);
    where = std::string(objname) + "@" + name;
  }
  if (!w.count_object(where)) return -1;
  Handle a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  if (!a) return w.error = w.path + ":" + where + ": cannot open the attribute", -1;
  Handle space(H5Aget_space(a.get()), H5Sclose), type(H5Aget_type(a.get()), H5Tclose);
  try {
    if (!w.add_bytes(declared_bytes(space.get(), type.get(), w.path + ":" + where), where)) return -1;
  } catch (const Error& e) {
    return w.error = e.what(), -1;
  }
  return 0;
}

herr_t check_link(hid_t group, const char* name, const H5L_info_t* info, void* data) {
  auto& w = *static_cast<StructureWalk*>(data);
  const std::string where = std::string("/") + name;
  if (!w.count_object(where)) return -1;
  if (info->type != H5L_TYPE_HARD) {
    w.error = w.path + ":" + where + ": is " + link_kind(info->type) + "; only hard links are read";
    return -1;
  }
  Handle obj(H5Oopen(group, name, H5P_DEFAULT), H5Oclose);
  if (!obj) return w.error = w.path + ":" + where + ": cannot open the object", -1;
  if (H5Iget_type(obj.get()) == H5I_DATASET) {
    if (const std::string why = foreign_storage(obj.get()); !why.empty())
      return w.error = w.path + ":" + where + ": is " + why + "; not read", -1;
    Handle space(H5Dget_space(obj.get()), H5Sclose), type(H5Dget_type(obj.get()), H5Tclose);
    try {
      if (!w.add_bytes(declared_bytes(space.get(), type.get(), w.path + ":" + where), where)) return -1;
    } catch (const Error& e) {
      return w.error = e.what(), -1;
    }
  }
  hsize_t at = 0;
  if (H5Aiterate2(obj.get(), H5_INDEX_NAME, H5_ITER_NATIVE, &at, check_attribute, &w) < 0) {
    if (w.error.empty()) w.error = w.path + ":" + where + ": cannot read its attributes";
    return -1;
  }
  return 0;
}

}  // namespace

void check_structure(hid_t file, const std::string& path, const ReadLimits& given) {
  ReadLimits limits = given;
  const auto budget = memory_budget_bytes();
  if (!limits.max_total_bytes) limits.max_total_bytes = budget;
  if (!limits.max_object_bytes) limits.max_object_bytes = budget / 4;
  StructureWalk w{path, limits};
  Handle root(H5Gopen2(file, "/", H5P_DEFAULT), H5Gclose);
  if (!root) fail(path, "cannot open root group");
  hsize_t at = 0;
  if (H5Aiterate2(root.get(), H5_INDEX_NAME, H5_ITER_NATIVE, &at, check_attribute, &w) < 0 ||
      H5Lvisit(root.get(), H5_INDEX_NAME, H5_ITER_NATIVE, check_link, &w) < 0)
    throw Error(w.error.empty() ? path + ": HDF5: cannot walk the file's objects" : w.error);
}

File::File(const std::filesystem::path& path, Mode mode, const ReadLimits& limits) : path_(path.string()) {
  silence_this_thread();
  hid_t id = H5I_INVALID_HID;
  if (mode != Mode::create_truncate) {
    // HDF5 would block on a FIFO until a writer comes, and read a device for ever.
    struct stat st {};
    if (::stat(path_.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) fail(path_, "not a regular file");
  }
  switch (mode) {
    case Mode::create_truncate:
      id = H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
      break;
    case Mode::read_only: id = H5Fopen(path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT); break;
    case Mode::read_write: id = H5Fopen(path_.c_str(), H5F_ACC_RDWR, H5P_DEFAULT); break;
  }
  if (id < 0) fail(path_, mode == Mode::create_truncate ? "cannot create file" : "cannot open file");
  h_ = Handle(id, H5Fclose);
  if (mode != Mode::create_truncate) check_structure(h_.get(), path_, limits);
}

Group File::root() const {
  hid_t id = H5Gopen2(h_.get(), "/", H5P_DEFAULT);
  if (id < 0) fail(path_, "cannot open root group");
  return Group(Handle(id, H5Gclose), path_ + ":/");
}

void File::flush() const { H5Fflush(h_.get(), H5F_SCOPE_GLOBAL); }

Group Group::create_group(const std::string& name) const {
  hid_t id = H5Gcreate2(h_.get(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (id < 0) fail(where_ + name, "cannot create group");
  return Group(Handle(id, H5Gclose), where_ + name + "/");
}

Group Group::open_group(const std::string& name) const {
  hid_t id = H5Gopen2(h_.get(), name.c_str(), H5P_DEFAULT);
  if (id < 0) fail(where_ + name, "no such group");
  return Group(Handle(id, H5Gclose), where_ + name + "/");
}

bool Group::exists(const std::string& name) const {
  return H5Lexists(h_.get(), name.c_str(), H5P_DEFAULT) > 0;
}

void Group::write(const std::string& n, const std::vector<double>& d, std::vector<hsize_t> dims) const {
  write_dataset(*this, n, d, std::move(dims));
}
void Group::write(const std::string& n, const std::vector<std::int64_t>& d, std::vector<hsize_t> dims) const {
  write_dataset(*this, n, d, std::move(dims));
}
void Group::write(const std::string& n, const std::vector<std::int32_t>& d, std::vector<hsize_t> dims) const {
  write_dataset(*this, n, d, std::move(dims));
}
void Group::write(const std::string& n, const std::vector<std::uint8_t>& d, std::vector<hsize_t> dims) const {
  write_dataset(*this, n, d, std::move(dims));
}
std::vector<double> Group::read_doubles(const std::string& n) const { return read_dataset<double>(*this, n); }
std::vector<std::int64_t> Group::read_int64(const std::string& n) const { return read_dataset<std::int64_t>(*this, n); }
std::vector<std::int32_t> Group::read_int32(const std::string& n) const { return read_dataset<std::int32_t>(*this, n); }
std::vector<std::uint8_t> Group::read_uint8(const std::string& n) const { return read_dataset<std::uint8_t>(*this, n); }

std::vector<hsize_t> Group::dims(const std::string& name) const {
  Handle ds = open_own_dataset(*this, name);
  Handle space(H5Dget_space(ds.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> d(static_cast<std::size_t>(std::max(rank, 0)));
  H5Sget_simple_extent_dims(space.get(), d.data(), nullptr);
  return d;
}

void Group::set_attr(const std::string& n, double v) const { write_attr(*this, n, v); }
void Group::set_attr(const std::string& n, std::int64_t v) const { write_attr(*this, n, v); }
namespace {

void write_string_attr(hid_t obj, const std::string& where, const std::string& name, const std::string& v) {
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), std::max<std::size_t>(1, v.size()));
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a(H5Acreate2(obj, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  std::string padded = v.empty() ? std::string(1, '\0') : v;
  if (!a || H5Awrite(a.get(), type.get(), padded.data()) < 0) fail(where + "@" + name, "cannot write attribute");
}

Handle variable_utf8() {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  return type;
}

void write_text_attr(hid_t obj, const std::string& where, const std::string& name, const std::string& v) {
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  const Handle type = variable_utf8();
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a(H5Acreate2(obj, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const char* text = v.c_str();
  if (!a || H5Awrite(a.get(), type.get(), &text) < 0) fail(where + "@" + name, "cannot write attribute");
}

std::string read_string_attr(hid_t obj, const std::string& where, const std::string& name) {
  Handle a(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
  if (!a) fail(where + "@" + name, "no such attribute");
  Handle type(H5Aget_type(a.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING) fail(where + "@" + name, "is not text");
  if (H5Tis_variable_str(type.get()) > 0) fail(where + "@" + name, "variable-length strings are not supported");
  check_single_value(a.get(), where + "@" + name);
  const std::size_t size = H5Tget_size(type.get());
  check_allocation(where + "@" + name, "characters", double(size), 1);
  std::string s(size, '\0');
  // Read in the file's own string type: converting between character sets is refused.
  if (H5Aread(a.get(), type.get(), s.data()) < 0) fail(where + "@" + name, "read failed");
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

}  // namespace

void Group::set_attr(const std::string& name, const std::string& v) const { write_string_attr(h_.get(), where_, name, v); }

void Group::set_units(const std::string& dataset, const std::string& units) const {
  Handle ds(H5Dopen2(h_.get(), dataset.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds) fail(where_ + dataset, "no such dataset");
  write_string_attr(ds.get(), where_ + dataset, "units", units);
}

void Group::set_text(const std::string& name, const std::string& v) const { write_text_attr(h_.get(), where_, name, v); }

void Group::set_text_units(const std::string& dataset, const std::string& units) const {
  Handle ds(H5Dopen2(h_.get(), dataset.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds) fail(where_ + dataset, "no such dataset");
  write_text_attr(ds.get(), where_ + dataset, "units", units);
}

void Group::write_texts(const std::string& name, const std::vector<std::string>& rows) const {
  const Handle type = variable_utf8();
  const hsize_t n = rows.size();
  Handle space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Handle ds(H5Dcreate2(h_.get(), name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  if (!ds) fail(where_ + name, "cannot create dataset");
  std::vector<const char*> ptrs;
  ptrs.reserve(rows.size());
  for (const auto& r : rows) ptrs.push_back(r.c_str());
  if (n > 0 && H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()) < 0)
    fail(where_ + name, "cannot write dataset");
}

std::string Group::units(const std::string& dataset) const {
  Handle ds(H5Dopen2(h_.get(), dataset.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds) fail(where_ + dataset, "no such dataset");
  return read_string_attr(ds.get(), where_ + dataset, "units");
}

double Group::attr_double(const std::string& n) const { return read_attr<double>(*this, n); }
std::int64_t Group::attr_int(const std::string& n) const { return read_attr<std::int64_t>(*this, n); }
std::string Group::attr_string(const std::string& name) const { return read_string_attr(h_.get(), where_, name); }
bool Group::has_attr(const std::string& name) const { return H5Aexists(h_.get(), name.c_str()) > 0; }

}  // namespace furrow::h5

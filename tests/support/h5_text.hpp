#pragma once
// The text of a run export as h5py sees it, read through the HDF5 C library: variable-length
// UTF-8 (h5py: str), or a test failure. furrow's own h5::File refuses variable-length data in a
// file it reads, so an export is opened with open_export().
#include <gtest/gtest.h>
#include <hdf5.h>

#include <string>
#include <vector>

#include "furrow/h5/h5.hpp"

namespace furrow::testing {

// An export's root group; the file closes when its last object does (H5F_CLOSE_WEAK).
inline h5::Group open_export(const std::string& path) {
  const hid_t fid = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(fid, 0) << path;
  h5::Group root(h5::Handle(H5Gopen2(fid, "/", H5P_DEFAULT), H5Gclose), "/");
  H5Fclose(fid);
  return root;
}

// A text attribute as h5py would see it: variable-length UTF-8 (str), else a failure.
inline std::string text_attr(hid_t obj, const std::string& name) {
  const hid_t a = H5Aopen(obj, name.c_str(), H5P_DEFAULT);
  if (a < 0) {
    ADD_FAILURE() << "no attribute " << name;
    return "";
  }
  const hid_t type = H5Aget_type(a);
  EXPECT_EQ(H5Tget_class(type), H5T_STRING) << name;
  EXPECT_GT(H5Tis_variable_str(type), 0) << name << ": fixed-length text comes back as bytes in h5py";
  EXPECT_EQ(H5Tget_cset(type), H5T_CSET_UTF8) << name;
  std::string out;
  if (H5Tis_variable_str(type) > 0) {
    char* text = nullptr;
    const hid_t mem = H5Tcopy(H5T_C_S1);
    H5Tset_size(mem, H5T_VARIABLE);
    H5Tset_cset(mem, H5T_CSET_UTF8);
    if (H5Aread(a, mem, &text) >= 0 && text) out = text;
    H5free_memory(text);
    H5Tclose(mem);
  }
  H5Tclose(type);
  H5Aclose(a);
  return out;
}

inline std::string units_of(const h5::Group& g, const std::string& dataset) {
  const hid_t ds = H5Dopen2(g.id(), dataset.c_str(), H5P_DEFAULT);
  const auto u = text_attr(ds, "units");
  H5Dclose(ds);
  return u;
}

// A dataset of variable-length UTF-8 text.
inline std::vector<std::string> texts(const h5::Group& g, const std::string& name) {
  const hid_t ds = H5Dopen2(g.id(), name.c_str(), H5P_DEFAULT);
  const hid_t type = H5Dget_type(ds), space = H5Dget_space(ds);
  EXPECT_GT(H5Tis_variable_str(type), 0) << name;
  EXPECT_EQ(H5Tget_cset(type), H5T_CSET_UTF8) << name;
  std::vector<char*> ptrs(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)), nullptr);
  std::vector<std::string> out;
  if (!ptrs.empty() && H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()) >= 0) {
    for (char* p : ptrs) out.emplace_back(p ? p : "");
    H5Dvlen_reclaim(type, space, H5P_DEFAULT, ptrs.data());
  }
  H5Sclose(space);
  H5Tclose(type);
  H5Dclose(ds);
  return out;
}

}  // namespace furrow::testing

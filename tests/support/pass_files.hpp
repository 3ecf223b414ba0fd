#pragma once
// Pass result and checkpoint files made by tests: valid ones (what a worker really uploads:
// the figures are the ones their own curve gives), and hostile ones built on the HDF5 C API
// (external storage, links, declared sizes far beyond their bytes).
#include <hdf5.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/analysis/steady_state.hpp"
#include "furrow/sim_result/pass_result.hpp"
#include "furrow/h5/h5.hpp"

namespace furrow::testing {

// A pass result as the study writes it: `records` records at 1 ms of a draft rising to
// `mean_n` and holding there with a ripple; attributes from MSER-5 over that curve.
inline simlink::PassResult valid_pass_result(double depth_mm, double speed_mps, double mean_n, std::size_t records = 700) {
  simlink::PassResult r;
  for (std::size_t i = 0; i < records; ++i) {
    const double t = 1e-3 * double(i);
    r.time_s.push_back(t);
    r.tool_x_m.push_back(-0.02 + speed_mps * t);
    const double rise = std::min(1.0, double(i) / (0.2 * double(records)));
    r.draft_n.push_back(mean_n * rise + 0.05 * mean_n * std::sin(40.0 * t));
    r.vertical_n.push_back(0.2 * r.draft_n.back());
    r.lateral_n.push_back(0.0);
    r.bonds_broken.push_back(std::int64_t(i / 10));
    r.far_wall_n.push_back(0.0);
    r.bin_drag_n.push_back(0.0);
  }
  const auto st = analysis::mser5(r.draft_n);
  r.depth_mm = depth_mm;
  r.speed_mps = speed_mps;
  r.preset = "test";
  r.steady_start_s = r.time_s[st.start_index];
  r.steady_mean_n = st.mean;
  r.steady_std_n = st.stddev;
  r.peak_to_peak_n = st.peak_to_peak();
  r.steady_trend_n = st.trend;
  r.steady_trend_share = st.trend_share;
  r.levels_off = st.levels_off();
  r.time_step_s = 1e-5;
  r.preset_json = nlohmann::json{{"name", "test"}, {"travel_m", speed_mps * 1e-3 * double(records)}, {"record_interval_s", 1e-3}}.dump();
  r.summary_json = nlohmann::json{{"steady_mean_n", r.steady_mean_n}, {"steady_start_s", r.steady_start_s},
                                  {"peak_to_peak_n", r.peak_to_peak_n}, {"levels_off", r.levels_off},
                                  {"depth_mm", depth_mm}, {"speed_mps", speed_mps}}
                       .dump();
  r.tool_triangles_m = std::vector<double>(9 * 4, 0.01);
  return r;
}

inline std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A pass checkpoint's shape: the request, a world with its version, the draft so far.
inline void write_valid_checkpoint(const std::string& path, double draft_n) {
  h5::File f(path, h5::File::Mode::create_truncate);
  const auto root = f.root();
  root.set_attr("request", std::string("{\"depth_mm\": 220}"));
  root.create_group("world").set_attr("checkpoint_version", std::int64_t(1));
  simlink::DraftSeries s;
  for (int i = 0; i < 50; ++i) {
    s.time_s.push_back(1e-3 * i);
    s.tool_x_m.push_back(1e-3 * i);
    s.draft_n.push_back(draft_n);
    s.vertical_n.push_back(0);
    s.lateral_n.push_back(0);
    s.bonds_broken.push_back(0);
  }
  s.write(root.create_group("draft"));
}

// A valid result whose draft_n is kept in another file (HDF5 external storage): reading it
// reads `outside`, whatever that is.
inline void write_result_with_external_draft(const std::string& path, const std::string& outside, std::size_t records = 700) {
  auto r = valid_pass_result(220, 1.0, 4000, records);
  r.write(path);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  const hid_t draft = H5Gopen2(file, "draft", H5P_DEFAULT);
  H5Ldelete(draft, "draft_n", H5P_DEFAULT);
  const hsize_t n = records;
  const hid_t space = H5Screate_simple(1, &n, nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_external(dcpl, outside.c_str(), 0, n * sizeof(double));
  const hid_t ds = H5Dcreate2(draft, "draft_n", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Dclose(ds);
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Gclose(draft);
  H5Fclose(file);
}

// A few KB that declare `datasets` series of `elements` doubles each (chunked, never written:
// HDF5 makes no chunk until one is written, and reads unwritten chunks as the fill value).
inline void write_result_declaring(const std::string& path, hsize_t elements, int datasets = 6) {
  auto r = valid_pass_result(220, 1.0, 4000);
  r.write(path);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  const hid_t draft = H5Gopen2(file, "draft", H5P_DEFAULT);
  const char* names[] = {"time_s", "tool_x_m", "draft_n", "vertical_n", "lateral_n", "bin_drag_n"};
  for (int k = 0; k < datasets && k < 6; ++k) {
    H5Ldelete(draft, names[k], H5P_DEFAULT);
    const hid_t space = H5Screate_simple(1, &elements, nullptr);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    const hsize_t chunk = 1 << 16;
    H5Pset_chunk(dcpl, 1, &chunk);
    const hid_t ds = H5Dcreate2(draft, names[k], H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    H5Dclose(ds);
    H5Pclose(dcpl);
    H5Sclose(space);
  }
  H5Gclose(draft);
  H5Fclose(file);
}

// A valid result whose `draft` group is reached through a soft or an external link.
inline void write_result_with_link(const std::string& path, bool external, const std::string& other_file = "") {
  auto r = valid_pass_result(220, 1.0, 4000);
  r.write(path);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  H5Lmove(file, "draft", file, "real_draft", H5P_DEFAULT, H5P_DEFAULT);
  if (external) H5Lcreate_external(other_file.c_str(), "/draft", file, "draft", H5P_DEFAULT, H5P_DEFAULT);
  else H5Lcreate_soft("/real_draft", file, "draft", H5P_DEFAULT, H5P_DEFAULT);
  H5Fclose(file);
}

}  // namespace furrow::testing

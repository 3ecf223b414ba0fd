// The pass-result validator (simlink::check_pass_result, which every uploaded result passes
// before it is stored) on hostile files. The input is a recipe: a real result of the study's
// shape (tests/support/pass_files.hpp) of a length the input picks, then up to eight changes
// the input picks and writes through the HDF5 library: attributes deleted, made non-finite,
// made arrays or text; series of other lengths, ranks, types, with NaN or time going back;
// datasets kept in other files (external storage), or declaring sizes far past their bytes;
// the draft group behind a soft or external link; the JSON attributes replaced by input text.
// Whatever the recipe makes, the validator refuses it with a furrow::Error, or accepts a result
// that the report reads back the same, with finite figures that its own curve gives. Under the
// 64 MiB budget no allocation may pass 256 MiB (-malloc_limit_mb in scripts/test.sh).
//
// Why a recipe and not raw bytes: libFuzzer mutating HDF5 files' bytes finds heap overflows in
// HDF5 1.10 itself within seconds (H5A__compact_build_table, on attribute messages). That is
// why the daemon checks an upload in a child process (`furrow check-result`, common/sandbox.hpp);
// this target is about what furrow's own checks let through. FURROW_FUZZ_RAW_HDF5=1 feeds the
// input to the validator as a file instead, for looking at the library by hand.
#include <fuzzer/FuzzedDataProvider.h>
#include <hdf5.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include "furrow/common/error.hpp"
#include "furrow/sim_result/result_check.hpp"
#include "fuzz_support.hpp"
#include "support/pass_files.hpp"

namespace {

const char* const kAttrs[] = {"format", "depth_mm", "speed_mps", "steady_start_s", "steady_mean_n", "steady_std_n",
                              "peak_to_peak_n", "steady_trend_n", "steady_trend_share", "levels_off", "time_step_s",
                              "preset_json", "summary_json"};
const char* const kSeries[] = {"time_s", "tool_x_m", "draft_n", "vertical_n", "lateral_n", "bonds_broken", "far_wall_n", "bin_drag_n"};

double pick_double(FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange<int>(0, 5)) {
    case 0: return std::nan("");
    case 1: return HUGE_VAL;
    case 2: return -1e308;
    case 3: return 0;
    default: return in.ConsumeFloatingPoint<double>();
  }
}

void replace_attr(hid_t obj, const char* name, FuzzedDataProvider& in) {
  H5Adelete(obj, name);
  switch (in.ConsumeIntegralInRange<int>(0, 3)) {
    case 0: return;  // missing
    case 1: {        // one number
      const hid_t sp = H5Screate(H5S_SCALAR);
      const hid_t a = H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT);
      const double v = pick_double(in);
      H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
      H5Aclose(a), H5Sclose(sp);
      return;
    }
    case 2: {  // many numbers
      const hsize_t n = in.ConsumeIntegralInRange<hsize_t>(0, 1000);
      const hid_t sp = H5Screate_simple(1, &n, nullptr);
      const hid_t a = H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT);
      H5Aclose(a), H5Sclose(sp);
      return;
    }
    default: {  // text from the input
      const std::string text = in.ConsumeRandomLengthString(4000);
      const hid_t t = H5Tcopy(H5T_C_S1);
      H5Tset_size(t, std::max<std::size_t>(1, text.size()));
      const hid_t sp = H5Screate(H5S_SCALAR);
      const hid_t a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
      std::string padded = text.empty() ? std::string(1, '\0') : text;
      H5Awrite(a, t, padded.data());
      H5Aclose(a), H5Sclose(sp), H5Tclose(t);
    }
  }
}

void replace_series(hid_t draft, const char* name, FuzzedDataProvider& in, const std::string& outside) {
  H5Ldelete(draft, name, H5P_DEFAULT);
  const int how = in.ConsumeIntegralInRange<int>(0, 5);
  if (how == 0) return;  // missing
  hsize_t dims[2] = {in.ConsumeIntegralInRange<hsize_t>(0, 2000), in.ConsumeIntegralInRange<hsize_t>(1, 4)};
  const int rank = how == 1 ? 2 : 1;
  if (how == 2) dims[0] = hsize_t(1) << in.ConsumeIntegralInRange<int>(20, 40);  // declared, never written
  const hid_t sp = H5Screate_simple(rank, dims, nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (how == 2) {
    const hsize_t chunk[2] = {1 << 16, 1};
    H5Pset_chunk(dcpl, rank, chunk);
  }
  if (how == 3) H5Pset_external(dcpl, outside.c_str(), 0, dims[0] * sizeof(double));
  const hid_t type = how == 4 ? H5T_NATIVE_INT32 : H5T_NATIVE_DOUBLE;
  const hid_t ds = H5Dcreate2(draft, name, type, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  if (ds >= 0 && how != 2 && how != 3 && type == H5T_NATIVE_DOUBLE) {
    std::vector<double> v(dims[0] * (rank == 2 ? dims[1] : 1));
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = double(i) * 1e-3;
    if (!v.empty() && in.ConsumeBool()) v[in.ConsumeIntegralInRange<std::size_t>(0, v.size() - 1)] = pick_double(in);
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  }
  if (ds >= 0) H5Dclose(ds);
  H5Pclose(dcpl), H5Sclose(sp);
}

// The recipe applied to a file written as the study writes it.
void make_file(const std::string& path, FuzzedDataProvider& in) {
  const auto records = in.ConsumeIntegralInRange<std::size_t>(1, 3000);
  auto r = furrow::testing::valid_pass_result(in.ConsumeBool() ? 220 : pick_double(in), in.ConsumeBool() ? 1.0 : pick_double(in),
                                              in.ConsumeFloatingPointInRange<double>(-1e4, 1e5), records);
  if (in.ConsumeBool() && !r.draft_n.empty()) r.draft_n[in.ConsumeIntegralInRange<std::size_t>(0, r.draft_n.size() - 1)] = pick_double(in);
  if (in.ConsumeBool() && r.time_s.size() > 1) r.time_s[in.ConsumeIntegralInRange<std::size_t>(1, r.time_s.size() - 1)] = 0;
  r.write(path);
  const std::string outside = (furrow::fuzz::scratch_dir() / "outside.bin").string();
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (file < 0) return;
  const int changes = in.ConsumeIntegralInRange<int>(0, 8);
  for (int k = 0; k < changes && in.remaining_bytes() > 0; ++k) {
    switch (in.ConsumeIntegralInRange<int>(0, 3)) {
      case 0: replace_attr(file, kAttrs[in.ConsumeIntegralInRange<int>(0, 12)], in); break;
      case 1: {
        const hid_t draft = H5Gopen2(file, "draft", H5P_DEFAULT);
        if (draft >= 0) replace_series(draft, kSeries[in.ConsumeIntegralInRange<int>(0, 7)], in, outside), H5Gclose(draft);
        break;
      }
      case 2:
        if (H5Lexists(file, "draft", H5P_DEFAULT) > 0 && H5Lmove(file, "draft", file, "draft_real", H5P_DEFAULT, H5P_DEFAULT) >= 0) {
          if (in.ConsumeBool()) H5Lcreate_soft("/draft_real", file, "draft", H5P_DEFAULT, H5P_DEFAULT);
          else H5Lcreate_external(path.c_str(), "/draft_real", file, "draft", H5P_DEFAULT, H5P_DEFAULT);
        }
        break;
      default: {
        const hid_t draft = H5Gopen2(file, "draft", H5P_DEFAULT);
        if (draft >= 0) replace_attr(draft, "units", in), H5Gclose(draft);
      }
    }
  }
  H5Fclose(file);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  furrow::fuzz::small_memory_budget();
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  std::ofstream(furrow::fuzz::scratch_dir() / "outside.bin") << std::string(1 << 16, 'S');
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool raw = std::getenv("FURROW_FUZZ_RAW_HDF5") != nullptr;
  const auto path = (furrow::fuzz::scratch_dir() / "upload.h5").string();
  if (raw) {
    std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), std::streamsize(size));
  } else {
    FuzzedDataProvider in(data, size);
    make_file(path, in);
  }
  try {
    const auto r = furrow::simlink::check_pass_result(path);
    // Accepted: the report reads the same, finite figures that its own curve gives.
    const auto again = furrow::simlink::PassResult::read(path);
    if (again.steady_mean_n != r.steady_mean_n || again.draft_n.size() != r.draft_n.size())
      furrow::fuzz::fail("the reader disagrees with the validator");
    if (!std::isfinite(r.steady_mean_n) || !std::isfinite(r.depth_mm) || !std::isfinite(r.speed_mps))
      furrow::fuzz::fail("an accepted result with a non-finite figure");
    for (double v : r.draft_n)
      if (!std::isfinite(v)) furrow::fuzz::fail("an accepted result with a non-finite draft");
    for (std::size_t i = 1; i < r.time_s.size(); ++i)
      if (!(r.time_s[i] > r.time_s[i - 1])) furrow::fuzz::fail("an accepted result whose time does not rise");
  } catch (const furrow::Error&) {
  }
  try {
    furrow::simlink::check_pass_checkpoint(path);
  } catch (const furrow::Error&) {
  }
  return 0;
}

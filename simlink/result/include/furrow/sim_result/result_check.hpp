#pragma once
// A pass's result file is checked before it is believed (docs/api.md, "What a result must
// be"): an upload from a worker over HTTP, a local worker's own result and a checkpoint all go
// through here before they are stored, offered or completed. The HDF5 layer already refuses
// files that would read elsewhere (external storage, links, virtual datasets) or declare more
// than the memory budget (h5::check_structure); this adds what a pass result must be.
#include <filesystem>
#include <optional>
#include <string>

#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/common/error.hpp"
#include "furrow/sim_result/pass_result.hpp"

namespace furrow::simlink {

// A file that is not what it says it is. The message names the file and what was wrong.
class InvalidResult : public Error {
 public:
  using Error::Error;
};

// What the receiver knows of the pass, from the job: the file must say the same.
struct PassExpectation {
  std::optional<double> depth_mm, speed_mps;
};

// The most records a pass of `travel_m` at `speed_mps`, recording every `record_interval_s`,
// can hold (its rounding of the interval to whole steps allowed for).
std::size_t max_pass_records(double travel_m, double speed_mps, double record_interval_s);

// Checks the whole file and returns it read. Throws InvalidResult unless:
// - it opens as HDF5 within the structure rules and the memory budget;
// - the attributes a result carries are there and finite (format, depth, speed, the steady
//   figures, time step, levels_off as 0 or 1, preset_json and summary_json as JSON objects);
// - depth and speed are the job's;
// - the series are the same length, at most the records its own preset's travel, speed and
//   record interval allow (checked on the declared sizes, before anything is read), time
//   rises, and every value is finite;
// - its steady figures are the ones its own curve gives (MSER-5 again over the draft), so no
//   number in it is without its provenance.
PassResult check_pass_result(const std::filesystem::path& file, const PassExpectation& expect = {});

// A pass's checkpoint as a worker uploads it: within the structure rules, naming its request,
// holding a world (a checkpoint version) and a draft series of equal lengths. The engine checks
// the world's arrays themselves when it restores one.
void check_pass_checkpoint(const std::filesystem::path& file);



}  // namespace furrow::simlink

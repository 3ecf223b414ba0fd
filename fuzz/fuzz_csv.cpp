// Arbitrary bytes as another logger's CSV, imported into a real SQLite file. An import either
// stores a complete run with every row as a sample, or fails and stores nothing.
//
// The first byte picks the mapping: 0x01 a catman-like one (`;`, decimal comma, units row,
// encoding told by the bytes: UTF-16 or UTF-8), 0x02 a Dewesoft-like one (everything "auto",
// units in the header's brackets), 0x03 a Latin-1 export with its units in the mapping; the
// rest of the input is the file. Any other first byte is part of a CSV read with furrow's own
// columns, so that the plain seeds stay what they are.
#include <cstdint>
#include <memory>
#include <sstream>
#include <string>

#include "furrow/common/json_file.hpp"
#include "furrow/fieldlog/replay.hpp"
#include "fuzz_support.hpp"

namespace {

furrow::fieldlog::CsvMapping mapping(const char* json) {
  return furrow::fieldlog::CsvMapping::from_json(furrow::parse_json_text(json, "fuzz-mapping.json"), "fuzz-mapping.json");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static furrow::store::RunStore store((furrow::fuzz::scratch_dir() / "csv.db").string());
  static const furrow::fieldlog::ReplayOptions defaults{
      .info = {}, .layout = furrow::decoder::FrameLayout::builtin_default(),
      .calibration = furrow::decoder::Calibration::builtin_default(),
      .geometry = furrow::decoder::HitchGeometry::builtin_default()};
  static const furrow::fieldlog::CsvMapping mappings[] = {
      {},
      mapping(R"({"time": {"column": "Time", "unit": "s"}, "top_link": {"column": "Top link", "unit": "kN"},
                  "left_pin": {"column": "Pin left"}, "right_pin": {"column": "Pin right", "scale": -1},
                  "delimiter": ";", "decimal": ",", "encoding": "auto"})"),
      mapping(R"({"time": {"column": "Time"}, "top_link": {"column": "Top"}, "left_pin": {"column": "Left"},
                  "right_pin": {"column": "Right"}})"),
      mapping(R"({"time": {"column": "Zeit", "unit": "ms"}, "top_link": {"column": "Oberlenker", "unit": "daN"},
                  "left_pin": {"column": "links", "unit": "lbf"}, "right_pin": {"column": "rechts", "unit": "kgf"},
                  "delimiter": "tab", "decimal": "auto", "encoding": "latin-1"})")};
  std::size_t pick = 0;
  if (size > 0 && data[0] >= 1 && data[0] <= 3) {
    pick = data[0];
    ++data;
    --size;
  }
  auto opts = defaults;
  opts.info.name = "fuzz";
  opts.info.depth_setpoint_mm = 220;
  opts.info.speed_setpoint_mps = 1;
  const auto runs_before = store.list_runs().size();
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const auto r = furrow::fieldlog::import_csv(store, in, "fuzz.csv", opts, mappings[pick]);
    const auto run = store.get_run(r.run_id);
    if (!run || run->state != furrow::store::RunState::complete || run->summary.sample_count < 1) furrow::fuzz::fail("an import stored an incomplete run");
    if (static_cast<std::int64_t>(store.samples(r.run_id).size()) != run->summary.sample_count)
      furrow::fuzz::fail("a run's summary counts other samples than it holds");
    store.delete_run(r.run_id);  // keep the file small
  } catch (const furrow::Error&) {
    if (store.list_runs().size() != runs_before) furrow::fuzz::fail("a failed import left a run behind");
  }
  return 0;
}

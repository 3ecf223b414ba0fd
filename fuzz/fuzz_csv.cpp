// Arbitrary bytes as another logger's CSV of newtons, imported into a real SQLite file. An
// import either stores a complete run with every row as a sample, or fails and stores nothing.
#include <cstdint>
#include <memory>
#include <sstream>
#include <string>

#include "furrow/fieldlog/replay.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static furrow::store::RunStore store((furrow::fuzz::scratch_dir() / "csv.db").string());
  static const furrow::fieldlog::ReplayOptions defaults{
      .info = {}, .layout = furrow::decoder::FrameLayout::builtin_default(),
      .calibration = furrow::decoder::Calibration::builtin_default(),
      .geometry = furrow::decoder::HitchGeometry::builtin_default()};
  auto opts = defaults;
  opts.info.name = "fuzz";
  opts.info.depth_setpoint_mm = 220;
  opts.info.speed_setpoint_mps = 1;
  const auto runs_before = store.list_runs().size();
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const auto r = furrow::fieldlog::import_csv(store, in, "fuzz.csv", opts);
    const auto run = store.get_run(r.run_id);
    if (!run || run->state != furrow::store::RunState::complete || run->summary.sample_count < 1) furrow::fuzz::fail("an import stored an incomplete run");
    store.delete_run(r.run_id);  // keep the file small
  } catch (const furrow::Error&) {
    if (store.list_runs().size() != runs_before) furrow::fuzz::fail("a failed import left a run behind");
  }
  return 0;
}

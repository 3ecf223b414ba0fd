#pragma once
// Offline ingestion: a recorded byte stream (or a CSV of newtons) becomes one stored run.
// Everything goes in one transaction, so a failure leaves no half-written run behind.
#include <filesystem>
#include <string>

#include "furrow/decoder/calibration.hpp"
#include "furrow/decoder/frame_layout.hpp"
#include "furrow/decoder/hitch.hpp"
#include "furrow/store/run_store.hpp"

namespace furrow::store {

struct ReplayOptions {
  RunInfo info;  // layout/calibration/geometry JSON are filled in from the objects below
  decoder::FrameLayout layout;
  decoder::Calibration calibration;
  decoder::HitchGeometry geometry;
  std::size_t chunk_bytes = 64 * 1024;
};

struct ReplayResult {
  std::int64_t run_id = 0;
  RunSummary summary;
};

// INPUT is a path, or "-" for standard input.
ReplayResult replay_recording(RunStore& store, const std::string& input, ReplayOptions opts);

// CSV with a header naming t_s and the three link forces in newtons (see docs/wire-format.md).
ReplayResult import_csv(RunStore& store, const std::filesystem::path& csv, ReplayOptions opts);

}  // namespace furrow::store

#pragma once
// Offline ingestion: a recording (the collector's bytes as captured, or a raw journal of the
// daemon's) or a CSV of newtons from another logger becomes one stored run. Samples stream
// into the store in batches inside one transaction, so a recording of hours never sits in
// memory and a failure (or an input with no samples at all) leaves no run behind.
#include <filesystem>
#include <istream>
#include <string>

#include "furrow/decoder/calibration.hpp"
#include "furrow/decoder/frame_layout.hpp"
#include "furrow/decoder/hitch.hpp"
#include "furrow/fieldlog/csv_mapping.hpp"
#include "furrow/store/run_store.hpp"

namespace furrow::fieldlog {

struct ReplayOptions {
  store::RunInfo info;  // layout/calibration/geometry JSON are filled in from the objects below
  decoder::FrameLayout layout;
  decoder::Calibration calibration;
  decoder::HitchGeometry geometry;
  std::size_t chunk_bytes = 64 * 1024;  // plain recordings are read this much at a time
  // Where info.started_at came from when it is set ("--started-at"); an empty started_at is
  // read from a CSV (its absolute-time column, else a "Recorded" line), else the import's time.
  std::string started_from = "--started-at";
};

struct ReplayResult {
  std::int64_t run_id = 0;
  store::RunSummary summary;
  std::string warning;  // e.g. a journal that ended in a damaged record; empty if none
  std::string started_at, started_from;  // the run's start, and where it came from (for the output)
};

// INPUT is a path (a plain recording or a journal, told by its magic), or "-" for standard
// input. Throws furrow::Error naming the input, and stores nothing, when it cannot be read or
// yields no sample.
ReplayResult replay_recording(store::RunStore& store, const std::string& input, ReplayOptions opts);

// A CSV of the time and the three link forces. By default its header names t_s, top_link_n,
// left_pin_n, right_pin_n (docs/wire-format.md); a mapping names another logger's columns,
// units and text (catman, Dewesoft: docs/csv-import.md). Errors name the file and the line (and
// the column); a file with no data rows is one.
ReplayResult import_csv(store::RunStore& store, const std::filesystem::path& csv, ReplayOptions opts,
                        const CsvMapping& mapping = {});
// The same from a stream; `where` names it in errors.
ReplayResult import_csv(store::RunStore& store, std::istream& in, const std::string& where, ReplayOptions opts,
                        const CsvMapping& mapping = {});

}  // namespace furrow::fieldlog

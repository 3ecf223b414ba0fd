#pragma once
// The result file of one subsoiler pass (docs/subsoiler.md, "Result file"): one struct, one
// writer, one reader. The pass writes it (and the draft series into its checkpoints), the
// report, `furrow sim-plot` and the tests read it, so its layout is spelled once, here. No
// dependency on the DEM: the report reads results without linking the engine.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "furrow/sim_result/pass_summary.hpp"

namespace furrow::h5 {
class Group;
}

namespace furrow::simlink {

// The recorded curve: one element per record of the pass.
struct DraftSeries {
  std::vector<double> time_s, tool_x_m, draft_n, vertical_n, lateral_n;
  std::vector<std::int64_t> bonds_broken;
  // What the bin's walls take along the travel (empty in results older than them): the far
  // wall's push, and the rest (floor, side walls, entry wall).
  std::vector<double> far_wall_n, bin_drag_n;

  // The group's datasets (`/draft`, or a checkpoint's).
  void write(const h5::Group& g) const;
  // Throws furrow::Error naming the file when a series is missing or lengths differ.
  static DraftSeries read(const h5::Group& g);
};

inline constexpr std::int64_t kPassResultFormat = 1;

// The steady figures are the root's attributes of the same names; files older than the trend
// and levels_off get them from the curve.
struct PassResult : DraftSeries, SteadyFigures {
  double depth_mm = 0, speed_mps = 0;
  std::string preset;
  double time_step_s = 0;
  std::string preset_json, summary_json;         // the preset and the run's summary, as JSON
  std::vector<double> tool_triangles_m;          // n x 3 x 3: the tool at t = 0

  // summary_json read (PassSummary::from_json); throws furrow::Error naming `where`.
  PassSummary summary(const std::string& where) const;
  // The travel from which its steady window could start: the summary's engaged_travel_m when its
  // preset counts the steady draft from the tool's engagement ("steady_from": "engagement"),
  // else 0 (the whole curve). Throws furrow::Error naming `where` when the preset asks and the
  // summary has no engaged_travel_m.
  double steady_from_travel_m(const std::string& where) const;
  // Writes the whole file under a temporary name, then renames it into place.
  void write(const std::filesystem::path& file) const;
  // With `curve` false the series are left empty (the summary's figures only; read anyway when
  // an old file needs them for the trend). Throws furrow::Error naming the file.
  static PassResult read(const std::filesystem::path& file, bool curve = true);
};

}  // namespace furrow::simlink

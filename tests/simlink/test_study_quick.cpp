// The depth check on the `quick` preset (the demo's): deeper is more draft at 180, 220
// and 260 mm. Its bed takes about 3 minutes to build and each pass about 40 s on two cores, so it
// is labelled `study` and run by `ctest --preset study`, not by the release suite that CI runs.
// The bed comes from the user's cache (FURROW_BED_CACHE, else ~/.cache/furrow/beds), so after
// the demo it is a cache hit.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <unistd.h>

#include "furrow/simlink/subsoiler.hpp"

namespace furrow::simlink {
namespace {

double pass_mean_at(double depth_mm) {
  SimRequest rq;
  rq.depth_mm = depth_mm;
  rq.speed_mps = 1.0;
  rq.preset = SimPreset::load("quick");
  rq.bed_cache_dir = default_bed_cache_dir();
  rq.out = std::filesystem::temp_directory_path() /
           ("furrow_study_quick_" + std::to_string(int(depth_mm)) + "_" + std::to_string(::getpid()) + ".h5");
  run_subsoiler(rq);
  const auto c = read_draft_curve(rq.out);
  std::filesystem::remove(rq.out);
  double s = 0;
  for (double d : c.draft_n) s += d;
  return s / double(c.draft_n.size());
}

TEST(QuickPreset, DeeperIsMoreDraft) {
  // On the mean over the whole pass, as for the `test` preset: with Table 1 the curve has no
  // steady part (docs/subsoiler.md), and the pass mean is the work per metre of travel. The
  // documented runs gave 3597 < 4453 < 5211 N; four engine revisions before them, each on
  // another trajectory, kept the same order with margins of 13-27 %.
  const double d180 = pass_mean_at(180), d220 = pass_mean_at(220), d260 = pass_mean_at(260);
  EXPECT_LT(d180, d220);
  EXPECT_LT(d220, d260);
  std::printf("quick preset, mean draft over the pass: %.0f / %.0f / %.0f N at 180 / 220 / 260 mm\n", d180, d220, d260);
}

}  // namespace
}  // namespace furrow::simlink

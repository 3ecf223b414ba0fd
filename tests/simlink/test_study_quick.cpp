// The depth check on the `quick` preset (the demo's): deeper is more draft at 180, 220
// and 260 mm. Its bed takes about 3 minutes to build and each pass about 40 s on two cores, so it
// is labelled `study` and run by `ctest --preset study`, not by the release suite that CI runs.
// The bed comes from the user's cache (FURROW_BED_CACHE, else ~/.cache/furrow/beds), so after
// the demo it is a cache hit.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <unistd.h>

#include "furrow/simlink/calibration.hpp"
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

// The calibrated soil of docs/calibration.md: the `quick` preset with the cemented bond, its
// strength fitted at 220 mm (5.94e5 Pa, `furrow calibrate ... --replicas 2`), one pass a depth on
// the seed-1 bed. What must hold whatever the chaotic flow does: every curve levels off, no
// bond breaks before the tool reaches the soil, deeper is more draft, and the training depth is
// within 10 % of its field mean (4275 N; the calibration's own tolerance plus one pass's scatter).
// The held-out errors are printed, not asserted: docs/calibration.md reports them (+25 % at
// 180 mm, -13 % at 260 mm with two replicas), and the aim of 15 % is not met at 180 mm.
TEST(QuickCemented, TheCalibratedSoilLevelsOffAndDeeperIsMoreDraft) {
  const SimPreset p = cemented_preset(SimPreset::load("quick"), 5.94e5);
  const double field[3] = {2831, 4275, 5448};
  double mean[3] = {};
  int k = 0;
  for (double depth : {180.0, 220.0, 260.0}) {
    SimRequest rq;
    rq.depth_mm = depth;
    rq.speed_mps = 1.0;
    rq.preset = p;
    rq.bed_cache_dir = default_bed_cache_dir();
    rq.out = std::filesystem::temp_directory_path() /
             ("furrow_study_cemented_" + std::to_string(int(depth)) + "_" + std::to_string(::getpid()) + ".h5");
    const SimSummary s = run_subsoiler(rq);
    std::filesystem::remove(rq.out);
    EXPECT_TRUE(s.levels_off) << depth << " mm: trend share " << s.steady_trend_share;
    EXPECT_EQ(s.bonds_broken_before_tool, 0u) << depth << " mm";
    EXPECT_GT(s.bonds_broken, 0u) << depth << " mm: the cemented bonds must fail where the tool passes";
    mean[k++] = s.steady_mean_n;
  }
  EXPECT_LT(mean[0], mean[1]);
  EXPECT_LT(mean[1], mean[2]);
  EXPECT_NEAR(mean[1], field[1], 0.10 * field[1]);
  std::printf("quick calibrated (5.94e5 Pa): %.0f / %.0f / %.0f N at 180 / 220 / 260 mm; against the field %+.1f / %+.1f / %+.1f %%\n",
              mean[0], mean[1], mean[2], 100 * (mean[0] / field[0] - 1), 100 * (mean[1] / field[1] - 1),
              100 * (mean[2] / field[2] - 1));
}

}  // namespace
}  // namespace furrow::simlink

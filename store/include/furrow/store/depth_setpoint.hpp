#pragma once
// When two depth set-points are one depth: runs, jobs, soil models and sweep points whose
// set-points differ by less than half a millimetre are the same depth (the collector's depth
// set-point is typed by hand in whole millimetres; a job's comes from a run's). The rule is here
// once; SQL that selects by depth binds kSameDepthMm.
#include <cmath>

namespace furrow::store {

inline constexpr double kSameDepthMm = 0.5;

inline bool same_depth(double a_mm, double b_mm) { return std::abs(a_mm - b_mm) < kSameDepthMm; }

}  // namespace furrow::store

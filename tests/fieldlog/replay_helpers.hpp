#pragma once
// The offline ingestion tests' options: the built-in layout, calibration and hitch geometry,
// a run at 220 mm and 1 m/s.
#include "furrow/fieldlog/replay.hpp"

namespace furrow::testing {

inline fieldlog::ReplayOptions replay_defaults() {
  fieldlog::ReplayOptions o{.info = {}, .layout = decoder::FrameLayout::builtin_default(),
                            .calibration = decoder::Calibration::builtin_default(),
                            .geometry = decoder::HitchGeometry::builtin_default()};
  o.info.name = "test";
  o.info.depth_setpoint_mm = 220;
  o.info.speed_setpoint_mps = 1.0;
  return o;
}

}  // namespace furrow::testing

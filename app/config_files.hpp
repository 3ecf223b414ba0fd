#pragma once
// Loading the three configuration files a command may be given, or the built-in defaults.
#include <string>

#include "furrow/decoder/calibration.hpp"
#include "furrow/decoder/frame_layout.hpp"
#include "furrow/decoder/hitch.hpp"

namespace furrow::app {

inline decoder::FrameLayout layout_or_default(const std::string& path) {
  return path.empty() ? decoder::FrameLayout::builtin_default() : decoder::FrameLayout::load(path);
}
inline decoder::Calibration calibration_or_default(const std::string& path) {
  return path.empty() ? decoder::Calibration::builtin_default() : decoder::Calibration::load(path);
}
inline decoder::HitchGeometry geometry_or_default(const std::string& path) {
  return path.empty() ? decoder::HitchGeometry::builtin_default() : decoder::HitchGeometry::load(path);
}

}  // namespace furrow::app

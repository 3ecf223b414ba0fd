#include "embedded_defaults.hpp"
#include "furrow/decoder/calibration.hpp"
#include "furrow/decoder/frame_layout.hpp"
#include "furrow/decoder/hitch.hpp"

namespace furrow::decoder {

const std::string& FrameLayout::builtin_default_json() {
  static const std::string s = embedded::layout_default;
  return s;
}
const FrameLayout& FrameLayout::builtin_default() {
  static const FrameLayout L = from_json(nlohmann::json::parse(builtin_default_json()), "built-in layout");
  return L;
}
const std::string& Calibration::builtin_default_json() {
  static const std::string s = embedded::calibration_default;
  return s;
}
const Calibration& Calibration::builtin_default() {
  static const Calibration c = from_json(nlohmann::json::parse(builtin_default_json()), "built-in calibration");
  return c;
}
const std::string& HitchGeometry::builtin_default_json() {
  static const std::string s = embedded::geometry_default;
  return s;
}
const HitchGeometry& HitchGeometry::builtin_default() {
  static const HitchGeometry g = from_json(nlohmann::json::parse(builtin_default_json()), "built-in geometry");
  return g;
}

}  // namespace furrow::decoder

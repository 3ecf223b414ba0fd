#pragma once
namespace furrow::decoder::embedded {
extern const char* const layout_default;
extern const char* const calibration_default;
extern const char* const geometry_default;
}

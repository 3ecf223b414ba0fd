#pragma once
// A soil test as the terminal and the job queue run it (docs/soil-tests.md): a JSON spec, the
// preset, the name of the soil it is recorded under; the curves as HDF5 and SVG, and a row in
// the run store's soil_tests table (schema v7) that the report's soil page and its tine-theory
// line read.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

namespace furrow::campaign {

struct SoilLabRun {
  std::string test = "triaxial";  // or "shear"
  std::string preset = "quick";   // a preset name or file (a calibrated soil model's preset file)
  std::string soil;               // the name it is recorded under; empty: the preset's name
  // The spec (docs/soil-tests.md, "The spec"): pressures_kpa, spheres, seed, bonds,
  // bond_strength_pa, friction, bonding_kpa, compaction_friction, inertial_number,
  // curve_points, and final_strain and strain_rate (triaxial) or displacement,
  // height_over_side and speed_mps (shear). Missing keys take the defaults.
  nlohmann::json spec = nlohmann::json::object();
  std::filesystem::path db;      // empty: not recorded
  std::filesystem::path out_h5;  // empty: none
  std::filesystem::path svg;     // empty: none
  int threads = 0;
  std::function<void(double fraction, const std::string& stage)> progress;
};

struct SoilLabOutcome {
  nlohmann::json summary;  // TriaxialResult / ShearResult to_json()
  nlohmann::json curves;   // {"tests": [...]}, as stored
  std::int64_t record_id = 0;  // 0: not recorded
};

// Checks the spec (errors name the field) before any work, runs the test, writes the outputs.
SoilLabOutcome run_soil_lab(const SoilLabRun& run);
// The spec alone checked against the preset (what `--enqueue` does before queueing).
void check_soil_lab(const SoilLabRun& run);

// The summary as the terminal prints it: the specimen, each test's peak and residual, and the
// Mohr-Coulomb c and phi from the peaks beside those from the residuals.
std::string soil_lab_text(const nlohmann::json& summary);
void print_soil_lab(const nlohmann::json& summary);

}  // namespace furrow::campaign

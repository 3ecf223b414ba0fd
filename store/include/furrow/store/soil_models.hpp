#pragma once
// Calibrated soil models in the run store (schema v6, docs/store.md): a preset JSON of the
// cemented soil with the strength the calibration found, and where it came from: the field
// runs and depth it was fitted to, the target draft, every strength tried.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/store/sqlite.hpp"

namespace furrow::store {

struct SoilModel {
  std::int64_t id = 0;
  std::string name;          // e.g. quick-cemented-2.1e+05-1a2b3c4d (base, strength, hash)
  std::string base_preset;   // the preset it was calibrated on (Table 1's inputs but the bond)
  std::string preset_hash;   // of preset_json
  std::string preset_path;   // the preset JSON file written beside the database
  nlohmann::json preset;     // the calibrated preset itself
  double depth_setpoint_mm = 0, speed_setpoint_mps = 0;  // the training depth and speed
  double target_n = 0;                                    // the field mean there
  std::vector<std::int64_t> run_ids;                      // the field runs behind the target
  double strength_pa = 0;
  bool converged = false;
  nlohmann::json calibration;  // settings, trials, stop reason
  std::string created_at;
  nlohmann::json to_json() const;
};

class SoilModels {
 public:
  explicit SoilModels(sql::Database& db);
  std::int64_t add(const SoilModel& m);  // a name already stored is an error naming it
  std::vector<SoilModel> list();         // oldest first
  std::optional<SoilModel> by_name(const std::string& name);
  // The newest model calibrated on this base preset, if any.
  std::optional<SoilModel> newest_for(const std::string& base_preset);

 private:
  sql::Database& db_;
};

}  // namespace furrow::store

#pragma once
// One bond strength the soil calibration tried (simlink/study's calibrate_strength), as a soil
// model's calibration JSON records it (`trials`, docs/calibration.md): written by the
// calibration, read back by a resumed calibration and by the report. Apart from the DEM.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace furrow::simlink {

// One strength tried: the steady draft of each replica (run_replicas: the bed of seed + k/2,
// mirrored along the travel for odd k) and their statistics.
struct StrengthTrial {
  double strength_pa = 0;
  std::vector<double> replica_means_n;
  std::vector<bool> replica_levels_off;
  std::vector<double> replica_sems_n;  // each pass's own standard error of its mean (batch means)
  double mean_n = 0;    // mean of the replicas' steady means
  double spread_n = 0;  // their sample standard deviation (0 for one replica)
  // The uncertainty of mean_n: the larger of spread / sqrt(replicas) and the passes' own
  // standard errors (rms) / sqrt(replicas); with one replica, that pass's own.
  double sem_n = 0;
  double wall_time_s = 0;
  std::vector<std::string> result_files;
  bool levels_off() const;  // every replica levels off
  // Fills mean, spread and sem from replica_means_n.
  void summarise();
  nlohmann::json to_json() const;
  // The mean, spread and sem as stored where the record has them (summarise made them), else
  // from the replicas. Throws for a trial with neither replicas nor a mean.
  static StrengthTrial from_json(const nlohmann::json& j);
};

}  // namespace furrow::simlink

#include "furrow/sim_result/strength_trial.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "furrow/analysis/steady_state.hpp"
#include "furrow/common/error.hpp"

namespace furrow::simlink {

bool StrengthTrial::levels_off() const {
  for (bool b : replica_levels_off)
    if (!b) return false;
  return !replica_levels_off.empty();
}

void StrengthTrial::summarise() {
  const double n = double(replica_means_n.size());
  if (n == 0) throw Error("calibration: a trial without passes");
  const auto ms = analysis::mean_and_sd(replica_means_n);
  mean_n = ms.mean;
  spread_n = ms.sd;
  double within2 = 0;
  for (double e : replica_sems_n) within2 += e * e;
  const double within = replica_sems_n.empty() ? 0 : std::sqrt(within2 / double(replica_sems_n.size()));
  sem_n = std::max(spread_n, within) / std::sqrt(n);
}

nlohmann::json StrengthTrial::to_json() const {
  return {{"strength_pa", strength_pa}, {"replica_means_n", replica_means_n}, {"replica_levels_off", replica_levels_off},
          {"replica_sems_n", replica_sems_n},
          {"mean_n", mean_n},           {"spread_n", spread_n},               {"sem_n", sem_n},
          {"levels_off", levels_off()}, {"wall_time_s", wall_time_s},         {"result_files", result_files}};
}

StrengthTrial StrengthTrial::from_json(const nlohmann::json& j) {
  StrengthTrial t;
  t.strength_pa = j.at("strength_pa").get<double>();
  t.replica_means_n = j.value("replica_means_n", std::vector<double>{});
  t.replica_levels_off = j.value("replica_levels_off", std::vector<bool>{});
  t.replica_sems_n = j.value("replica_sems_n", std::vector<double>{});
  t.wall_time_s = j.value("wall_time_s", 0.0);
  t.result_files = j.value("result_files", std::vector<std::string>{});
  const auto stored = [&](const char* key) { return j.contains(key) && j[key].is_number(); };
  if (!t.replica_means_n.empty()) t.summarise();
  else if (!stored("mean_n")) throw Error("calibration trial: it has neither replica_means_n nor mean_n");
  for (auto [key, figure] : {std::pair{"mean_n", &t.mean_n}, std::pair{"spread_n", &t.spread_n}, std::pair{"sem_n", &t.sem_n}})
    if (stored(key)) *figure = j[key].get<double>();
  return t;
}

}  // namespace furrow::simlink

// The strength search of docs/calibration.md: power-law steps towards the target until it is
// bracketed (the prior slope after one trial, the last two trials' slope after that), then
// Illinois regula falsi on log draft against log strength, with the replicas' scatter as the
// tolerance.
#include "furrow/simlink/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "furrow/analysis/steady_state.hpp"
#include "furrow/common/error.hpp"

namespace furrow::simlink {

namespace {
// The product's soil ends a pass once its mean is known to 2 % (docs/subsoiler.md, "Stopping
// when the mean is known"); the presets that reproduce the paper keep the fixed travel.
void stop_when_known(SimPreset& p) {
  if (p.stop_rule.enabled) return;
  p.stop_rule.enabled = true;
  p.stop_rule.relative_sem = 0.02;
  p.stop_rule.min_travel_m = std::min(p.stop_rule.min_travel_m, p.travel_m);
}
std::string short_pa(double pa) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", pa);
  return buf;
}
}  // namespace

SimPreset cemented_preset(const SimPreset& base, double strength_pa, const std::string& name) {
  if (!(strength_pa > 0) || !std::isfinite(strength_pa)) throw Error("cemented soil: the bond strength must be > 0 Pa");
  SimPreset p = base;
  ParallelBondModel b;
  b.radius_multiplier = base.bed.bond.radius_multiplier;
  b.stiffness_from_contact = true;
  b.normal_strength_pa = b.shear_strength_pa = strength_pa;
  p.bed.bond = b;
  p.rest_before_bonding_s = kCementedRestS;
  stop_when_known(p);
  const std::string buf = short_pa(strength_pa);
  p.name = name.empty() ? base.name + "-cemented-" + buf : name;
  p.description = "Preset '" + base.name + "' with Table 1's bond replaced by the cemented bond (as stiff as the contact, " +
                  "normal = shear strength " + buf + " Pa), rested before bonding.";
  return p;
}


CohesiveSoilFixed cohesive_soil_fixed() { return {}; }

SimPreset cohesive_preset(const SimPreset& base, double cohesion_pa, const std::string& name) {
  if (!(cohesion_pa > 0) || !std::isfinite(cohesion_pa)) throw Error("cohesive soil: the contact cohesion must be > 0 Pa");
  const CohesiveSoilFixed fixed = cohesive_soil_fixed();
  SimPreset p = base;
  p.install_bonds = false;
  p.bed.soil.cohesion_pa = cohesion_pa;
  p.bed.soil.cohesion_radius_multiplier = fixed.cohesion_radius_multiplier;
  p.bed.soil.rolling_friction = fixed.rolling_friction;
  // The same rest as the cemented soil's: the bed is settled cohesionless, and the contacts pull
  // it together once the cohesion is on.
  p.rest_before_bonding_s = kCementedRestS;
  stop_when_known(p);
  const std::string s = short_pa(cohesion_pa);
  p.name = name.empty() ? base.name + "-cohesive-" + s : name;
  p.description = "Preset '" + base.name + "' with its cohesion in the contacts: no bonds, a contact cohesion of " + s +
                  " Pa that re-forms on every contact (foot " + short_pa(fixed.cohesion_radius_multiplier) +
                  " x the smaller radius), rolling resistance " + short_pa(fixed.rolling_friction) + ".";
  return p;
}

const char* soil_law_name(SoilLaw law) { return law == SoilLaw::cohesive ? "cohesive" : "cemented"; }

SoilLaw parse_soil_law(const std::string& name, const std::string& where) {
  if (name == "cohesive") return SoilLaw::cohesive;
  if (name == "cemented") return SoilLaw::cemented;
  throw Error(where + ": unknown soil law '" + name + "' (cohesive: contact cohesion, the default; cemented: the cemented bond)");
}

const char* default_base_preset(SoilLaw law) { return law == SoilLaw::cohesive ? "quick-long" : "quick"; }

SimPreset soil_law_preset(SoilLaw law, const SimPreset& base, double strength_pa, const std::string& name) {
  return law == SoilLaw::cohesive ? cohesive_preset(base, strength_pa, name) : cemented_preset(base, strength_pa, name);
}

std::optional<SoilLaw> soil_law_of(const SimPreset& p) {
  if (!p.install_bonds && p.bed.soil.cohesive()) return SoilLaw::cohesive;
  if (p.install_bonds && p.bed.bond.stiffness_from_contact) return SoilLaw::cemented;
  return std::nullopt;
}

nlohmann::json CalibrationSettings::to_json() const {
  return {{"target_n", target_n},
          {"first_strength_pa", first_strength_pa},
          {"strength_min_pa", strength_min_pa},
          {"strength_max_pa", strength_max_pa},
          {"bracket_factor", bracket_factor},
          {"prior_slope", prior_slope},
          {"prior_depth_exponent", prior_depth_exponent},
          {"relative_tolerance", relative_tolerance},
          {"max_trials", max_trials}};
}

const StrengthTrial& CalibrationResult::chosen() const {
  for (const auto& t : trials)
    if (t.strength_pa == strength_pa) return t;
  throw Error("calibration: no trial at the chosen strength");
}

nlohmann::json CalibrationResult::to_json() const {
  nlohmann::json tj = nlohmann::json::array();
  for (const auto& t : trials) tj.push_back(t.to_json());
  return {{"strength_pa", strength_pa}, {"converged", converged}, {"stop_reason", stop_reason}, {"trials", tj}};
}

namespace {

std::string newtons(double f) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f N", f);
  return buf;
}
std::string pascals(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g Pa", s);
  return buf;
}

// The search's state: the trials so far and the tolerance test.
struct Search {
  const CalibrationSettings& cs;
  const TrialFn& run;
  const std::vector<StrengthTrial>& known;
  const TrialDoneFn& on_trial;
  CalibrationResult result;

  // Runs (or recalls) the trial at s.
  const StrengthTrial& trial(double s) {
    const int k = int(result.trials.size());
    StrengthTrial t;
    bool recalled = false;
    for (const auto& q : known)
      if (std::abs(q.strength_pa - s) <= 1e-9 * s) t = q, recalled = true;
    if (!recalled) {
      t = run(s, k);
      t.strength_pa = s;
      t.summarise();
    }
    result.trials.push_back(t);
    if (on_trial && !recalled) on_trial(result.trials.back(), k);
    return result.trials.back();
  }
  bool close_enough(const StrengthTrial& t) const {
    return std::abs(t.mean_n - cs.target_n) <= std::max(2 * t.sem_n, cs.relative_tolerance * cs.target_n);
  }
  bool out_of_trials() const { return int(result.trials.size()) >= cs.max_trials; }
  CalibrationResult done(double s, bool converged, std::string why) {
    result.strength_pa = s;
    result.converged = converged;
    result.stop_reason = std::move(why);
    return result;
  }
  // The trial closest to the target, when the trials run out.
  CalibrationResult closest(std::string why) {
    const StrengthTrial* best = &result.trials.front();
    for (const auto& t : result.trials)
      if (std::abs(t.mean_n - cs.target_n) < std::abs(best->mean_n - cs.target_n)) best = &t;
    return done(best->strength_pa, false, std::move(why));
  }
};

// The step towards the target from the last trial `b` (and the one before it, `a`, when there
// is one): the strength a power law D ~ S^k through `b` puts at the target, k the prior slope
// after one trial and the two trials' log-log slope after two (the prior again when their slope
// is not a positive number: scatter, or a flat stretch). At most bracket_factor^2 either way,
// within the search range. A function of the trials alone, so a resumed search asks the same.
double step_towards(const CalibrationSettings& cs, const StrengthTrial* a, const StrengthTrial& b) {
  double k = cs.prior_slope;
  if (a) {
    const double two = (std::log(std::max(b.mean_n, 1e-9)) - std::log(std::max(a->mean_n, 1e-9))) /
                       (std::log(b.strength_pa) - std::log(a->strength_pa));
    if (std::isfinite(two) && two > 0) k = two;
  }
  const double s = b.strength_pa, most = cs.bracket_factor * cs.bracket_factor;
  double next = s * std::pow(cs.target_n / std::max(b.mean_n, 1e-9), 1 / k);
  next = std::min(std::max(next, s / most), s * most);
  return std::min(std::max(next, cs.strength_min_pa), cs.strength_max_pa);
}

}  // namespace

CalibrationResult calibrate_strength(const CalibrationSettings& cs, const TrialFn& run_trial,
                                     const std::vector<StrengthTrial>& known, const TrialDoneFn& on_trial) {
  if (!(cs.target_n > 0)) throw Error("calibration: the target draft must be > 0 N");
  if (!(cs.strength_min_pa > 0 && cs.strength_min_pa <= cs.first_strength_pa && cs.first_strength_pa <= cs.strength_max_pa))
    throw Error("calibration: the strengths must be 0 < min <= first <= max");
  if (!(cs.bracket_factor > 1) || cs.max_trials < 2) throw Error("calibration: bracket factor must be > 1 and max trials >= 2");
  if (!(cs.prior_slope > 0) || !std::isfinite(cs.prior_slope)) throw Error("calibration: the prior slope must be > 0");
  Search q{cs, run_trial, known, on_trial, {}};
  const double T = cs.target_n;
  // 1. Bracket: power-law steps from the first strength towards the target.
  double s = cs.first_strength_pa;
  StrengthTrial a = q.trial(s);
  if (q.close_enough(a)) return q.done(s, true, "the first strength is within the tolerance");
  const bool up = a.mean_n < T;
  StrengthTrial b = a;
  bool two = false;  // a is the trial before b
  for (;;) {
    if (q.out_of_trials()) return q.closest("no bracket within " + std::to_string(cs.max_trials) + " trials");
    const double next = step_towards(cs, two ? &a : nullptr, b);
    if (next == s) {
      if (up)
        throw UnreachableTarget("target " + newtons(T) + " is above the draft of the strongest bond tried (" + pascals(s) +
                                ": " + newtons(b.mean_n) + "); reachable in " + pascals(cs.strength_min_pa) + " .. " +
                                pascals(cs.strength_max_pa) + ": up to " + newtons(b.mean_n));
      throw UnreachableTarget("target " + newtons(T) + " is below the draft of the weakest bond tried (" + pascals(s) + ": " +
                              newtons(b.mean_n) + ", close to the cohesionless soil's); reachable in " +
                              pascals(cs.strength_min_pa) + " .. " + pascals(cs.strength_max_pa) + ": from " +
                              newtons(b.mean_n));
    }
    a = b;
    two = true;
    s = next;
    b = q.trial(s);
    if (q.close_enough(b)) return q.done(s, true, "within the tolerance while bracketing");
    if ((b.mean_n < T) != up) break;
  }
  // 2. Illinois regula falsi on y = ln(draft / target) against x = ln(strength), lo below the
  //    target and hi above it.
  StrengthTrial lo = up ? a : b, hi = up ? b : a;
  double xl = std::log(lo.strength_pa), xh = std::log(hi.strength_pa);
  double yl = std::log(std::max(lo.mean_n, 1e-9) / T), yh = std::log(hi.mean_n / T);
  int side = 0;  // which end was kept last time (Illinois halves the other's weight)
  while (!q.out_of_trials()) {
    const double x = yh == yl ? 0.5 * (xl + xh) : xl - yl * (xh - xl) / (yh - yl);
    const StrengthTrial& t = q.trial(std::exp(x));
    if (q.close_enough(t)) return q.done(t.strength_pa, true, "within the tolerance");
    const double y = std::log(std::max(t.mean_n, 1e-9) / T);
    if (y < 0) {
      xl = x, yl = y;
      if (side == -1) yh *= 0.5;
      side = -1;
    } else {
      xh = x, yh = y;
      if (side == 1) yl *= 0.5;
      side = 1;
    }
  }
  return q.closest("the closest of " + std::to_string(cs.max_trials) + " trials (none within the tolerance)");
}

}  // namespace furrow::simlink

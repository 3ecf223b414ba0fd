#pragma once
// Calibrating the cemented soil against the field: the one unknown is the bond strength
// (normal = shear, Pa); everything else is the preset's (Table 1). The steady draft of a pass is
// monotone and smooth in the strength, close to a power law, so the search steps towards the
// target along a power law (a prior slope, then the trials' own) until it is bracketed, and then
// closes in by regula falsi (Illinois) on log draft against log strength (docs/calibration.md).
//
//   CalibrationSettings cs{.target_n = 4268};
//   CalibrationResult r = calibrate_strength(cs, [&](double s, int k) { return run_trial(s); });
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/sim_result/strength_trial.hpp"
#include "furrow/simlink/subsoiler.hpp"

namespace furrow::simlink {

// The soil of a preset with Table 1's bond replaced by the cemented bond of one strength (the
// stiffness rule: as stiff as the contact), a rest before bonding, and its own name.
SimPreset cemented_preset(const SimPreset& base, double strength_pa, const std::string& name = "");
constexpr double kCementedRestS = 0.03;  // the rest before bonding of a cemented preset (s)

// What of the cohesive soil is not fitted to the field (docs/calibration.md, "The cohesive
// soil"): set from the soil laboratory towards a loam, never from the held-out depths.
struct CohesiveSoilFixed {
  double rolling_friction = 0;             // mu_r of the soil-soil contact
  double cohesion_radius_multiplier = 1;   // the bridge's foot over the smaller radius
};
CohesiveSoilFixed cohesive_soil_fixed();

// The soil of a preset whose cohesion is in its contacts (cohesive_contact.hpp): no bonds, the
// soil-soil contact with the contact cohesion cohesion_pa (the one unknown) and the fixed
// parts, the same rest and stopping rule as the cemented soil, and its own name.
SimPreset cohesive_preset(const SimPreset& base, double cohesion_pa, const std::string& name = "");
// Where a cohesive calibration starts without a stored model: near the demo's field draft at
// 220 mm on `quick` (docs/calibration.md).
constexpr double kCohesiveFirstPa = 1.5e5;

// The soil laws a calibration fits, each with one unknown stress: "cohesive" (contact cohesion
// that re-forms, the default: it predicts the held-out depths best, docs/calibration.md) and
// "cemented" (the cemented bond's strength).
enum class SoilLaw { cohesive, cemented };
constexpr SoilLaw kDefaultSoilLaw = SoilLaw::cohesive;
const char* soil_law_name(SoilLaw law);
// "cohesive" or "cemented"; anything else an Error naming `where` and the choices.
SoilLaw parse_soil_law(const std::string& name, const std::string& where);
// The preset a law is calibrated on unless told otherwise: the cohesive soil on `quick-long`,
// whose 1.3 m of travel lets its heave build and its draft level off (quick's 0.7 m does not:
// docs/subsoiler.md, "A bin long enough to level off"); the cemented soil on `quick`, where its
// documented figures were made.
const char* default_base_preset(SoilLaw law);
// The preset of a law at one value of its unknown.
SimPreset soil_law_preset(SoilLaw law, const SimPreset& base, double strength_pa, const std::string& name = "");
// Which law a calibrated preset is (its bonds and contacts); empty if neither.
std::optional<SoilLaw> soil_law_of(const SimPreset& p);

struct CalibrationSettings {
  double target_n = 0;                 // the field's mean steady draft at the training depth
  double first_strength_pa = 3e5;      // where the search starts (campaign::calibrate_soil: from
                                       // the nearest model of the same base, when the store has one)
  double strength_min_pa = 1e3;        // the search range (the reference's 1e3 .. 1e7 Pa)
  double strength_max_pa = 1e7;
  // Until the target is bracketed each step is the power law's D ~ S^k through the last trial:
  // k = prior_slope after one trial, the last two trials' log-log slope after two; a step is at
  // most bracket_factor^2 either way.
  double bracket_factor = 3;
  double prior_slope = 1.3;            // d ln(draft) / d ln(strength) (1.2-1.4 measured)
  // d ln(draft) / d ln(depth) of the simulated soil at one strength (0.78 on `quick`, 180-260
  // mm; the field's is 1.8): how campaign::calibration_start carries a model to another depth.
  double prior_depth_exponent = 0.8;
  // Done when |mean - target| <= max(2 sem, relative_tolerance x target): the target inside the
  // simulated mean's uncertainty, or closer than the tolerance the field itself can resolve.
  double relative_tolerance = 0.03;
  int max_trials = 8;                  // strengths tried at most (each with its replicas)
  nlohmann::json to_json() const;
};

struct CalibrationResult {
  double strength_pa = 0;    // the calibrated strength (the converged trial, else the closest)
  bool converged = false;
  std::string stop_reason;
  std::vector<StrengthTrial> trials;  // in the order tried
  const StrengthTrial& chosen() const;
  nlohmann::json to_json() const;
};

// A target the model cannot reach with strengths in the search range: the message gives the
// range of draft it can reach.
struct UnreachableTarget : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Runs one strength (all its replicas); k is the trial's number (0, 1, ...).
using TrialFn = std::function<StrengthTrial(double strength_pa, int k)>;
// Called after each trial (e.g. to save progress so that a killed calibration resumes).
using TrialDoneFn = std::function<void(const StrengthTrial&, int k)>;

// The search. `known` are trials already done (a resumed calibration): a strength the search
// asks for again is taken from there instead of being run, so the search retraces its steps.
CalibrationResult calibrate_strength(const CalibrationSettings& settings, const TrialFn& run_trial,
                                     const std::vector<StrengthTrial>& known = {}, const TrialDoneFn& on_trial = {});

}  // namespace furrow::simlink

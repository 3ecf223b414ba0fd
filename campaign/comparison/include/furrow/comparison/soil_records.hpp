#pragma once
// The soil's records as the comparison reads them: a calibrated model's trials and the soil
// laboratory's triaxial records (store::SoilTestRecord, `furrow soiltest triaxial`). Readers
// that take what a record holds and leave out what it does not (records of older versions).
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/sim_result/strength_trial.hpp"
#include "furrow/store/soil_models.hpp"
#include "furrow/store/soil_tests.hpp"

namespace furrow::comparison {

// A number at a path in a JSON object (a preset's bed.density_kg_per_m3), if it is there.
std::optional<double> number_at(const nlohmann::json& j, std::initializer_list<const char*> path);

// The strengths the calibration tried (the model's calibration JSON, `trials`), in the order
// tried; a trial the record cannot give is left out.
std::vector<simlink::StrengthTrial> soil_trials(const store::SoilModel& m);

// A triaxial record: the figures of its summary JSON and the curves of its curves JSON. A figure
// the record does not hold is empty; a test without a confining pressure and a peak is left out.
struct TriaxialView {
  struct Test {
    double confining_kpa = 0, peak_deviator_kpa = 0;
    std::optional<double> axial_strain_at_peak, residual_deviator_kpa, final_volumetric_strain, bonds_broken,
        servo_max_error;
    // The peak came before the last tenth of the strain (the residual is post-peak); null for a
    // record older than the key.
    std::optional<bool> residual_after_peak;
  };
  struct StrainCurve {
    double confining_kpa = 0;
    std::vector<double> axial_strain, deviator_kpa;
  };
  struct Fit {
    double cohesion_kpa = 0, friction_angle_deg = 0;
    std::optional<double> residual_kpa, cohesion_se_kpa;  // residual_kpa: the fit's rms misfit
    int points = 0;
  };
  store::SoilTestRecord record;
  std::vector<Test> tests;          // in the record's order
  std::vector<StrainCurve> curves;  // deviator against axial strain, per confining pressure
  std::optional<Fit> fit;           // over the peaks; null: one confining pressure (one circle cannot separate c from phi)
  // Over the residuals (each test's residual_deviator_kpa, the post-peak plateau): the soil's c
  // and phi once it has failed. Null as `fit` is, and for a record older than the residual fit.
  std::optional<Fit> residual_fit;
  std::optional<double> porosity, bulk_porosity, spheres, bonds;  // the specimen's
};
TriaxialView triaxial_view(store::SoilTestRecord record);
// The newest triaxial record of `soil` (a soil model's name, or a preset's as printed), read.
std::optional<TriaxialView> newest_triaxial(store::SoilTests& tests, const std::string& soil);

}  // namespace furrow::comparison

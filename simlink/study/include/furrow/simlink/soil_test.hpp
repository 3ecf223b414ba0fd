#pragma once
// The virtual soil laboratory (docs/soil-tests.md): a triaxial cell and a direct shear box
// filled with a preset's soil (its radii, density, contacts and bonds), so that a calibrated
// DEM soil can be read as a soil: cohesion c and internal friction angle phi.
//
//   TriaxialSpec t;  t.confining_kpa = {25, 50, 100};
//   TriaxialResult r = run_triaxial(SimPreset::load("quick"), t);
//   r.mohr_coulomb->cohesion_kpa ...           (the envelope of the peaks)
//   r.mohr_coulomb_residual->cohesion_kpa ...  (of the post-peak plateau: what is left once it failed)
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/simlink/subsoiler.hpp"

namespace furrow::simlink {

// A Mohr-Coulomb envelope fitted to failure points (least squares). For a triaxial series the
// fit is sigma_1f = a + b sigma_3 (phi = asin((b-1)/(b+1)), c = a / (2 sqrt b)); for a shear
// box tau_f = c + sigma_n tan(phi). residual_kpa: root mean square misfit of the fitted quantity
// (sigma_1f or tau_f) at the points, the fit's own measure of how well one line describes them.
struct MohrCoulombFit {
  double cohesion_kpa = 0, friction_angle_deg = 0, residual_kpa = 0;
  // The standard error of c from the fit's residual (the intercept's, over 2 sqrt(N_phi) for a
  // triaxial series); NaN with two points (no degree of freedom left).
  double cohesion_se_kpa = 0;
  std::size_t points = 0;
  nlohmann::json to_json() const;
};
// Needs two or more distinct pressures; throws Error otherwise (one Mohr circle cannot separate
// c from phi).
MohrCoulombFit fit_triaxial_envelope(const std::vector<double>& sigma3_kpa, const std::vector<double>& sigma1_failure_kpa);
MohrCoulombFit fit_shear_envelope(const std::vector<double>& normal_kpa, const std::vector<double>& shear_failure_kpa);

// How the specimen is made and loaded. The soil (radii, density, soil contact, bond) is the
// preset's bed; walls and platens are frictionless (a lubricated cell: no end restraint).
struct SoilSampleSpec {
  std::int64_t spheres = 5000;
  std::uint64_t seed = 1;
  // "preset": the preset's bond (made between the spheres touching at the bonding pressure);
  // "none": an unbonded specimen of the same soil.
  std::string bonds = "preset";
  std::optional<double> bond_strength_pa;  // overrides normal and shear strength (bonds "preset")
  std::optional<double> friction;          // overrides the soil-soil friction
  // The isotropic stress at which the specimen is compacted and bonded: the bed's own stress at
  // the tool's depth is a few kPa (rho g z = 1.6e3 x 9.81 x 0.22 = 3.5 kPa).
  double bonding_pressure_kpa = 5;
  // Friction while the cloud is compacted: lower packs denser. Chosen so that the specimen's
  // porosity lands near the bed's 0.40 (docs/soil-tests.md reports the porosity obtained).
  double compaction_friction = 0.2;
  double time_step_safety = 0.5;  // of the stable step with the bonds counted
};

struct TriaxialSpec {
  SoilSampleSpec sample;
  std::vector<double> confining_kpa{25, 50, 100};
  double final_axial_strain = 0.15;
  // The axial strain rate from the inertial number I = rate d_mean sqrt(rho / sigma_3) at the
  // lowest confining pressure (I <= 1e-3 is the usual quasi-static bound); rate_per_s > 0
  // sets it directly.
  double inertial_number = 1e-3;
  double strain_rate_per_s = 0;
  int curve_points = 200;
  nlohmann::json to_json() const;
};

// The specimen before loading, shared by every confining pressure of a series.
struct SampleInfo {
  std::size_t spheres = 0, bonds = 0;
  double porosity = 0;       // interior (one largest diameter in from the walls), as the bed's
  double bulk_porosity = 0;  // the whole cell
  double side_m[3] = {0, 0, 0};
  double radius_min_m = 0, radius_max_m = 0, mean_diameter_m = 0;
  double time_step_s = 0;
  std::int64_t compaction_steps = 0;
  double build_wall_time_s = 0;
  nlohmann::json to_json() const;
};

struct TriaxialCurve {
  double confining_kpa = 0;
  std::vector<double> axial_strain, volumetric_strain;  // compression positive
  std::vector<double> deviator_kpa, sigma1_kpa, sigma3_kpa;
  std::vector<std::int64_t> bonds_broken;
  double peak_deviator_kpa = 0, axial_strain_at_peak = 0;
  double residual_deviator_kpa = 0;  // mean over the last tenth of the strain
  // The peak came before that last tenth: the residual is a post-peak value. False for a curve
  // that still rises (or peaks) at the end of loading, whose "residual" is its end.
  bool residual_after_peak = false;
  // Largest |sigma_3 - target| / target over the loading, each lateral axis (x, y) on its own:
  // how well the servo held the confining pressure.
  double servo_max_error = 0, servo_mean_error = 0;
  double strain_rate_per_s = 0, inertial_number = 0;
  std::int64_t steps = 0;
  double wall_time_s = 0;
  nlohmann::json to_json() const;  // the figures, not the curves
};

struct TriaxialResult {
  std::string preset;
  TriaxialSpec spec;
  SampleInfo sample;
  std::vector<TriaxialCurve> tests;
  std::optional<MohrCoulombFit> mohr_coulomb;  // over the peaks, with two or more confining pressures
  // Over the residuals (residual_deviator_kpa, the post-peak plateau): the remoulded soil's c and phi.
  std::optional<MohrCoulombFit> mohr_coulomb_residual;
  double wall_time_s = 0;
  nlohmann::json to_json() const;
  void write_h5(const std::filesystem::path& file) const;  // curves + summary (docs/soil-tests.md)
};

// A triaxial series' envelopes from its curves: over the peaks (sigma_1f = sigma_3 + the peak
// deviator) and over the residuals (sigma_3 + residual_deviator_kpa, the mean over the last tenth
// of the strain: the post-peak plateau of a soil that has failed, or the end of a curve that
// still hardens). nullopt with fewer than two distinct confining pressures.
std::optional<MohrCoulombFit> peak_envelope(const std::vector<TriaxialCurve>& tests);
std::optional<MohrCoulombFit> residual_envelope(const std::vector<TriaxialCurve>& tests);

// Progress over the whole series, from the stepping thread.
// threads > 0 sets the OpenMP thread count.
TriaxialResult run_triaxial(const SimPreset& preset, const TriaxialSpec& spec, const ProgressFn& progress = {}, int threads = 0);

// Checks the spec against the preset; throws Error naming the field.
void validate(const SimPreset& preset, const TriaxialSpec& spec);

// ---- the direct shear box -------------------------------------------------------------------

// A square box of side L in two halves (the lower one driven along x, the upper one held), the
// specimen filled one-dimensionally to the bonding pressure, bonded, brought to the normal
// stress by the top platen's servo (a constant normal load), then sheared at constant speed.
struct ShearBoxSpec {
  SoilSampleSpec sample;
  std::vector<double> normal_kpa{25, 50, 100};
  double height_over_side = 0.6;        // the specimen's height over its side after filling
  double final_displacement_ratio = 0.1;  // shear displacement at which loading stops, over L
  // The shear speed from the inertial number with the shear band taken as ten mean diameters
  // thick: v = 10 I sqrt(sigma_n / rho) at the lowest normal stress; speed_mps > 0 sets it.
  double inertial_number = 1e-3;
  double speed_mps = 0;
  int curve_points = 200;
  nlohmann::json to_json() const;
};

struct ShearCurve {
  double normal_kpa = 0;
  // Stresses on the nominal area L^2 (the constant normal load over the box's plan, as a
  // laboratory reports them); dilation: the top platen's rise.
  std::vector<double> displacement_m, shear_kpa, normal_measured_kpa, dilation_m;
  std::vector<std::int64_t> bonds_broken;
  double peak_shear_kpa = 0, displacement_at_peak_m = 0;
  double residual_shear_kpa = 0;  // mean over the last tenth of the displacement
  bool residual_after_peak = false;  // the peak came before that last tenth (as the triaxial's)
  double servo_max_error = 0, servo_mean_error = 0;  // of the normal stress, as the triaxial's
  std::size_t spheres_outside = 0;  // at the end, centres outside their half of the box (0 expected)
  double speed_mps = 0, inertial_number = 0;
  std::int64_t steps = 0;
  double wall_time_s = 0;
  nlohmann::json to_json() const;
};

struct ShearResult {
  std::string preset;
  ShearBoxSpec spec;
  SampleInfo sample;
  std::vector<ShearCurve> tests;
  std::optional<MohrCoulombFit> mohr_coulomb;  // tau_f = c + sigma_n tan(phi) over the peaks
  std::optional<MohrCoulombFit> mohr_coulomb_residual;  // the same over residual_shear_kpa
  double wall_time_s = 0;
  nlohmann::json to_json() const;
  void write_h5(const std::filesystem::path& file) const;
};

// A shear series' envelopes over its peaks and over its residuals (residual_shear_kpa, the mean
// over the last tenth of the displacement); nullopt with fewer than two distinct normal stresses.
std::optional<MohrCoulombFit> peak_envelope(const std::vector<ShearCurve>& tests);
std::optional<MohrCoulombFit> residual_envelope(const std::vector<ShearCurve>& tests);

void validate(const SimPreset& preset, const ShearBoxSpec& spec);
ShearResult run_shear_box(const SimPreset& preset, const ShearBoxSpec& spec, const ProgressFn& progress = {}, int threads = 0);

}  // namespace furrow::simlink

#pragma once
// The soil laboratory's shared parts (internal to the study room): the cell of six walls, the
// wall servo, compaction of a specimen, the soil's materials. soil_test.cpp (triaxial) and
// shear_box.cpp use them.
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include "furrow/simlink/soil_test.hpp"
#include "furrow/dem/world.hpp"
#include "furrow/h5/h5.hpp"
#include "sphere_cloud.hpp"

namespace furrow::simlink::soil_lab {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr int kServoEvery = 10;  // steps between servo updates (the walls keep their speed in between)

std::string num(double v);

// The six walls of the cell, as planes: 0 x_min, 1 x_max, 2 y_min, 3 y_max, 4 z_min (bottom
// platen), 5 z_max (top platen). Planes, not rectangles, so that walls sliding past each other
// never open a gap at an edge.
struct Cell {
  int wall[6] = {0, 0, 0, 0, 0, 0};
};

Cell add_cell(World& w, Vec3 lo, Vec3 hi, int material);
double wall_coordinate(const World& w, const Cell& c, int k);
Vec3 cell_size(const World& w, const Cell& c);
// The normal stress (Pa, compression positive) the spheres put on wall k at the last force
// evaluation: the load against the wall's inward normal over the face's current area.
double wall_stress(const World& w, const Cell& c, int k);

// The PFC servo with an integral part: a wall moves inward at G (e + I), e = target - measured,
// I the running sum of beta e. G is chosen so that one update interval changes the wall's stress
// by at most `alpha` of the error if the wall's contacts were springs of the wall stiffness in
// parallel (an upper bound of the specimen's stiffness, so the loop does not overshoot); the
// integral part carries the steady speed a dilating or contracting specimen needs, which a
// proportional servo alone can only get from a standing error. Capped at v_max.
struct Servo {
  double wall_stiffness_n_per_m = 0, dt = 0, alpha = 1.0, beta = 0.3, v_max = 0.2;
  double integral[8] = {0, 0, 0, 0, 0, 0, 0, 0};  // Pa, per servo slot
  // The inward speed for slot k (a wall) of face `area` whose stress reads `measured_pa`.
  double speed(int k, double area, double measured_pa, double target_pa, double contacts) {
    const double gain = alpha * area / (wall_stiffness_n_per_m * std::max(1.0, contacts) * kServoEvery * dt);
    const double e = target_pa - measured_pa;
    integral[k] = std::clamp(integral[k] + beta * e, -v_max / gain, v_max / gain);
    return std::clamp(gain * (e + integral[k]), -v_max, v_max);
  }
  void drive(World& w, const Cell& c, int k, double target_pa) {
    const Vec3 s = cell_size(w, c);
    const double area = k < 2 ? s.y * s.z : (k < 4 ? s.x * s.z : s.x * s.y);
    const double v = speed(k, area, wall_stress(w, c, k), target_pa, double(w.contacts().boundaries) / 6.0);
    w.set_wall_velocity(c.wall[k], v * w.boundaries().wall(c.wall[k]).normal);
  }
  void reset() { std::fill(std::begin(integral), std::end(integral), 0.0); }
};

// Largest |stress - target| / target over walls [first, last).
double stress_error(const World& w, const Cell& c, int first, int last, double target_pa);
// Servo updates (drive, then kServoEvery steps) until error() < tol for 50 updates in a row
// with size() (the cell's volume, the specimen's height) steady to 1e-4 over them, or max_steps.
struct AtRest {
  std::int64_t steps = 0;
  bool settled = false;
};
AtRest until_at_rest(World& w, const std::function<void()>& drive, const std::function<double()>& error,
                     const std::function<double()>& size, double tol, std::int64_t max_steps,
                     const std::function<void(double)>& tick);
// Servo walls [first, last) to target until all are within `tol` for 50 updates in a row with
// the cell's volume steady (under 1e-4 over them); the walls are then stopped and the servo's
// integrals cleared. Returns the steps; throws after max.
std::int64_t hold_stress(World& w, const Cell& c, Servo& servo, int first, int last, double target_pa, double tol,
                         std::int64_t max_steps, const std::string& what, const std::function<void(double)>& tick);
double solid_volume(const World& w);
// The soil (material 0) and wall (returned in wall_material) materials: the preset's soil
// contact with friction mu, frictionless undamped walls, the preset's bond unless bonds "none".
int set_up_materials(World& w, const SimPreset& p, const SoilSampleSpec& s, double mu, int& wall_material);
// compaction: without the contacts' cohesion and rolling resistance (the loose cloud packed).
World soil_world(const SimPreset& p, const SoilSampleSpec& s, double mu, const SphereCloud& sp, int& wall_material,
                 bool compaction);

struct Compacted {
  SphereCloud spheres;
  Vec3 lo, hi;  // the cell's walls at the end
  double mean_diameter_m = 0, time_step_s = 0;
  std::int64_t steps = 0;
};
// The specimen's spheres drawn from the preset's radii, placed loose and compacted to the
// bonding pressure with the compaction friction: isotropically in a cube (height_over_side 0)
// or one-dimensionally (the top wall alone on the servo) in a column of square footprint sized
// so that the compacted specimen is about that tall over its side.
Compacted compact(const SimPreset& p, const SoilSampleSpec& s, double height_over_side, const std::function<void(double)>& tick);

// Bonds the specimen at rest (bonds "preset": every touching pair) and describes it: spheres,
// bonds, the box [lo, lo + size], its porosity (whole and interior) and how it was made.
SampleInfo bond_and_describe(World& w, const SimPreset& p, const SoilSampleSpec& s, const Compacted& packed, Vec3 lo, Vec3 size,
                             std::int64_t steps, std::chrono::steady_clock::time_point t0);

// The specimen's fields, checked against the preset; throws Error naming the field.
void validate_sample(const SimPreset& preset, const SoilSampleSpec& s);
nlohmann::json sample_spec_json(const SoilSampleSpec& s);

// A series' summary (docs/soil-tests.md): kind, preset, spec, sample, the tests, the fits over the
// peaks and over the residuals.
template <class Result>
nlohmann::json result_json(const char* kind, const Result& r) {
  nlohmann::json t = nlohmann::json::array();
  for (const auto& c : r.tests) t.push_back(c.to_json());
  nlohmann::json j = {{"kind", kind}, {"preset", r.preset}, {"spec", r.spec.to_json()}, {"sample", r.sample.to_json()},
                      {"tests", t}, {"wall_time_s", r.wall_time_s}};
  j["mohr_coulomb"] = r.mohr_coulomb ? r.mohr_coulomb->to_json() : nlohmann::json(nullptr);
  j["mohr_coulomb_residual"] = r.mohr_coulomb_residual ? r.mohr_coulomb_residual->to_json() : nlohmann::json(nullptr);
  return j;
}

// The HDF5 file of a series (format furrow-soiltest-1): root attributes (with peak_ and
// residual_cohesion_kpa and _friction_angle_deg from the summary's fits), then `fill` writes
// test k's attributes and curves into group tests/k. Written beside and renamed into place.
void write_soil_test_h5(const std::filesystem::path& file, const std::string& kind, const std::string& preset,
                        const nlohmann::json& summary, std::size_t tests,
                        const std::function<void(const h5::Group& g, std::size_t k)>& fill);

}  // namespace furrow::simlink::soil_lab

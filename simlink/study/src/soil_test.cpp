// The virtual triaxial cell (docs/soil-tests.md): a cuboid specimen of the preset's soil between
// six frictionless walls, compacted and bonded at a low isotropic stress, brought to the
// confining pressure, then compressed axially at a constant strain rate while the four lateral
// walls are servo-controlled to hold the confining pressure (the PFC / YADE arrangement).
#include "furrow/simlink/soil_test.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include <omp.h>

#include "furrow/common/error.hpp"
#include "furrow/dem/world.hpp"
#include "furrow/h5/h5.hpp"
#include "soil_lab.hpp"

namespace furrow::simlink {

namespace soil_lab {


std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

// Least squares y = a + b x with the root mean square residual.
struct Line {
  double a = 0, b = 0, rms = 0;
  double se_a = std::numeric_limits<double>::quiet_NaN(), se_b = std::numeric_limits<double>::quiet_NaN();
};
Line fit_line(const std::vector<double>& x, const std::vector<double>& y, const std::string& what) {
  if (x.size() != y.size()) throw Error(what + ": " + std::to_string(x.size()) + " pressures but " + std::to_string(y.size()) + " failure values");
  std::vector<double> distinct = x;
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  if (distinct.size() < 2)
    throw Error(what + ": needs failure points at two or more distinct pressures (one Mohr circle cannot separate c from phi)");
  const double n = double(x.size());
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / n, my = std::accumulate(y.begin(), y.end(), 0.0) / n;
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) sxx += (x[i] - mx) * (x[i] - mx), sxy += (x[i] - mx) * (y[i] - my);
  Line l;
  l.b = sxy / sxx;
  l.a = my - l.b * mx;
  double ss = 0;
  for (std::size_t i = 0; i < x.size(); ++i) ss += (y[i] - l.a - l.b * x[i]) * (y[i] - l.a - l.b * x[i]);
  l.rms = std::sqrt(ss / n);
  // Standard errors of intercept and slope (n - 2 degrees of freedom; none with two points).
  if (x.size() > 2) {
    const double s2 = ss / (n - 2);
    l.se_a = std::sqrt(s2 * (1 / n + mx * mx / sxx));
    l.se_b = std::sqrt(s2 / sxx);
  }
  return l;
}


Cell add_cell(World& w, Vec3 lo, Vec3 hi, int material) {
  Cell c;
  const Vec3 normals[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  const char* names[6] = {"x_min", "x_max", "y_min", "y_max", "bottom", "top"};
  for (int k = 0; k < 6; ++k) {
    Wall wl;
    wl.name = std::string("cell.") + names[k];
    wl.point = (k % 2 == 0) ? lo : hi;
    wl.normal = normals[k];
    wl.u = k < 4 ? Vec3{0, 0, 1} : Vec3{1, 0, 0};
    wl.v = cross(wl.normal, wl.u);
    wl.material = material;
    c.wall[k] = w.add_wall(wl);
  }
  return c;
}

double wall_coordinate(const World& w, const Cell& c, int k) {
  const int id = c.wall[k];
  const Vec3 p = w.boundaries().wall(id).point + w.boundaries().wall_offset(id);
  return k < 2 ? p.x : (k < 4 ? p.y : p.z);
}

Vec3 cell_size(const World& w, const Cell& c) {
  return {wall_coordinate(w, c, 1) - wall_coordinate(w, c, 0), wall_coordinate(w, c, 3) - wall_coordinate(w, c, 2),
          wall_coordinate(w, c, 5) - wall_coordinate(w, c, 4)};
}

// The normal stress (Pa, compression positive) the spheres put on wall k at the last force
// evaluation: the load against the wall's inward normal over the face's current area.
double wall_stress(const World& w, const Cell& c, int k) {
  const Vec3 s = cell_size(w, c);
  const double area = k < 2 ? s.y * s.z : (k < 4 ? s.x * s.z : s.x * s.y);
  const int id = c.wall[k];
  return -dot(w.boundaries().wall_load(id).force, w.boundaries().wall(id).normal) / area;
}


double stress_error(const World& w, const Cell& c, int first, int last, double target_pa) {
  double e = 0;
  for (int k = first; k < last; ++k) e = std::max(e, std::abs(wall_stress(w, c, k) - target_pa) / target_pa);
  return e;
}

AtRest until_at_rest(World& w, const std::function<void()>& drive, const std::function<double()>& error,
                     const std::function<double()>& size, double tol, std::int64_t max_steps,
                     const std::function<void(double)>& tick) {
  // At rest, not passing through: within tol for 50 updates in a row (500 steps) with the size
  // changed by under 1e-4 over them. A stress met on the way (a loose packing still collapsing,
  // walls still moving) restarts the window.
  constexpr int kWindow = 50;
  AtRest r;
  int in_a_row = 0;
  double start = size();
  while (r.steps < max_steps && !r.settled) {
    drive();
    w.step(kServoEvery);
    r.steps += kServoEvery;
    if (error() < tol) {
      if (in_a_row++ == 0) start = size();
      if (in_a_row >= kWindow) {
        if (std::abs(size() - start) < 1e-4 * start) r.settled = true;
        else in_a_row = 0;
      }
    } else {
      in_a_row = 0;
    }
    if (tick && r.steps % 1000 == 0) tick(double(r.steps) / double(max_steps));
  }
  return r;
}

std::int64_t hold_stress(World& w, const Cell& c, Servo& servo, int first, int last, double target_pa, double tol,
                         std::int64_t max_steps, const std::string& what, const std::function<void(double)>& tick) {
  const AtRest r = until_at_rest(
      w, [&] { for (int k = first; k < last; ++k) servo.drive(w, c, k, target_pa); },
      [&] { return stress_error(w, c, first, last, target_pa); },
      [&] {
        const Vec3 s = cell_size(w, c);
        return s.x * s.y * s.z;
      },
      tol, max_steps, tick);
  for (int k = 0; k < 6; ++k) w.set_wall_velocity(c.wall[k], {});
  servo.reset();
  if (!r.settled)
    throw Error(what + ": the walls did not come to rest at " + num(target_pa / 1000) + " kPa within " + std::to_string(max_steps) +
                " steps (largest error " + num(100 * stress_error(w, c, first, last, target_pa)) + " %)");
  return r.steps;
}

double solid_volume(const World& w) {
  double v = 0;
  for (const double r : w.particles().radius) v += 4.0 / 3.0 * kPi * r * r * r;
  return v;
}

// The specimen has the preset's bonds: asked for, and the preset's soil has them (a soil whose
// cohesion is in its contacts, "bonds": "none", has none in the cell either).
bool bonded(const SimPreset& p, const SoilSampleSpec& s) { return s.bonds == "preset" && p.install_bonds; }

// Materials, contacts and walls of the cell for the preset's soil with soil-soil friction mu.
int set_up_materials(World& w, const SimPreset& p, const SoilSampleSpec& s, double mu, int& wall_material, bool compaction) {
  const int soil = w.add_material({"soil", p.bed.density_kg_per_m3});
  wall_material = w.add_material({"cell", 7850});
  // The specimen is compacted without the contacts' cohesion and rolling resistance, as a bed is
  // settled, and has them from the rest at the bonding pressure on.
  ContactLaw::Params soil_c = compaction ? p.bed.soil.without_parts() : p.bed.soil;
  ContactLaw::set_friction(soil_c, mu);
  ContactLaw::Params wall_c = p.bed.wall;
  ContactLaw::set_friction(wall_c, 0);  // a lubricated cell: no end restraint, no membrane friction
  // No dashpot at the walls either: a wall's viscous force follows its own speed at once, which
  // the servo would read as stress and fight (with the bin's 0.8 the loop is unstable at any
  // useful gain). The soil's contacts keep their damping.
  ContactLaw::remove_damping(wall_c);
  w.set_contact(soil, soil, soil_c);
  w.set_contact(soil, wall_material, wall_c);
  if (bonded(p, s)) {
    ParallelBondModel b = p.bed.bond;
    if (s.bond_strength_pa) b.normal_strength_pa = b.shear_strength_pa = *s.bond_strength_pa;
    w.set_bond_model(soil, soil, b);
  }
  return soil;
}

World soil_world(const SimPreset& p, const SoilSampleSpec& s, double mu, const SphereCloud& sp, int& wall_material,
                 bool compaction) {
  World w;
  add_spheres(w, sp, set_up_materials(w, p, s, mu, wall_material, compaction));
  w.set_gravity({0, 0, 0});  // a laboratory specimen: its weight is negligible against 25-100 kPa
  return w;
}

Compacted compact(const SimPreset& p, const SoilSampleSpec& s, double height_over_side, const std::function<void(double)>& tick) {
  const double r_min = p.bed.radius_min_m, r_max = p.bed.radius_min_m * p.bed.radius_ratio;
  std::mt19937_64 gen(s.seed);
  std::vector<double> radii;
  double vol = 0;
  for (std::int64_t k = 0; k < s.spheres; ++k) {
    radii.push_back(r_min + (r_max - r_min) * unit_random(gen));
    vol += 4.0 / 3.0 * kPi * radii.back() * radii.back() * radii.back();
  }
  Compacted out;
  out.mean_diameter_m = 2 * std::accumulate(radii.begin(), radii.end(), 0.0) / double(radii.size());
  std::sort(radii.begin(), radii.end(), std::greater<>());
  // The loose cloud at solid fraction 0.25 (random placement finds room quickly): a cube, or a
  // column whose footprint gives the asked height over side once compacted to porosity 0.40.
  const double footprint_m = height_over_side > 0 ? std::cbrt(vol / (0.6 * height_over_side)) : 0.0;
  const Vec3 size = footprint_m > 0 ? Vec3{footprint_m, footprint_m, vol / (0.25 * footprint_m * footprint_m)}
                                    : Vec3{std::cbrt(vol / 0.25), std::cbrt(vol / 0.25), std::cbrt(vol / 0.25)};
  SphereCloud cloud;
  place_at_random(radii, r_max, {0, 0, 0}, size, gen, cloud, "soiltest: specimen");
  // Compaction with reduced friction and local damping: all six walls on the servo (isotropic),
  // or the top alone with the sides fixed (one-dimensional, as a shear box is filled).
  int wall_mat = 0;
  World w = soil_world(p, s, std::min(s.compaction_friction, s.friction.value_or(ContactLaw::friction(p.bed.soil))), cloud,
                       wall_mat, true);
  const Cell c = add_cell(w, {0, 0, 0}, size, wall_mat);
  out.time_step_s = s.time_step_safety * w.stable_time_step(bonded(p, s));
  w.set_time_step(out.time_step_s);
  w.set_local_damping(0.7);
  Servo servo;
  servo.wall_stiffness_n_per_m = ContactLaw::normal_stiffness(p.bed.wall);
  servo.dt = out.time_step_s;
  out.steps = hold_stress(w, c, servo, footprint_m > 0 ? 5 : 0, 6, s.bonding_pressure_kpa * 1000, 0.01, 2000000,
                          "soiltest: compaction", tick);
  out.spheres = take_spheres(w);
  out.lo = {wall_coordinate(w, c, 0), wall_coordinate(w, c, 2), wall_coordinate(w, c, 4)};
  out.hi = {wall_coordinate(w, c, 1), wall_coordinate(w, c, 3), wall_coordinate(w, c, 5)};
  return out;
}

SampleInfo bond_and_describe(World& w, const SimPreset& p, const SoilSampleSpec& s, const Compacted& packed, Vec3 lo, Vec3 size,
                             std::int64_t steps, std::chrono::steady_clock::time_point t0) {
  SampleInfo info;
  info.bonds = bonded(p, s) ? w.bond_all_within(0.0) : 0;
  info.spheres = w.num_particles();
  info.side_m[0] = size.x, info.side_m[1] = size.y, info.side_m[2] = size.z;
  info.bulk_porosity = 1 - solid_volume(w) / (size.x * size.y * size.z);
  // Measured as the bed's is: one largest diameter in from every wall (the layer at a wall is
  // looser), so the two porosities compare.
  const double r_max = p.bed.radius_min_m * p.bed.radius_ratio, m = 2 * r_max;
  const auto& q = w.particles();
  info.porosity = porosity_in_box(q.x, q.y, q.z, q.radius, lo + Vec3{m, m, m}, lo + size - Vec3{m, m, m});
  info.radius_min_m = p.bed.radius_min_m, info.radius_max_m = r_max;
  info.mean_diameter_m = packed.mean_diameter_m;
  info.time_step_s = packed.time_step_s;
  info.compaction_steps = steps;
  info.build_wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return info;
}

}  // namespace soil_lab

namespace {

using namespace soil_lab;

struct Specimen {
  World world;
  Cell cell;
  Servo servo;
  SampleInfo info;
};

Specimen make_specimen(const SimPreset& p, const SoilSampleSpec& s, const std::function<void(double)>& tick) {
  const auto t0 = std::chrono::steady_clock::now();
  const Compacted packed = compact(p, s, 0.0, [&](double f) { if (tick) tick(0.5 * f); });
  // The real friction (a new world from the positions: the contact table is set-up data), at
  // rest again under the same stress, then the bonds between touching spheres.
  Specimen b;
  int wall_mat = 0;
  b.world = soil_world(p, s, s.friction.value_or(ContactLaw::friction(p.bed.soil)), packed.spheres, wall_mat, false);
  b.cell = add_cell(b.world, packed.lo, packed.hi, wall_mat);
  b.world.set_time_step(packed.time_step_s);
  b.servo.wall_stiffness_n_per_m = ContactLaw::normal_stiffness(p.bed.wall);
  b.servo.dt = packed.time_step_s;
  b.world.set_local_damping(0.7);
  std::int64_t steps = packed.steps;
  steps += hold_stress(b.world, b.cell, b.servo, 0, 6, s.bonding_pressure_kpa * 1000, 0.01, 2000000,
                       "soiltest: rest at the bonding pressure", [&](double f) { if (tick) tick(0.5 + 0.5 * f); });
  const Vec3 lo{wall_coordinate(b.world, b.cell, 0), wall_coordinate(b.world, b.cell, 2), wall_coordinate(b.world, b.cell, 4)};
  b.info = bond_and_describe(b.world, p, s, packed, lo, cell_size(b.world, b.cell), steps, t0);
  return b;
}

TriaxialCurve shear(Specimen sp, const TriaxialSpec& spec, double sigma3_kpa, double rate, double density,
                    const std::function<void(double)>& tick) {
  const auto t0 = std::chrono::steady_clock::now();
  World& w = sp.world;
  const Cell& c = sp.cell;
  const double target = sigma3_kpa * 1000;
  TriaxialCurve out;
  out.confining_kpa = sigma3_kpa;
  out.strain_rate_per_s = rate;
  out.inertial_number = rate * sp.info.mean_diameter_m * std::sqrt(density / target);
  // Consolidation to the confining pressure (isotropic), with the bonds in place.
  w.set_local_damping(0.7);
  hold_stress(w, c, sp.servo, 0, 6, target, 0.01, 2000000, "soiltest: consolidation to " + num(sigma3_kpa) + " kPa", {});
  // Axial loading: no local damping (the contacts' own viscous damping only), platens at
  // constant speed, lateral walls on the servo with a cap well above the platens' speed.
  w.set_local_damping(0);
  const Vec3 s0 = cell_size(w, c);
  const double h0 = s0.z, v0 = s0.x * s0.y * s0.z;
  const double platen_speed = 0.5 * rate * h0;
  Servo lateral = sp.servo;
  lateral.v_max = std::max(20 * platen_speed, 1e-3);
  const std::int64_t total = std::int64_t(std::ceil(spec.final_axial_strain / rate / w.time_step()));
  const std::int64_t record_every = std::max<std::int64_t>(kServoEvery, total / std::max(10, spec.curve_points));
  const auto broken0 = w.bonds().counts().broken_tensile + w.bonds().counts().broken_shear;
  w.set_wall_velocity(c.wall[4], {0, 0, platen_speed});
  w.set_wall_velocity(c.wall[5], {0, 0, -platen_speed});
  double err_sum = 0, acc_x = 0, acc_y = 0, acc_1 = 0;
  std::size_t err_n = 0, acc_n = 0;
  std::int64_t done = 0, next_record = 0;
  while (done < total) {
    for (int k = 0; k < 4; ++k) lateral.drive(w, c, k, target);
    w.step(kServoEvery);
    done += kServoEvery;
    // The servo's accuracy per lateral axis (both walls of an axis averaged, as a cell's
    // pressure gauge reads it, and over each record interval, a gauge's finite bandwidth),
    // from 0.2 % of strain on (the platens' start).
    const Vec3 s = cell_size(w, c);
    const double ea = (h0 - s.z) / h0;
    const double sx = 0.5 * (wall_stress(w, c, 0) + wall_stress(w, c, 1)), sy = 0.5 * (wall_stress(w, c, 2) + wall_stress(w, c, 3));
    acc_x += sx, acc_y += sy, acc_1 += 0.5 * (wall_stress(w, c, 4) + wall_stress(w, c, 5)), ++acc_n;
    if (done >= next_record || done >= total) {
      next_record += record_every;
      const double mx = acc_x / acc_n, my = acc_y / acc_n, s1 = acc_1 / acc_n, s3 = 0.5 * (mx + my);
      acc_x = acc_y = acc_1 = 0, acc_n = 0;
      if (ea > 0.002) {
        for (const double sv : {mx, my}) {
          const double e = std::abs(sv - target) / target;
          out.servo_max_error = std::max(out.servo_max_error, e);
          err_sum += e, ++err_n;
        }
      }
      out.axial_strain.push_back(ea);
      out.volumetric_strain.push_back((v0 - s.x * s.y * s.z) / v0);
      out.sigma1_kpa.push_back(s1 / 1000);
      out.sigma3_kpa.push_back(s3 / 1000);
      out.deviator_kpa.push_back((s1 - s3) / 1000);
      const auto bc = w.bonds().counts();
      out.bonds_broken.push_back(std::int64_t(bc.broken_tensile + bc.broken_shear - broken0));
      if (tick) tick(double(done) / double(total));
    }
  }
  out.servo_mean_error = err_n ? err_sum / double(err_n) : 0;
  out.steps = done;
  const auto peak = std::max_element(out.deviator_kpa.begin(), out.deviator_kpa.end());
  out.peak_deviator_kpa = *peak;
  out.axial_strain_at_peak = out.axial_strain[std::size_t(peak - out.deviator_kpa.begin())];
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < out.axial_strain.size(); ++i)
    if (out.axial_strain[i] >= 0.9 * spec.final_axial_strain) sum += out.deviator_kpa[i], ++n;
  out.residual_deviator_kpa = n ? sum / double(n) : out.deviator_kpa.back();
  out.residual_after_peak = out.axial_strain_at_peak < 0.9 * spec.final_axial_strain;
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace

MohrCoulombFit fit_triaxial_envelope(const std::vector<double>& sigma3_kpa, const std::vector<double>& sigma1_failure_kpa) {
  const Line l = fit_line(sigma3_kpa, sigma1_failure_kpa, "Mohr-Coulomb fit (triaxial)");
  MohrCoulombFit f;
  f.points = sigma3_kpa.size();
  f.residual_kpa = l.rms;
  // N_phi = b; below 1 the envelope would have a negative friction angle: reported as it is.
  f.friction_angle_deg = std::asin(std::clamp((l.b - 1) / (l.b + 1), -1.0, 1.0)) / kDeg;
  f.cohesion_kpa = l.b > 0 ? l.a / (2 * std::sqrt(l.b)) : 0;
  f.cohesion_se_kpa = l.b > 0 ? l.se_a / (2 * std::sqrt(l.b)) : l.se_a;
  return f;
}

MohrCoulombFit fit_shear_envelope(const std::vector<double>& normal_kpa, const std::vector<double>& shear_failure_kpa) {
  const Line l = fit_line(normal_kpa, shear_failure_kpa, "Mohr-Coulomb fit (shear box)");
  MohrCoulombFit f;
  f.points = normal_kpa.size();
  f.residual_kpa = l.rms;
  f.friction_angle_deg = std::atan(l.b) / kDeg;
  f.cohesion_kpa = l.a;
  f.cohesion_se_kpa = l.se_a;
  return f;
}

namespace {
// The envelope over one figure of each curve (sigma_1f for a triaxial series, tau_f for a shear
// box); nullopt with fewer than two distinct pressures.
template <class Curve, class Fit>
std::optional<MohrCoulombFit> envelope_over(const std::vector<Curve>& tests, double Curve::*pressure,
                                            const std::function<double(const Curve&)>& failure, Fit fit) {
  std::vector<double> p, f;
  for (const auto& c : tests) p.push_back(c.*pressure), f.push_back(failure(c));
  try {
    return fit(p, f);
  } catch (const Error&) {
    return std::nullopt;  // one pressure (or one repeated): one point, no envelope
  }
}
}  // namespace

std::optional<MohrCoulombFit> peak_envelope(const std::vector<TriaxialCurve>& tests) {
  return envelope_over<TriaxialCurve>(tests, &TriaxialCurve::confining_kpa,
                                      [](const TriaxialCurve& c) { return c.confining_kpa + c.peak_deviator_kpa; },
                                      fit_triaxial_envelope);
}
std::optional<MohrCoulombFit> residual_envelope(const std::vector<TriaxialCurve>& tests) {
  return envelope_over<TriaxialCurve>(tests, &TriaxialCurve::confining_kpa,
                                      [](const TriaxialCurve& c) { return c.confining_kpa + c.residual_deviator_kpa; },
                                      fit_triaxial_envelope);
}
std::optional<MohrCoulombFit> peak_envelope(const std::vector<ShearCurve>& tests) {
  return envelope_over<ShearCurve>(tests, &ShearCurve::normal_kpa, [](const ShearCurve& c) { return c.peak_shear_kpa; },
                                   fit_shear_envelope);
}
std::optional<MohrCoulombFit> residual_envelope(const std::vector<ShearCurve>& tests) {
  return envelope_over<ShearCurve>(tests, &ShearCurve::normal_kpa, [](const ShearCurve& c) { return c.residual_shear_kpa; },
                                   fit_shear_envelope);
}

nlohmann::json MohrCoulombFit::to_json() const {
  nlohmann::json j = {{"cohesion_kpa", cohesion_kpa}, {"friction_angle_deg", friction_angle_deg}, {"residual_kpa", residual_kpa}, {"points", points}};
  j["cohesion_se_kpa"] = std::isfinite(cohesion_se_kpa) ? nlohmann::json(cohesion_se_kpa) : nlohmann::json(nullptr);
  return j;
}

nlohmann::json soil_lab::sample_spec_json(const SoilSampleSpec& s) {
  nlohmann::json j = {{"spheres", s.spheres},
                      {"seed", s.seed},
                      {"bonds", s.bonds},
                      {"bonding_pressure_kpa", s.bonding_pressure_kpa},
                      {"compaction_friction", s.compaction_friction},
                      {"time_step_safety", s.time_step_safety}};
  if (s.bond_strength_pa) j["bond_strength_pa"] = *s.bond_strength_pa;
  if (s.friction) j["friction"] = *s.friction;
  return j;
}

nlohmann::json TriaxialSpec::to_json() const {
  nlohmann::json j = soil_lab::sample_spec_json(sample);
  j["confining_kpa"] = confining_kpa;
  j["final_axial_strain"] = final_axial_strain;
  j["inertial_number"] = inertial_number;
  j["strain_rate_per_s"] = strain_rate_per_s;
  return j;
}

nlohmann::json SampleInfo::to_json() const {
  return {{"spheres", spheres},
          {"bonds", bonds},
          {"porosity", porosity},
          {"bulk_porosity", bulk_porosity},
          {"side_m", {side_m[0], side_m[1], side_m[2]}},
          {"radius_min_m", radius_min_m},
          {"radius_max_m", radius_max_m},
          {"mean_diameter_m", mean_diameter_m},
          {"time_step_s", time_step_s},
          {"compaction_steps", compaction_steps},
          {"build_wall_time_s", build_wall_time_s}};
}

nlohmann::json TriaxialCurve::to_json() const {
  return {{"confining_kpa", confining_kpa},
          {"peak_deviator_kpa", peak_deviator_kpa},
          {"axial_strain_at_peak", axial_strain_at_peak},
          {"residual_deviator_kpa", residual_deviator_kpa},
          {"residual_after_peak", residual_after_peak},
          {"bonds_broken", bonds_broken.empty() ? 0 : bonds_broken.back()},
          {"final_volumetric_strain", volumetric_strain.empty() ? 0.0 : volumetric_strain.back()},
          {"servo_max_error", servo_max_error},
          {"servo_mean_error", servo_mean_error},
          {"strain_rate_per_s", strain_rate_per_s},
          {"inertial_number", inertial_number},
          {"steps", steps},
          {"wall_time_s", wall_time_s}};
}

nlohmann::json TriaxialResult::to_json() const { return soil_lab::result_json("triaxial", *this); }

void soil_lab::write_soil_test_h5(const std::filesystem::path& file, const std::string& kind, const std::string& preset,
                                  const nlohmann::json& summary, std::size_t tests,
                                  const std::function<void(const h5::Group& g, std::size_t k)>& fill) {
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  const auto tmp = file.string() + ".tmp";
  {
    h5::File f(tmp, h5::File::Mode::create_truncate);
    const auto root = f.root();
    root.set_attr("format", std::string("furrow-soiltest-1"));
    root.set_attr("kind", kind);
    root.set_attr("preset", preset);
    root.set_attr("summary_json", summary.dump());
    // Peak and residual c and phi as attributes too, for a reader that does not parse the JSON
    // (absent when the series has no envelope: one pressure).
    for (const auto& [key, prefix] : {std::pair{"mohr_coulomb", "peak_"}, std::pair{"mohr_coulomb_residual", "residual_"}}) {
      if (!summary.contains(key) || !summary[key].is_object()) continue;
      root.set_attr(std::string(prefix) + "cohesion_kpa", summary[key].at("cohesion_kpa").get<double>());
      root.set_attr(std::string(prefix) + "friction_angle_deg", summary[key].at("friction_angle_deg").get<double>());
    }
    const auto g = root.create_group("tests");
    for (std::size_t k = 0; k < tests; ++k) fill(g.create_group(std::to_string(k)), k);
  }
  std::filesystem::rename(tmp, file);
}

void TriaxialResult::write_h5(const std::filesystem::path& file) const {
  soil_lab::write_soil_test_h5(file, "triaxial", preset, to_json(), tests.size(), [&](const h5::Group& t, std::size_t k) {
    const auto& c = tests[k];
    t.set_attr("confining_kpa", c.confining_kpa);
    t.set_attr("peak_deviator_kpa", c.peak_deviator_kpa);
    t.set_attr("residual_deviator_kpa", c.residual_deviator_kpa);
    t.write("axial_strain", c.axial_strain);
    t.write("volumetric_strain", c.volumetric_strain);
    t.write("deviator_kpa", c.deviator_kpa);
    t.write("sigma1_kpa", c.sigma1_kpa);
    t.write("sigma3_kpa", c.sigma3_kpa);
    t.write("bonds_broken", c.bonds_broken);
    t.set_units({{"axial_strain", "1"}, {"volumetric_strain", "1"}, {"deviator_kpa", "kPa"}, {"sigma1_kpa", "kPa"},
                 {"sigma3_kpa", "kPa"}, {"bonds_broken", "1"}});
  });
}

void soil_lab::validate_sample(const SimPreset& preset, const SoilSampleSpec& s) {
  if (s.spheres < 50 || s.spheres > 2000000) throw Error("soiltest: spheres must be in [50, 2000000] (got " + std::to_string(s.spheres) + ")");
  if (s.bonds != "preset" && s.bonds != "none") throw Error("soiltest: bonds must be \"preset\" or \"none\" (got \"" + s.bonds + "\")");
  if (s.bond_strength_pa) {
    if (s.bonds == "none")
      throw Error("soiltest: bond_strength_pa is given but bonds is \"none\": an unbonded specimen has no bond strength to set");
    if (!(*s.bond_strength_pa > 0) || !std::isfinite(*s.bond_strength_pa))
      throw Error("soiltest: bond_strength_pa must be > 0 (got " + num(*s.bond_strength_pa) + ")");
  }
  if (s.friction && !(*s.friction >= 0 && *s.friction < 10)) throw Error("soiltest: friction must be in [0, 10) (got " + num(*s.friction) + ")");
  if (!(s.bonding_pressure_kpa > 0)) throw Error("soiltest: bonding_pressure_kpa must be > 0 (got " + num(s.bonding_pressure_kpa) + ")");
  if (!(s.compaction_friction >= 0)) throw Error("soiltest: compaction_friction must be >= 0 (got " + num(s.compaction_friction) + ")");
  if (!(s.time_step_safety > 0 && s.time_step_safety <= 1))
    throw Error("soiltest: time_step_safety must be in (0, 1] (got " + num(s.time_step_safety) + ")");
  if (bonded(preset, s) && !(preset.bed.bond.normal_strength_pa > 0))
    throw Error("soiltest: bonds \"preset\", but preset '" + preset.name + "' has no bond strength (bed.bond.normal_strength_pa)");
}

void validate(const SimPreset& preset, const TriaxialSpec& spec) {
  if (spec.confining_kpa.empty()) throw Error("soiltest: confining_kpa: give at least one confining pressure");
  for (const double p : spec.confining_kpa)
    if (!(p > 0) || !std::isfinite(p)) throw Error("soiltest: confining_kpa: each pressure must be > 0 kPa (got " + num(p) + ")");
  if (!(spec.final_axial_strain > 0 && spec.final_axial_strain <= 0.5))
    throw Error("soiltest: final_axial_strain must be in (0, 0.5] (got " + num(spec.final_axial_strain) + ")");
  if (!(spec.strain_rate_per_s > 0) && !(spec.inertial_number > 0 && spec.inertial_number < 1))
    throw Error("soiltest: inertial_number must be in (0, 1) when no strain_rate_per_s is given (got " + num(spec.inertial_number) + ")");
  if (spec.strain_rate_per_s < 0 || !std::isfinite(spec.strain_rate_per_s))
    throw Error("soiltest: strain_rate_per_s must be > 0 (got " + num(spec.strain_rate_per_s) + ")");
  if (spec.curve_points < 10) throw Error("soiltest: curve_points must be >= 10 (got " + std::to_string(spec.curve_points) + ")");
  soil_lab::validate_sample(preset, spec.sample);
}

TriaxialResult run_triaxial(const SimPreset& preset, const TriaxialSpec& spec, const ProgressFn& progress, int threads) {
  validate(preset, spec);
  if (threads > 0) omp_set_num_threads(threads);
  const auto t0 = std::chrono::steady_clock::now();
  TriaxialResult r;
  r.preset = preset.name;
  r.spec = spec;
  // Progress: the specimen a tenth, each confining pressure an equal share of the rest.
  const double n = double(spec.confining_kpa.size());
  Specimen base = make_specimen(preset, spec.sample, [&](double f) {
    if (progress) progress(0.1 * f, "specimen");
  });
  r.sample = base.info;
  const double lowest = *std::min_element(spec.confining_kpa.begin(), spec.confining_kpa.end());
  const double rate = spec.strain_rate_per_s > 0
                          ? spec.strain_rate_per_s
                          : spec.inertial_number / (base.info.mean_diameter_m * std::sqrt(preset.bed.density_kg_per_m3 / (lowest * 1000)));
  for (std::size_t k = 0; k < spec.confining_kpa.size(); ++k) {
    const double s3 = spec.confining_kpa[k];
    r.tests.push_back(shear(base, spec, s3, rate, preset.bed.density_kg_per_m3, [&](double f) {
      if (progress) progress(0.1 + 0.9 * (double(k) + f) / n, "triaxial at " + num(s3) + " kPa");
    }));
  }
  // Two or more distinct pressures are needed; one, or repeated ones alone, give no envelope.
  r.mohr_coulomb = peak_envelope(r.tests);
  r.mohr_coulomb_residual = residual_envelope(r.tests);
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace furrow::simlink

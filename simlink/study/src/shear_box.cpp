// The virtual direct shear box (docs/soil-tests.md): a square box of side L in two halves. The
// lower half (floor, four side walls and a lip behind it) is driven along +x; the upper half
// (four side walls and a lip ahead of it) is held still; the top platen is a plane on a servo
// that keeps the normal stress. The lips are horizontal plates at the split that close the
// openings the halves uncover as they slide apart, so no sphere leaves the box. Walls are
// frictionless and undamped, so the upper half's x walls carry the whole shear force.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include <omp.h>

#include "furrow/common/error.hpp"
#include "furrow/simlink/soil_test.hpp"
#include "furrow/h5/h5.hpp"
#include "soil_lab.hpp"

namespace furrow::simlink {

namespace {

using namespace soil_lab;

struct ShearBox {
  World world;
  int bottom = 0, top = 0;
  std::vector<int> lower;       // walls moving with the lower half (floor, sides, lip)
  int upper_x_min = 0, upper_x_max = 0;
  double side = 0, height = 0;  // L, and the specimen's height at the start of shearing
  double x0 = 0, y0 = 0, split = 0;  // the box's corner and the halves' split height
  Servo servo;
  SampleInfo info;
};

int add_rect(World& w, const std::string& name, Vec3 centre, Vec3 normal, Vec3 u, double half_u, double half_v, int material) {
  Wall wl;
  wl.name = "shear_box." + name;
  wl.point = centre;
  wl.normal = normal;
  wl.u = u;
  wl.v = cross(normal, u);
  wl.half_u = half_u;
  wl.half_v = half_v;
  wl.material = material;
  return w.add_wall(wl);
}

double top_z(const ShearBox& b) { return b.world.boundaries().wall(b.top).point.z + b.world.boundaries().wall_offset(b.top).z; }
double bottom_z(const ShearBox& b) { return b.world.boundaries().wall(b.bottom).point.z + b.world.boundaries().wall_offset(b.bottom).z; }
// Normal stress on the top platen over the nominal area L^2.
double normal_stress(const ShearBox& b) { return b.world.boundaries().wall_load(b.top).force.z / (b.side * b.side); }

// The top platen's servo to the normal stress; returns the stress read.
void drive_top(ShearBox& b, double target_pa) {
  const double s = normal_stress(b);
  const double contacts = double(b.world.contacts().boundaries) / 5.0;  // floor, top and ~3 loaded sides share them
  const double v = b.servo.speed(0, b.side * b.side, s, target_pa, contacts);
  b.world.set_wall_velocity(b.top, {0, 0, -v});
}

// As soil_lab::hold_stress, for the top platen: at rest with the specimen's height steady.
std::int64_t hold_normal(ShearBox& b, double target_pa, const std::string& what) {
  const std::int64_t max_steps = 2000000;
  const AtRest r = until_at_rest(
      b.world, [&] { drive_top(b, target_pa); }, [&] { return std::abs(normal_stress(b) - target_pa) / target_pa; },
      [&] { return top_z(b) - bottom_z(b); }, 0.01, max_steps, {});
  b.world.set_wall_velocity(b.top, {});
  b.servo.reset();
  if (!r.settled)
    throw Error(what + ": the top platen did not come to rest at " + num(target_pa / 1000) + " kPa within " +
                std::to_string(max_steps) + " steps");
  return r.steps;
}

// The box around a one-dimensionally compacted specimen: the split at half its height.
ShearBox make_box(const SimPreset& p, const ShearBoxSpec& spec, const std::function<void(double)>& tick) {
  const auto t0 = std::chrono::steady_clock::now();
  const SoilSampleSpec& s = spec.sample;
  const double r_max = p.bed.radius_min_m * p.bed.radius_ratio;
  const Compacted packed = compact(p, s, spec.height_over_side, [&](double f) { if (tick) tick(0.5 * f); });
  ShearBox b;
  int wall_mat = 0;
  b.world = soil_world(p, s, s.friction.value_or(ContactLaw::friction(p.bed.soil)), packed.spheres, wall_mat, false);
  World& w = b.world;
  const double L = packed.hi.x - packed.lo.x, H = packed.hi.z - packed.lo.z, split = packed.lo.z + 0.5 * H;
  const double x0 = packed.lo.x, y0 = packed.lo.y, cx = x0 + 0.5 * L, cy = y0 + 0.5 * L;
  const double travel = spec.final_displacement_ratio * L + 2 * r_max;  // the lips' length
  b.side = L;
  b.x0 = x0, b.y0 = y0, b.split = split;
  // Planes for floor and top (their spheres never reach an edge); rectangles for the halves.
  {
    Wall f;
    f.name = "shear_box.floor";
    f.point = {cx, cy, packed.lo.z};
    f.normal = {0, 0, 1};
    f.material = wall_mat;
    b.bottom = w.add_wall(f);
    Wall t = f;
    t.name = "shear_box.top";
    t.point = {cx, cy, packed.hi.z};
    t.normal = {0, 0, -1};
    b.top = w.add_wall(t);
  }
  const double hl = 0.5 * (split - packed.lo.z);          // half height of the lower half
  const double hu = H;                                    // the upper half's walls reach 2 H above the split
  b.lower = {b.bottom,
             add_rect(w, "lower.x_min", {x0, cy, split - hl}, {1, 0, 0}, {0, 1, 0}, 0.5 * L, hl, wall_mat),
             add_rect(w, "lower.x_max", {x0 + L, cy, split - hl}, {-1, 0, 0}, {0, 1, 0}, 0.5 * L, hl, wall_mat),
             add_rect(w, "lower.y_min", {cx, y0, split - hl}, {0, 1, 0}, {1, 0, 0}, 0.5 * L, hl, wall_mat),
             add_rect(w, "lower.y_max", {cx, y0 + L, split - hl}, {0, -1, 0}, {1, 0, 0}, 0.5 * L, hl, wall_mat),
             // The lower half's lip: behind its x_min wall, facing up, under the upper half's
             // spheres that the lower half's advance uncovers.
             add_rect(w, "lower.lip", {x0 - 0.5 * travel, cy, split}, {0, 0, 1}, {1, 0, 0}, 0.5 * travel, 0.5 * L, wall_mat)};
  b.upper_x_min = add_rect(w, "upper.x_min", {x0, cy, split + hu}, {1, 0, 0}, {0, 1, 0}, 0.5 * L, hu, wall_mat);
  b.upper_x_max = add_rect(w, "upper.x_max", {x0 + L, cy, split + hu}, {-1, 0, 0}, {0, 1, 0}, 0.5 * L, hu, wall_mat);
  add_rect(w, "upper.y_min", {cx, y0, split + hu}, {0, 1, 0}, {1, 0, 0}, 0.5 * L, hu, wall_mat);
  add_rect(w, "upper.y_max", {cx, y0 + L, split + hu}, {0, -1, 0}, {1, 0, 0}, 0.5 * L, hu, wall_mat);
  // The upper half's lip: ahead of its x_max wall, facing down, over the lower half's spheres
  // that come out from under it.
  add_rect(w, "upper.lip", {x0 + L + 0.5 * travel, cy, split}, {0, 0, -1}, {1, 0, 0}, 0.5 * travel, 0.5 * L, wall_mat);
  w.set_time_step(packed.time_step_s);
  b.servo.wall_stiffness_n_per_m = ContactLaw::normal_stiffness(p.bed.wall);
  b.servo.dt = packed.time_step_s;
  w.set_local_damping(0.7);
  std::int64_t steps = packed.steps + hold_normal(b, s.bonding_pressure_kpa * 1000, "soiltest shear: rest at the bonding pressure");
  if (tick) tick(1.0);
  b.height = top_z(b) - bottom_z(b);
  b.info = bond_and_describe(w, p, s, packed, {x0, y0, bottom_z(b)}, {L, L, b.height}, steps, t0);
  return b;
}

ShearCurve shear(ShearBox b, const ShearBoxSpec& spec, double normal_kpa, double speed, double density,
                 const std::function<void(double)>& tick) {
  const auto t0 = std::chrono::steady_clock::now();
  World& w = b.world;
  const double target = normal_kpa * 1000;
  ShearCurve out;
  out.normal_kpa = normal_kpa;
  out.speed_mps = speed;
  // I = (v / band) d sqrt(rho / sigma_n) with the band ten mean diameters thick.
  out.inertial_number = speed / 10 * std::sqrt(density / target);
  w.set_local_damping(0.7);
  hold_normal(b, target, "soiltest shear: consolidation to " + num(normal_kpa) + " kPa");
  w.set_local_damping(0);
  const double area = b.side * b.side, z0 = top_z(b);
  const double travel = spec.final_displacement_ratio * b.side;
  const std::int64_t total = std::int64_t(std::ceil(travel / speed / w.time_step()));
  const std::int64_t record_every = std::max<std::int64_t>(kServoEvery, total / std::max(10, spec.curve_points));
  const auto broken0 = w.bonds().counts().broken_tensile + w.bonds().counts().broken_shear;
  for (const int k : b.lower) w.set_wall_velocity(k, {speed, 0, 0});
  double acc_n = 0, acc_t = 0, err_sum = 0;
  std::size_t acc_k = 0, err_k = 0;
  std::int64_t done = 0, next_record = 0;
  while (done < total) {
    drive_top(b, target);
    w.step(kServoEvery);
    done += kServoEvery;
    // The force that holds the upper half still, over the nominal area.
    acc_n += normal_stress(b);
    acc_t += (w.boundaries().wall_load(b.upper_x_min).force.x + w.boundaries().wall_load(b.upper_x_max).force.x) / area;
    ++acc_k;
    if (done >= next_record || done >= total) {
      next_record += record_every;
      const double n = acc_n / double(acc_k), t = acc_t / double(acc_k);
      acc_n = acc_t = 0, acc_k = 0;
      const double d = speed * double(done) * w.time_step();
      if (d > 0.002 * b.side) {
        const double e = std::abs(n - target) / target;
        out.servo_max_error = std::max(out.servo_max_error, e);
        err_sum += e, ++err_k;
      }
      out.displacement_m.push_back(d);
      out.shear_kpa.push_back(t / 1000);
      out.normal_measured_kpa.push_back(n / 1000);
      out.dilation_m.push_back(top_z(b) - z0);
      const auto bc = w.bonds().counts();
      out.bonds_broken.push_back(std::int64_t(bc.broken_tensile + bc.broken_shear - broken0));
      if (tick) tick(double(done) / double(total));
    }
  }
  out.servo_mean_error = err_k ? err_sum / double(err_k) : 0;
  out.steps = done;
  {
    // Spheres whose centre is no longer inside its half: the lips and walls should keep this 0.
    const double d = w.boundaries().wall_offset(b.lower[1]).x;
    const auto& q = w.particles();
    for (std::size_t i = 0; i < q.size(); ++i) {
      const double shift = q.z[i] < b.split ? d : 0.0;
      const bool inside = q.x[i] >= b.x0 + shift && q.x[i] <= b.x0 + b.side + shift && q.y[i] >= b.y0 && q.y[i] <= b.y0 + b.side &&
                          q.z[i] >= bottom_z(b) && q.z[i] <= top_z(b);
      if (!inside) ++out.spheres_outside;
    }
  }
  const auto peak = std::max_element(out.shear_kpa.begin(), out.shear_kpa.end());
  out.peak_shear_kpa = *peak;
  out.displacement_at_peak_m = out.displacement_m[std::size_t(peak - out.shear_kpa.begin())];
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < out.displacement_m.size(); ++i)
    if (out.displacement_m[i] >= 0.9 * travel) sum += out.shear_kpa[i], ++n;
  out.residual_shear_kpa = n ? sum / double(n) : out.shear_kpa.back();
  out.residual_after_peak = out.displacement_at_peak_m < 0.9 * travel;
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace

nlohmann::json ShearBoxSpec::to_json() const {
  nlohmann::json j = sample_spec_json(sample);
  j["normal_kpa"] = normal_kpa;
  j["height_over_side"] = height_over_side;
  j["final_displacement_ratio"] = final_displacement_ratio;
  j["inertial_number"] = inertial_number;
  j["speed_mps"] = speed_mps;
  return j;
}

nlohmann::json ShearCurve::to_json() const {
  return {{"normal_kpa", normal_kpa},
          {"peak_shear_kpa", peak_shear_kpa},
          {"displacement_at_peak_m", displacement_at_peak_m},
          {"residual_shear_kpa", residual_shear_kpa},
          {"residual_after_peak", residual_after_peak},
          {"bonds_broken", bonds_broken.empty() ? 0 : bonds_broken.back()},
          {"final_dilation_m", dilation_m.empty() ? 0.0 : dilation_m.back()},
          {"spheres_outside", spheres_outside},
          {"servo_max_error", servo_max_error},
          {"servo_mean_error", servo_mean_error},
          {"speed_mps", speed_mps},
          {"inertial_number", inertial_number},
          {"steps", steps},
          {"wall_time_s", wall_time_s}};
}

nlohmann::json ShearResult::to_json() const { return result_json("shear", *this); }

void ShearResult::write_h5(const std::filesystem::path& file) const {
  write_soil_test_h5(file, "shear", preset, to_json(), tests.size(), [&](const h5::Group& t, std::size_t k) {
    const auto& c = tests[k];
    t.set_attr("normal_kpa", c.normal_kpa);
    t.set_attr("peak_shear_kpa", c.peak_shear_kpa);
    t.set_attr("residual_shear_kpa", c.residual_shear_kpa);
    t.write("displacement_m", c.displacement_m);
    t.write("shear_kpa", c.shear_kpa);
    t.write("normal_kpa", c.normal_measured_kpa);
    t.write("dilation_m", c.dilation_m);
    t.write("bonds_broken", c.bonds_broken);
    t.set_units({{"displacement_m", "m"}, {"shear_kpa", "kPa"}, {"normal_kpa", "kPa"}, {"dilation_m", "m"},
                 {"bonds_broken", "1"}});
  });
}

void validate(const SimPreset& preset, const ShearBoxSpec& spec) {
  if (spec.normal_kpa.empty()) throw Error("soiltest shear: normal_kpa: give at least one normal stress");
  for (const double p : spec.normal_kpa)
    if (!(p > 0) || !std::isfinite(p)) throw Error("soiltest shear: normal_kpa: each stress must be > 0 kPa (got " + num(p) + ")");
  if (!(spec.height_over_side >= 0.2 && spec.height_over_side <= 2))
    throw Error("soiltest shear: height_over_side must be in [0.2, 2] (got " + num(spec.height_over_side) + ")");
  if (!(spec.final_displacement_ratio > 0 && spec.final_displacement_ratio <= 0.3))
    throw Error("soiltest shear: final_displacement_ratio must be in (0, 0.3] (got " + num(spec.final_displacement_ratio) + ")");
  if (!(spec.speed_mps > 0) && !(spec.inertial_number > 0 && spec.inertial_number < 1))
    throw Error("soiltest shear: inertial_number must be in (0, 1) when no speed_mps is given (got " + num(spec.inertial_number) + ")");
  if (spec.speed_mps < 0 || !std::isfinite(spec.speed_mps)) throw Error("soiltest shear: speed_mps must be > 0 (got " + num(spec.speed_mps) + ")");
  if (spec.curve_points < 10) throw Error("soiltest shear: curve_points must be >= 10 (got " + std::to_string(spec.curve_points) + ")");
  validate_sample(preset, spec.sample);
}

ShearResult run_shear_box(const SimPreset& preset, const ShearBoxSpec& spec, const ProgressFn& progress, int threads) {
  validate(preset, spec);
  if (threads > 0) omp_set_num_threads(threads);
  const auto t0 = std::chrono::steady_clock::now();
  ShearResult r;
  r.preset = preset.name;
  r.spec = spec;
  const double n = double(spec.normal_kpa.size());
  ShearBox base = make_box(preset, spec, [&](double f) {
    if (progress) progress(0.1 * f, "specimen");
  });
  r.sample = base.info;
  const double lowest = *std::min_element(spec.normal_kpa.begin(), spec.normal_kpa.end());
  const double speed = spec.speed_mps > 0 ? spec.speed_mps
                                          : 10 * spec.inertial_number * std::sqrt(lowest * 1000 / preset.bed.density_kg_per_m3);
  for (std::size_t k = 0; k < spec.normal_kpa.size(); ++k) {
    const double sn = spec.normal_kpa[k];
    r.tests.push_back(shear(base, spec, sn, speed, preset.bed.density_kg_per_m3, [&](double f) {
      if (progress) progress(0.1 + 0.9 * (double(k) + f) / n, "shear box at " + num(sn) + " kPa");
    }));
  }
  r.mohr_coulomb = peak_envelope(r.tests);  // one normal stress: one point, no envelope
  r.mohr_coulomb_residual = residual_envelope(r.tests);
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace furrow::simlink

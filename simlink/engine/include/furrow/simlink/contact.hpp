#pragma once
// The contact model as small evaluators (no virtual calls): a linear spring-dashpot normal
// part, an incremental shear spring with a Coulomb slider and a shear dashpot, and the
// Potyondy-Cundall parallel bond. The generic loops in world.cpp call these for sphere-sphere,
// sphere-wall and sphere-triangle contacts alike. docs/dem-model.md writes out the equations.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

#include "furrow/simlink/vec3.hpp"

namespace furrow {
class JsonObject;  // furrow/common/json_file.hpp
}

namespace furrow::simlink {

// PFC-style linear contact between two materials.
struct LinearContact {
  double contact_normal_stiffness_n_per_m = 0;
  double contact_shear_stiffness_n_per_m = 0;
  double friction = 0;                    // Coulomb coefficient
  double damping_ratio_normal = 0;        // fraction of critical, beta_n
  double damping_ratio_shear = 0;         // beta_s

  // The one reader of a contact's parameters, for scenes and presets alike: normal_stiffness_n_per_m
  // (required, > 0), shear_stiffness_n_per_m, friction, damping_ratio_normal and
  // damping_ratio_shear (each >= 0, default 0; the damping ratios < 1). Keys other than these
  // and `also_allowed` are errors naming them.
  static LinearContact from_json(const JsonObject& o, std::initializer_list<std::string_view> also_allowed = {});
  nlohmann::json to_json() const;
};

// Parallel bond (Potyondy & Cundall 2004) between two materials.
struct ParallelBondModel {
  double radius_multiplier = 1.0;           // lambda: bond radius = lambda * min(R1, R2)
  double normal_stiffness_pa_per_m = 0;     // kn-bar, stiffness per unit area
  double shear_stiffness_pa_per_m = 0;      // ks-bar
  double normal_strength_pa = 0;            // sigma_c (tensile)
  double shear_strength_pa = 0;             // tau_c
  // Optional liquid-bridge rupture (the bond stands for the moisture's bridges): with a moisture
  // content w > 0 (mass of water over mass of solid), each sphere's water is shared equally by
  // its bonds, and a bond also breaks (counted as tensile) when the surface gap exceeds the
  // rupture distance of a bridge of that volume, S_c = V^(1/3) (Lian et al. 1993, zero contact
  // angle). 0: bonds break only at their strength (Potyondy-Cundall as is).
  double rupture_moisture_by_mass = 0;

  // The one reader of a bond model: normal/shear stiffness (Pa/m) and strength (Pa), each
  // required and > 0; radius_multiplier (> 0, default 1); rupture_moisture_by_mass in [0, 1)
  // (default 0). Keys other than these and `also_allowed` are errors naming them.
  static ParallelBondModel from_json(const JsonObject& o, std::initializer_list<std::string_view> also_allowed = {});
  nlohmann::json to_json() const;
};

// Rupture distance of a liquid bridge of volume v_m3 at zero contact angle (Lian, Thornton and
// Adams 1993: S_c = (1 + theta/2) V^(1/3)).
inline double liquid_bridge_rupture_gap(double v_m3) { return std::cbrt(v_m3); }
constexpr double kWaterDensityKgPerM3 = 1000.0;

// Result of one linear contact evaluation: the force on body i (the other body gets -force).
struct ContactForce {
  Vec3 force;
  double normal_force = 0;  // magnitude of the (repulsive) normal force, >= 0
};

// Dashpot coefficients of a contact, c = 2 beta sqrt(m_eff k), normal and shear. They depend
// only on the model and the two masses, so the pair loop keeps them per neighbour entry.
struct ContactDamping {
  double normal = 0, shear = 0;
};
inline ContactDamping contact_damping(const LinearContact& c, double m_eff) {
  return {2.0 * c.damping_ratio_normal * std::sqrt(m_eff * c.contact_normal_stiffness_n_per_m),
          2.0 * c.damping_ratio_shear * std::sqrt(m_eff * c.contact_shear_stiffness_n_per_m)};
}

// Evaluates the linear contact. n points from body i to body j; overlap > 0; v_rel is the
// velocity of j's surface relative to i's at the contact point; shear is the shear spring force
// on i carried from the previous step (updated in place); cd the dashpot coefficients.
inline ContactForce evaluate_linear_contact(const LinearContact& c, Vec3 n, double overlap, Vec3 v_rel,
                                            ContactDamping cd, double dt, Vec3& shear) {
  const double vn = dot(v_rel, n);  // < 0 while approaching
  const Vec3 vt = v_rel - vn * n;
  const double kn = c.contact_normal_stiffness_n_per_m, ks = c.contact_shear_stiffness_n_per_m;
  const double cn = cd.normal, cs = cd.shear;
  // Normal: spring plus dashpot, never tensile (the contact cannot pull).
  const double fn = std::max(0.0, kn * overlap - cn * vn);
  // Shear spring: keep the carried force in the current contact plane (project, keep its size),
  // then add the increment from this step's tangential motion.
  const double s_old2 = norm2(shear);
  if (s_old2 > 0) {
    shear -= dot(shear, n) * n;
    const double s_new2 = norm2(shear);
    if (s_new2 > 0) shear *= std::sqrt(s_old2 / s_new2);
  }
  shear += (ks * dt) * vt;
  const double fs_max = c.friction * fn;
  Vec3 fs;
  const double s2 = norm2(shear);
  if (s2 > fs_max * fs_max) {
    // Sliding: the spring sits on the Coulomb limit and the shear dashpot is inactive.
    shear *= (s2 > 0 ? fs_max / std::sqrt(s2) : 0.0);
    fs = shear;
  } else {
    fs = shear + cs * vt;
    const double f2 = norm2(fs);
    if (f2 > fs_max * fs_max) fs *= fs_max / std::sqrt(f2);
  }
  return {fs - fn * n, fn};
}

// The same with the reduced mass m_eff (walls, meshes: the dashpots are computed here).
inline ContactForce evaluate_linear_contact(const LinearContact& c, Vec3 n, double overlap, Vec3 v_rel,
                                            double m_eff, double dt, Vec3& shear) {
  return evaluate_linear_contact(c, n, overlap, v_rel, contact_damping(c, m_eff), dt, shear);
}

// Geometry of one parallel bond, from the two radii.
struct BondGeometry {
  double radius = 0, area = 0, inertia = 0, polar = 0;
  // Precomputed for the rim-stress check: 1/A, R/I, R/J.
  double inv_area = 0, rim_over_inertia = 0, rim_over_polar = 0;
};
inline BondGeometry bond_geometry(const ParallelBondModel& b, double r1, double r2) {
  constexpr double pi = 3.14159265358979323846;
  BondGeometry g;
  g.radius = b.radius_multiplier * std::min(r1, r2);
  g.area = pi * g.radius * g.radius;
  g.inertia = 0.25 * pi * g.radius * g.radius * g.radius * g.radius;
  g.polar = 2.0 * g.inertia;
  g.inv_area = 1.0 / g.area;
  g.rim_over_inertia = g.radius / g.inertia;
  g.rim_over_polar = g.radius / g.polar;
  return g;
}

// Carried state of one parallel bond: the forces and moments act on particle i
// (particle j gets the opposite), normal parts along n (from i to j), shear parts in the plane.
enum class BondState : std::uint8_t { intact = 0, broken_tensile = 1, broken_shear = 2 };
struct BondForces {
  double normal_force = 0;  // > 0 in tension
  Vec3 shear_force;
  double twist_moment = 0;  // about n
  Vec3 bending_moment;
};

// What one intact bond pushes on its spheres in a step: the force on i (j gets -f) and the
// torques on i and on j.
struct BondPush {
  Vec3 f, ti, tj;
};

// Keeps a carried bond vector in the current bond plane: drops its normal part c and restores
// the magnitude. The bond axis turns little in one step, so q = c^2/|v|^2 is tiny and the series
// of 1/sqrt(1 - q) replaces the square root (used for q < 1e-5, where it is exact to rounding).
inline void rotate_into_plane_small(Vec3& v, Vec3 n) {
  const double a2 = norm2(v);
  if (a2 == 0) return;
  const double c = dot(v, n);
  v -= c * n;
  const double q = c * c / a2;
  if (q < 1e-5) {  // series error 5q^3/16 < 4e-16: below rounding
    v *= 1.0 + q * (0.5 + 0.375 * q);
  } else {
    const double b2 = norm2(v);
    if (b2 > 0) v *= std::sqrt(a2 / b2);
  }
}

// A bond's stiffnesses (model x geometry), rim-stress factors and strengths, constant for its
// life: all the bond loop needs besides the bond's state, so it never looks up the model.
struct BondStiffness {
  double normal_n_per_m = 0, shear_n_per_m = 0;        // kn-bar A, ks-bar A
  double twist_nm_per_rad = 0, bend_nm_per_rad = 0;    // ks-bar J, kn-bar I
  double inv_area = 0, rim_over_inertia = 0, rim_over_polar = 0;
  double normal_strength_pa = 0, shear_strength_pa = 0;  // sigma_c, tau_c of the model
};
inline BondStiffness bond_stiffness(const ParallelBondModel& b, const BondGeometry& g) {
  return {b.normal_stiffness_pa_per_m * g.area,
          b.shear_stiffness_pa_per_m * g.area,
          b.shear_stiffness_pa_per_m * g.polar,
          b.normal_stiffness_pa_per_m * g.inertia,
          g.inv_area,
          g.rim_over_inertia,
          g.rim_over_polar,
          b.normal_strength_pa,
          b.shear_strength_pa};
}

// Updates a bond by one step's relative motion: du is the displacement of j relative to i at
// the bond centre, dtheta the rotation of j relative to i. Returns the new state (broken or not).
inline BondState update_parallel_bond(const BondStiffness& k, Vec3 n, Vec3 du, Vec3 dtheta, BondForces& s) {
  rotate_into_plane_small(s.shear_force, n);
  rotate_into_plane_small(s.bending_moment, n);
  const double dun = dot(du, n);
  const Vec3 dus = du - dun * n;
  const double dtn = dot(dtheta, n);
  const Vec3 dts = dtheta - dtn * n;
  s.normal_force += k.normal_n_per_m * dun;
  s.shear_force += k.shear_n_per_m * dus;
  s.twist_moment += k.twist_nm_per_rad * dtn;
  s.bending_moment += k.bend_nm_per_rad * dts;
  // Largest stresses on the bond's rim (beam theory).
  const double sigma = s.normal_force * k.inv_area + norm(s.bending_moment) * k.rim_over_inertia;
  const double tau = norm(s.shear_force) * k.inv_area + std::abs(s.twist_moment) * k.rim_over_polar;
  if (sigma >= k.normal_strength_pa) return BondState::broken_tensile;
  if (tau >= k.shear_strength_pa) return BondState::broken_shear;
  return BondState::intact;
}
inline BondState update_parallel_bond(const ParallelBondModel& b, const BondGeometry& g, Vec3 n, Vec3 du,
                                      Vec3 dtheta, BondForces& s) {
  return update_parallel_bond(bond_stiffness(b, g), n, du, dtheta, s);
}

}  // namespace furrow::simlink

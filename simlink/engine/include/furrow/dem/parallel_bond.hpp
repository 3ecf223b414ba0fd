#pragma once
// The parallel bond law (Potyondy & Cundall 2004): an elastic beam of cement between two spheres
// that carries normal and shear force, twist and bending, and breaks when the largest stress on
// its rim reaches its tensile or shear strength; with an optional liquid-bridge rupture. Its
// parameters and their one JSON reader (parallel_bond.cpp), its geometry, carried state, per-step
// update and stored energy. The engine steps bonds in lanes (src/bond_lanes*.{hpp,cpp}), which
// do exactly update_parallel_bond's operations, lane by lane.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

#include "furrow/dem/vec3.hpp"

namespace furrow {
class JsonObject;  // furrow/common/json_file.hpp
}

namespace furrow::simlink {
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
  // The cemented bond's rule (PFC's deformability idea): each bond is as stiff as the contact
  // of the same pair, kn-bar = kn / A and ks-bar = ks / A with A the bond's own area, so its
  // axial stiffness is the contact's kn and shear/normal is ks/kn. The two stiffnesses above
  // are then unused (0). JSON: "stiffness_rule": "contact" (default "given").
  bool stiffness_from_contact = false;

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
// The same by the cemented bond's rule, from the contact's normal and shear stiffness (N/m).
inline BondStiffness bond_stiffness_from_contact(const ParallelBondModel& b, const BondGeometry& g, double kn, double ks) {
  return {kn, ks, ks * g.polar * g.inv_area, kn * g.inertia * g.inv_area, g.inv_area, g.rim_over_inertia,
          g.rim_over_polar, b.normal_strength_pa, b.shear_strength_pa};
}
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


// Elastic energy a bond stores in its four springs (normal, shear, twist, bending).
inline double parallel_bond_energy(const BondStiffness& k, const BondForces& s) {
  double e = 0;
  if (k.normal_n_per_m > 0)
    e += 0.5 * s.normal_force * s.normal_force / k.normal_n_per_m + 0.5 * norm2(s.bending_moment) / k.bend_nm_per_rad;
  if (k.shear_n_per_m > 0)
    e += 0.5 * norm2(s.shear_force) / k.shear_n_per_m + 0.5 * s.twist_moment * s.twist_moment / k.twist_nm_per_rad;
  return e;
}

// Largest axial or shear stiffness (N/m) a bond of this model between spheres of radius at most
// r_max can have, for the stable time step (by the contact rule: the contact's, given apart).
inline double parallel_bond_stiffness_bound(const ParallelBondModel& b, double r_max) {
  constexpr double pi = 3.14159265358979323846;
  const double rb = b.radius_multiplier * r_max;
  return std::max(b.normal_stiffness_pa_per_m, b.shear_stiffness_pa_per_m) * pi * rb * rb;
}

}  // namespace furrow::simlink

#pragma once
// The cohesive contact law: the linear contact (linear_contact.hpp) plus two optional parts, each
// off at zero, so that a contact without them is the linear law to the bit:
//   - a contact cohesion that re-forms: every touching pair, new ones included, is pulled together
//     by F_c = cohesion_pa x A, with A = pi (lambda r_min)^2 + pi a^2 (a bridge's foot over the
//     smaller sphere, plus the geometric contact circle of the overlap, so the pull grows with the
//     area in contact: linear cohesion, as LIGGGHTS' sjkr2 or EDEM's, with a foot because a linear
//     spring alone would cancel a pull that is itself linear in the overlap);
//   - a rolling resistance (EPSD2, an elastic-plastic spring on the relative rotation):
//     k_r = 2.25 kn mu_r^2 R*^2, its moment capped at mu_r R* f_n.
// docs/dem-model.md "Contact cohesion and rolling resistance" writes out the equations.
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <string_view>
#include <vector>

#include "furrow/dem/linear_contact.hpp"

namespace furrow::simlink {

struct CohesiveContact : LinearContact {
  double cohesion_pa = 0;                  // tensile stress of the bridge, k_coh (J/m^3 = Pa)
  double cohesion_radius_multiplier = 1;   // lambda: the bridge's foot radius over the smaller radius
  double rolling_friction = 0;             // mu_r, dimensionless (0: free rolling)

  CohesiveContact() = default;
  CohesiveContact(const LinearContact& c) : LinearContact(c) {}  // NOLINT: a linear contact is a cohesive one without its parts

  bool cohesive() const { return cohesion_pa > 0; }
  bool rolls_resisted() const { return rolling_friction > 0; }
  // What the bed is built with: the same contact without cohesion or rolling resistance (a bed is
  // settled cohesionless and the soil made cohesive afterwards, so the packing does not loosen).
  CohesiveContact without_parts() const { return CohesiveContact(static_cast<const LinearContact&>(*this)); }

  // The linear keys, plus cohesion_pa, cohesion_radius_multiplier (> 0) and rolling_friction
  // (each >= 0, default 0, 1, 0).
  template <class Obj>
  static CohesiveContact from_json(const Obj& o, std::initializer_list<std::string_view> also_allowed = {}) {
    std::vector<std::string_view> extra{"cohesion_pa", "cohesion_radius_multiplier", "rolling_friction"};
    extra.insert(extra.end(), also_allowed.begin(), also_allowed.end());
    CohesiveContact c(LinearContact::from_json_keys(o, extra));
    c.cohesion_pa = o.non_negative_or("cohesion_pa", 0);
    c.cohesion_radius_multiplier = o.number_or("cohesion_radius_multiplier", 1.0);
    if (!(c.cohesion_radius_multiplier > 0 && c.cohesion_radius_multiplier <= 2))
      o.fail("cohesion_radius_multiplier", "must be in (0, 2] (the bridge's foot over the smaller radius)");
    c.rolling_friction = o.non_negative_or("rolling_friction", 0);
    if (c.rolling_friction > 1) o.fail("rolling_friction", "must be <= 1 (a lever of R* at most)");
    return c;
  }
  // The parts' keys are written only when they are on, so a linear contact's JSON (and a bed's
  // hash made from it) is what it was before the parts existed.
  template <class Json = nlohmann::json>
  Json to_json() const {
    Json j = LinearContact::to_json<Json>();
    if (cohesion_pa > 0) {
      j["cohesion_pa"] = cohesion_pa;
      j["cohesion_radius_multiplier"] = cohesion_radius_multiplier;
    }
    if (rolling_friction > 0) j["rolling_friction"] = rolling_friction;
    return j;
  }
};

// What a cohesive contact carries: the shear spring (first, so a checkpoint of the linear law's
// history reads into it) and the rolling spring's moment on body i.
struct CohesiveHistory {
  Vec3 shear;
  Vec3 rolling;
};

// The pull of the bridge (N) at a given overlap of spheres ri, rj (rj = 0: a flat boundary).
inline double cohesion_force(const CohesiveContact& c, double overlap, double ri, double rj) {
  const double rmin = rj > 0 ? std::min(ri, rj) : ri;
  const double foot = c.cohesion_radius_multiplier * rmin;
  double a2;  // squared radius of the circle where the two surfaces cross
  if (rj > 0) {
    const double d = ri + rj - overlap;
    const double x = (d * d + ri * ri - rj * rj) / (2 * d);
    a2 = std::max(0.0, ri * ri - x * x);
  } else {
    a2 = std::max(0.0, overlap * (2 * ri - overlap));
  }
  constexpr double pi = 3.14159265358979323846;
  return c.cohesion_pa * pi * (foot * foot + a2);
}

inline double effective_radius(double ri, double rj) { return rj > 0 ? ri * rj / (ri + rj) : ri; }

// The rolling spring's stiffness (N m / rad), EPSD2's rule.
inline double rolling_stiffness(const CohesiveContact& c, double r_eff) {
  return 2.25 * c.contact_normal_stiffness_n_per_m * c.rolling_friction * c.rolling_friction * r_eff * r_eff;
}

struct CohesiveContactLaw {
  using Params = CohesiveContact;
  using History = CohesiveHistory;
  using Damping = ContactDamping;

  static Damping damping(const Params& c, double m_eff) { return contact_damping(c, m_eff); }

  static ContactForce force(const Params& c, const ContactPoint& p, Damping d, double dt, History& h) {
    if (!c.cohesive() && !c.rolls_resisted()) return evaluate_linear_contact(c, p.n, p.overlap, p.v_rel, d, dt, h.shear);
    // The normal spring-dashpot as the linear law's (never tensile: the dashpot acts on the
    // elastic part only, so it cannot turn the bridge's pull into a spurious push), the shear
    // limit on that elastic part (a bridge under no net load still resists shear: mu F_c), then
    // the bridge's pull.
    const double vn = dot(p.v_rel, p.n);
    const Vec3 vt = p.v_rel - vn * p.n;
    const double f_el = std::max(0.0, c.contact_normal_stiffness_n_per_m * p.overlap - d.normal * vn);
    const Vec3 fs = linear_shear_force(c, p.n, vt, d.shear, dt, c.friction * f_el, h.shear);
    const double f_coh = c.cohesive() ? cohesion_force(c, p.overlap, p.r_i, p.r_j) : 0.0;
    ContactForce out{fs - (f_el - f_coh) * p.n, f_el - f_coh};
    if (c.rolls_resisted()) {
      const double r_eff = effective_radius(p.r_i, p.r_j);
      // The spring on the rotation of i relative to j, in the contact plane (twist is free).
      Vec3 m = h.rolling;
      const double m_old2 = norm2(m);
      if (m_old2 > 0) {
        m -= dot(m, p.n) * p.n;
        const double m_new2 = norm2(m);
        if (m_new2 > 0) m *= std::sqrt(m_old2 / m_new2);
      }
      const Vec3 w_roll = p.w_rel - dot(p.w_rel, p.n) * p.n;  // w_i - w_j, tangential
      m -= (rolling_stiffness(c, r_eff) * dt) * w_roll;
      const double m_max = c.rolling_friction * r_eff * f_el;
      const double m2 = norm2(m);
      if (m2 > m_max * m_max) m *= (m2 > 0 ? m_max / std::sqrt(m2) : 0.0);
      h.rolling = m;
      out.moment = m;
      out.has_moment = true;
    }
    return out;
  }
  // Elastic energy of the normal spring, less the bridge's work from first touch (its potential
  // is zero at touch and falls as the overlap grows: the pair is bound).
  static double normal_energy(const Params& c, double overlap) {
    return LinearContactLaw::normal_energy(c, overlap);
  }
  static double cohesion_energy(const Params& c, double overlap, double ri, double rj) {
    if (!c.cohesive() || overlap <= 0) return 0;
    // The pull is a quadratic in the overlap near enough (a^2 is exact for a flat, and for two
    // spheres differs by overlap^3 / d terms); Simpson's rule over it is exact for a quadratic.
    const double f0 = cohesion_force(c, 0, ri, rj), fm = cohesion_force(c, 0.5 * overlap, ri, rj),
                 f1 = cohesion_force(c, overlap, ri, rj);
    return -overlap * (f0 + 4 * fm + f1) / 6;
  }
  static double history_energy(const Params& c, const History& h) {
    return LinearContactLaw::history_energy(c, h.shear);
  }
  static double rolling_energy(const Params& c, const History& h, double r_eff) {
    const double kr = c.rolls_resisted() ? rolling_stiffness(c, r_eff) : 0;
    return kr > 0 ? 0.5 * norm2(h.rolling) / kr : 0.0;
  }
  static double normal_stiffness(const Params& c) { return c.contact_normal_stiffness_n_per_m; }
  static double shear_stiffness(const Params& c) { return c.contact_shear_stiffness_n_per_m; }
  // The rolling spring turns a sphere against its inertia 0.4 m r^2 with k_r <= 2.25 kn mu_r^2 r^2
  // (R* <= r): as stiff, for the stable step, as a spring of 5.625 mu_r^2 kn on its mass (above
  // kn once mu_r > 0.42). Without rolling resistance the linear law's.
  static double stiffness(const Params& c) {
    const double k = LinearContactLaw::stiffness(c);
    return c.rolls_resisted() ? std::max(k, 5.625 * c.rolling_friction * c.rolling_friction * c.contact_normal_stiffness_n_per_m)
                              : k;
  }
  static double damping_ratio(const Params& c) { return LinearContactLaw::damping_ratio(c); }
  static double friction(const Params& c) { return c.friction; }
  static void set_friction(Params& c, double mu) { c.friction = mu; }
  static void remove_damping(Params& c) { c.damping_ratio_normal = c.damping_ratio_shear = 0; }
};

}  // namespace furrow::simlink

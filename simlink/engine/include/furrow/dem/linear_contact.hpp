#pragma once
// The linear contact law (PFC's linear model): a spring-dashpot normal part that cannot pull, an
// incremental shear spring with a Coulomb slider and a shear dashpot. Everything of the law is
// here: its parameters with their one JSON reader and writer, the per-contact history and the
// evaluator the generic pair, wall and mesh loops of the engine call (LinearContactLaw).
// contact_law.hpp names the law the engine is built with. docs/dem-model.md writes out the
// equations.
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "furrow/dem/vec3.hpp"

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
  // and `also_allowed` are errors naming them. Obj is furrow::JsonObject (common/json_file.hpp),
  // a template only so that this header need not include the JSON library: the reader is
  // compiled where it is called.
  template <class Obj>
  static LinearContact from_json(const Obj& o, std::initializer_list<std::string_view> also_allowed = {}) {
    return from_json_keys(o, std::vector<std::string_view>(also_allowed.begin(), also_allowed.end()));
  }
  // The same, with the other allowed keys as a list (a law built on this one adds its own).
  template <class Obj>
  static LinearContact from_json_keys(const Obj& o, const std::vector<std::string_view>& also_allowed) {
    std::vector<std::string_view> keys{"normal_stiffness_n_per_m", "shear_stiffness_n_per_m", "friction",
                                       "damping_ratio_normal", "damping_ratio_shear"};
    keys.insert(keys.end(), also_allowed.begin(), also_allowed.end());
    o.only(keys);
    LinearContact c;
    c.contact_normal_stiffness_n_per_m = o.positive("normal_stiffness_n_per_m");
    c.contact_shear_stiffness_n_per_m = o.non_negative_or("shear_stiffness_n_per_m", 0);
    c.friction = o.non_negative_or("friction", 0);
    c.damping_ratio_normal = o.non_negative_or("damping_ratio_normal", 0);
    c.damping_ratio_shear = o.non_negative_or("damping_ratio_shear", 0);
    if (c.damping_ratio_normal >= 1) o.fail("damping_ratio_normal", "must be < 1 (an overdamped contact never rebounds)");
    if (c.damping_ratio_shear >= 1) o.fail("damping_ratio_shear", "must be < 1");
    return c;
  }
  // Json is nlohmann::json (a template parameter for the same reason).
  template <class Json = nlohmann::json>
  Json to_json() const {
    return Json{{"normal_stiffness_n_per_m", contact_normal_stiffness_n_per_m},
                {"shear_stiffness_n_per_m", contact_shear_stiffness_n_per_m},
                {"friction", friction},
                {"damping_ratio_normal", damping_ratio_normal},
                {"damping_ratio_shear", damping_ratio_shear}};
  }
};

// One contact as the loops hand it to a law: n points from body i to body j; overlap > 0; v_rel
// is the velocity of j's surface relative to i's at the contact point; w_rel = w_i - w_j the
// relative rotation; r_i, r_j the radii (r_j = 0 for a wall or a mesh: a flat).
struct ContactPoint {
  Vec3 n;
  double overlap;
  Vec3 v_rel;
  Vec3 w_rel;
  double r_i, r_j;
};

// Result of one contact evaluation: the force on body i (the other body gets -force) and, for a
// law with a moment of its own (rolling resistance), the moment on i about its centre (j gets
// -moment; has_moment false: none, so the loops add nothing).
struct ContactForce {
  Vec3 force;
  double normal_force = 0;  // the normal force, > 0 pushing (< 0 only where a law pulls)
  Vec3 moment{};
  bool has_moment = false;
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

// The shear spring of the linear contact: the carried force kept in the current contact plane
// (projected, its size kept), the increment from this step's tangential motion vt, the Coulomb
// limit fs_max with the dashpot cs inactive while sliding. Returns the shear force on i.
inline Vec3 linear_shear_force(const LinearContact& c, Vec3 n, Vec3 vt, double cs, double dt, double fs_max, Vec3& shear) {
  const double ks = c.contact_shear_stiffness_n_per_m;
  const double s_old2 = norm2(shear);
  if (s_old2 > 0) {
    shear -= dot(shear, n) * n;
    const double s_new2 = norm2(shear);
    if (s_new2 > 0) shear *= std::sqrt(s_old2 / s_new2);
  }
  shear += (ks * dt) * vt;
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
  return fs;
}

// Evaluates the linear contact. n points from body i to body j; overlap > 0; v_rel is the
// velocity of j's surface relative to i's at the contact point; shear is the shear spring force
// on i carried from the previous step (updated in place); cd the dashpot coefficients.
inline ContactForce evaluate_linear_contact(const LinearContact& c, Vec3 n, double overlap, Vec3 v_rel,
                                            ContactDamping cd, double dt, Vec3& shear) {
  const double vn = dot(v_rel, n);  // < 0 while approaching
  const Vec3 vt = v_rel - vn * n;
  // Normal: spring plus dashpot, never tensile (the contact cannot pull).
  const double fn = std::max(0.0, c.contact_normal_stiffness_n_per_m * overlap - cd.normal * vn);
  const Vec3 fs = linear_shear_force(c, n, vt, cd.shear, dt, c.friction * fn, shear);
  return {fs - fn * n, fn};
}

// The same with the reduced mass m_eff (walls, meshes: the dashpots are computed here).
inline ContactForce evaluate_linear_contact(const LinearContact& c, Vec3 n, double overlap, Vec3 v_rel,
                                            double m_eff, double dt, Vec3& shear) {
  return evaluate_linear_contact(c, n, overlap, v_rel, contact_damping(c, m_eff), dt, shear);
}


// The law as the engine's loops see it (HOOMD-style evaluator: no virtual call, the loop is a
// template over it). A contact law provides:
//   Params      its parameters per material pair (read by Params::from_json);
//   History     what one contact carries from step to step (stored per pair, wall and mesh entry
//               and checkpointed as three doubles, so a law with other history adds its own
//               checkpoint fields);
//   Damping     per-contact constants that depend only on the pair's masses (cached per pair);
//   force       the force on body i for one step (and a moment, if the law has one);
//   normal_energy / history_energy   the elastic energy it stores (diagnostics);
//   stiffness / damping_ratio         the largest of each, for the stable time step;
//   normal_stiffness / shear_stiffness  for the cemented bond's rule and the soil tests' servo;
//   friction / set_friction / remove_damping  what the study varies of a contact.
struct LinearContactLaw {
  using Params = LinearContact;
  using History = Vec3;  // the shear spring's force on body i
  using Damping = ContactDamping;

  static Damping damping(const Params& c, double m_eff) { return contact_damping(c, m_eff); }
  static ContactForce force(const Params& c, const ContactPoint& p, Damping d, double dt, History& h) {
    return evaluate_linear_contact(c, p.n, p.overlap, p.v_rel, d, dt, h);
  }
  static double normal_energy(const Params& c, double overlap) {
    return 0.5 * c.contact_normal_stiffness_n_per_m * overlap * overlap;
  }
  static double history_energy(const Params& c, const History& h) {
    return c.contact_shear_stiffness_n_per_m > 0 ? 0.5 * norm2(h) / c.contact_shear_stiffness_n_per_m : 0.0;
  }
  // The contact's normal and shear spring stiffness (N/m): the cemented bond's rule copies them.
  static double normal_stiffness(const Params& c) { return c.contact_normal_stiffness_n_per_m; }
  static double shear_stiffness(const Params& c) { return c.contact_shear_stiffness_n_per_m; }
  static double stiffness(const Params& c) {
    return std::max(c.contact_normal_stiffness_n_per_m, c.contact_shear_stiffness_n_per_m);
  }
  static double damping_ratio(const Params& c) { return std::max(c.damping_ratio_normal, c.damping_ratio_shear); }
  // What the study varies of a contact: its Coulomb friction (the frictionless pour of a bed, a
  // soil test's compaction and its lubricated cell) and its dashpots (a servo-driven wall has
  // none).
  static double friction(const Params& c) { return c.friction; }
  static void set_friction(Params& c, double mu) { c.friction = mu; }
  static void remove_damping(Params& c) { c.damping_ratio_normal = c.damping_ratio_shear = 0; }
};

}  // namespace furrow::simlink

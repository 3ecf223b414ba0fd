#include "furrow/dem/world.hpp"

// The world's set-up, its state by particle id, the step (velocity Verlet) and the diagnostics.
// The neighbour build is in neighbours.cpp, the force passes in forces.cpp, the parts' own work
// in their files (materials.cpp, bond_set.cpp, boundaries.cpp, resting.cpp).
#include <algorithm>
#include <cmath>
#include <limits>

#include "furrow/common/error.hpp"
#include "world_internal.hpp"

namespace furrow::simlink {

World::World() = default;

World::ScratchBox::ScratchBox() : p_(std::make_unique<StepScratch>()) {}
World::ScratchBox::~ScratchBox() = default;
World::ScratchBox::ScratchBox(const ScratchBox&) : p_(std::make_unique<StepScratch>()) {}
World::ScratchBox& World::ScratchBox::operator=(const ScratchBox&) {
  p_ = std::make_unique<StepScratch>();
  return *this;
}

// ---------------------------------------------------------------- set-up

int World::add_material(const Material& m) { return materials_.add(m); }

void World::set_contact(int a, int b, const ContactLaw::Params& c) {
  materials_.set_contact(a, b, c);
  nbrs_.refresh_damping(p_, materials_);  // listed pairs of these materials get the new dashpots
  // Bonds whose stiffness follows the contact (the cemented rule) get it anew.
  bonds_.forget_constants();
  if (prepared_) {
    bonds_.rebuild_rows(p_, materials_, slabs_);
    resting_.mark_dirty();
  }
}

void World::set_bond_model(int a, int b, const ParallelBondModel& m) {
  materials_.set_bond(a, b, m);
  // Bonds already made get their rupture gaps from the new model.
  bonds_.forget_constants();
  if (prepared_) {
    bonds_.rebuild_rows(p_, materials_, slabs_);
    resting_.mark_dirty();
  }
}

std::int64_t World::add_sphere(const SphereSpec& s) {
  if (!(s.radius > 0)) throw Error("sphere radius must be > 0");
  if (s.material < 0 || s.material >= materials_.size()) throw Error("sphere material index out of range");
  constexpr double pi = 3.14159265358979323846;
  const double m = materials_[s.material].density_kg_per_m3 * 4.0 / 3.0 * pi * s.radius * s.radius * s.radius;
  const double inertia = 0.4 * m * s.radius * s.radius;
  const std::int64_t id = p_.add(s, m, inertia);
  resting_.append(s.position);
  nbrs_.append_position(s.position);
  prepared_ = false;  // new particles need a fresh neighbour list
  return id;
}

int World::add_wall(const Wall& w) {
  prepared_ = false;
  return bounds_.add_wall(w, materials_.size());
}

int World::add_mesh(const TriangleMesh& m) {
  prepared_ = false;
  return bounds_.add_mesh(m, materials_.size());
}

void World::add_bond(std::int64_t id_a, std::int64_t id_b) {
  bonds_.add(id_a, id_b, p_, materials_);
  if (prepared_) {
    bonds_.rebuild_rows(p_, materials_, slabs_);
    resting_.mark_dirty();
  }
}

void World::add_bonds(const std::vector<std::int32_t>& ids_a, const std::vector<std::int32_t>& ids_b) {
  if (ids_a.size() != ids_b.size()) throw Error("add_bonds: two id lists of different lengths");
  for (std::size_t k = 0; k < ids_a.size(); ++k)
    bonds_.add(ids_a[k], ids_b[k], p_, materials_);
  if (prepared_) {
    bonds_.rebuild_rows(p_, materials_, slabs_);
    resting_.mark_dirty();
  }
}

std::size_t World::bond_all_within(double gap_m) {
  const std::size_t n = p_.size();
  if (n == 0) return 0;
  const double rmax = *std::max_element(p_.radius.begin(), p_.radius.end());
  CellGrid g;
  g.build(p_.x.data(), p_.y.data(), p_.z.data(), n, 2 * rmax + gap_m);
  std::size_t made = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 xi{p_.x[i], p_.y[i], p_.z[i]};
    const int cx = g.coord(xi.x, g.lo.x, g.nx), cy = g.coord(xi.y, g.lo.y, g.ny), cz = g.coord(xi.z, g.lo.z, g.nz);
    std::vector<std::int32_t> found;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = cx + dx, y = cy + dy, z = cz + dz;
          if (x < 0 || y < 0 || z < 0 || x >= g.nx || y >= g.ny || z >= g.nz) continue;
          const std::size_t c = (std::size_t(z) * g.ny + y) * g.nx + x;
          for (std::int32_t k = g.start[c]; k < g.start[c + 1]; ++k) {
            const std::int32_t j = g.list[k];
            if (std::size_t(j) <= i) continue;
            const double d = norm(Vec3{p_.x[j], p_.y[j], p_.z[j]} - xi);
            if (d - p_.radius[i] - p_.radius[j] < gap_m && materials_.bond(p_.material[i], p_.material[j]))
              found.push_back(j);
          }
        }
    std::sort(found.begin(), found.end());  // bond order independent of the cell layout
    for (auto j : found) {
      bonds_.add(p_.id[i], p_.id[j], p_, materials_);
      ++made;
    }
  }
  if (prepared_) {
    bonds_.rebuild_rows(p_, materials_, slabs_);
    resting_.mark_dirty();
  }
  return made;
}

double World::stable_time_step(bool bonds_to_come) const {
  // Per material pair: the lightest moving sphere of either material on the pair's stiffness
  // (a band of fine, softer spheres beside coarse stiff ones is limited by its own pairs, not by
  // the fine mass on the coarse stiffness). With one moving material this is the lightest
  // sphere on the stiffest contact, as it always was. The damping ratio and the bond's bound
  // stay the largest over all pairs (they differ little; one bound keeps it simple).
  const int ts = materials_.size();
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> m_min(std::size_t(std::max(ts, 1)), inf);
  double r_max = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    if (!p_.fixed[i]) {
      auto& m = m_min[std::size_t(p_.material[i])];
      m = std::min(m, p_.mass[i]);
    }
    r_max = std::max(r_max, p_.radius[i]);
  }
  double beta = 0, kb = 0;
  for (int a = 0; a < ts * ts; ++a) {
    if (materials_.has_contact(a)) beta = std::max(beta, ContactLaw::damping_ratio(materials_.contact_at(a)));
    if (materials_.has_bond(a) && (bonds_to_come || bonds_.size() > 0)) {
      const ParallelBondModel& b = materials_.bond_at(a);
      kb = std::max(kb, b.stiffness_from_contact ? ContactLaw::stiffness(materials_.contact_at(a))
                                                 : parallel_bond_stiffness_bound(b, r_max));
    }
  }
  // Among the pairs of one lightest mass, the stiffest decides; so the minimum over pairs of
  // m / k, taken as (m, k) to keep the old expression's rounding where one material moves.
  double best_m = inf, best_k = 0;
  for (int a = 0; a < ts; ++a)
    for (int b = 0; b < ts; ++b) {
      if (!materials_.has_contact(a * ts + b)) continue;
      const double m = std::min(m_min[std::size_t(a)], m_min[std::size_t(b)]);
      const double k = ContactLaw::stiffness(materials_.contact_at(a * ts + b));
      if (!std::isfinite(m) || !(k > 0)) continue;
      if (best_k == 0 || m * best_k < best_m * k || (m == best_m && k > best_k)) best_m = m, best_k = k;
    }
  const double k = best_k + kb;
  if (!(k > 0) || !std::isfinite(best_m)) return inf;
  return std::sqrt(best_m / k) * (std::sqrt(1 + beta * beta) - beta);
}

// ---------------------------------------------------------------- state by id

std::size_t Particles::row(std::int64_t sphere_id) const {
  if (sphere_id < 0 || sphere_id >= std::int64_t(row_of_id.size()))
    throw Error("no particle with id " + std::to_string(sphere_id));
  return std::size_t(row_of_id[std::size_t(sphere_id)]);
}
void World::set_resting(const RestingRule& rule) {
  if (rule.enabled && window_.on()) throw Error("resting regions and the active window cannot both be on");
  resting_.set_rule(rule, p_);
}

void World::set_active_window(const ActiveWindowRule& rule) {
  if (rule.enabled && resting_.rule().enabled) throw Error("resting regions and the active window cannot both be on");
  window_.set_rule(rule, bounds_);
  if (!rule.enabled) {  // every sphere it held moves again
    for (std::size_t i = 0; i < p_.size(); ++i) resting_.release(i);
  }
}

void World::set_velocity(std::int64_t id, Vec3 v) {
  auto i = index_of(id);
  resting_.wake(i);  // a resting sphere given a velocity moves
  p_.vx[i] = v.x; p_.vy[i] = v.y; p_.vz[i] = v.z;
}

std::int64_t Particles::add(const SphereSpec& s, double m, double in) {
  const std::int64_t new_id = std::int64_t(row_of_id.size());
  row_of_id.push_back(std::int64_t(size()));
  id.push_back(new_id);
  x.push_back(s.position.x); y.push_back(s.position.y); z.push_back(s.position.z);
  vx.push_back(s.velocity.x); vy.push_back(s.velocity.y); vz.push_back(s.velocity.z);
  wx.push_back(s.angular_velocity.x); wy.push_back(s.angular_velocity.y); wz.push_back(s.angular_velocity.z);
  for (auto* v : {&fx, &fy, &fz, &tx, &ty, &tz}) v->push_back(0.0);
  radius.push_back(s.radius);
  mass.push_back(m);
  inertia.push_back(in);
  material.push_back(s.material);
  fixed.push_back(s.fixed ? 1 : 0);
  inv_mass.push_back(s.fixed ? 0.0 : 1.0 / m);
  inv_inertia.push_back(s.fixed ? 0.0 : 1.0 / in);
  return new_id;
}

void Particles::permute(const std::vector<std::int32_t>& order) {
  for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &radius, &mass, &inertia,
                  &inv_mass, &inv_inertia})
    simlink::permute(*v, order);
  simlink::permute(id, order);
  simlink::permute(material, order);
  simlink::permute(fixed, order);
  for (std::size_t k = 0; k < size(); ++k) row_of_id[std::size_t(id[k])] = std::int64_t(k);
}

void Particles::derive(const std::string& where, int materials) {
  const std::size_t n = size();
  inv_mass.resize(n);
  inv_inertia.resize(n);
  row_of_id.assign(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    if (id[i] < 0 || std::size_t(id[i]) >= n || material[i] < 0 || material[i] >= materials)
      throw Error(where + "/particles: bad id or material at row " + std::to_string(i));
    row_of_id[std::size_t(id[i])] = std::int64_t(i);
    inv_mass[i] = fixed[i] ? 0.0 : 1.0 / mass[i];
    inv_inertia[i] = fixed[i] ? 0.0 : 1.0 / inertia[i];
  }
}

SphereState Particles::state(std::size_t i) const {
  return {{x[i], y[i], z[i]}, {vx[i], vy[i], vz[i]}, {wx[i], wy[i], wz[i]},
          {fx[i], fy[i], fz[i]}, {tx[i], ty[i], tz[i]}, radius[i], mass[i]};
}

// ---------------------------------------------------------------- integration

void World::prepare() {
  if (!(settings_.dt > 0)) throw Error("time step not set (must be > 0)");
  nbrs_.resolve_skins(settings_.skin, settings_.boundary_skin, p_.radius);
  nbrs_.clear();  // no history to carry into a fresh set-up
  bounds_.clear_entries();
  rebuild();
  bonds_.rebuild_rows(p_, materials_, slabs_);
  resting_.mark_dirty();
  // The first evaluation sees the initial state: no motion has happened yet, so the shear
  // springs and bonds get no increment (dt = 0).
  compute_forces(0.0, 0.0);
  prepared_ = true;
}

void World::step(std::int64_t count) {
  if (!prepared_) prepare();
  const std::size_t n = p_.size();
  const double dt = settings_.dt, h = 0.5 * settings_.dt, alpha = settings_.local_damping;
  const std::vector<std::uint8_t>& rest = resting_.rows();
  for (std::int64_t s = 0; s < count; ++s) {
    // Rows at rest since the last build sit at their list positions with no velocity: nothing
    // to drift, nothing moved.
    const std::uint8_t* still = resting_.still_rows();
    // Half kick and drift (velocity Verlet), and the largest move since the last list build.
    double m2 = 0;
    const double* xr = nbrs_.xr().data();
    const double* yr = nbrs_.yr().data();
    const double* zr = nbrs_.zr().data();
#pragma omp parallel if (n >= kParallelMin) reduction(max : m2)
    {
      const Slabs::Run own = slabs_.thread_run(omp_get_thread_num(), omp_get_num_threads());
      const std::int32_t* rows = slabs_.rows().data();
      for (std::int32_t row = slabs_.start()[own.first]; row < slabs_.start()[own.last]; ++row) {
        const std::size_t i = std::size_t(rows[row]);
        if (still && still[i]) continue;
        if (!p_.fixed[i] && !rest[i]) {  // a resting sphere's velocities are zero and stay so
          const double im = p_.inv_mass[i], ii = p_.inv_inertia[i];
          p_.vx[i] += h * im * damped(p_.fx[i], p_.vx[i], alpha);
          p_.vy[i] += h * im * damped(p_.fy[i], p_.vy[i], alpha);
          p_.vz[i] += h * im * damped(p_.fz[i], p_.vz[i], alpha);
          p_.wx[i] += h * ii * damped(p_.tx[i], p_.wx[i], alpha);
          p_.wy[i] += h * ii * damped(p_.ty[i], p_.wy[i], alpha);
          p_.wz[i] += h * ii * damped(p_.tz[i], p_.wz[i], alpha);
        }
        p_.x[i] += dt * p_.vx[i];
        p_.y[i] += dt * p_.vy[i];
        p_.z[i] += dt * p_.vz[i];
        const double dx = p_.x[i] - xr[i], dy = p_.y[i] - yr[i], dz = p_.z[i] - zr[i];
        m2 = std::max(m2, dx * dx + dy * dy + dz * dz);
      }
    }
    bounds_.drift(dt);
    ++clock_.step;
    clock_.time = double(clock_.step) * dt;  // no drift from summing dt
    // Rebuild when an entry could be missing: two spheres that each moved half the pairs'
    // skin, or a sphere and a wall or mesh that together moved the boundary skin.
    const double moved = std::sqrt(m2);
    if (2 * moved >= nbrs_.skin() || moved + bounds_.displacement() >= nbrs_.boundary_skin()) rebuild();
    compute_forces(dt, h);
  }
}

// ---------------------------------------------------------------- diagnostics

double kinetic_energy(const World& w) {
  const Particles& p = w.particles();
  double e = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.fixed[i]) continue;
    e += 0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
    e += 0.5 * p.inertia[i] * (p.wx[i] * p.wx[i] + p.wy[i] * p.wy[i] + p.wz[i] * p.wz[i]);
  }
  return e;
}

double potential_energy(const World& w) {
  const Particles& p = w.particles();
  const Vec3 g = w.gravity();
  double e = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.fixed[i]) e -= p.mass[i] * dot(g, Vec3{p.x[i], p.y[i], p.z[i]});
  return e;
}

double elastic_energy(const World& w) {
  const Particles& p = w.particles();
  double e = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    w.neighbours().add_row_energy(i, p, w.materials(), e);
    w.boundaries().add_wall_energy(i, p, w.materials(), e);
  }
  w.bonds().add_energy(p, w.materials(), e);
  return e;
}

double unbalanced_force_ratio(const World& w) {
  const Particles& p = w.particles();
  double f = 0, mg = 0;
  const double g = norm(w.gravity());
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.fixed[i]) continue;
    f += std::sqrt(p.fx[i] * p.fx[i] + p.fy[i] * p.fy[i] + p.fz[i] * p.fz[i]);
    mg += p.mass[i] * g;
  }
  return mg > 0 ? f / mg : 0;
}

Vec3 momentum(const World& w) {
  const Particles& p = w.particles();
  Vec3 m{};
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.fixed[i]) m += p.mass[i] * Vec3{p.vx[i], p.vy[i], p.vz[i]};
  return m;
}

}  // namespace furrow::simlink

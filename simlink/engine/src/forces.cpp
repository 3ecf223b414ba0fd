// One force evaluation, in four passes:
//   1. sphere pairs and the bonds that stay within a slab, slab colour by slab colour, added
//      straight into the particles' accumulators (race-free: see World::build_slabs);
//   2. the bonds stretched across slabs, serially in bond order;
//   3. per particle: the accumulators, gravity, walls and meshes, and the closing half kick;
//   4. the walls' and meshes' totals, serially in entry order.
// The pair, wall and mesh loops are generic in the contact law (a template parameter, here
// World::ContactLaw); the law itself is a small evaluator struct (linear_contact.hpp).
#include <type_traits>

#include "bond_lanes.hpp"
#include "world_internal.hpp"

namespace furrow::simlink {

namespace {

// The sphere-sphere loop of one particle over its listed partners j > i, generic in the law:
// what it reads, as plain arrays.
template <class Law>
struct PairRows {
  const HotPos* P;
  const HotVel* V;
  HotAcc* A;
  const std::int32_t* start;
  const std::int32_t* partner;
  std::size_t last_entry;
  typename Law::History* history;
  const typename Law::Damping* damping;
  const typename Law::Params* law;
  const std::uint8_t* has_law;
  const std::int32_t* material;
  int table_size;
  double dt;

  // Resting regions: per particle, at rest or not; null when none rests.
  const std::uint8_t* rest;

  // Adds the contacts of particle i into fi, ti (i's) and into the partners' accumulators;
  // returns how many push (positive normal force). A resting i skips its resting partners (the
  // pair's force is held: two frozen spheres would give the same one).
  std::size_t add_row(std::int32_t i, Vec3& fi, Vec3& ti) const {
    return rest && rest[i] ? add_row_of<true>(i, fi, ti) : add_row_of<false>(i, fi, ti);
  }

  template <bool kSkipResting>
  std::size_t add_row_of(std::int32_t i, Vec3& fi, Vec3& ti) const {
    constexpr std::size_t kPrefetchAhead = 8;
    const Vec3 xi{P[i].x, P[i].y, P[i].z}, vi = V[i].v, wi = V[i].w;
    const double ri = P[i].r;
    std::size_t pushing = 0;
    for (std::int32_t k = start[i]; k < start[i + 1]; ++k) {
      const std::int32_t j = partner[k];
      if constexpr (kSkipResting) {
        if (rest[j]) continue;
      }
      // The partners are scattered in memory where the hardware cannot guess them; ask for the
      // one eight entries ahead now (position, velocity, accumulator), so it is in cache when
      // it is needed. A hint only: nothing computed changes.
      {
        const std::int32_t ahead = partner[std::min(std::size_t(k) + kPrefetchAhead, last_entry)];
        __builtin_prefetch(&P[ahead]);
        __builtin_prefetch(&V[ahead]);
        __builtin_prefetch(&A[ahead], 1);
      }
      const Vec3 d{P[j].x - xi.x, P[j].y - xi.y, P[j].z - xi.z};
      const double d2 = norm2(d), rs = ri + P[j].r;
      const int pair = material[i] * table_size + material[j];
      if (d2 >= rs * rs || d2 == 0 || !has_law[pair]) {
        history[k] = typename Law::History{};
        continue;
      }
      const double dist = std::sqrt(d2);
      const Vec3 nn = (1.0 / dist) * d;
      const double overlap = rs - dist;
      const Vec3 ai = (ri - 0.5 * overlap) * nn, aj = -(P[j].r - 0.5 * overlap) * nn;
      const Vec3 vj = V[j].v, wj = V[j].w;
      const Vec3 vrel = (vj + cross(wj, aj)) - (vi + cross(wi, ai));
      const ContactForce cf = Law::force(law[pair], nn, overlap, vrel, damping[k], dt, history[k]);
      fi += cf.force;
      ti += cross(ai, cf.force);
      const Vec3 tj = cross(aj, -cf.force);
      A[j].f -= cf.force;
      A[j].t += tj;
      if (cf.normal_force > 0) ++pushing;
    }
    return pushing;
  }
};

// The bonds a particle owns (stepped in lanes just before its slab's pairs): adds what the
// intact ones push, counts the ones that broke this step.
struct OwnedBonds {
  const std::int32_t* start;
  const std::int32_t* own;
  const std::uint8_t* outcome;
  const BondPush* push;
  const std::int32_t* partner;
  HotAcc* A;

  void add_row(std::int32_t i, Vec3& fi, Vec3& ti, std::size_t& broke_t, std::size_t& broke_s) const {
    for (std::int32_t k = start[i]; k < start[i + 1]; ++k) {
      const std::int32_t b = own[k];
      const int r = outcome[b];
      if (r == bond_lanes::kIntact) {
        const BondPush& p = push[b];
        const std::int32_t j = partner[b];
        fi += p.f;
        ti += p.ti;
        A[j].f -= p.f;
        A[j].t += p.tj;
      } else if (r == bond_lanes::kBrokeTensile) {
        ++broke_t;
      } else if (r == bond_lanes::kBrokeShear) {
        ++broke_s;
      }
    }
  }
};

// One slab of pass 1: its bonds in lanes, then each of its particles' pairs and bonds.
template <class Law>
void slab_forces(int sl, const std::int32_t* slab_start, const std::int32_t* slab_rows, const std::int32_t* slab_bond_start,
                 const bond_lanes::Batch& bonds, bond_lanes::StepFn bond_step, const PairRows<Law>& pairs,
                 const OwnedBonds& owned, const std::uint8_t* row_quiet, std::size_t& contacts, std::size_t& broke_t,
                 std::size_t& broke_s) {
  if (slab_bond_start[sl] < slab_bond_start[sl + 1])
    bond_step(bonds, std::size_t(slab_bond_start[sl]), std::size_t(slab_bond_start[sl + 1]));
  for (std::int32_t r = slab_start[sl]; r < slab_start[sl + 1]; ++r) {
    const std::int32_t i = slab_rows[r];
    if (row_quiet && row_quiet[i]) continue;  // resting, and so is everything it lists
    Vec3 fi{}, ti{};
    contacts += pairs.add_row(i, fi, ti);
    owned.add_row(i, fi, ti, broke_t, broke_s);
    pairs.A[i].f += fi;
    pairs.A[i].t += ti;
  }
}

}  // namespace

void World::compute_forces(double dt, double kick_h) {
  if (rest_rule_.enabled && n_resting_ > 0) wake_resting();
  ForceTally tally;
  pair_and_slab_bond_forces(dt, tally);
  leftover_bond_forces(tally);
  bond_counts_.broken_tensile += tally.broke_tensile;
  bond_counts_.broken_shear += tally.broke_shear;
  bond_counts_.intact -= tally.broke_tensile + tally.broke_shear;
  particle_forces_and_kick(dt, kick_h, tally);
  n_pair_contacts_ = tally.pair_contacts;
  n_boundary_contacts_ = tally.boundary_contacts;
  sum_boundary_loads();
}

namespace {

bond_lanes::Batch bond_batch(const HotPos* P, const HotVel* V) {
  static_assert(sizeof(HotPos) == 4 * sizeof(double) && sizeof(HotVel) == 6 * sizeof(double));
  bond_lanes::Batch b;
  b.pos = reinterpret_cast<const double*>(P);
  b.vel = reinterpret_cast<const double*>(V);
  return b;
}

}  // namespace

void World::pair_and_slab_bond_forces(double dt, ForceTally& tally) {
  const std::size_t n = p_.size();
  Scratch& s = *scratch_;
  s.hot_pos.resize(n);
  s.hot_vel.resize(n);
  s.hot_acc.resize(n);
  HotPos* P = s.hot_pos.data();
  HotVel* V = s.hot_vel.data();
  HotAcc* A = s.hot_acc.data();
  const std::size_t nb = bonds_.i.size();
  s.bond_push.resize(nb);
  s.bond_outcome.resize(nb);
  bond_lanes::Batch batch = bond_batch(P, V);
  batch.i = bonds_.i.data();
  batch.j = bonds_.j.data();
  batch.state = bonds_.state.data();
  batch.forces = bonds_.forces.data();
  batch.constants = bonds_.stiffness.data();
  batch.rupture_gap = bonds_.rupture_gap.data();
  batch.dt = dt;
  batch.push = s.bond_push.data();
  batch.outcome = s.bond_outcome.data();
  s.bond_batch = batch;  // pass 2 steps the leftovers with the same
  // With spheres at rest, the rows and bonds between two of them are left out (wake_resting
  // made the lists this step).
  const bool resting = n_resting_ > 0;
  batch.order = resting ? s.rest_slab_bonds.data() : slab_bonds_.data();
  const std::int32_t* slab_bond_start = resting ? s.rest_slab_bond_start.data() : slab_bond_start_.data();
  const std::uint8_t* row_quiet = resting ? s.row_quiet.data() : nullptr;
  const bond_lanes::StepFn bond_step = bond_lanes::chosen_step();
  const PairRows<ContactLaw> pairs{P, V, A, nbr_start_.data(), nbr_j_.data(), nbr_j_.empty() ? 0 : nbr_j_.size() - 1,
                                   pair_shear_.data(), pair_damp_.data(), contact_table_.data(), has_contact_.data(),
                                   p_.material.data(), table_size_, dt, resting ? rest_.data() : nullptr};
  const OwnedBonds owned{bond_own_start_.data(), bond_own_.data(), s.bond_outcome.data(), s.bond_push.data(),
                         bonds_.j.data(), A};
  // Each thread keeps the same run of slabs in every loop of the step (thread_slabs), so the
  // particle data it fills, accumulates into and integrates stays in its own core's cache.
  const int team = n >= kParallelMin ? omp_get_max_threads() : 1;
  if (s.slab_claims.size() < std::size_t(3 * team)) s.slab_claims = std::vector<SlabClaim>(std::size_t(3 * team));
  std::size_t contacts = 0, broke_t = 0, broke_s = 0;
#pragma omp parallel if (n >= kParallelMin) reduction(+ : contacts, broke_t, broke_s)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    const SlabRun own = thread_slabs(t, nt);
    for (int colour = 0; colour < 3; ++colour) s.slab_claims[std::size_t(colour * nt + t)].next.store(0);
    for (std::int32_t r = slab_start_[own.first]; r < slab_start_[own.last]; ++r) {
      const std::int32_t i = slab_rows_[r];
      P[i] = {p_.x[i], p_.y[i], p_.z[i], p_.radius[i]};
      V[i] = {{p_.vx[i], p_.vy[i], p_.vz[i]}, {p_.wx[i], p_.wy[i], p_.wz[i]}};
      A[i] = {};
    }
#pragma omp barrier
    for (int colour = 0; colour < 3; ++colour) {
      if (colour > 0) {
#pragma omp barrier
      }
      // A thread first takes the slabs of this colour in its own run, then helps with the
      // others' (claimed one at a time), so the load balances without scattering the data.
      for (int step = 0; step < nt; ++step) {
        const int u = (t + step) % nt;
        const SlabRun run = thread_slabs(u, nt);
        const int first = run.first + (colour - run.first % 3 + 3) % 3;
        const int m = first < run.last ? (run.last - first + 2) / 3 : 0;
        std::atomic<int>& claim = s.slab_claims[std::size_t(colour * nt + u)].next;
        for (int k = claim.fetch_add(1, std::memory_order_relaxed); k < m; k = claim.fetch_add(1, std::memory_order_relaxed))
          slab_forces(first + 3 * k, slab_start_.data(), slab_rows_.data(), slab_bond_start, batch, bond_step, pairs,
                      owned, row_quiet, contacts, broke_t, broke_s);
      }
    }
  }
  tally.pair_contacts += contacts;
  tally.broke_tensile += broke_t;
  tally.broke_shear += broke_s;
}

void World::leftover_bond_forces(ForceTally& tally) {
  Scratch& s = *scratch_;
  bond_lanes::Batch batch = s.bond_batch;  // pass 1's, over the leftovers
  const std::vector<std::int32_t>& leftover = n_resting_ > 0 ? s.rest_leftover : bond_leftover_;
  batch.order = leftover.data();
  bond_lanes::chosen_step()(batch, 0, leftover.size());
  HotAcc* A = s.hot_acc.data();
  for (const std::int32_t b : leftover) {
    const int r = s.bond_outcome[b];
    if (r == bond_lanes::kBrokeTensile) ++tally.broke_tensile;
    if (r == bond_lanes::kBrokeShear) ++tally.broke_shear;
    if (r != bond_lanes::kIntact) continue;
    const BondPush& push = s.bond_push[b];
    const std::int32_t i = bonds_.i[b], j = bonds_.j[b];
    A[i].f += push.f;
    A[i].t += push.ti;
    A[j].f -= push.f;
    A[j].t += push.tj;
  }
}

void World::particle_forces_and_kick(double dt, double kick_h, ForceTally& tally) {
  const std::size_t n = p_.size();
  const HotAcc* A = scratch_->hot_acc.data();
  const Vec3 g = gravity_;
  // Resting regions: quiet while within the rest distance of its anchor; quiet for the rest
  // time: at rest. A sphere that leaves the distance starts again from where it is, with a
  // count of 0, which is what wakes its resting neighbours in the next step (wake_resting).
  const bool resting_on = rest_rule_.enabled && kick_h > 0;
  const double d2 = rest_rule_.distance_m * rest_rule_.distance_m;
  const std::int32_t quiet_steps = std::int32_t(std::ceil(rest_rule_.time_s / dt_));
  bool boundary_moves = false;
  if (resting_on) {
    for (const Wall& w : walls_) boundary_moves = boundary_moves || norm2(w.velocity) > 0;
    for (const TriangleMesh& m : meshes_) boundary_moves = boundary_moves || norm2(m.velocity) > 0;
  }
  std::size_t boundary_contacts = 0, fell_asleep = 0;
#pragma omp parallel if (n >= kParallelMin) reduction(+ : boundary_contacts, fell_asleep)
  {
    const SlabRun own = thread_slabs(omp_get_thread_num(), omp_get_num_threads());
    for (std::int32_t row = slab_start_[own.first]; row < slab_start_[own.last]; ++row) {
      const std::size_t i = std::size_t(slab_rows_[row]);
      // A resting sphere keeps its force, moment and boundary contacts as they were.
      if (rest_[i]) continue;
      Vec3 f = A[i].f;
      if (!p_.fixed[i]) f += p_.mass[i] * g;
      Vec3 t = A[i].t;
      const SphereAt sp{{p_.x[i], p_.y[i], p_.z[i]},
                        {p_.vx[i], p_.vy[i], p_.vz[i]},
                        {p_.wx[i], p_.wy[i], p_.wz[i]},
                        p_.radius[i],
                        p_.fixed[i] ? p_.mass[i] : 1.0 / inv_mass_[i],
                        p_.material[i]};
      boundary_contacts += add_wall_contacts<ContactLaw>(i, sp, dt, f, t);
      for (std::int32_t e = mp_start_[i]; e < mp_start_[i + 1]; ++e)
        boundary_contacts += add_mesh_contacts<ContactLaw>(e, sp, dt, f, t);
      p_.fx[i] = f.x; p_.fy[i] = f.y; p_.fz[i] = f.z;
      p_.tx[i] = t.x; p_.ty[i] = t.y; p_.tz[i] = t.z;
      // Second half kick of velocity Verlet, fused here to save a pass over the particles.
      if (kick_h > 0 && !p_.fixed[i]) {
        const double alpha = local_damping_, im = inv_mass_[i], ii = inv_inertia_[i];
        p_.vx[i] += kick_h * im * damped(f.x, p_.vx[i], alpha);
        p_.vy[i] += kick_h * im * damped(f.y, p_.vy[i], alpha);
        p_.vz[i] += kick_h * im * damped(f.z, p_.vz[i], alpha);
        p_.wx[i] += kick_h * ii * damped(t.x, p_.wx[i], alpha);
        p_.wy[i] += kick_h * ii * damped(t.y, p_.wy[i], alpha);
        p_.wz[i] += kick_h * ii * damped(t.z, p_.wz[i], alpha);
      }
      if (!resting_on || p_.fixed[i]) continue;
      const double ex = p_.x[i] - anchor_x_[i], ey = p_.y[i] - anchor_y_[i], ez = p_.z[i] - anchor_z_[i];
      bool quiet = ex * ex + ey * ey + ez * ez < d2;
      // Next to a moving wall or tool nothing rests (wake_resting would wake it at once).
      if (quiet && boundary_moves) {
        for (std::int32_t e = wall_start_[i]; e < wall_start_[i + 1] && quiet; ++e)
          quiet = !(norm2(walls_[wall_idx_[e]].velocity) > 0);
        for (std::int32_t e = mp_start_[i]; e < mp_start_[i + 1] && quiet; ++e)
          quiet = !(norm2(meshes_[mp_mesh_[e]].velocity) > 0);
      }
      if (!quiet) {
        rest_count_[i] = 0;
        anchor_x_[i] = p_.x[i];
        anchor_y_[i] = p_.y[i];
        anchor_z_[i] = p_.z[i];
      } else if (++rest_count_[i] >= quiet_steps) {
        rest_[i] = 1;
        p_.vx[i] = p_.vy[i] = p_.vz[i] = 0;
        p_.wx[i] = p_.wy[i] = p_.wz[i] = 0;
        ++fell_asleep;
      }
    }
  }
  tally.boundary_contacts += boundary_contacts;
  if (fell_asleep > 0) {
    n_resting_ += fell_asleep;
    rest_events_ += fell_asleep;
    rest_dirty_ = true;
  }
}

// ---------------------------------------------------------------- resting regions

void World::wake_resting() {
  const std::size_t n = p_.size();
  Scratch& s = *scratch_;
  s.wake.assign(n, 0);
  if (s.row_quiet.size() != n || !s.rest_rows_made) rest_dirty_ = true;
  // Moving: awake, and either it has just travelled the rest distance or it is the wake
  // distance from its anchor (or it is kinematic and moves). By default a quarter of the rest
  // distance: a resting sphere is rigid, so a neighbour pressing into it overlaps it by up to
  // that much more than the soft contact would let it, and the rest distance itself (0.1 mm)
  // is as large as a loaded contact's overlap (docs/subsoiler.md, "Resting regions").
  const double wd = rest_rule_.wake_distance_m > 0 ? rest_rule_.wake_distance_m : 0.25 * rest_rule_.distance_m;
  const double wake2 = wd * wd;
  const auto moving = [&](std::size_t i) {
    if (rest_[i]) return false;
    if (p_.fixed[i]) return p_.vx[i] != 0 || p_.vy[i] != 0 || p_.vz[i] != 0;
    if (rest_count_[i] == 0) return true;
    const double ex = p_.x[i] - anchor_x_[i], ey = p_.y[i] - anchor_y_[i], ez = p_.z[i] - anchor_z_[i];
    return ex * ex + ey * ey + ez * ez > wake2;
  };
  // Marks are only ever set to 1, from any thread (relaxed atomic stores): the outcome does not
  // depend on the order, so not on the thread count.
  std::uint8_t* marks = s.wake.data();
  const auto mark = [marks](std::size_t i) { __atomic_store_n(&marks[i], std::uint8_t(1), __ATOMIC_RELAXED); };
  const bool quiet_known = !rest_dirty_;
  const std::uint8_t* quiet = s.row_quiet.data();
#pragma omp parallel if (n >= kParallelMin)
  {
    const SlabRun own = thread_slabs(omp_get_thread_num(), omp_get_num_threads());
    for (std::int32_t row = slab_start_[own.first]; row < slab_start_[own.last]; ++row) {
      const std::size_t i = std::size_t(slab_rows_[row]);
      if (rest_[i]) {
        for (std::int32_t e = wall_start_[i]; e < wall_start_[i + 1]; ++e)
          if (norm2(walls_[wall_idx_[e]].velocity) > 0) mark(i);
        for (std::int32_t e = mp_start_[i]; e < mp_start_[i + 1]; ++e)
          if (norm2(meshes_[mp_mesh_[e]].velocity) > 0) mark(i);
        // A quiet row's partners were all at rest when it was marked, and nothing has woken
        // since (only wake_resting wakes), so none of them moves.
        if (quiet_known && quiet[i]) continue;
        for (std::int32_t k = nbr_start_[i]; k < nbr_start_[i + 1]; ++k)
          if (moving(std::size_t(nbr_j_[k]))) {
            mark(i);
            break;
          }
      } else if (moving(i)) {
        for (std::int32_t k = nbr_start_[i]; k < nbr_start_[i + 1]; ++k)
          if (rest_[nbr_j_[k]]) mark(std::size_t(nbr_j_[k]));
      }
    }
  }
  // Bonded partners, which a stretched bond can hold beyond the listed pairs.
  for (std::size_t b = 0; b < bonds_.i.size(); ++b) {
    if (bonds_.state[b]) continue;
    const std::size_t i = std::size_t(bonds_.i[b]), j = std::size_t(bonds_.j[b]);
    if (rest_[i] == rest_[j]) continue;
    if (rest_[i] && moving(j)) marks[i] = 1;
    if (rest_[j] && moving(i)) marks[j] = 1;
  }
  for (std::size_t i = 0; i < n; ++i)
    if (marks[i]) wake(i);
  if (rest_dirty_) refresh_resting_rows();
}

void World::refresh_resting_rows() {
  const std::size_t n = p_.size();
  Scratch& s = *scratch_;
  s.row_quiet.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!rest_[i]) continue;
    bool q = true;
    for (std::int32_t k = nbr_start_[i]; k < nbr_start_[i + 1] && q; ++k) q = rest_[nbr_j_[k]] != 0;
    for (std::int32_t k = bond_own_start_[i]; k < bond_own_start_[i + 1] && q; ++k) q = rest_[bonds_.j[bond_own_[k]]] != 0;
    s.row_quiet[i] = q ? 1 : 0;
  }
  // The bonds of the step: those with a sphere awake. The others are marked inactive, so the
  // pair loop adds nothing for them and counts no break.
  const std::size_t nb = bonds_.i.size();
  s.bond_outcome.resize(nb);
  s.bond_push.resize(nb);
  const auto awake_bond = [&](std::int32_t b) {
    if (!rest_[bonds_.i[b]] || !rest_[bonds_.j[b]]) return true;
    s.bond_outcome[b] = bond_lanes::kInactive;
    return false;
  };
  s.rest_slab_bond_start.assign(slab_bond_start_.size(), 0);
  s.rest_slab_bonds.clear();
  for (std::size_t q = 0; q + 1 < slab_bond_start_.size(); ++q) {
    for (std::int32_t k = slab_bond_start_[q]; k < slab_bond_start_[q + 1]; ++k)
      if (awake_bond(slab_bonds_[k])) s.rest_slab_bonds.push_back(slab_bonds_[k]);
    s.rest_slab_bond_start[q + 1] = std::int32_t(s.rest_slab_bonds.size());
  }
  s.rest_leftover.clear();
  for (const std::int32_t b : bond_leftover_)
    if (awake_bond(b)) s.rest_leftover.push_back(b);
  s.rest_rows_made = true;
  rest_dirty_ = false;
}

template <class Law>
std::size_t World::add_wall_contacts(std::size_t i, const SphereAt& s, double dt, Vec3& f, Vec3& t) {
  std::size_t pushing = 0;
  for (std::int32_t e = wall_start_[i]; e < wall_start_[i + 1]; ++e) {
    const int w = wall_idx_[e];
    const Wall& wl = walls_[w];
    const int pair = s.material * table_size_ + wl.material;
    WallTouch tc;
    if (!has_contact_[pair] || !touch_wall(wl, wall_offset_[w], s.x, s.r, tc)) {
      wall_shear_[e] = typename Law::History{};
      wall_out_[e] = BoundaryLoad{};
      continue;
    }
    const Vec3 nn = -tc.normal;  // from the particle to the wall
    const Vec3 a = tc.point - s.x;
    const Vec3 vrel = wl.velocity - (s.v + cross(s.w, a));
    const auto& law = contact_table_[pair];
    const ContactForce cf = Law::force(law, nn, s.r - tc.distance, vrel, Law::damping(law, s.m_eff), dt, wall_shear_[e]);
    f += cf.force;
    t += cross(a, cf.force);
    wall_out_[e] = {-cf.force, cross(tc.point - (wl.point + wall_offset_[w]), -cf.force)};
    if (cf.normal_force > 0) ++pushing;
  }
  return pushing;
}

namespace {

// One touch of a sphere with a mesh triangle: the closest point (in the mesh's frame at time 0),
// its distance, which feature of the triangle it lies on, and the triangle.
struct MeshTouch {
  Vec3 q;
  double dist;
  int feature;
  std::int32_t tri;
};

// The distinct touches of a sphere at pl (radius ri) with candidate triangles cand[begin, end):
// faces first, then edges, then vertices, nearest first; an edge or vertex touch whose point
// lies on a triangle already kept is the same contact seen from a neighbouring triangle, and is
// dropped, so shared edges count once. Returns how many were kept (at most max_keep).
int distinct_touches(const Triangle* tris, const std::int32_t* cand, std::int32_t begin, std::int32_t end, Vec3 pl,
                     double ri, MeshTouch* keep, int max_keep) {
  constexpr int kMaxTouch = 16;
  MeshTouch touch[kMaxTouch];
  int nt = 0;
  for (std::int32_t k = begin; k < end && nt < kMaxTouch; ++k) {
    Feature ft;
    const Vec3 q = closest_point_on_triangle(tris[cand[k]], pl, ft);
    const double d2 = norm2(pl - q);
    if (d2 < ri * ri) touch[nt++] = {q, std::sqrt(d2), int(ft), cand[k]};
  }
  std::sort(touch, touch + nt, [](const MeshTouch& a, const MeshTouch& b) {
    return a.feature != b.feature ? a.feature < b.feature : (a.dist != b.dist ? a.dist < b.dist : a.tri < b.tri);
  });
  int nk = 0;
  const double tol = 1e-9 * ri;
  for (int c = 0; c < nt && nk < max_keep; ++c) {
    bool dup = false;
    for (int a = 0; a < nk && !dup; ++a) {
      if (touch[c].feature == int(Feature::face)) break;
      Feature ft;
      const Vec3 q = closest_point_on_triangle(tris[keep[a].tri], touch[c].q, ft);
      dup = norm2(q - touch[c].q) <= tol * tol;
    }
    if (!dup) keep[nk++] = touch[c];
  }
  return nk;
}

}  // namespace

template <class Law>
std::size_t World::add_mesh_contacts(std::int32_t e, const SphereAt& s, double dt, Vec3& f, Vec3& t) {
  static_assert(std::is_same_v<typename Law::History, decltype(MeshSlot::shear)>,
                "a mesh slot carries the law's history");
  const int m = mp_mesh_[e];
  const TriangleMesh& mesh = meshes_[m];
  const Vec3 off = mesh_offset_[m];
  const Vec3 pl = s.x - off;  // particle centre in the mesh's frame at time 0
  MeshTouch keep[kMeshSlots];
  const int nk = distinct_touches(tris_.data(), cand_tri_.data(), mp_tri_begin_[e], mp_tri_end_[e], pl, s.r, keep, kMeshSlots);
  MeshSlot* slots = &mp_slots_[std::size_t(e) * kMeshSlots];
  MeshSlot fresh[kMeshSlots];
  bool taken[kMeshSlots] = {false, false, false, false};
  BoundaryLoad load{};
  const int pair = s.material * table_size_ + mesh.material;
  const bool has = has_contact_[pair];
  std::size_t pushing = 0;
  for (int c = 0; c < nk && has; ++c) {
    const MeshTouch& tc = keep[c];
    const Vec3 nout = tc.dist > 0 ? (1.0 / tc.dist) * (pl - tc.q) : tri_normal_[tc.tri];
    // Carry the history of the previous step's contact with the most similar normal (so it
    // survives the move from one triangle to the next).
    int best = -1;
    double best_dot = 0.7;
    for (int q = 0; q < kMeshSlots; ++q)
      if (slots[q].used && !taken[q] && dot(slots[q].normal, nout) > best_dot) {
        best = q;
        best_dot = dot(slots[q].normal, nout);
      }
    typename Law::History shear{};
    if (best >= 0) {
      taken[best] = true;
      shear = slots[best].shear;
    }
    const Vec3 qw = tc.q + off;
    const Vec3 a = qw - s.x;
    const Vec3 vrel = mesh.velocity - (s.v + cross(s.w, a));
    const auto& law = contact_table_[pair];
    const ContactForce cf = Law::force(law, -nout, s.r - tc.dist, vrel, Law::damping(law, s.m_eff), dt, shear);
    fresh[c] = {nout, shear, 1};
    f += cf.force;
    t += cross(a, cf.force);
    load.force -= cf.force;
    load.moment += cross(qw - (mesh.reference_point + off), -cf.force);
    if (cf.normal_force > 0) ++pushing;
  }
  for (int q = 0; q < kMeshSlots; ++q) slots[q] = fresh[q];
  mp_out_[e] = load;
  return pushing;
}

void World::sum_boundary_loads() {
  for (auto& l : wall_load_) l = {};
  for (std::size_t e = 0; e < wall_idx_.size(); ++e) {
    wall_load_[wall_idx_[e]].force += wall_out_[e].force;
    wall_load_[wall_idx_[e]].moment += wall_out_[e].moment;
  }
  for (auto& l : mesh_load_) l = {};
  for (std::size_t e = 0; e < mp_mesh_.size(); ++e) {
    mesh_load_[mp_mesh_[e]].force += mp_out_[e].force;
    mesh_load_[mp_mesh_[e]].moment += mp_out_[e].moment;
  }
}

}  // namespace furrow::simlink

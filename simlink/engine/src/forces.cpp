// One force evaluation, in four passes:
//   1. sphere pairs and the bonds that stay within a slab, slab colour by slab colour, added
//      straight into the particles' accumulators (race-free: see slabs.hpp);
//   2. the bonds stretched across slabs, serially in bond order;
//   3. per particle: the accumulators, gravity, walls and meshes, and the closing half kick;
//   4. the walls' and meshes' totals, serially in entry order.
// The pair, wall and mesh loops are generic in the contact law (a template parameter, here
// ContactLaw of contact_law.hpp); the law itself is a small evaluator struct.
#include "bond_lanes.hpp"
#include "boundary_contacts.hpp"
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
      const ContactForce cf = Law::force(law[pair], {nn, overlap, vrel, wi - wj, ri, P[j].r}, damping[k], dt, history[k]);
      fi += cf.force;
      ti += cross(ai, cf.force);
      Vec3 tj = cross(aj, -cf.force);
      if (cf.has_moment) {
        ti += cf.moment;
        tj -= cf.moment;
      }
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
  if (resting_.active()) resting_.wake_next_to_moving(p_, nbrs_, bonds_, bounds_, slabs_, *scratch_);
  if (window_.on()) {
    window_.follow(p_, bounds_, resting_);
    if (resting_.count() > 0) resting_.refresh_if_stale(nbrs_, bonds_, *scratch_);
  }
  ForceTally tally;
  pair_and_slab_bond_forces(dt, tally);
  leftover_bond_forces(tally);
  bonds_.count_breaks(tally.broke_tensile, tally.broke_shear);
  particle_forces_and_kick(dt, kick_h, tally);
  contacts_.spheres = tally.pair_contacts;
  contacts_.boundaries = tally.boundary_contacts;
  bounds_.sum_loads();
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
  StepScratch& s = *scratch_;
  s.hot_pos.resize(n);
  s.hot_vel.resize(n);
  s.hot_acc.resize(n);
  HotPos* P = s.hot_pos.data();
  HotVel* V = s.hot_vel.data();
  HotAcc* A = s.hot_acc.data();
  const std::size_t nb = bonds_.size();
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
  // With spheres at rest, the rows and bonds between two of them are left out
  // (Resting::wake_next_to_moving made the lists this step).
  const bool resting = resting_.count() > 0;
  batch.order = resting ? s.rest_slab_bonds.data() : bonds_.slab_bonds.data();
  const std::int32_t* slab_bond_start = resting ? s.rest_slab_bond_start.data() : bonds_.slab_start.data();
  const std::uint8_t* row_quiet = resting ? s.row_quiet.data() : nullptr;
  const bond_lanes::StepFn bond_step = bond_lanes::chosen_step();
  const std::vector<std::int32_t>& partner = nbrs_.partner();
  const PairRows<ContactLaw> pairs{P, V, A, nbrs_.start().data(), partner.data(), partner.empty() ? 0 : partner.size() - 1,
                                   nbrs_.history().data(), nbrs_.damping().data(), materials_.contact_table(),
                                   materials_.has_contact_table(), p_.material.data(), materials_.size(), dt,
                                   resting ? resting_.rows().data() : nullptr};
  const OwnedBonds owned{bonds_.own_start.data(), bonds_.own.data(), s.bond_outcome.data(), s.bond_push.data(),
                         bonds_.j.data(), A};
  const std::int32_t* slab_start = slabs_.start().data();
  const std::int32_t* slab_rows = slabs_.rows().data();
  const std::uint8_t* held_rows = resting ? resting_.rows().data() : nullptr;
  if (held_rows && s.filled_held.size() != n) s.filled_held.assign(n, 0);
  if (!held_rows) s.filled_held.clear();  // every copy is made below: none is known to be current
  std::uint8_t* filled_held = s.filled_held.data();
  // Each thread keeps the same run of slabs in every loop of the step (thread_run), so the
  // particle data it fills, accumulates into and integrates stays in its own core's cache.
  const int team = n >= kParallelMin ? omp_get_max_threads() : 1;
  if (s.slab_claims.size() < std::size_t(3 * team)) s.slab_claims = std::vector<SlabClaim>(std::size_t(3 * team));
  std::size_t contacts = 0, broke_t = 0, broke_s = 0;
#pragma omp parallel if (n >= kParallelMin) reduction(+ : contacts, broke_t, broke_s)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    const Slabs::Run own = slabs_.thread_run(t, nt);
    for (int colour = 0; colour < 3; ++colour) s.slab_claims[std::size_t(colour * nt + t)].next.store(0);
    for (std::int32_t r = slab_start[own.first]; r < slab_start[own.last]; ++r) {
      const std::int32_t i = slab_rows[r];
      // A sphere that rested (or was held) at the last fill too has the same copies; its
      // accumulator is not read (the particle pass skips it) until it moves, and then it is
      // not resting here.
      if (held_rows) {
        if (held_rows[i] && filled_held[i]) continue;
        filled_held[i] = held_rows[i];
      }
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
        const Slabs::Run run = slabs_.thread_run(u, nt);
        const int first = run.first + (colour - run.first % 3 + 3) % 3;
        const int m = first < run.last ? (run.last - first + 2) / 3 : 0;
        std::atomic<int>& claim = s.slab_claims[std::size_t(colour * nt + u)].next;
        for (int k = claim.fetch_add(1, std::memory_order_relaxed); k < m; k = claim.fetch_add(1, std::memory_order_relaxed))
          slab_forces(first + 3 * k, slab_start, slab_rows, slab_bond_start, batch, bond_step, pairs, owned, row_quiet,
                      contacts, broke_t, broke_s);
      }
    }
  }
  tally.pair_contacts += contacts;
  tally.broke_tensile += broke_t;
  tally.broke_shear += broke_s;
}

void World::leftover_bond_forces(ForceTally& tally) {
  StepScratch& s = *scratch_;
  bond_lanes::Batch batch = s.bond_batch;  // pass 1's, over the leftovers
  const std::vector<std::int32_t>& leftover = resting_.count() > 0 ? s.rest_leftover : bonds_.leftover;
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
  const Vec3 g = settings_.gravity;
  // Resting regions: each awake free sphere is quiet or not (Resting::settle).
  const RestingRule& rule = resting_.rule();
  const bool resting_on = rule.enabled && kick_h > 0;
  const double d2 = rule.distance_m * rule.distance_m;
  const std::int32_t quiet_steps = std::int32_t(std::ceil(rule.time_s / settings_.dt));
  const bool boundary_moves = resting_on && bounds_.any_moving();
  const std::vector<std::uint8_t>& rest = resting_.rows();
  std::size_t boundary_contacts = 0, fell_asleep = 0;
#pragma omp parallel if (n >= kParallelMin) reduction(+ : boundary_contacts, fell_asleep)
  {
    const Slabs::Run own = slabs_.thread_run(omp_get_thread_num(), omp_get_num_threads());
    const std::int32_t* rows = slabs_.rows().data();
    for (std::int32_t row = slabs_.start()[own.first]; row < slabs_.start()[own.last]; ++row) {
      const std::size_t i = std::size_t(rows[row]);
      // A resting sphere keeps its force, moment and boundary contacts as they were.
      if (rest[i]) continue;
      Vec3 f = A[i].f;
      if (!p_.fixed[i]) f += p_.mass[i] * g;
      Vec3 t = A[i].t;
      const SphereAt sp{{p_.x[i], p_.y[i], p_.z[i]},
                        {p_.vx[i], p_.vy[i], p_.vz[i]},
                        {p_.wx[i], p_.wy[i], p_.wz[i]},
                        p_.radius[i],
                        p_.fixed[i] ? p_.mass[i] : 1.0 / p_.inv_mass[i],
                        p_.material[i]};
      boundary_contacts += bounds_.add_wall_contacts<ContactLaw>(i, sp, materials_, dt, f, t);
      for (std::int32_t e = bounds_.meshes.start[i]; e < bounds_.meshes.start[i + 1]; ++e)
        boundary_contacts += bounds_.add_mesh_contacts<ContactLaw>(e, sp, materials_, dt, f, t);
      p_.fx[i] = f.x; p_.fy[i] = f.y; p_.fz[i] = f.z;
      p_.tx[i] = t.x; p_.ty[i] = t.y; p_.tz[i] = t.z;
      // Second half kick of velocity Verlet, fused here to save a pass over the particles.
      if (kick_h > 0 && !p_.fixed[i]) {
        const double alpha = settings_.local_damping, im = p_.inv_mass[i], ii = p_.inv_inertia[i];
        p_.vx[i] += kick_h * im * damped(f.x, p_.vx[i], alpha);
        p_.vy[i] += kick_h * im * damped(f.y, p_.vy[i], alpha);
        p_.vz[i] += kick_h * im * damped(f.z, p_.vz[i], alpha);
        p_.wx[i] += kick_h * ii * damped(t.x, p_.wx[i], alpha);
        p_.wy[i] += kick_h * ii * damped(t.y, p_.wy[i], alpha);
        p_.wz[i] += kick_h * ii * damped(t.z, p_.wz[i], alpha);
      }
      if (!resting_on || p_.fixed[i]) continue;
      // Next to a moving wall or tool nothing rests (wake_next_to_moving would wake it at once).
      if (resting_.settle(i, p_, d2, quiet_steps, [&] { return boundary_moves && bounds_.touches_moving(i); }))
        ++fell_asleep;
    }
  }
  tally.boundary_contacts += boundary_contacts;
  resting_.count_fallen_asleep(fell_asleep);
}

}  // namespace furrow::simlink

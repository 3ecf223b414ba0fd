// Resting regions: the rule, waking, the rows and bonds a step leaves out while spheres rest,
// and their part of the checkpoint (in "particles"). The per-sphere update of the force pass is
// Resting::settle (resting.hpp).
#include "furrow/dem/resting.hpp"

#include <algorithm>

#include "furrow/common/error.hpp"
#include "furrow/dem/bond_set.hpp"
#include "furrow/dem/boundaries.hpp"
#include "furrow/dem/neighbour_list.hpp"
#include "furrow/dem/slabs.hpp"
#include "furrow/h5/h5.hpp"
#include "world_internal.hpp"

namespace furrow::simlink {

void Resting::set_rule(const RestingRule& rule, const Particles& p) {
  if (rule.enabled && !(rule.distance_m > 0 && rule.time_s > 0))
    throw Error("resting regions: distance_m and time_s must be > 0");
  if (rule.enabled && !(rule.wake_distance_m >= 0 && rule.wake_distance_m <= rule.distance_m))
    throw Error("resting regions: wake_distance_m must be in [0, distance_m] (0 = a quarter of it)");
  if (rule.enabled && !rule_.enabled) {  // quiet counts start here, from where each sphere is
    std::fill(quiet_.begin(), quiet_.end(), 0);
    anchor_x_ = p.x; anchor_y_ = p.y; anchor_z_ = p.z;
  }
  const bool was_enabled = rule_.enabled;
  rule_ = rule;
  if (!rule.enabled) {
    // Everything awake again: the step is the plain one. (A rule that was off put nothing to
    // rest: any spheres held then are the active window's, which stay held.)
    if (was_enabled) {
      for (std::size_t i = 0; i < rest_.size(); ++i)
        if (rest_[i]) ++wake_events_;
      std::fill(rest_.begin(), rest_.end(), std::uint8_t(0));
      still_.clear();
      count_ = 0;
    }
    std::fill(quiet_.begin(), quiet_.end(), 0);
    anchor_x_ = p.x; anchor_y_ = p.y; anchor_z_ = p.z;
  }
  dirty_ = true;
}

void Resting::append(Vec3 x) {
  still_.clear();
  rest_.push_back(0);
  quiet_.push_back(0);
  anchor_x_.push_back(x.x);
  anchor_y_.push_back(x.y);
  anchor_z_.push_back(x.z);
}

void Resting::permute(const std::vector<std::int32_t>& order) {
  still_.clear();
  simlink::permute(rest_, order);
  simlink::permute(quiet_, order);
  simlink::permute(anchor_x_, order);
  simlink::permute(anchor_y_, order);
  simlink::permute(anchor_z_, order);
  dirty_ = true;
}

void Resting::wake(std::size_t i) {
  if (!rest_[i]) return;
  rest_[i] = 0;
  if (!still_.empty()) still_[i] = 0;
  quiet_[i] = 1;  // awake, anchored where it rested: not "just travelled"
  --count_;
  ++wake_events_;
  dirty_ = true;
}

void Resting::hold(std::size_t i, Particles& p) {
  if (rest_[i]) return;
  rest_[i] = 1;
  if (!still_.empty()) still_[i] = 0;  // it may have moved since the build
  p.vx[i] = p.vy[i] = p.vz[i] = 0;
  p.wx[i] = p.wy[i] = p.wz[i] = 0;
  ++count_;
  dirty_ = true;
}

void Resting::release(std::size_t i) {
  if (!rest_[i]) return;
  rest_[i] = 0;
  if (!still_.empty()) still_[i] = 0;
  --count_;
  dirty_ = true;
}

void Resting::refresh_if_stale(const NeighbourList& nb, const BondSet& bonds, StepScratch& s) {
  if (dirty_ || s.row_quiet.size() != rest_.size() || !s.rest_rows_made) refresh_rows(nb, bonds, s);
}

void Resting::count_fallen_asleep(std::size_t n) {
  if (n == 0) return;
  count_ += n;
  rest_events_ += n;
  dirty_ = true;
}

void Resting::wake_next_to_moving(const Particles& p, const NeighbourList& nb, const BondSet& bonds,
                                  const Boundaries& bounds, const Slabs& slabs, StepScratch& s) {
  const std::size_t n = p.size();
  s.wake.assign(n, 0);
  if (s.row_quiet.size() != n || !s.rest_rows_made) dirty_ = true;
  // Moving: awake, and either it has just travelled the rest distance or it is the wake
  // distance from its anchor (or it is kinematic and moves). By default a quarter of the rest
  // distance: a resting sphere is rigid, so a neighbour pressing into it overlaps it by up to
  // that much more than the soft contact would let it, and the rest distance itself (0.1 mm)
  // is as large as a loaded contact's overlap (docs/subsoiler.md, "Resting regions").
  const double wd = rule_.wake_distance_m > 0 ? rule_.wake_distance_m : 0.25 * rule_.distance_m;
  const double wake2 = wd * wd;
  const auto moving = [&](std::size_t i) {
    if (rest_[i]) return false;
    if (p.fixed[i]) return p.vx[i] != 0 || p.vy[i] != 0 || p.vz[i] != 0;
    if (quiet_[i] == 0) return true;
    const double ex = p.x[i] - anchor_x_[i], ey = p.y[i] - anchor_y_[i], ez = p.z[i] - anchor_z_[i];
    return ex * ex + ey * ey + ez * ez > wake2;
  };
  // Marks are only ever set to 1, from any thread (relaxed atomic stores): the outcome does not
  // depend on the order, so not on the thread count.
  std::uint8_t* marks = s.wake.data();
  const auto mark = [marks](std::size_t i) { __atomic_store_n(&marks[i], std::uint8_t(1), __ATOMIC_RELAXED); };
  const bool quiet_known = !dirty_;
  const std::uint8_t* quiet = s.row_quiet.data();
  const std::int32_t* start = nb.start().data();
  const std::int32_t* partner = nb.partner().data();
#pragma omp parallel if (n >= kParallelMin)
  {
    const Slabs::Run own = slabs.thread_run(omp_get_thread_num(), omp_get_num_threads());
    for (std::int32_t row = slabs.start()[own.first]; row < slabs.start()[own.last]; ++row) {
      const std::size_t i = std::size_t(slabs.rows()[row]);
      if (rest_[i]) {
        if (bounds.touches_moving(i)) mark(i);
        // A quiet row's partners were all at rest when it was marked, and nothing has woken
        // since (only this wakes), so none of them moves.
        if (quiet_known && quiet[i]) continue;
        for (std::int32_t k = start[i]; k < start[i + 1]; ++k)
          if (moving(std::size_t(partner[k]))) {
            mark(i);
            break;
          }
      } else if (moving(i)) {
        for (std::int32_t k = start[i]; k < start[i + 1]; ++k)
          if (rest_[partner[k]]) mark(std::size_t(partner[k]));
      }
    }
  }
  // Bonded partners, which a stretched bond can hold beyond the listed pairs.
  for (std::size_t b = 0; b < bonds.size(); ++b) {
    if (bonds.state[b]) continue;
    const std::size_t i = std::size_t(bonds.i[b]), j = std::size_t(bonds.j[b]);
    if (rest_[i] == rest_[j]) continue;
    if (rest_[i] && moving(j)) marks[i] = 1;
    if (rest_[j] && moving(i)) marks[j] = 1;
  }
  for (std::size_t i = 0; i < n; ++i)
    if (marks[i]) wake(i);
  if (dirty_) refresh_rows(nb, bonds, s);
}

void Resting::refresh_rows(const NeighbourList& nb, const BondSet& bonds, StepScratch& s) {
  const std::size_t n = rest_.size();
  s.row_quiet.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!rest_[i]) continue;
    bool q = true;
    for (std::int32_t k = nb.start()[i]; k < nb.start()[i + 1] && q; ++k) q = rest_[nb.partner()[k]] != 0;
    for (std::int32_t k = bonds.own_start[i]; k < bonds.own_start[i + 1] && q; ++k)
      q = rest_[bonds.j[bonds.own[k]]] != 0;
    s.row_quiet[i] = q ? 1 : 0;
  }
  // The bonds of the step: those with a sphere awake. The others are marked inactive, so the
  // pair loop adds nothing for them and counts no break.
  const std::size_t nbonds = bonds.size();
  s.bond_outcome.resize(nbonds);
  s.bond_push.resize(nbonds);
  const auto awake_bond = [&](std::int32_t b) {
    if (!rest_[bonds.i[b]] || !rest_[bonds.j[b]]) return true;
    s.bond_outcome[b] = bond_lanes::kInactive;
    return false;
  };
  s.rest_slab_bond_start.assign(bonds.slab_start.size(), 0);
  s.rest_slab_bonds.clear();
  for (std::size_t q = 0; q + 1 < bonds.slab_start.size(); ++q) {
    for (std::int32_t k = bonds.slab_start[q]; k < bonds.slab_start[q + 1]; ++k)
      if (awake_bond(bonds.slab_bonds[k])) s.rest_slab_bonds.push_back(bonds.slab_bonds[k]);
    s.rest_slab_bond_start[q + 1] = std::int32_t(s.rest_slab_bonds.size());
  }
  s.rest_leftover.clear();
  for (const std::int32_t b : bonds.leftover)
    if (awake_bond(b)) s.rest_leftover.push_back(b);
  s.rest_rows_made = true;
  dirty_ = false;
}

void Resting::save(const h5::Group& P) const {
  P.write("resting", rest_);  // the next step reads who rests and for how long
  P.write("quiet_steps", quiet_);
  P.write("anchor_x", anchor_x_);
  P.write("anchor_y", anchor_y_);
  P.write("anchor_z", anchor_z_);
}

void Resting::load(const h5::Group& P, const Particles& p, const std::string& where) {
  const std::size_t n = p.size();
  // Checkpoints written before resting regions existed have no such arrays: nothing rested.
  rest_ = P.exists("resting") ? P.read_uint8("resting") : std::vector<std::uint8_t>(n, 0);
  quiet_ = P.exists("quiet_steps") ? P.read_int32("quiet_steps") : std::vector<std::int32_t>(n, 0);
  if (P.exists("anchor_x")) {
    anchor_x_ = P.read_doubles("anchor_x");
    anchor_y_ = P.read_doubles("anchor_y");
    anchor_z_ = P.read_doubles("anchor_z");
  } else {
    anchor_x_ = p.x; anchor_y_ = p.y; anchor_z_ = p.z;
  }
  if (rest_.size() != n || quiet_.size() != n || anchor_x_.size() != n || anchor_y_.size() != n ||
      anchor_z_.size() != n)
    throw Error(where + "/particles/resting: wrong length");
  count_ = std::size_t(std::count_if(rest_.begin(), rest_.end(), [](std::uint8_t r) { return r != 0; }));
  still_.clear();
  dirty_ = true;
}

}  // namespace furrow::simlink

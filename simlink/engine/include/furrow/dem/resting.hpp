#pragma once
// Resting regions (docs/dem-model.md, "Resting regions"): a sphere that stays within distance_m
// of one place for time_s is put to rest: velocities zeroed, position frozen, no integration, and
// no contact or bond evaluated between two resting spheres (their forces are held: frozen spheres
// would give the same ones). A displacement, not a speed: in a bonded bed every sphere rings at a
// few cm/s with micrometre amplitudes (each broken bond sends a wave), so no speed threshold
// separates the soil at rest from the soil that flows. A sphere wakes, with all of its contacts
// evaluated in that same step, when a listed or bonded neighbour is awake and wake_distance_m
// from its anchor (0: a quarter of distance_m), or when it has an entry with a moving wall or
// mesh (so it is awake before a moving tool can touch it). Off by default; with it off, nothing
// in the step changes. Checkpoint: resting, quiet_steps and anchor_x, _y, _z in "particles".
#include <cstdint>
#include <string>
#include <vector>

#include "furrow/dem/particles.hpp"

namespace furrow::h5 {
class Group;
}

namespace furrow::simlink {

class NeighbourList;
class BondSet;
struct Boundaries;
class Slabs;
struct StepScratch;  // src/world_internal.hpp

struct RestingRule {
  bool enabled = false;
  double distance_m = 1e-4;
  double time_s = 0.01;
  double wake_distance_m = 0;
};

class Resting {
 public:
  // The rule applies from the next step on; switching an enabled rule off wakes everything.
  void set_rule(const RestingRule& rule, const Particles& p);
  const RestingRule& rule() const { return rule_; }
  std::size_t count() const { return count_; }
  bool at(std::size_t row) const { return rest_[row] != 0; }
  // Per row, at rest (1) or not: what the force loops skip.
  const std::vector<std::uint8_t>& rows() const { return rest_; }
  // How many times spheres were put to rest and woken, since the world was made.
  std::size_t rest_events() const { return rest_events_; }
  std::size_t wake_events() const { return wake_events_; }
  // Per row, whether it has rested (or been held) since the last neighbour build, so that it
  // sits exactly at its list position: the drift has nothing to do for it. Empty: none known.
  const std::uint8_t* still_rows() const { return still_.empty() ? nullptr : still_.data(); }
  // At a neighbour build (after any re-sort): the rows at rest now are still until they move.
  void mark_still_at_build() {
    if (count_ == 0) still_.clear();
    else still_ = rest_;
  }
  // Whether some sphere rests this step (the rule on and one at rest).
  bool active() const { return rule_.enabled && count_ > 0; }

  void append(Vec3 x);
  void permute(const std::vector<std::int32_t>& order);
  // Wakes one sphere, by row.
  void wake(std::size_t row);
  // The active window's hold and release (active_window.hpp): a sphere held where it is, its
  // velocities zeroed, and let go again. Not counted as rest or wake events.
  void hold(std::size_t row, Particles& p);
  void release(std::size_t row);
  // With spheres held by the active window (no rule that wakes them): the rows with nothing to
  // evaluate and the bond filter, remade when the held set or the lists changed.
  void refresh_if_stale(const NeighbourList& nb, const BondSet& bonds, StepScratch& s);
  // The rows with nothing to evaluate and the bond filter are out of date: the resting set, the
  // lists or the bond rows changed since they were made.
  void mark_dirty() { dirty_ = true; }

  // Before the forces of a step: wakes the resting spheres next to anything moving, then (when
  // the resting set changed) marks the rows with nothing to evaluate and filters the bonds
  // between two resting spheres out of the step.
  void wake_next_to_moving(const Particles& p, const NeighbourList& nb, const BondSet& bonds, const Boundaries& bounds,
                           const Slabs& slabs, StepScratch& s);

  // After row i's forces and closing kick (the rule on, i free): quiet while within the rest
  // distance of its anchor; quiet for the rest time: at rest. A sphere that leaves the distance
  // starts again from where it is, with a count of 0, which is what wakes its resting
  // neighbours in the next step. Returns whether it fell asleep. Next to a moving wall or tool
  // (next_to_moving(), asked only of a sphere that is quiet otherwise) nothing rests.
  template <class NextToMoving>
  bool settle(std::size_t i, Particles& p, double d2, std::int32_t quiet_steps, const NextToMoving& next_to_moving) {
    const double ex = p.x[i] - anchor_x_[i], ey = p.y[i] - anchor_y_[i], ez = p.z[i] - anchor_z_[i];
    const bool quiet = ex * ex + ey * ey + ez * ez < d2 && !next_to_moving();
    if (!quiet) {
      quiet_[i] = 0;
      anchor_x_[i] = p.x[i];
      anchor_y_[i] = p.y[i];
      anchor_z_[i] = p.z[i];
      return false;
    }
    if (++quiet_[i] < quiet_steps) return false;
    rest_[i] = 1;
    if (!still_.empty()) still_[i] = 0;  // it may have moved since the build
    p.vx[i] = p.vy[i] = p.vz[i] = 0;
    p.wx[i] = p.wy[i] = p.wz[i] = 0;
    return true;
  }
  void count_fallen_asleep(std::size_t n);

  void save(const h5::Group& particles) const;
  // `where` names the checkpoint group in the errors.
  void load(const h5::Group& particles, const Particles& p, const std::string& where);

 private:
  void refresh_rows(const NeighbourList& nb, const BondSet& bonds, StepScratch& s);

  RestingRule rule_;
  // Per particle: at rest or not, its count of quiet steps (0: it has just travelled distance_m
  // from its anchor, the place its count started from) and the anchor.
  std::vector<std::uint8_t> rest_;
  std::vector<std::int32_t> quiet_;
  std::vector<double> anchor_x_, anchor_y_, anchor_z_;
  std::vector<std::uint8_t> still_;  // mark_still_at_build
  std::size_t count_ = 0, rest_events_ = 0, wake_events_ = 0;
  bool dirty_ = true;
};

}  // namespace furrow::simlink

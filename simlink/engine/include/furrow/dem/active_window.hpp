#pragma once
// The active window (docs/dem-model.md, "The active window"): only the spheres near a moving
// tool are integrated. A sphere whose centre is farther than reach_m from the tool's surface is
// held where it is (velocities zeroed, not integrated, no contact or bond evaluated between two
// held spheres), a fixed boundary that the active soil still presses on; it is activated when
// the tool comes within reach_m and held again once the tool has left it behind and it has
// slowed below settle_speed_mps (soil still falling back is not frozen in the air). The reach
// extends ahead_m farther ahead of the tool (+x: the travel) and up to the top (the soil a tine
// heaves to the surface).
//
// The window moves in steps: it is re-evaluated each time the tool has travelled another
// update_m, so the held set (and the rows and bonds the force pass leaves out) changes a few
// hundred times in a pass, not every step. Whether a sphere is near the tool is read off a
// distance field of the tool's triangles made once on a grid in the tool's own frame (the tool
// only translates), conservative by half a cell's diagonal. Off by default; off, nothing in
// the step changes. The held spheres are Resting's rows (the same force-pass skips), so the
// window and resting regions are exclusive. Checkpoint: the held flags are resting's; the
// window's own state (its last step, its counts) in group "active_window".
#include <cstdint>
#include <vector>

#include "furrow/dem/geometry.hpp"
#include "furrow/dem/particles.hpp"

namespace furrow::h5 {
class Group;
}

namespace furrow::simlink {

struct Boundaries;
class Resting;

struct ActiveWindowRule {
  bool enabled = false;
  int mesh = 0;                    // the tool the window follows (a mesh index)
  double reach_m = 0.12;           // centres this close to the tool's surface are integrated,
  double ahead_m = 0;              // ... and this much farther ahead (+x) of those,
  double update_m = 0.005;         // the window is re-evaluated every this much of tool travel
  double settle_speed_mps = 0.05;  // a sphere outside the reach is held once slower than this
};

class ActiveWindow {
 public:
  // Checks the rule against the mesh it names (the reach at least four updates).
  void set_rule(const ActiveWindowRule& rule, const Boundaries& bounds);
  const ActiveWindowRule& rule() const { return rule_; }
  bool on() const { return rule_.enabled; }

  // Before a step's forces: when the tool has travelled another update_m since the last
  // evaluation (or never evaluated), activates the held spheres within reach and holds the
  // others that are slow enough. Serial and in row order: the same outcome on any thread count.
  void follow(Particles& p, const Boundaries& bounds, Resting& resting);

  // Whether a centre at q, in the tool's frame at time 0 (world position minus the mesh's
  // offset), is within reach of the tool's surface (conservatively: a little beyond).
  bool near(Vec3 q) const;

  std::size_t activations() const { return activations_; }
  std::size_t holds() const { return holds_; }
  std::int64_t evaluations() const { return evaluations_; }

  void save(const h5::Group& root) const;
  void load(const h5::Group& root);

 private:
  void make_field(const std::vector<Triangle>& tris);

  ActiveWindowRule rule_;
  // The distance field: per cell of a grid over the tool's box grown by the reach, whether the
  // cell's centre is within reach + half the cell's diagonal of a triangle.
  Vec3 lo_;
  double cell_ = 0;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<std::uint8_t> near_;
  // The tool's travel, in update_m, at the last evaluation (-1: none yet).
  std::int64_t last_update_ = -1;
  std::size_t activations_ = 0, holds_ = 0;
  std::int64_t evaluations_ = 0;
};

}  // namespace furrow::simlink

#pragma once
// The parallel bonds of a world (parallel_bond.hpp is the law): which spheres each bond joins,
// its geometry, carried forces and state, and the rows the force passes step them by. Bonds are
// stored sorted by their particle i (then by the order added) so that the bond loop, which walks
// the particles in memory order, reads them in sequence; they are re-sorted whenever the
// particles are. Grouped by particle i and by slab, they are computed in the same slab colours as
// the pairs; bonds stretched across more than one slab boundary are done serially afterwards.
// Checkpoint: the "bonds" group (in the order added) and the bond count attributes.
#include <cstdint>
#include <utility>
#include <vector>

#include "furrow/dem/parallel_bond.hpp"
#include "furrow/dem/particles.hpp"

namespace furrow::h5 {
class Group;
}

namespace furrow::simlink {

class MaterialTable;
class Slabs;

struct BondCounts {
  std::size_t intact = 0, broken_tensile = 0, broken_shear = 0;
};

class BondSet {
 public:
  std::size_t size() const { return i.size(); }
  BondCounts counts() const { return counts_; }
  // b is the bond's number in the order bonds were added (storage order follows the particles).
  BondState state_of(std::size_t b) const { return BondState(state[std::size_t(slot_[b])]); }
  const BondForces& forces_of(std::size_t b) const { return forces[std::size_t(slot_[b])]; }
  // The two spheres of bond b, as indices into the particle arrays in their order now.
  std::pair<std::int32_t, std::int32_t> particles_of(std::size_t b) const {
    const auto s = std::size_t(slot_[b]);
    return {i[s], j[s]};
  }
  // Which bond kernel this process steps bonds with: "avx", "sse2" or "scalar" (same results).
  static const char* kernel();

  // Bonds spheres id_a and id_b with their materials' bond model.
  void add(std::int64_t id_a, std::int64_t id_b, const Particles& p, const MaterialTable& m);
  // The particles were reordered: inverse maps old rows to new.
  void renumber(const std::vector<std::int32_t>& inverse);
  // The models changed: the derived constants (rupture gaps, stiffnesses) are made anew.
  void forget_constants() { rupture_gap.clear(); }
  // Remakes what follows from the bond list, the particles and the slabs: the constants when the
  // list changed, the sort by owner, the rows of each particle and slab, and the leftovers.
  void rebuild_rows(const Particles& p, const MaterialTable& m, const Slabs& slabs);
  // A bond's constants (stiffnesses by its model's rule, rim factors, strengths): the stored
  // ones once rebuild_rows has made them, else made now.
  BondStiffness constants(std::size_t storage_index, const Particles& p, const MaterialTable& m) const;
  // Counts the bonds that broke in a step.
  void count_breaks(std::size_t tensile, std::size_t shear);
  // Adds into e the energy stored in the intact bonds, in the order added.
  void add_energy(const Particles& p, const MaterialTable& m, double& e) const;

  void save(const h5::Group& root) const;
  void load_counts(const h5::Group& root);
  void load(const h5::Group& root, const Particles& p, const MaterialTable& m, const Slabs& slabs);

  // The bond arrays, in storage order (the force passes read and update them).
  std::vector<std::int32_t> i, j;  // current particle indices
  std::vector<BondGeometry> geom;
  std::vector<BondForces> forces;
  std::vector<std::uint8_t> state;
  // Surface gap at which each bond's liquid bridge ruptures (infinite without rupture), and the
  // bond loop's constants: derived from the radii, masses, bond list and models, so never
  // checkpointed.
  std::vector<double> rupture_gap;
  std::vector<BondStiffness> stiffness;
  std::vector<std::int32_t> serial;  // order in which each stored bond was added
  // The bonds owned by each particle (its i), and those stretched across slabs (in bond order).
  std::vector<std::int32_t> own_start, own, leftover;
  // The bonds owned by each slab's particles (storage indices, in the slab's row order): a slab
  // steps its bonds just before its pairs, so their results are still in cache when added.
  std::vector<std::int32_t> slab_start, slab_bonds;

 private:
  BondStiffness constants_of(std::size_t storage_index, const Particles& p, const MaterialTable& m) const;
  void sort_by_owner();

  // Storage index of the bond added serial-th.
  std::vector<std::int32_t> slot_;
  bool unsorted_ = false;
  BondCounts counts_;
};

}  // namespace furrow::simlink

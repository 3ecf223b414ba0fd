#pragma once
// The sphere pairs within the skin (HOOMD's neighbour list as an object of its own): a half list
// (j > i) in CSR form, with the contact law's history per entry (what a contact carries from step
// to step) and its dashpot constants, and the positions the list was built at, from which the
// step measures how far the spheres have moved. Built from a cell grid; a new build carries each
// pair's history over from the old list. Checkpoint: the "neighbours" group (start, j, shear) and
// the list positions xr, yr, zr in "particles".
#include <cstdint>
#include <vector>

#include "furrow/dem/contact_law.hpp"
#include "furrow/dem/particles.hpp"

namespace furrow::h5 {
class Group;
}

namespace furrow::simlink {

struct CellGrid;  // src/world_internal.hpp
struct HotPos;    // src/world_internal.hpp
class MaterialTable;

class NeighbourList {
 public:
  // The pairs' skin and the walls' and meshes' (docs/dem-model.md): the users' values (0 = the
  // defaults: 0.2 x the smallest radius, and the pairs' skin), resolved when the world is
  // prepared.
  void resolve_skins(double pair_user, double boundary_user, const std::vector<double>& radius);
  double skin() const { return skin_; }
  double boundary_skin() const { return boundary_skin_; }
  std::size_t builds() const { return builds_; }
  void count_build() { ++builds_; }

  // The list positions: where each sphere was at the last build.
  const std::vector<double>& xr() const { return xr_; }
  const std::vector<double>& yr() const { return yr_; }
  const std::vector<double>& zr() const { return zr_; }
  void append_position(Vec3 x);
  void take_positions(const Particles& p);
  void permute_positions(const std::vector<std::int32_t>& order);

  // The pairs: partners of row i are partner()[start()[i] .. start()[i + 1]).
  const std::vector<std::int32_t>& start() const { return start_; }
  const std::vector<std::int32_t>& partner() const { return partner_; }
  std::vector<ContactLaw::History>& history() { return history_; }
  const std::vector<ContactLaw::History>& history() const { return history_; }
  const std::vector<ContactLaw::Damping>& damping() const { return damping_; }
  bool built_for(std::size_t n) const { return start_.size() == n + 1; }
  void clear() { start_.clear(); }

  // Lists the pairs within the skin, each with a fresh history (search: scratch for the list
  // positions and radii, interleaved); carry_history then gives the pairs the old list (`old`,
  // with perm_old mapping new rows to old) had their histories back.
  void build(const CellGrid& g, const std::vector<double>& radius, std::vector<HotPos>& search);
  void carry_history(const NeighbourList& old, const std::vector<std::int64_t>& perm_old);
  void swap_pairs(NeighbourList& other);
  // The law's per-pair constants (dashpot coefficients, which depend only on the pair's masses and
  // model), so the pair loop does not take a division and two square roots per contact.
  void refresh_damping(const Particles& p, const MaterialTable& m);

  // Adds into e the elastic energy stored in row i's listed contacts (normal and history), entry
  // by entry.
  void add_row_energy(std::size_t i, const Particles& p, const MaterialTable& m, double& e) const;

  void save(const h5::Group& root, const h5::Group& particles) const;
  void load(const h5::Group& root, const h5::Group& particles, const Particles& p, const MaterialTable& m);

 private:
  std::vector<std::int32_t> start_, partner_;
  std::vector<ContactLaw::History> history_;
  std::vector<ContactLaw::Damping> damping_;
  std::vector<double> xr_, yr_, zr_;
  double skin_ = 0, boundary_skin_ = 0;
  std::size_t builds_ = 0;
};

}  // namespace furrow::simlink

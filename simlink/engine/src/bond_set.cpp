// The bond set: adding bonds, their sort by owner, the rows the force passes step them by, their
// constants and energy, and their part of the checkpoint.
#include "furrow/dem/bond_set.hpp"

#include <algorithm>
#include <limits>
#include <numeric>
#include <string>
#include <type_traits>

#include "checkpoint_io.hpp"
#include "furrow/common/error.hpp"
#include "furrow/dem/materials.hpp"
#include "furrow/dem/slabs.hpp"
#include "furrow/h5/h5.hpp"
#include "world_internal.hpp"

namespace furrow::simlink {

const char* BondSet::kernel() { return bond_lanes::chosen_step_name(); }

void BondSet::add(std::int64_t id_a, std::int64_t id_b, const Particles& p, const MaterialTable& m) {
  if (id_a == id_b) throw Error("bond: a particle cannot bond to itself (id " + std::to_string(id_a) + ")");
  const std::size_t a = p.row(id_a), b = p.row(id_b);
  const ParallelBondModel* model = m.bond(p.material[a], p.material[b]);
  if (!model)
    throw Error("bond " + std::to_string(id_a) + "-" + std::to_string(id_b) + ": no bond model for materials '" +
                m[p.material[a]].name + "' and '" + m[p.material[b]].name + "'");
  i.push_back(std::int32_t(a));
  j.push_back(std::int32_t(b));
  geom.push_back(bond_geometry(*model, p.radius[a], p.radius[b]));
  forces.push_back({});
  state.push_back(0);
  slot_.push_back(std::int32_t(serial.size()));
  serial.push_back(std::int32_t(serial.size()));
  unsorted_ = true;
  ++counts_.intact;
}

void BondSet::renumber(const std::vector<std::int32_t>& order) {
  std::vector<std::int32_t> inverse(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) inverse[std::size_t(order[k])] = std::int32_t(k);
  for (auto& b : i) b = inverse[std::size_t(b)];
  for (auto& b : j) b = inverse[std::size_t(b)];
  unsorted_ = true;
}

void BondSet::count_breaks(std::size_t tensile, std::size_t shear) {
  counts_.broken_tensile += tensile;
  counts_.broken_shear += shear;
  counts_.intact -= tensile + shear;
}

void BondSet::sort_by_owner() {
  const std::size_t nb = i.size();
  std::vector<std::int32_t> order(nb);
  std::iota(order.begin(), order.end(), 0);
  // Ties broken by serial: a particle's bonds keep the order they were added in, so every sum
  // over them is the same as with the bonds unsorted.
  std::sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) {
    return i[a] != i[b] ? i[a] < i[b] : serial[a] < serial[b];
  });
  permute(i, order);
  permute(j, order);
  permute(geom, order);
  permute(forces, order);
  permute(state, order);
  permute(serial, order);
  if (rupture_gap.size() == nb) permute(rupture_gap, order);
  if (stiffness.size() == nb) permute(stiffness, order);
  slot_.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) slot_[std::size_t(serial[b])] = std::int32_t(b);
  unsorted_ = false;
}

BondStiffness BondSet::constants_of(std::size_t b, const Particles& p, const MaterialTable& m) const {
  const int pair = p.material[std::size_t(i[b])] * m.size() + p.material[std::size_t(j[b])];
  const ParallelBondModel& model = m.bond_at(pair);
  if (!model.stiffness_from_contact) return bond_stiffness(model, geom[b]);
  const auto& c = m.contact_at(pair);
  return bond_stiffness_from_contact(model, geom[b], ContactLaw::normal_stiffness(c), ContactLaw::shear_stiffness(c));
}

BondStiffness BondSet::constants(std::size_t b, const Particles& p, const MaterialTable& m) const {
  return stiffness.size() == i.size() ? stiffness[b] : constants_of(b, p, m);
}

void BondSet::rebuild_rows(const Particles& p, const MaterialTable& m, const Slabs& slabs) {
  const std::size_t n = p.size();
  // Bonds are only ever added, so a size change means the list (and each sphere's share of its
  // water) changed; broken bonds keep their share, so a restart sees the same gaps.
  if (rupture_gap.size() != i.size()) {
    std::vector<std::int32_t> z(n, 0);
    for (std::size_t b = 0; b < i.size(); ++b) ++z[i[b]], ++z[j[b]];
    rupture_gap.assign(i.size(), std::numeric_limits<double>::infinity());
    stiffness.resize(i.size());
    for (std::size_t b = 0; b < i.size(); ++b) {
      const std::int32_t pi = i[b], pj = j[b];
      const ParallelBondModel& model = m.bond_at(p.material[pi] * m.size() + p.material[pj]);
      stiffness[b] = constants_of(b, p, m);
      if (!(model.rupture_moisture_by_mass > 0)) continue;
      const double water_i = model.rupture_moisture_by_mass * p.mass[pi] / kWaterDensityKgPerM3;
      const double water_j = model.rupture_moisture_by_mass * p.mass[pj] / kWaterDensityKgPerM3;
      rupture_gap[b] = liquid_bridge_rupture_gap(water_i / z[pi] + water_j / z[pj]);
    }
  }
  if (unsorted_) sort_by_owner();
  const std::vector<std::int32_t>& slab_of = slabs.of();
  const bool have_slabs = slab_of.size() == n;
  own_start.assign(n + 1, 0);
  leftover.clear();
  auto crosses = [&](std::size_t b) { return !have_slabs || std::abs(slab_of[i[b]] - slab_of[j[b]]) > 1; };
  // A broken bond is left out of the rows: it adds nothing and never mends, and a step would
  // still walk it (an unbonded bed's bonds all break at once, a cemented pass breaks half).
  for (std::size_t b = 0; b < i.size(); ++b)
    if (state[b] == 0 && !crosses(b)) ++own_start[i[b] + 1];
  for (std::size_t r = 0; r < n; ++r) own_start[r + 1] += own_start[r];
  own.resize(own_start[n]);
  std::vector<std::int32_t> fill(own_start.begin(), own_start.end() - 1);
  for (std::size_t b = 0; b < i.size(); ++b) {
    if (state[b] != 0) continue;
    if (crosses(b)) leftover.push_back(std::int32_t(b));
    else own[fill[i[b]]++] = std::int32_t(b);
  }
  const std::vector<std::int32_t>& slab_rows_start = slabs.start();
  slab_start.assign(slab_rows_start.size(), 0);
  slab_bonds.clear();
  if (have_slabs) {
    slab_bonds.reserve(own.size());
    for (std::size_t q = 0; q + 1 < slab_rows_start.size(); ++q) {
      for (std::int32_t r = slab_rows_start[q]; r < slab_rows_start[q + 1]; ++r) {
        const std::int32_t pi = slabs.rows()[r];
        slab_bonds.insert(slab_bonds.end(), own.begin() + own_start[pi], own.begin() + own_start[pi + 1]);
      }
      slab_start[q + 1] = std::int32_t(slab_bonds.size());
    }
  }
  // The leftovers are summed serially in the order the bonds were added.
  std::sort(leftover.begin(), leftover.end(), [&](std::int32_t a, std::int32_t b) { return serial[a] < serial[b]; });
}

void BondSet::add_energy(const Particles& p, const MaterialTable& m, double& e) const {
  for (const std::int32_t b : slot_) {  // in the order added, so the sum does not depend on the sort
    if (state[b]) continue;
    e += parallel_bond_energy(constants(std::size_t(b), p, m), forces[b]);
  }
}

void BondSet::save(const h5::Group& root) const {
  static_assert(sizeof(BondForces) == 8 * sizeof(double));
  static_assert(sizeof(BondGeometry) == 7 * sizeof(double));
  root.set_attr("bonds_intact", std::int64_t(counts_.intact));
  root.set_attr("bonds_broken_tensile", std::int64_t(counts_.broken_tensile));
  root.set_attr("bonds_broken_shear", std::int64_t(counts_.broken_shear));
  const auto B = root.create_group("bonds");
  // In the order the bonds were added (the storage order is a cache layout, re-derived on load).
  const auto added = [&](const auto& v) {
    std::remove_const_t<std::remove_reference_t<decltype(v)>> out;
    out.reserve(v.size());
    for (const std::int32_t b : slot_) out.push_back(v[b]);
    return out;
  };
  B.write("i", added(i));
  B.write("j", added(j));
  B.write("geometry", checkpoint_io::flat(added(geom)));
  B.write("forces", checkpoint_io::flat(added(forces)));
  B.write("state", added(state));
}

void BondSet::load_counts(const h5::Group& root) {
  counts_.intact = std::size_t(root.attr_int("bonds_intact"));
  counts_.broken_tensile = std::size_t(root.attr_int("bonds_broken_tensile"));
  counts_.broken_shear = std::size_t(root.attr_int("bonds_broken_shear"));
}

void BondSet::load(const h5::Group& root, const Particles& p, const MaterialTable& m, const Slabs& slabs) {
  const auto B = root.open_group("bonds");
  i = B.read_int32("i");
  j = B.read_int32("j");
  geom = checkpoint_io::unflat<BondGeometry>(B.read_doubles("geometry"), "bonds/geometry");
  forces = checkpoint_io::unflat<BondForces>(B.read_doubles("forces"), "bonds/forces");
  state = B.read_uint8("state");
  rupture_gap.clear();  // derived: recomputed from what was just read
  serial.resize(i.size());
  std::iota(serial.begin(), serial.end(), 0);
  slot_ = serial;
  unsorted_ = true;
  rebuild_rows(p, m, slabs);
}

}  // namespace furrow::simlink

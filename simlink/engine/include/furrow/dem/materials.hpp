#pragma once
// The materials of a world and the laws between each pair of them (MercuryDPM's "species"): per
// material pair, the contact law's Params and the parallel bond model, set symmetrically, each
// with a flag for the pairs that have one. The pair loops index the tables by
// material_a * size() + material_b.
#include <cstdint>
#include <string>
#include <vector>

#include "furrow/dem/contact_law.hpp"
#include "furrow/dem/parallel_bond.hpp"

namespace furrow::simlink {

struct Material {
  std::string name;
  double density_kg_per_m3 = 0;
};

class MaterialTable {
 public:
  // Appends a material (density > 0) and returns its index.
  int add(const Material& m);
  // -1 if unknown.
  int index(const std::string& name) const;
  int size() const { return int(materials_.size()); }
  const Material& operator[](int k) const { return materials_[std::size_t(k)]; }

  void set_contact(int a, int b, const ContactLaw::Params& c);
  void set_bond(int a, int b, const ParallelBondModel& m);
  // Null where the pair has none.
  const ContactLaw::Params* contact(int a, int b) const;
  const ParallelBondModel* bond(int a, int b) const;

  // The tables as the loops read them, by pair = a * size() + b.
  const ContactLaw::Params* contact_table() const { return contact_.data(); }
  const std::uint8_t* has_contact_table() const { return has_contact_.data(); }
  bool has_contact(int pair) const { return has_contact_[std::size_t(pair)] != 0; }
  bool has_bond(int pair) const { return has_bond_[std::size_t(pair)] != 0; }
  const ContactLaw::Params& contact_at(int pair) const { return contact_[std::size_t(pair)]; }
  const ParallelBondModel& bond_at(int pair) const { return bond_[std::size_t(pair)]; }

 private:
  void grow(int n);
  int pair(int a, int b) const { return a * size() + b; }

  std::vector<Material> materials_;
  std::vector<ContactLaw::Params> contact_;
  std::vector<std::uint8_t> has_contact_;
  std::vector<ParallelBondModel> bond_;
  std::vector<std::uint8_t> has_bond_;
};

}  // namespace furrow::simlink

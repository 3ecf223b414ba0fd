// The materials and the per-pair table of contact and bond laws.
#include "furrow/dem/materials.hpp"

#include "furrow/common/error.hpp"

namespace furrow::simlink {

void MaterialTable::grow(int n) {
  const int old = n - 1;  // materials come one at a time
  std::vector<ContactLaw::Params> c(std::size_t(n) * n);
  std::vector<std::uint8_t> hc(std::size_t(n) * n, 0);
  std::vector<ParallelBondModel> b(std::size_t(n) * n);
  std::vector<std::uint8_t> hb(std::size_t(n) * n, 0);
  for (int a = 0; a < old; ++a)
    for (int q = 0; q < old; ++q) {
      c[a * n + q] = contact_[a * old + q];
      hc[a * n + q] = has_contact_[a * old + q];
      b[a * n + q] = bond_[a * old + q];
      hb[a * n + q] = has_bond_[a * old + q];
    }
  contact_.swap(c);
  has_contact_.swap(hc);
  bond_.swap(b);
  has_bond_.swap(hb);
}

int MaterialTable::add(const Material& m) {
  if (!(m.density_kg_per_m3 > 0)) throw Error("material '" + m.name + "': density must be > 0");
  materials_.push_back(m);
  grow(size());
  return size() - 1;
}

int MaterialTable::index(const std::string& name) const {
  for (std::size_t k = 0; k < materials_.size(); ++k)
    if (materials_[k].name == name) return int(k);
  return -1;
}

void MaterialTable::set_contact(int a, int b, const ContactLaw::Params& c) {
  if (a < 0 || b < 0 || a >= size() || b >= size()) throw Error("set_contact: bad material index");
  contact_[std::size_t(pair(a, b))] = contact_[std::size_t(pair(b, a))] = c;
  has_contact_[std::size_t(pair(a, b))] = has_contact_[std::size_t(pair(b, a))] = 1;
}

void MaterialTable::set_bond(int a, int b, const ParallelBondModel& m) {
  if (a < 0 || b < 0 || a >= size() || b >= size()) throw Error("set_bond_model: bad material index");
  if (m.stiffness_from_contact && !has_contact(pair(a, b)))
    throw Error("bond model for materials '" + materials_[a].name + "' and '" + materials_[b].name +
                "': stiffness_rule \"contact\" needs their contact set first");
  bond_[std::size_t(pair(a, b))] = bond_[std::size_t(pair(b, a))] = m;
  has_bond_[std::size_t(pair(a, b))] = has_bond_[std::size_t(pair(b, a))] = 1;
}

const ContactLaw::Params* MaterialTable::contact(int a, int b) const {
  return has_contact(pair(a, b)) ? &contact_[std::size_t(pair(a, b))] : nullptr;
}
const ParallelBondModel* MaterialTable::bond(int a, int b) const {
  return has_bond(pair(a, b)) ? &bond_[std::size_t(pair(a, b))] : nullptr;
}

}  // namespace furrow::simlink

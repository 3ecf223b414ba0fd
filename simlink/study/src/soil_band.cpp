// The band of finer spheres along the tool's path: its levels, strips and stiffness rule.
#include "furrow/simlink/soil_band.hpp"

#include <cmath>
#include <string>

#include "furrow/common/json_file.hpp"

namespace furrow::simlink {

double BedBand::factor(int level) const {
  if (level <= 0 || !on()) return 1.0;
  if (level == 1) return radius_factor;
  // Transition step j = 1..N outwards: f^((N + 1 - j) / (N + 1)), geometric from the band to 1.
  const int n = transition_levels, j = level - 1;
  return std::pow(radius_factor, double(n + 1 - j) / double(n + 1));
}

std::vector<BedBand::Strip> BedBand::strips(double width) const {
  const double c = 0.5 * width;
  if (!on()) return {{0, width, 0}};
  std::vector<Strip> right{{c, c + half_width_m, 1}};
  if (transition_m > 0) {
    const double step = transition_m / transition_levels;
    for (int j = 1; j <= transition_levels; ++j)
      right.push_back({c + half_width_m + (j - 1) * step, c + half_width_m + j * step, 1 + j});
  }
  if (right.back().y1 < width) right.push_back({right.back().y1, width, 0});
  // Mirrored to the left, then the two halves of the band joined into one strip.
  std::vector<Strip> out;
  for (auto it = right.rbegin(); it != right.rend(); ++it) out.push_back({width - it->y1, width - it->y0, it->level});
  out.back().y1 = right.front().y1;
  for (std::size_t k = 1; k < right.size(); ++k) out.push_back(right[k]);
  return out;
}

int BedBand::level_at(double y, double width) const {
  for (const auto& s : strips(width))
    if (y >= s.y0 && y < s.y1) return s.level;
  return 0;
}

nlohmann::json BedBand::to_json() const {
  return {{"radius_factor", radius_factor},
          {"half_width_m", half_width_m},
          {"transition_m", transition_m},
          {"transition_levels", transition_levels}};
}

BedBand BedBand::from_json(const JsonObject& o, double width, double largest_diameter_m) {
  o.only({"radius_factor", "half_width_m", "transition_m", "transition_levels"});
  BedBand b;
  b.radius_factor = o.number("radius_factor");
  if (!(b.radius_factor > 0.2 && b.radius_factor <= 1)) o.fail("radius_factor", "must be in (0.2, 1] (1: no band)");
  b.half_width_m = o.positive("half_width_m");
  b.transition_m = o.non_negative_or("transition_m", 0);
  b.transition_levels = int(o.integer_in("transition_levels", 2, 1, 6));
  if (b.half_width_m + b.transition_m > 0.5 * width)
    o.fail("half_width_m", "the band and its transition (" + std::to_string(b.half_width_m + b.transition_m) +
                               " m each side) must fit in half the bin's width (" + std::to_string(0.5 * width) + " m)");
  // Every strip holds at least one column of its own largest spheres (the deposit's lattice).
  for (const auto& s : b.strips(width)) {
    const double d = b.factor(s.level) * largest_diameter_m;
    if (s.y1 - s.y0 < d * (1 - 1e-9))
      o.fail(s.level == 0 ? "half_width_m" : s.level == 1 ? "half_width_m" : "transition_m",
             std::string(s.level == 0 ? "the spec's spheres between the transition and the wall"
                                      : s.level == 1 ? "the band" : "each transition step") +
                 " must be at least one of its largest spheres wide (" + std::to_string(d) + " m; it is " +
                 std::to_string(s.y1 - s.y0) + " m)");
  }
  return b;
}

double band_pair_factor(const BedBand& band, int a, int b) {
  const double fa = band.factor(a), fb = band.factor(b);
  if (a == b) return fa;  // exactly the level's own factor (1 for the spec's spheres)
  return 2 * fa * fb / (fa + fb);
}

ContactLaw::Params contact_at_factor(ContactLaw::Params c, double factor) {
  c.contact_normal_stiffness_n_per_m *= factor;
  c.contact_shear_stiffness_n_per_m *= factor;
  return c;
}

ParallelBondModel bond_at_factor(ParallelBondModel b, double factor) {
  b.normal_stiffness_pa_per_m /= factor;
  b.shear_stiffness_pa_per_m /= factor;
  return b;
}

std::vector<int> add_soil_levels(World& w, const BedBand& band, double density_kg_per_m3, const ContactLaw::Params& soil,
                                 const ParallelBondModel& bond) {
  std::vector<int> m;
  for (int k = 0; k < band.levels(); ++k)
    m.push_back(w.add_material({k == 0 ? "soil" : "soil-level-" + std::to_string(k), density_kg_per_m3}));
  for (int a = 0; a < band.levels(); ++a)
    for (int b = a; b < band.levels(); ++b) {
      const double f = band_pair_factor(band, a, b);
      // Level 0 with itself keeps the spec's parameters untouched (a bed without a band is
      // today's bed to the bit).
      w.set_contact(m[a], m[b], f == 1.0 ? soil : contact_at_factor(soil, f));
      w.set_bond_model(m[a], m[b], f == 1.0 ? bond : bond_at_factor(bond, f));
    }
  return m;
}

void set_soil_levels_contact(World& w, const BedBand& band, const std::vector<int>& levels, int other,
                             const ContactLaw::Params& c) {
  for (int k = 0; k < int(levels.size()); ++k) {
    const double f = band.factor(k);
    w.set_contact(levels[k], other, f == 1.0 ? c : contact_at_factor(c, f));
  }
}

}  // namespace furrow::simlink

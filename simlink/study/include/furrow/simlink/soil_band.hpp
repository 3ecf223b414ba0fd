#pragma once
// A bed refined where the tool works (docs/subsoiler.md, "A band refined at the tine"): spheres
// finer by a factor in a band along the tool's path (the bin's centre line, y = width / 2, the
// whole depth), a graded transition of a few steps on each side, the spec's spheres elsewhere.
//
// Each level is its own material. So that the bulk stiffness and the strength do not change
// with the radius, a level of radius factor f has contact stiffnesses f x the spec's (a linear
// spring k = E* x r: stress k delta / r^2 = E* x strain) and a bond stiffness per area 1/f x
// the spec's; strengths, the contact cohesion and the friction are stresses and ratios and stay.
// Two levels meet as their two half-springs in series: factor 2 f_a f_b / (f_a + f_b).
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/dem/contact_law.hpp"
#include "furrow/dem/parallel_bond.hpp"
#include "furrow/dem/world.hpp"

namespace furrow {
class JsonObject;
}

namespace furrow::simlink {

struct BedBand {
  double radius_factor = 1;  // the band's radii over the spec's, in (0, 1]; 1: no band
  double half_width_m = 0;   // the band is |y - width / 2| <= this
  double transition_m = 0;   // graded steps outside the band, on each side
  int transition_levels = 2; // steps in the transition, factors graded geometrically to 1

  bool on() const { return radius_factor < 1; }
  // Level 0 is the spec's spheres (factor 1), level 1 the band, 2.. the transition outwards.
  int levels() const { return on() ? 2 + (transition_m > 0 ? transition_levels : 0) : 1; }
  double factor(int level) const;
  // The level of a sphere centred at y in a bin `width` wide.
  int level_at(double y, double width) const;
  // The y-strips of each level: [y0, y1) with its level, in order across the bin.
  struct Strip {
    double y0, y1;
    int level;
  };
  std::vector<Strip> strips(double width) const;

  nlohmann::json to_json() const;
  // The "band" object of a bed spec; the strips checked against the bin width and the largest
  // diameter (each at least one of its own largest spheres wide).
  static BedBand from_json(const JsonObject& o, double width, double largest_diameter_m);
};

// The stiffness factor where levels a and b touch (their half-springs in series).
double band_pair_factor(const BedBand& band, int a, int b);
// The contact (stiffnesses x factor) and the bond model (stiffness per area / factor) of a pair.
ContactLaw::Params contact_at_factor(ContactLaw::Params c, double factor);
ParallelBondModel bond_at_factor(ParallelBondModel b, double factor);

// The soil's materials, one per level ("soil", then "soil-level-1", ...; level k is the k-th
// returned), with the contact and bond model between every two of them by the rule above.
std::vector<int> add_soil_levels(World& w, const BedBand& band, double density_kg_per_m3, const ContactLaw::Params& soil,
                                 const ParallelBondModel& bond);
// The contact of every soil level with `other` (a wall, the tool): the given one x the level's factor.
void set_soil_levels_contact(World& w, const BedBand& band, const std::vector<int>& levels, int other,
                             const ContactLaw::Params& c);

}  // namespace furrow::simlink

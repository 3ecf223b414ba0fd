#pragma once
// Spheres as plain arrays between the stages of a build (each stage a fresh World from them), and
// random sequential placement without overlap in a box: the loose start of the bed's pour
// ("random" deposit) and of a soil test's specimen. Internal to the study room.
#include <random>
#include <string>
#include <vector>

#include "furrow/dem/vec3.hpp"
#include "furrow/dem/world.hpp"

namespace furrow::simlink {

// A uniform double in [0, 1) from the generator's top 53 bits (the same on every platform,
// unlike std::uniform_real_distribution).
inline double unit_random(std::mt19937_64& g) { return double(g() >> 11) * (1.0 / 9007199254740992.0); }

struct SphereCloud {
  std::vector<double> x, y, z, r;
};

// The world's spheres in id order (the order they were added), positions and radii.
SphereCloud take_spheres(const World& w);
// Adds the cloud's spheres to the world, of one material, at rest.
void add_spheres(World& w, const SphereCloud& sp, int material);

// Places spheres of `radii` (in the order given: largest first lets the small ones fill the
// gaps) at random, each wholly inside [lo, lo + size], none overlapping, appending to `cloud`.
// Checked on a hash grid of pitch 2 r_max (r_max: the largest radius). Throws Error, `what`
// first, when a sphere finds no room in a million attempts.
void place_at_random(const std::vector<double>& radii, double r_max, Vec3 lo, Vec3 size, std::mt19937_64& gen,
                     SphereCloud& cloud, const std::string& what);

}  // namespace furrow::simlink

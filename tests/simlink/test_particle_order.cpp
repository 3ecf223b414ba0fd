// The particles' memory order after the cell sort: the slab axis (the packing's longest) is the
// slowest key, so each slab of the pair loop, and each thread's run of slabs, is one stretch of
// the arrays (docs/dem-model.md, "Parallelism and determinism"). The results do not depend on
// it, only the speed does, so only a test of the order itself catches a sort that loses it.
// (Test names here avoid the word "Slow": the sanitizer run leaves out tests matching it.)
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "helpers.hpp"

using namespace furrow::simlink;
using namespace furrow::simlink::test;

namespace {

// Spheres on a jittered lattice in a box `cells` lattice steps long per axis, added in a
// shuffled order so that any order found afterwards is the sort's.
World shuffled_box(const int cells[3], double spacing, double r_min, double r_max, unsigned seed) {
  World w = one_material_world(contact(1e5, 8e4, 0.5, 0.2, 0.2));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.1 * spacing, 0.1 * spacing), radius(r_min, r_max);
  std::vector<SphereSpec> specs;
  for (int i = 0; i < cells[0]; ++i)
    for (int j = 0; j < cells[1]; ++j)
      for (int k = 0; k < cells[2]; ++k) {
        SphereSpec s;
        s.position = {i * spacing + jitter(rng), j * spacing + jitter(rng), k * spacing + jitter(rng)};
        s.radius = radius(rng);
        specs.push_back(s);
      }
  std::shuffle(specs.begin(), specs.end(), rng);
  for (const auto& s : specs) w.add_sphere(s);
  w.set_time_step(1e-5);
  return w;
}

// Largest amount by which a particle's coordinate on `axis` exceeds that of any particle stored
// after it (0 for a sorted array).
double worst_inversion(const World& w, int axis) {
  const auto& p = w.particles();
  const std::vector<double>& c = axis == 0 ? p.x : axis == 1 ? p.y : p.z;
  double suffix_min = 1e300, worst = 0;
  for (std::size_t k = c.size(); k-- > 0;) {
    worst = std::max(worst, c[k] - suffix_min);
    suffix_min = std::min(suffix_min, c[k]);
  }
  return worst;
}

}  // namespace

class SlabAxisOrder : public ::testing::TestWithParam<int> {};

TEST_P(SlabAxisOrder, SortPutsTheLongestAxisOutermost) {
  const int axis = GetParam();
  int cells[3] = {6, 6, 6};
  cells[axis] = 60;  // 1.2 m along the tested axis, 0.12 m across
  const double spacing = 0.02, r_max = 0.006;
  World w = shuffled_box(cells, spacing, 0.004, r_max, 7u + unsigned(axis));
  ASSERT_GT(w.num_particles(), 2048u);  // the threaded code path
  const double shuffled = worst_inversion(w, axis);
  w.step(1);  // the first list build sorts
  // Sorted by cells of 2 r_max + skin (or at most a few times that, when the grid coarsens), a
  // particle can sit above a later one by less than one or two cells along the slowest key; with
  // the key fastest or in the middle the coordinate would cycle through the whole 1.2 m.
  const double cell = 2 * r_max + w.neighbours().skin();
  EXPECT_GT(shuffled, 1.0);  // the test starts from disorder
  EXPECT_LT(worst_inversion(w, axis), 2 * cell) << "axis " << axis;
  // And the other two axes are not the slowest: they do cycle.
  for (int other = 0; other < 3; ++other) {
    if (other == axis) continue;
    EXPECT_GT(worst_inversion(w, other), 0.05) << "axis " << other;
  }
}

INSTANTIATE_TEST_SUITE_P(EachAxis, SlabAxisOrder, ::testing::Values(0, 1, 2),
                         [](const ::testing::TestParamInfo<int>& i) { return std::string(1, "xyz"[i.param]); });

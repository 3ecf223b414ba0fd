#pragma once
// Small builders shared by the simlink tests.
#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "furrow/dem/world.hpp"

namespace furrow::simlink::test {

constexpr double kPi = 3.14159265358979323846;

inline double sphere_mass(double density, double r) { return density * 4.0 / 3.0 * kPi * r * r * r; }

// One material "m" with one linear contact model against itself.
inline World one_material_world(const ContactLaw::Params& c, double density = 2500.0) {
  World w;
  const int m = w.add_material({"m", density});
  w.set_contact(m, m, c);
  w.set_gravity({0, 0, 0});
  return w;
}

inline ContactLaw::Params contact(double kn, double ks, double mu, double bn, double bs) {
  ContactLaw::Params c;
  c.contact_normal_stiffness_n_per_m = kn;
  c.contact_shear_stiffness_n_per_m = ks;
  c.friction = mu;
  c.damping_ratio_normal = bn;
  c.damping_ratio_shear = bs;
  return c;
}

inline std::filesystem::path temp_path(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "furrow_simlink_tests";
  std::filesystem::create_directories(dir);
  return dir / name;
}

inline Wall plane(const std::string& name, Vec3 point, Vec3 normal, int material = 0) {
  Wall w;
  w.name = name;
  w.point = point;
  w.normal = normal;
  w.material = material;
  return w;
}

}  // namespace furrow::simlink::test

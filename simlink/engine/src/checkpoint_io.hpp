#pragma once
// How the world's parts write their arrays to a checkpoint: plain structs of doubles (Vec3,
// BondForces...) go to HDF5 as flat double arrays, verbatim, so that a restart reads back the
// same bits.
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "furrow/common/error.hpp"

namespace furrow::simlink::checkpoint_io {

template <class T>
std::vector<double> flat(const std::vector<T>& v) {
  static_assert(sizeof(T) % sizeof(double) == 0 && std::is_trivially_copyable_v<T>);
  std::vector<double> out(v.size() * (sizeof(T) / sizeof(double)));
  if (!v.empty()) std::memcpy(out.data(), v.data(), out.size() * sizeof(double));
  return out;
}

template <class T>
std::vector<T> unflat(const std::vector<double>& d, const std::string& what) {
  constexpr std::size_t k = sizeof(T) / sizeof(double);
  if (d.size() % k != 0) throw Error("checkpoint: dataset '" + what + "' has a bad size");
  std::vector<T> out(d.size() / k);
  if (!out.empty()) std::memcpy(static_cast<void*>(out.data()), d.data(), d.size() * sizeof(double));
  return out;
}

// The contact law's history of `entries` contacts. A checkpoint written when the history was the
// shear spring alone (three doubles) reads into the first three doubles of each entry, the rest
// zero (the shear spring comes first in every law's history).
template <class History>
std::vector<History> unflat_history(const std::vector<double>& d, std::size_t entries, const std::string& what) {
  constexpr std::size_t k = sizeof(History) / sizeof(double);
  if (d.size() == entries * k) return unflat<History>(d, what);
  if (k > 3 && d.size() == entries * 3) {
    std::vector<History> out(entries);
    for (std::size_t e = 0; e < entries; ++e) std::memcpy(static_cast<void*>(&out[e]), d.data() + 3 * e, 3 * sizeof(double));
    return out;
  }
  throw Error("checkpoint: dataset '" + what + "' has " + std::to_string(d.size()) + " values for " +
              std::to_string(entries) + " contacts");
}

}  // namespace furrow::simlink::checkpoint_io

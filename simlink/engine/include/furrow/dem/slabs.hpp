#pragma once
// The slabs the force passes are scheduled by: cuts along the longest axis of the packing (its
// list positions), at least one cutoff wide, so a listed pair spans at most two neighbouring
// slabs. Slabs three apart never share a particle and can add pair forces straight into the
// particles' accumulators in parallel (three colours), race-free and in an order that does not
// depend on the thread count.
#include <cstdint>
#include <vector>

namespace furrow::simlink {

class Slabs {
 public:
  // The run of slabs [first, last) that thread t of nt works on in every per-particle loop of a
  // step and in the pair loop (each colour's slabs within it), about n/nt particles: one thread
  // keeps touching the same particles, so their data stays in its core's cache (dynamic
  // scheduling would move half of it between cores every step). In the pair loop a thread that
  // is done with its own slabs of a colour helps with the others' (SlabClaim), so the load still
  // balances.
  struct Run {
    int first = 0, last = 0;
  };
  // The axis (0, 1, 2 for x, y, z) along which the points are spread widest, with their lowest
  // coordinate and their length: the slabs cut it, and the particle sort keys it slowest.
  struct Extent {
    int axis = 0;
    double low = 0, length = 0;
  };
  static Extent longest_axis(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z);

  // Cuts the list positions into slabs of at least `cutoff` along their longest axis.
  void build(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z, double cutoff);
  Run thread_run(int t, int nt) const;
  int count() const { return int(start_.size()) - 1; }
  // Rows of slab q: rows()[start()[q] .. start()[q + 1]).
  const std::vector<std::int32_t>& start() const { return start_; }
  const std::vector<std::int32_t>& rows() const { return rows_; }
  // The slab of each particle (empty before the first build).
  const std::vector<std::int32_t>& of() const { return of_; }

 private:
  std::vector<std::int32_t> start_{0}, rows_, of_;
};

}  // namespace furrow::simlink

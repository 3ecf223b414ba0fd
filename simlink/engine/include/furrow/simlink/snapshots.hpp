#pragma once
// Particle snapshots in HDF5 with an XDMF index for ParaView (docs/scene-format.md), shared by
// `furrow dem run` (run.cpp) and `furrow sim` (subsoiler_sim.cpp).
#include <filesystem>
#include <string>
#include <vector>

#include "furrow/simlink/world.hpp"
#include "furrow/store/h5.hpp"

namespace furrow::simlink {

// Group `snaps`/NNNNNN with position (n x 3), velocity (n x 3), radius, id; attrs time_s, step.
void write_snapshot(const h5::Group& snaps, std::size_t index, const World& w);
// A temporal collection of the snapshots in h5name:/snapshots/NNNNNN.
void write_xdmf(const std::filesystem::path& xdmf, const std::string& h5name, const std::vector<double>& times,
                std::size_t n);

}  // namespace furrow::simlink

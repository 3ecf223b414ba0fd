#pragma once
#include <cstdint>
#include <filesystem>
#include <ostream>

#include "furrow/store/run_store.hpp"

namespace furrow::store {

// One row per sample; header line first (docs/export-format.md).
void export_csv(RunStore& store, std::int64_t run_id, std::ostream& out);
// The HDF5 layout of docs/export-format.md.
void export_h5(RunStore& store, std::int64_t run_id, const std::filesystem::path& out);

}  // namespace furrow::store

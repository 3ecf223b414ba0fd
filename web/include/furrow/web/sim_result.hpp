#pragma once
// The simulated draft curve of a done job, read from its result file through the pass's own
// reader (furrow/simlink/pass_result.hpp), so the report and the pass share one layout. That
// library is apart from the DEM: the report does not link the engine.
#include <filesystem>

#include "furrow/simlink/pass_result.hpp"

namespace furrow::web {

using SimCurve = simlink::PassResult;

// Throws furrow::Error naming the file and the missing object.
inline SimCurve read_sim_curve(const std::filesystem::path& result_h5, bool curve = true) {
  return simlink::PassResult::read(result_h5, curve);
}

}  // namespace furrow::web

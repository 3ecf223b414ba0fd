#pragma once
// The simulation queue's endpoints and the per-depth view (docs/api.md).
#include "furrow/store/run_store.hpp"
#include "furrow/web/http_server.hpp"

namespace furrow::web {

void add_jobs_routes(Router& router, store::RunStore& store);

// Field runs at one depth set-point, their mean and spread, and the simulation there.
nlohmann::json depth_summary(store::RunStore& store, double depth_setpoint_mm);

}  // namespace furrow::web

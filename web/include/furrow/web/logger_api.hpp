#pragma once
// The field-logging endpoints (docs/api.md): status, runs, and the live event stream.
#include "furrow/fieldlog/field_logger.hpp"
#include "furrow/web/http_server.hpp"

namespace furrow::web {

// `extra_status`, when given, adds its object's keys to /api/status (the HTTP server's own
// counters, made after the routes).
void add_logger_routes(Router& router, fieldlog::FieldLogger& logger,
                       std::function<nlohmann::json()> extra_status = {});

// A run as `GET /api/runs/{id}` answers it: the row with its gaps and journal losses.
nlohmann::json run_detail_json(store::RunStore& st, const store::RunRow& r);

// Parses a path id; throws HttpError(400) naming the parameter.
std::int64_t parse_id(const Request& req, const std::string& param);

}  // namespace furrow::web

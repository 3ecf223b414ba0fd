#include "furrow/web/jobs_api.hpp"

#include <cmath>

#include "furrow/comparison/field_runs.hpp"
#include "furrow/store/depth_setpoint.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/web/logger_api.hpp"

namespace furrow::web {

nlohmann::json public_job_json(const jobs::Job& job) {
  nlohmann::json j = job.to_json();
  if (const auto hash = job.worker.find('#'); hash != std::string::npos) j["worker"] = job.worker.substr(0, hash);
  return j;
}

nlohmann::json depth_summary(store::RunStore& st, double depth) {
  nlohmann::json runs = nlohmann::json::array();
  const auto all = st.list_runs();
  for (const auto& r : all)
    if (store::same_depth(r.info.depth_setpoint_mm, depth)) runs.push_back(r.to_json());
  nlohmann::json field = nullptr;
  if (const auto f = comparison::field_stats(all, depth))
    field = {{"runs", f->runs}, {"mean_draft_n", f->mean}, {"stddev_n", f->sd}, {"min_n", f->min}, {"max_n", f->max}};
  jobs::JobQueue q(st.db());
  const auto job = q.for_depth(depth);
  return {{"depth_setpoint_mm", depth}, {"runs", runs}, {"field", field},
          {"simulation", job ? public_job_json(*job) : nlohmann::json(nullptr)}};
}

void add_jobs_routes(Router& router, store::RunStore& st) {
  router.add(http::verb::get, "/api/jobs", [&st](const Request&) {
    jobs::JobQueue q(st.db());
    nlohmann::json arr = nlohmann::json::array();
    for (const auto& j : q.list()) arr.push_back(public_job_json(j));
    return Response::json(arr);
  });
  router.add(http::verb::get, "/api/jobs/{id}", [&st](const Request& req) {
    const auto id = parse_id(req, "id");
    jobs::JobQueue q(st.db());
    const auto j = q.get(id);
    if (!j) throw HttpError(404, "no job with id " + std::to_string(id));
    return Response::json(public_job_json(*j));
  });
  router.add(http::verb::post, "/api/jobs/{id}/cancel", [&st](const Request& req) {
    const auto id = parse_id(req, "id");
    jobs::JobQueue q(st.db());
    if (!q.get(id)) throw HttpError(404, "no job with id " + std::to_string(id));
    try {
      return Response::json(public_job_json(q.cancel(id)));
    } catch (const Error& e) {
      throw HttpError(409, e.what());
    }
  });
  router.add(http::verb::get, "/api/depths/{mm}", [&st](const Request& req) {
    const std::string s = req.params.at("mm");
    char* end = nullptr;
    const double d = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size() || !(d > 0 && d < 2000))
      throw HttpError(400, "path parameter 'mm': '" + s + "' is not a depth in mm");
    auto j = depth_summary(st, d);
    if (j["runs"].empty() && j["simulation"].is_null()) throw HttpError(404, "no runs or simulation at " + s + " mm");
    return Response::json(j);
  });
}

}  // namespace furrow::web

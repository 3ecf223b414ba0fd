#include "furrow/web/jobs_api.hpp"

#include <cmath>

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
  std::vector<double> means;
  for (const auto& r : st.list_runs()) {
    if (std::abs(r.info.depth_setpoint_mm - depth) >= 0.5) continue;
    runs.push_back(r.to_json());
    if (r.state == store::RunState::complete && r.summary.mean_draft_n) means.push_back(*r.summary.mean_draft_n);
  }
  nlohmann::json field = nullptr;
  if (!means.empty()) {
    double sum = 0, lo = means[0], hi = means[0];
    for (double m : means) {
      sum += m;
      lo = std::min(lo, m);
      hi = std::max(hi, m);
    }
    const double mean = sum / double(means.size());
    double ss = 0;
    for (double m : means) ss += (m - mean) * (m - mean);
    field = {{"runs", means.size()}, {"mean_draft_n", mean},
             {"stddev_n", means.size() > 1 ? std::sqrt(ss / double(means.size() - 1)) : 0.0},
             {"min_n", lo}, {"max_n", hi}};
  }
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

#include "furrow/store/depth_setpoint.hpp"
#include "furrow/web/logger_api.hpp"

#include <charconv>
#include <cmath>

namespace furrow::web {

std::int64_t parse_id(const Request& req, const std::string& param) {
  const auto it = req.params.find(param);
  const std::string s = it == req.params.end() ? "" : it->second;
  std::int64_t v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || v <= 0)
    throw HttpError(400, "path parameter '" + param + "': '" + s + "' is not a positive integer");
  return v;
}

namespace {
template <class F>
Response guarded(F&& f) {
  try {
    return f();
  } catch (const RequestError& e) {
    return Response::error(e.status(), e.what());
  }
}

// `max_points` of a samples request: 2 to 100 000, 5 000 when not given; any other query
// parameter (but the server's `token`) is a 400.
std::size_t max_points_of(const Request& req) {
  for (const auto& [k, v] : req.query)
    if (k != "token" && k != "max_points") throw HttpError(400, "unknown query parameter '" + k + "'");
  const auto it = req.query.find("max_points");
  if (it == req.query.end()) return 5000;
  std::size_t v = 0;
  const auto& s = it->second;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || v < 2 || v > 100000)
    throw HttpError(400, "query parameter 'max_points': '" + s + "' is not an integer from 2 to 100000");
  return v;
}

double rounded(double v, double scale) { return std::round(v * scale) / scale; }

// The samples as rows of `columns`, every step-th from the first, and the last always: the
// live stream goes on from the last one.
nlohmann::json sample_rows(const std::vector<decoder::Sample>& all, std::size_t max_points, std::size_t& step) {
  const std::size_t n = all.size();
  step = n <= max_points ? 1 : (n + max_points - 2) / (max_points - 1);  // ceil(n / (max - 1)): room for the last
  nlohmann::json rows = nlohmann::json::array();
  auto add = [&rows](const decoder::Sample& s) {
    rows.push_back({rounded(s.t_s, 1e4), rounded(s.force_n[0], 100), rounded(s.force_n[1], 100), rounded(s.force_n[2], 100),
                    rounded(s.draft_n, 100), rounded(s.vertical_n, 100)});
  };
  for (std::size_t i = 0; i < n; i += step) add(all[i]);
  if (n > 0 && (n - 1) % step != 0) add(all[n - 1]);
  return rows;
}

}  // namespace

nlohmann::json run_detail_json(store::RunStore& st, const store::RunRow& r) {
  auto j = r.to_json();
  nlohmann::json gaps = nlohmann::json::array();
  for (const auto& g : st.gaps(r.id)) gaps.push_back(g.to_json());
  j["gaps"] = gaps;
  nlohmann::json losses = nlohmann::json::array();
  for (const auto& l : st.journal_losses(r.id)) losses.push_back(l.to_json());
  j["journal_losses"] = losses;
  return j;
}

void add_logger_routes(Router& router, fieldlog::FieldLogger& logger, std::function<nlohmann::json()> extra_status) {
  router.add(http::verb::get, "/api/status", [&logger, extra_status](const Request&) {
    nlohmann::json st = logger.status();
    if (extra_status) {
      const nlohmann::json extra = extra_status();  // kept alive through the loop
      for (const auto& [k, v] : extra.items()) st[k] = v;
    }
    return Response::json(st);
  });

  router.add(http::verb::get, "/api/runs", [&logger](const Request& req) {
    std::optional<double> depth;
    if (auto it = req.query.find("depth_mm"); it != req.query.end()) {
      try {
        std::size_t used = 0;
        depth = std::stod(it->second, &used);
        if (used != it->second.size()) throw std::invalid_argument("trailing");
      } catch (const std::exception&) {
        throw HttpError(400, "query parameter 'depth_mm': '" + it->second + "' is not a number");
      }
    }
    nlohmann::json arr = nlohmann::json::array();
    for (const auto& r : logger.store().list_runs())
      if (!depth || store::same_depth(r.info.depth_setpoint_mm, *depth)) arr.push_back(r.to_json());
    return Response::json(arr);
  });

  router.add(http::verb::get, "/api/runs/{id}", [&logger](const Request& req) {
    const auto id = parse_id(req, "id");
    const auto r = logger.store().get_run(id);
    if (!r) throw HttpError(404, "no run with id " + std::to_string(id));
    return Response::json(run_detail_json(logger.store(), *r));
  });

  // A run's samples so far (the open run's too, those not yet committed included): the live
  // page's back-fill when it opens (docs/api.md).
  router.add(http::verb::get, "/api/runs/{id}/samples", [&logger](const Request& req) {
    const auto id = parse_id(req, "id");
    const auto max_points = max_points_of(req);
    const auto r = logger.store().get_run(id);
    if (!r) throw HttpError(404, "no run with id " + std::to_string(id));
    const auto all = logger.run_samples(id);
    std::size_t step = 1;
    nlohmann::json j = {{"run", r->to_json()}, {"sample_count", all.size()}};
    j["points"] = sample_rows(all, max_points, step);
    j["step"] = step;
    j["columns"] = {"t_s", "top_link_n", "left_pin_n", "right_pin_n", "draft_n", "vertical_n"};
    Response res;  // on one line: thousands of rows, which indenting would make three times as long
    res.body = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
    return res;
  });

  router.add(http::verb::post, "/api/runs", [&logger](const Request& req) {
    return guarded([&] {
      const auto start = fieldlog::StartRunRequest::from_json(req.json_body());
      return Response::json(run_detail_json(logger.store(), logger.start_run(start)), 201);
    });
  });

  router.add(http::verb::post, "/api/runs/{id}/stop", [&logger](const Request& req) {
    const auto id = parse_id(req, "id");
    return guarded([&] { return Response::json(run_detail_json(logger.store(), logger.stop_run(id))); });
  });

  router.add_stream("/api/live", [&logger](const Request&, std::shared_ptr<EventStream> s) {
    const int sub = logger.subscribe([s](const fieldlog::LiveSample& ls) { s->send(ls.to_json(), "sample"); });
    s->on_close([&logger, sub] { logger.unsubscribe(sub); });
  });
}

}  // namespace furrow::web

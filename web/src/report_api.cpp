// The report's routes: HTML pages under /report (and / for the summary; the soil model at
// /report/soil), /api/summary as JSON or CSV (with the tine theory from the soil laboratory's
// records), the steady windows set by hand, and each run's export as CSV or HDF5 (docs/api.md).
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "furrow/common/error.hpp"
#include "furrow/comparison/errors.hpp"
#include "report_model.hpp"

#include "furrow/jobs/sweep.hpp"
#include "furrow/store/export.hpp"
#include "furrow/web/logger_api.hpp"
#include "furrow/web/report.hpp"
#include "furrow/web/svg_chart.hpp"

namespace furrow::web {

namespace {

// Pages may hold inline script and style only; nothing is fetched from anywhere but here.
const char* const kCsp =
    "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:; connect-src 'self'; "
    "form-action 'self'; base-uri 'none'; frame-ancestors 'none'";

Response html(std::string body, int status = 200) {
  auto r = Response::text(std::move(body), "text/html; charset=utf-8", status);
  r.headers.emplace_back("Content-Security-Policy", kCsp);
  r.headers.emplace_back("Cache-Control", "no-store");
  r.headers.emplace_back("X-Content-Type-Options", "nosniff");
  return r;
}

Response error_page(int status, const std::string& message) {
  const std::string title = status == 404 ? "Not found" : status == 400 ? "Bad request" : "Error";
  return html("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" + std::to_string(status) + " " + title +
                  " - furrow</title></head><body><h1>" + std::to_string(status) + " " + title + "</h1><p class=\"error\">" +
                  html_escape(message) + "</p><p><a href=\"/report/summary\">Study summary</a></p></body></html>\n",
              status);
}

// Unknown query parameters are a mistake worth telling (a misspelt "axis" would otherwise
// silently give the default); `token` is the server's.
void only_params(const Request& req, std::initializer_list<const char*> allowed) {
  const std::set<std::string> ok(allowed.begin(), allowed.end());
  for (const auto& [k, v] : req.query)
    if (k != "token" && !ok.count(k)) throw HttpError(400, "unknown query parameter '" + k + "'");
}

PageOptions options_for(const Request&) { return PageOptions{}; }

// A page handler: client errors become a plain error page, not JSON.
template <class F>
Handler page_handler(F f) {
  return [f](const Request& req) -> Response {
    try {
      return html(f(req));
    } catch (const HttpError& e) {
      return error_page(e.status(), e.what());
    } catch (const comparison::NotFound& e) {
      return error_page(404, e.what());
    }
  };
}

// An API route over the comparison: its NotFound is a 404.
template <class F>
Handler api_handler(F f) {
  return [f](const Request& req) -> Response {
    try {
      return f(req);
    } catch (const comparison::NotFound& e) {
      throw HttpError(404, e.what());
    }
  };
}

const std::initializer_list<const char*> kAsabeParams = {"texture", "a", "b", "c", "f_i", "range_pct", "tools"};

std::optional<store::RunRow> finished_run(store::RunStore& st, const Request& req) {
  const auto id = parse_id(req, "id");
  auto r = st.get_run(id);
  if (!r) throw HttpError(404, "no run with id " + std::to_string(id));
  if (r->state == store::RunState::open) throw HttpError(409, "run " + std::to_string(id) + " is still open");
  return r;
}

// A run's samples as a file to save, named by the run's id.
Response download(std::string bytes, const std::string& content_type, std::int64_t id, const std::string& ext) {
  auto r = Response::text(std::move(bytes), content_type);
  r.headers.emplace_back("Content-Disposition", "attachment; filename=\"furrow-run-" + std::to_string(id) + "." + ext + "\"");
  r.headers.emplace_back("Cache-Control", "no-store");
  r.headers.emplace_back("X-Content-Type-Options", "nosniff");
  return r;
}

store::RunRow known_run(store::RunStore& st, const Request& req) {
  const auto id = parse_id(req, "id");
  auto r = st.get_run(id);
  if (!r) throw HttpError(404, "no run with id " + std::to_string(id));
  return *r;
}

// The HDF5 export is written by HDF5 to a file: a private temporary one, read back and removed.
std::string h5_export_bytes(store::RunStore& st, std::int64_t id) {
  std::string path = (std::filesystem::temp_directory_path() / "furrow-export-XXXXXX.h5").string();
  const int fd = mkstemps(path.data(), 3);
  if (fd < 0) throw Error(path + ": cannot create a temporary file: " + std::strerror(errno));
  ::close(fd);
  struct Remove {
    std::string p;
    ~Remove() {
      std::error_code ec;
      std::filesystem::remove(p, ec);
    }
  } remove{path};
  store::export_h5(st, id, path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot read the export back");
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// The downloads of the runs page: what `furrow export` writes (docs/export-format.md). An open
// run gives the samples committed so far.
void add_export_routes(Router& router, store::RunStore& st) {
  router.add(http::verb::get, "/api/runs/{id}/export.csv", [&st](const Request& req) {
    only_params(req, {});
    const auto run = known_run(st, req);
    std::ostringstream out;
    store::export_csv(st, run.id, out);
    return download(out.str(), "text/csv; charset=utf-8", run.id, "csv");
  });
  router.add(http::verb::get, "/api/runs/{id}/export.h5", [&st](const Request& req) {
    only_params(req, {});
    const auto run = known_run(st, req);
    return download(h5_export_bytes(st, run.id), "application/x-hdf5", run.id, "h5");
  });
}

}  // namespace

void add_report_routes(Router& router, store::RunStore& st) {
  add_export_routes(router, st);
  auto summary = page_handler([&st](const Request& req) {
    only_params(req, kAsabeParams);
    return summary_page(st, asabe_from_query(req.query), options_for(req));
  });
  router.add(http::verb::get, "/", summary);
  router.add(http::verb::get, "/report", summary);
  router.add(http::verb::get, "/report/summary", summary);

  router.add(http::verb::get, "/report/runs", page_handler([&st](const Request& req) {
               only_params(req, {"depth_mm"});
               std::optional<double> depth;
               if (auto it = req.query.find("depth_mm"); it != req.query.end())
                 depth = parse_depth_mm(it->second, "query parameter 'depth_mm'");
               return runs_page(st, depth, options_for(req));
             }));

  router.add(http::verb::get, "/report/depth/{mm}", page_handler([&st](const Request& req) {
               only_params(req, {"axis", "range"});
               const double d = parse_depth_mm(req.params.at("mm"), "path parameter 'mm'");
               const auto it = req.query.find("axis");
               const auto r = req.query.find("range");
               return depth_page(st, d, it == req.query.end() ? XAxis::time : parse_axis(it->second), options_for(req),
                                 r == req.query.end() ? XRange::compare : parse_range(r->second));
             }));

  router.add(http::verb::get, "/report/soil", page_handler([&st](const Request& req) {
               only_params(req, {"name"});
               std::optional<std::string> name;
               if (auto it = req.query.find("name"); it != req.query.end()) name = it->second;
               return soil_page(st, name, options_for(req));
             }));

  router.add(http::verb::get, "/report/live", page_handler([](const Request& req) {
               only_params(req, {});
               return live_page(options_for(req));
             }));

  router.add(http::verb::get, "/api/summary", [&st](const Request& req) {
    only_params(req, {"texture", "a", "b", "c", "f_i", "range_pct", "tools", "format"});
    std::string format = "json";
    if (auto it = req.query.find("format"); it != req.query.end()) {
      format = it->second;
      if (format != "json" && format != "csv") throw HttpError(400, "query parameter 'format': '" + format + "' is not json or csv");
    } else if (req.header("accept").find("text/csv") != std::string::npos) {
      format = "csv";
    }
    // With the tine theory from the soil laboratory's c and phi, when the store has them.
    const auto sum = comparison::study_summary(st, asabe_from_query(req.query));
    if (format == "csv") {
      auto r = Response::text(summary_csv(sum), "text/csv; charset=utf-8");
      r.headers.emplace_back("Content-Disposition", "inline; filename=\"furrow-summary.csv\"");
      return r;
    }
    return Response::json(summary_json(sum));
  });

  router.add(http::verb::get, "/report/sweep/{id}", page_handler([&st](const Request& req) {
               only_params(req, kAsabeParams);
               return sweep_page(st, parse_id(req, "id"), asabe_from_query(req.query), options_for(req));
             }));
  router.add(http::verb::get, "/api/sweeps", [&st](const Request& req) {
    only_params(req, {});
    nlohmann::json arr = nlohmann::json::array();
    for (const auto& s : jobs::Sweeps(st.db()).list()) arr.push_back(s.to_json());
    return Response::json(arr);
  });
  router.add(http::verb::get, "/api/sweeps/{id}", api_handler([&st](const Request& req) {
    only_params(req, {"texture", "a", "b", "c", "f_i", "range_pct", "tools", "format"});
    const auto id = parse_id(req, "id");
    const auto it = req.query.find("format");
    const std::string format = it == req.query.end() ? "json" : it->second;
    if (format != "json" && format != "csv") throw HttpError(400, "query parameter 'format': '" + format + "' is not json or csv");
    const auto g = comparison::sweep_grid(st, id, asabe_from_query(req.query));
    if (format == "csv") {
      auto r = Response::text(sweep_csv(g), "text/csv; charset=utf-8");
      r.headers.emplace_back("Content-Disposition", "inline; filename=\"furrow-sweep-" + std::to_string(id) + ".csv\"");
      return r;
    }
    return Response::json(sweep_json(g));
  }));

  router.add(http::verb::post, "/api/runs/{id}/steady", [&st](const Request& req) {
    const auto run = finished_run(st, req);
    const auto body = req.json_body();
    if (!body.is_object()) throw HttpError(400, "body: expected an object with start_s and end_s");
    for (const auto& [k, v] : body.items())
      if (k != "start_s" && k != "end_s") throw HttpError(400, "body: unknown field '" + k + "'");
    for (const char* k : {"start_s", "end_s"}) {
      if (!body.contains(k)) throw HttpError(400, std::string("body: missing field '") + k + "' (null for automatic)");
      if (!body[k].is_null() && !body[k].is_number()) throw HttpError(400, std::string("body: field '") + k + "' is not a number");
    }
    const bool reset = body["start_s"].is_null() && body["end_s"].is_null();
    if (!reset && (body["start_s"].is_null() || body["end_s"].is_null()))
      throw HttpError(400, "body: start_s and end_s are both numbers, or both null for the automatic window");
    try {
      if (reset) st.set_steady_window(run->id, std::nullopt);
      else st.set_steady_window(run->id, store::SteadyWindow{body["start_s"].get<double>(), body["end_s"].get<double>()});
    } catch (const Error& e) {
      throw HttpError(400, e.what());
    }
    return Response::json(run_detail_json(st, *st.get_run(run->id)));
  });

  router.add(http::verb::delete_, "/api/runs/{id}/steady", [&st](const Request& req) {
    const auto run = finished_run(st, req);
    st.set_steady_window(run->id, std::nullopt);
    return Response::json(run_detail_json(st, *st.get_run(run->id)));
  });
}

}  // namespace furrow::web

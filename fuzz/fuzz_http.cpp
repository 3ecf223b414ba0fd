// Arbitrary bytes as one HTTP request, through Beast's parser and the daemon's real router
// (the logger's, the jobs' and the report's routes on a real SQLite file), as a connection
// would hand them over (web::respond_to_bytes). What must hold for every input: no exception
// escapes, no answer is a 500 (a handler that fails on its input is a bug, not a server
// error), and every JSON answer is valid UTF-8 JSON.
#include <cstdint>
#include <memory>
#include <string>

#include <boost/asio/io_context.hpp>

#include "furrow/common/text.hpp"
#include "furrow/fieldlog/field_logger.hpp"
#include "furrow/web/http_server.hpp"
#include "furrow/web/jobs_api.hpp"
#include "furrow/web/logger_api.hpp"
#include "furrow/web/report.hpp"
#include "fuzz_support.hpp"

namespace {

struct Daemon {
  boost::asio::io_context io;
  std::unique_ptr<furrow::fieldlog::FieldLogger> logger;
  furrow::web::Router router;
  Daemon() {
    furrow::fieldlog::LoggerConfig cfg;
    cfg.database = (furrow::fuzz::scratch_dir() / "fuzz.db").string();
    cfg.journal_dir = (furrow::fuzz::scratch_dir() / "journal").string();
    logger = std::make_unique<furrow::fieldlog::FieldLogger>(io, cfg);
    furrow::web::add_logger_routes(router, *logger);
    furrow::web::add_jobs_routes(router, logger->store());
    furrow::web::add_report_routes(router, logger->store());
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Daemon d;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const furrow::web::Response r = furrow::web::respond_to_bytes(d.router, bytes);
  if (r.status == 500) furrow::fuzz::fail("a 500 answer: " + r.body);
  if (r.content_type == "application/json") {
    if (!furrow::is_valid_utf8(r.body)) furrow::fuzz::fail("a JSON answer that is not UTF-8");
    if (!nlohmann::json::accept(r.body)) furrow::fuzz::fail("a JSON answer that does not parse: " + r.body);
  }
  return 0;
}

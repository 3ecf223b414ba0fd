// furrow check-result FILE: checks a pass result (or, with --checkpoint, a pass checkpoint) as
// the daemon checks an upload (docs/api.md, "What a result must be"). The daemon runs it in a
// child process on every uploaded file (common/sandbox.hpp), so that a file that makes the HDF5
// library fail takes down this child, never the daemon. Exit 0 and the result's figures on
// standard output when it passes; exit 1 and what was wrong on standard error when not.
#include <cstdio>
#include <optional>

#include "commands.hpp"
#include <nlohmann/json.hpp>

#include "furrow/sim_result/result_check.hpp"

namespace furrow::app {

void register_check_result(CLI::App& app) {
  auto* cmd = app.add_subcommand("check-result", "Check a pass result or checkpoint file as the daemon checks an upload");
  struct Args {
    std::string file;
    double depth_mm = 0, speed_mps = 0;
    bool checkpoint = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("file", a->file, "The HDF5 file")->required();
  cmd->add_option("--depth-mm", a->depth_mm, "The depth the pass must be at (default: any)");
  cmd->add_option("--speed-mps", a->speed_mps, "The speed the pass must be at (default: any)");
  cmd->add_flag("--checkpoint", a->checkpoint, "The file is a pass checkpoint, not a result");
  cmd->callback([a] {
    if (a->checkpoint) {
      simlink::check_pass_checkpoint(a->file);
      std::printf("{\"valid\": true, \"kind\": \"checkpoint\"}\n");
      return;
    }
    simlink::PassExpectation expect;
    if (a->depth_mm > 0) expect.depth_mm = a->depth_mm;
    if (a->speed_mps > 0) expect.speed_mps = a->speed_mps;
    const auto r = simlink::check_pass_result(a->file, expect);
    const nlohmann::json out = {{"valid", true}, {"kind", "result"}, {"records", r.time_s.size()},
                                {"summary", r.summary(a->file).to_json()}};
    std::printf("%s\n", out.dump().c_str());
  });
}

}  // namespace furrow::app

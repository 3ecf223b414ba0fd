// `furrow dem run SCENE --out RESULT.h5 [--csv DIR] [--threads N] [--restart FILE]`
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "furrow/common/error.hpp"
#include "furrow/dem/run.hpp"
#include "furrow/dem/scene.hpp"

namespace furrow::app {

void register_dem(CLI::App& app) {
  auto* dem = app.add_subcommand("dem", "DEM simulation of bonded spheres, walls and moving meshes");
  dem->require_subcommand(1);
  auto* run = dem->add_subcommand("run", "run a scene file and write the result as HDF5 (+ XDMF, CSV)");
  struct Args {
    std::string scene, out, csv, restart;
    int threads = 0;
    bool no_progress = false;
  };
  auto a = std::make_shared<Args>();
  run->add_option("SCENE", a->scene, "scene JSON file (docs/scene-format.md)")->required();
  run->add_option("--out", a->out, "result HDF5 file")->required();
  run->add_option("--csv", a->csv, "also write the recorded series as CSV files into this folder");
  run->add_option("--threads", a->threads, "OpenMP threads (default: all cores)");
  run->add_option("--restart", a->restart, "continue from a checkpoint (or the /checkpoint of a result file)");
  run->add_flag("--no-progress", a->no_progress, "do not draw the progress bar");
  run->callback([a] {
    if (a->threads < 0) throw Error("--threads: must be >= 1");
    auto scene = simlink::load_scene(a->scene);
    simlink::RunOptions opt;
    opt.out = a->out;
    if (!a->csv.empty()) opt.csv_dir = a->csv;
    if (!a->restart.empty()) opt.restart = a->restart;
    opt.threads = a->threads;
    opt.progress = !a->no_progress;
    const auto summary = simlink::run_scene(scene, opt);
    std::printf("%s\n", summary.to_json().dump(2).c_str());
  });
}

}  // namespace furrow::app

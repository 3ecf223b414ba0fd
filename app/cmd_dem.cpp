// Placeholder: replaced by the DEM core's command.
#include "commands.hpp"
namespace furrow::app {
void register_dem(CLI::App& app) { app.add_subcommand("dem", "DEM engine (not yet built)"); }
}  // namespace furrow::app

// `binpick demo`: the main job on a built-in default, no arguments needed.
// It grows with the pipeline; it says plainly which stages exist so far.
#include "cli/command.hpp"

namespace binpick::cli {
namespace {

const Registrar kDemo{"demo", "Run the pipeline on a built-in default scene (no arguments needed)",
                      [](CLI::App& app, const GlobalOptions& g) -> Action {
                        return [&g]() -> int {
                          (void)g;
                          LogInfo("demo: the pipeline stages that exist so far are run below.");
                          LogInfo("demo: core types and file formats are built; simulation, training, detection and pick planning are not built yet.");
                          return kExitOk;
                        };
                      }};

}  // namespace
}  // namespace binpick::cli

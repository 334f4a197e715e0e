#pragma once
// Subcommand registry. Each cmd_<name>.cpp defines a static Registrar:
//
//   static const binpick::cli::Registrar kTrain{"train", "Build a pose model", [](CLI::App& app, const GlobalOptions& g) {
//     auto opts = std::make_shared<TrainOptions>();
//     app.add_option("mesh", opts->mesh, "...")->required();
//     return [opts, &g]() -> int { ...; return kExitOk; };
//   }};
//
// The setup function adds options to `app` and returns the action, which main
// runs after a successful parse. Actions throw InputError (exit 3), UsageError
// (exit 2) or anything else (exit 1); main reports the message. A name with a
// space ("eval clear") is a subcommand of the command named before the space;
// the deepest parsed subcommand's action runs.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "cli/common.hpp"

namespace binpick::cli {

using Action = std::function<int()>;
using Setup = std::function<Action(CLI::App& app, const GlobalOptions& global)>;

struct CommandSpec {
  std::string name;
  std::string help;
  Setup setup;
};

std::vector<CommandSpec>& CommandRegistry();

// The scene inputs shared by the image-based commands: --model (repeatable),
// --depth, --K and --depth-scale.
void AddModelAndDepthOptions(CLI::App& app, std::vector<std::string>& models, std::string& depth, std::string& K,
                             double& depth_scale);

struct Registrar {
  Registrar(std::string name, std::string help, Setup setup) {
    CommandRegistry().push_back({std::move(name), std::move(help), std::move(setup)});
  }
};

}  // namespace binpick::cli

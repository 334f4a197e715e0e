// `binpick parts list` and `binpick parts export NAME OUT.ply`: the built-in
// parametric parts of the simulator.
#include <memory>

#include "cli/command.hpp"
#include "core/error.hpp"
#include "io/mesh_io.hpp"
#include "sim/parts.hpp"

namespace binpick::cli {
namespace {

struct PartsOptions {
  std::string name, out;
};

const Registrar kParts{"parts", "List or export the built-in parametric parts", [](CLI::App& app, const GlobalOptions& g) -> Action {
  auto opts = std::make_shared<PartsOptions>();
  app.require_subcommand(1);
  CLI::App* list = app.add_subcommand("list", "List the built-in parts with their default sizes");
  CLI::App* exp = app.add_subcommand("export", "Write a built-in part as a mesh (mm): .ply, .stl or .obj");
  exp->add_option("name", opts->name, "Part name (see `binpick parts list`)")->required();
  exp->add_option("out", opts->out, "Output mesh file")->required();
  return [opts, list, exp, &g]() -> int {
    if (list->parsed()) {
      nlohmann::json j = nlohmann::json::array();
      for (const auto& p : sim::BuiltinParts()) {
        if (g.json) j.push_back({{"name", p.name}, {"description", p.description}});
        else std::printf("%-10s %s\n", p.name.c_str(), p.description.c_str());
      }
      if (g.json) PrintJson(j);
      return kExitOk;
    }
    if (exp->parsed()) {
      const TriangleMesh mesh = sim::MakeBuiltinPart(opts->name);
      io::WriteMesh(opts->out, mesh);
      LogInfo("wrote " + opts->name + " (" + std::to_string(mesh.vertices.size()) + " vertices, " + std::to_string(mesh.faces.size()) +
              " triangles) to " + opts->out);
      return kExitOk;
    }
    throw UsageError("parts: give `list` or `export NAME OUT`");
  };
}};

}  // namespace
}  // namespace binpick::cli

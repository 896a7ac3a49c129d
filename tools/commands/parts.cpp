// binpick parts: the procedural industrial parts as binary STL files.
#include <iostream>

#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/io/mesh_io.hpp"
#include "commands.hpp"

namespace binpick::cli {

Command add_parts(CLI::App& app) {
  struct Options {
    fs::path out;
    std::vector<std::string> names;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("parts", "Write the procedural industrial parts as binary STL files (metres)");
  cmd->add_option("--out", o->out, "output folder (created if missing)")->required();
  cmd->add_option("--name", o->names, "parts to write (default: all)")->check(CLI::IsMember(geometry::part_names()));
  return {cmd, [o] {
            fs::create_directories(o->out);
            for (const auto& name : o->names.empty() ? geometry::part_names() : o->names) {
              const auto part = geometry::make_part(name);
              const fs::path path = o->out / (name + ".stl");
              io::save_stl(part.mesh, path);
              std::cout << "wrote " << path.string() << ": " << part.mesh.triangles.size() << " triangles, diameter "
                        << part.mesh.diameter() << " m, " << part.primitives.size() << " collision primitives\n";
            }
            return 0;
          }};
}

}  // namespace binpick::cli

// binpick parts: the parts zoo as binary STL files, each with its dimensions and symmetries.
#include <iomanip>
#include <iostream>
#include <sstream>

#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/geometry/symmetry.hpp"
#include "binpick/io/atomic_file.hpp"
#include "binpick/io/mesh_io.hpp"
#include "commands.hpp"

namespace binpick::cli {

Command add_parts(CLI::App& app) {
  struct Options {
    fs::path out;
    std::vector<std::string> names;
    std::optional<std::uint64_t> seed;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("parts", summary_of("parts"));
  cmd->add_option("--out", o->out, "output folder (created if missing)")->required();
  cmd->add_option("--name", o->names, "parts to write (default: all)")->check(CLI::IsMember(geometry::part_names()));
  cmd->add_option("--seed", o->seed, "draw each part's dimensions from this seed (default: the nominal part)");
  return {cmd, [o] {
            io::create_folder(o->out);
            for (const auto& name : o->names.empty() ? geometry::part_names() : o->names) {
              const auto part = geometry::make_part(name, o->seed);
              const auto symmetries = geometry::detect_symmetries(part.mesh);
              const fs::path path = o->out / (name + ".stl");
              io::save_stl(part.mesh, path);
              std::ostringstream dims;
              for (const auto& [field, value] : part.dimensions) dims << " " << field << "=" << value;
              std::cout << "wrote " << path.string() << ": " << part.mesh.triangles.size() << " triangles, diameter "
                        << std::setprecision(4) << part.mesh.diameter() << " m, " << part.primitives.size()
                        << " collision primitives, symmetries: " << symmetries.discrete.size() + 1 << " discrete"
                        << (symmetries.continuous.empty() ? "" : " x continuous") << ";" << dims.str() << "\n";
            }
            return 0;
          }};
}

}  // namespace binpick::cli

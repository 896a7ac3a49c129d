// binpick cell: a cell file as binpick reads it (every field, the defaults included), or the
// reference of the fields that come from the algorithms' parameters.
#include <iostream>

#include "binpick/error.hpp"
#include "binpick/pipeline/cell.hpp"
#include "commands.hpp"

namespace binpick::cli {

Command add_cell(CLI::App& app) {
  struct Options {
    std::optional<fs::path> cell, out;
    bool reference = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("cell", summary_of("cell"));
  cmd->add_option("cell", o->cell, "cell YAML file, checked and written out whole");
  cmd->add_option("--out", o->out, "write it here (atomically) instead of to stdout");
  cmd->add_flag("--reference", o->reference, "print the reference of the parameter blocks (markdown: docs/cell.md)");
  return {cmd, [o] {
            if (o->reference == o->cell.has_value()) throw InputError("binpick cell", "", "give a cell file or --reference, not both");
            if (o->reference) {
              std::cout << pipeline::cell_reference();
              return 0;
            }
            const auto cell = load_cell(*o->cell);
            if (!o->out) {
              std::cout << pipeline::cell_text(cell);
              return 0;
            }
            pipeline::save_cell(cell, *o->out);
            std::cerr << "binpick: wrote " << o->out->string() << "\n";
            return 0;
          }};
}

}  // namespace binpick::cli

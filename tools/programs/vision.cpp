// binpick-vision: the commands a cell runs (recognition, picking steps, view planning).
#include "../commands/commands.hpp"
#include "../program.hpp"

int main(int argc, char** argv) {
  using namespace binpick::cli;
  return run_program(argc, argv, [](CLI::App& app) {
    return std::vector<Command>{add_parts(app), add_cell(app), add_views(app),     add_recognize(app), add_step(app),
                                add_serve(app), add_plan_view(app), add_show(app),      add_bench(app)};
  });
}

// binpick-eval: recognition measured against ground truth, and against the PCL reference
// pipeline (whose PCL module loads VTK).
#include "../commands/commands.hpp"
#include "../program.hpp"

int main(int argc, char** argv) {
  using namespace binpick::cli;
  return run_program(argc, argv, [](CLI::App& app) { return std::vector<Command>{add_eval(app)}; });
}

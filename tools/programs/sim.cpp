// binpick-sim: the simulated cell (MuJoCo): recorded piles, grasp trials, the closed loop.
#include "../commands/commands.hpp"
#include "../program.hpp"

int main(int argc, char** argv) {
  using namespace binpick::cli;
  return run_program(argc, argv, [](CLI::App& app) {
    return std::vector<Command>{add_simulate(app), add_train(app), add_run(app)};
  });
}

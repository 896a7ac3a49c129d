// binpick command line: parses arguments, builds Params, calls the library, prints results.
// Exit codes: 0 success, 2 bad input (message names the file and field), 1 any other failure
// (a file that cannot be written or read: IoError, naming the file).
// One file per subcommand in tools/commands/.
#include <filesystem>
#include <iostream>

#include "binpick/error.hpp"
#include "binpick/version.hpp"
#include "commands/commands.hpp"

int main(int argc, char** argv) {
  namespace cli = binpick::cli;
  CLI::App app{"binpick: iterative visual recognition for learning-based randomized bin-picking"};
  app.set_version_flag("--version", std::string("binpick ") + binpick::kVersion);
  app.require_subcommand(1);
  std::vector<cli::Command> commands{cli::add_parts(app), cli::add_views(app), cli::add_recognize(app),
                                     cli::add_step(app),  cli::add_eval(app),  cli::add_bench(app),
                                     cli::add_plan_view(app), cli::add_serve(app)};
#ifdef BINPICK_WITH_SIM
  commands.push_back(cli::add_simulate(app));
  commands.push_back(cli::add_train(app));
  commands.push_back(cli::add_run(app));
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    for (const auto& c : commands)
      if (c.app->parsed()) return c.run();
  } catch (const binpick::InputError& e) {
    std::cerr << "binpick: error: " << e.what() << std::endl;
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {  // the commands' own folders
    std::cerr << "binpick: error: " << e.path1().string() << ": " << e.code().message() << std::endl;
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "binpick: error: " << e.what() << std::endl;
    return 1;
  }
  return 1;
}

#include "program.hpp"

#include <filesystem>
#include <iostream>

#include "binpick/error.hpp"
#include "binpick/version.hpp"

namespace binpick::cli {

int run_program(int argc, char** argv, const std::function<std::vector<Command>(CLI::App&)>& add_commands) {
  CLI::App app{"binpick: iterative visual recognition for learning-based randomized bin-picking", "binpick"};
  app.set_version_flag("--version", std::string("binpick ") + kVersion);
  app.require_subcommand(1);
  app.option_defaults()->always_capture_default();  // --help shows every option's default
  const std::vector<Command> commands = add_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    // Malformed arguments read like every other error: "binpick: error: ...", exit 2.
    std::cerr << "binpick: error: " << e.what() << "\nbinpick: `binpick " << (argc > 1 ? argv[1] : "COMMAND")
              << " --help` lists the options" << std::endl;
    return 2;
  }
  try {
    for (const auto& c : commands)
      if (c.app->parsed()) return c.run();
  } catch (const InputError& e) {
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

}  // namespace binpick::cli

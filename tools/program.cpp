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
  const std::vector<Command> commands = add_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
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

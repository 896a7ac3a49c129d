#pragma once
// The main of a binpick program (binpick-vision, binpick-eval, binpick-sim): parses the
// arguments of its commands, runs the one given and maps errors to exit codes:
// 0 success, 2 bad input (the message names the file and field), 1 any other failure (a file
// that cannot be written or read: IoError, naming the file).
#include <functional>
#include <vector>

#include "cli_common.hpp"

namespace binpick::cli {

int run_program(int argc, char** argv, const std::function<std::vector<Command>(CLI::App&)>& add_commands);

}  // namespace binpick::cli

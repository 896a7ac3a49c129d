// binpick: the command line's entry point. It runs no command itself: it executes the program
// that holds the command (command_table.hpp), found beside it or in ../libexec/binpick, with
// the same arguments. So `binpick --version` and `--help` load no library, and each command
// loads only the libraries its program needs. Exit codes are the command's; 2 for a command
// that does not exist, 1 for a program that cannot be found or started.
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "binpick/version.hpp"
#include "command_table.hpp"

namespace {

namespace fs = std::filesystem;
using binpick::cli::kCommands;

void print_usage(std::FILE* out) {
  std::fprintf(out,
               "binpick: iterative visual recognition for learning-based randomized bin-picking\n"
               "Usage: binpick [--help] [--version] COMMAND [OPTIONS]\n\nCommands:\n");
  for (const auto& c : kCommands) std::fprintf(out, "  %-10s  %s\n", c.name, c.summary);
  std::fprintf(out, "\n`binpick COMMAND --help` lists a command's options.\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    print_usage(stderr);
    return 2;
  }
  const std::string first = argv[1];
  if (first == "--version") {
    std::printf("binpick %s\n", binpick::kVersion);
    return 0;
  }
  if (first == "--help" || first == "-h") {
    print_usage(stdout);
    return 0;
  }
  const auto* command = binpick::cli::find_command(argv[1]);
  if (!command) {
    std::fprintf(stderr, "binpick: error: '%s' is not a binpick command\n\n", argv[1]);
    print_usage(stderr);
    return 2;
  }
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  const fs::path here = error ? fs::path(argv[0]).parent_path() : self.parent_path();
  // A step allocates and frees buffers of several MB (the capture, its copies, the merged
  // cloud), each of them fresh pages from the kernel by default. Kept on the heap and backed
  // by transparent huge pages, the demo's incremental step takes a third of the page faults
  // (9.2k -> 3.1k) and 0.27 -> 0.23 s as a process. The heap takes them up to 4 MB (a
  // Kinect capture's 3.7 MB): with 32 MB, the freed buffers' holes were not reused and a
  // 25-step `binpick run` grew from 144 to 684 MB resident; with 4 MB it stays at 116 MB, its
  // steps as fast (recognition 0.209 against 0.213 s, median). A user's own GLIBC_TUNABLES is
  // left as it is.
  setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=1:glibc.malloc.mmap_threshold=4194304", 0);
  for (const fs::path& dir : {here, here / ".." / "libexec" / "binpick"}) {
    const fs::path program = dir / command->program;
    if (!fs::exists(program)) continue;
    execv(program.c_str(), argv);
    std::fprintf(stderr, "binpick: error: %s: cannot be started: %s\n", program.c_str(), std::strerror(errno));
    return 1;
  }
  std::fprintf(stderr, "binpick: error: the command '%s' needs the program %s, found neither in %s nor in %s\n", argv[1],
               command->program, here.c_str(), (here / ".." / "libexec" / "binpick").c_str());
  return 1;
}

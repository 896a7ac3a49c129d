#include "binpick/io/atomic_file.hpp"

#include <atomic>
#include <string>
#include <system_error>

#include <unistd.h>

#include "binpick/error.hpp"

namespace binpick::io {

std::filesystem::path temporary_sibling(const std::filesystem::path& target) {
  static std::atomic<unsigned> counter{0};
  const auto name = "." + target.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                    std::to_string(counter++);
  return target.parent_path() / name;
}

void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path& tmp)>& write) {
  namespace fs = std::filesystem;
  if (!target.parent_path().empty() && !fs::is_directory(target.parent_path()))
    throw InputError(target.string(), "", "folder " + target.parent_path().string() + " does not exist");
  const fs::path tmp = temporary_sibling(target);
  try {
    write(tmp);
    fs::rename(tmp, target);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(tmp, ignored);
    throw;
  }
}

}  // namespace binpick::io

#include "binpick/io/atomic_file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <string>
#include <system_error>

#include "binpick/error.hpp"

namespace binpick::io {
namespace {

std::string temporary_prefix(const std::filesystem::path& target) { return "." + target.filename().string() + ".tmp-"; }

// Temporaries of processes that are gone (killed while they wrote): `.NAME.tmp-PID-N` with
// no process PID. Those of running processes, this one's included, are left alone.
void remove_stale_temporaries(const std::filesystem::path& target) {
  namespace fs = std::filesystem;
  const fs::path folder = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  const std::string prefix = temporary_prefix(target);
  std::error_code error;
  for (fs::directory_iterator it(folder, error), end; !error && it != end; it.increment(error)) {
    const std::string name = it->path().filename().string();
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = name.substr(prefix.size());
    const auto dash = rest.find('-');
    if (dash == 0 || dash == std::string::npos || rest.find_first_not_of("0123456789") != dash) continue;
    const long pid = std::stol(rest.substr(0, dash));
    if (pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) {
      std::error_code ignored;
      fs::remove_all(it->path(), ignored);
    }
  }
}

// Runs a file system operation, its failure as an IoError naming `path`.
template <typename Op>
void io_step(const std::filesystem::path& path, Op&& op) {
  try {
    op();
  } catch (const std::filesystem::filesystem_error& e) {
    throw IoError(path.string(), e.code().message());
  }
}

}  // namespace

void create_folder(const std::filesystem::path& folder) {
  io_step(folder, [&] { std::filesystem::create_directories(folder); });
}

std::filesystem::path temporary_sibling(const std::filesystem::path& target) {
  static std::atomic<unsigned> counter{0};
  remove_stale_temporaries(target);
  const auto name = temporary_prefix(target) + std::to_string(::getpid()) + "-" + std::to_string(counter++);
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
    io_step(target, [&] { fs::rename(tmp, target); });
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(tmp, ignored);
    throw;
  }
}

void replace_folder(const std::filesystem::path& folder, const std::filesystem::path& target) {
  namespace fs = std::filesystem;
  if (!fs::exists(target)) {
    io_step(target, [&] { fs::rename(folder, target); });
    return;
  }
  // One step: `folder` becomes `target`, the old target takes `folder`'s name.
  if (::renameat2(AT_FDCWD, folder.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) != 0) {
    if (errno != EINVAL && errno != ENOSYS)  // a file system without RENAME_EXCHANGE: two renames
      throw IoError(target.string(), std::string("cannot be replaced: ") + std::strerror(errno));
    const fs::path old = temporary_sibling(target);
    io_step(target, [&] {
      fs::rename(target, old);
      fs::rename(folder, target);
      fs::remove_all(old);
    });
    return;
  }
  io_step(folder, [&] { fs::remove_all(folder); });
}

}  // namespace binpick::io

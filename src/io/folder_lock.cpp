#include "binpick/io/folder_lock.hpp"

#include <chrono>
#include <string>
#include <thread>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include "binpick/error.hpp"
#include "binpick/io/atomic_file.hpp"

namespace binpick::io {

namespace {

std::string holder_of(int fd) {
  char text[32] = {};
  const auto n = ::pread(fd, text, sizeof text - 1, 0);
  const std::string pid = n > 0 ? std::string(text, static_cast<std::size_t>(n)) : "";
  return pid.empty() ? "another process" : "process " + pid;
}

}  // namespace

FolderLock::FolderLock(const std::filesystem::path& folder, double wait_seconds) {
  if (std::filesystem::exists(folder) && !std::filesystem::is_directory(folder))
    throw InputError(folder.string(), "", "is not a folder");
  create_folder(folder);
  const auto path = folder / "lock";
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw IoError(path.string(), "cannot be opened");
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_seconds);
  while (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    if (std::chrono::steady_clock::now() >= until) {
      const std::string holder = holder_of(fd_);
      ::close(fd_);
      throw InputError(folder.string(), "lock",
                       "in use by " + holder + " (one binpick step or serve per state folder; --wait SECONDS waits for it)");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const std::string pid = std::to_string(::getpid());
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    ::close(fd_);
    throw IoError(path.string(), "cannot be written");
  }
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock
}

}  // namespace binpick::io

#pragma once
/// @file
/// One process at a time in a folder (a state folder: `binpick step`, `serve`): an advisory
/// lock (flock) on FOLDER/lock, released when the holder exits, however it exits.

#include <filesystem>

namespace binpick::io {

class FolderLock {
 public:
  /// Takes the lock of `folder` (created where missing), waiting up to `wait_seconds` for a
  /// holder to let go (0: not at all). The lock file then holds this process's PID.
  /// @throws InputError naming the folder and the holder's PID when it is held beyond the wait;
  ///         IoError when the lock file cannot be opened
  explicit FolderLock(const std::filesystem::path& folder, double wait_seconds = 0);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace binpick::io

#pragma once
/// @file
/// Crash-safe output: write to a temporary sibling, then rename over the target.

#include <filesystem>
#include <functional>

namespace binpick::io {

/// Errors: IoError when the file system fails (the rename, a folder to create), InputError
/// when the target's folder does not exist.

/// Creates `folder` and its parents where missing.
void create_folder(const std::filesystem::path& folder);

/// Calls `write(tmp)` with a temporary path in the target's folder, then renames it to
/// `target`. If `write` throws, the temporary is removed and `target` is left untouched.
void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path& tmp)>& write);

/// A fresh, unique temporary path beside `target` (same folder, so rename is atomic):
/// `.NAME.tmp-PID-N`. Removes the ones processes that no longer run left there (killed while
/// they wrote).
std::filesystem::path temporary_sibling(const std::filesystem::path& target);

/// Moves the folder `folder` (a temporary sibling, complete) to `target` atomically: an old
/// `target` is swapped out in one step (renameat2 RENAME_EXCHANGE), then removed, so that a
/// process killed at any point leaves the old folder or the new one at `target`.
void replace_folder(const std::filesystem::path& folder, const std::filesystem::path& target);

}  // namespace binpick::io

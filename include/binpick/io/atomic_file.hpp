#pragma once
/// @file
/// Crash-safe output: write to a temporary sibling, then rename over the target.

#include <filesystem>
#include <functional>

namespace binpick::io {

/// Calls `write(tmp)` with a temporary path in the target's folder, then renames it to
/// `target`. If `write` throws, the temporary is removed and `target` is left untouched.
void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path& tmp)>& write);

/// A fresh, unique temporary path beside `target` (same folder, so rename is atomic).
std::filesystem::path temporary_sibling(const std::filesystem::path& target);

}  // namespace binpick::io

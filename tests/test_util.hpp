#pragma once
// Small helpers shared by the test suites.
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <system_error>

namespace binpick::test {

/// A fresh temporary folder, removed with its contents on destruction.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() / ("binpick-test-" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// The seed of a test that draws a part nobody tuned for. BINPICK_TEST_SEED=N repeats a draw,
/// BINPICK_TEST_SEED=fresh draws a new one; unset, the suite's fixed seed, so that a commit's
/// verdict does not change from one run to the next (fresh draws are measured by
/// scripts/fresh-draws.sh, whose pass rates are in CONTRIBUTING.md).
inline std::uint64_t draw_seed() {
  constexpr std::uint64_t kSuiteSeed = 20261225;
  const char* given = std::getenv("BINPICK_TEST_SEED");
  if (!given) return kSuiteSeed;
  if (std::string(given) == "fresh") return std::random_device{}();
  char* end = nullptr;
  const std::uint64_t seed = std::strtoull(given, &end, 10);
  if (end == given || *end != '\0') throw std::invalid_argument("BINPICK_TEST_SEED: not a number or 'fresh': " + std::string(given));
  return seed;
}

}  // namespace binpick::test

#pragma once
// Fuzz targets: the readers take paths, so each input is written to a file in a folder of
// this process's own under the system temp folder (removed at exit).
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

namespace binpick::fuzz {

inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    const auto d = std::filesystem::temp_directory_path() / ("binpick-fuzz-" + std::to_string(getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(std::filesystem::temp_directory_path() / ("binpick-fuzz-" + std::to_string(getpid())), ec);
    });
    return d;
  }();
  return dir;
}

inline std::filesystem::path write_file(const std::string& name, const std::string& bytes) {
  const auto path = scratch_dir() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

inline std::string as_string(const std::uint8_t* data, std::size_t size) { return std::string(reinterpret_cast<const char*>(data), size); }

/// A versioned, checksummed binpick file (src/io/binary_io.hpp) around `payload`, so that the
/// fuzzer reaches the payload's parser instead of stopping at the checksum.
inline std::string checksummed(const char (&magic)[9], std::uint32_t version, const std::string& payload) {
  std::uint64_t sum = 0xcbf29ce484222325ull;
  for (unsigned char c : payload) sum = (sum ^ c) * 0x100000001b3ull;
  const std::uint64_t size = payload.size();
  std::string out(magic, 8);
  out.append(reinterpret_cast<const char*>(&version), sizeof(version));
  out.append(reinterpret_cast<const char*>(&size), sizeof(size));
  out.append(reinterpret_cast<const char*>(&sum), sizeof(sum));
  return out + payload;
}

}  // namespace binpick::fuzz

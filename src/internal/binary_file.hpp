#pragma once
// Internal: versioned, checksummed binary files. Layout: 8-byte magic, uint32 version,
// uint64 payload size, uint64 FNV-1a checksum of the payload, payload. Little-endian
// (every machine binpick targets); the reader bounds-checks every read.
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <type_traits>

#include "binpick/error.hpp"
#include "binpick/io/atomic_file.hpp"
#include "binpick/io/input_limits.hpp"

namespace binpick::internal {

inline std::uint64_t fnv1a(const std::string& bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : bytes) h = (h ^ c) * 0x100000001b3ull;
  return h;
}

class BinaryWriter {
 public:
  template <typename T>
  void put(const T& value) {
    static_assert(std::is_standard_layout_v<T>, "plain data only (Eigen fixed-size types are)");
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  template <typename T>
  void put_array(const T* values, std::size_t n) {
    static_assert(std::is_standard_layout_v<T>, "plain data only (Eigen fixed-size types are)");
    put<std::uint64_t>(n);
    bytes_.append(reinterpret_cast<const char*>(values), n * sizeof(T));
  }

  /// Writes magic, version, size, checksum and the payload to `path`, atomically.
  void save(const std::filesystem::path& path, const char (&magic)[9], std::uint32_t version) const {
    io::write_atomically(path, [&](const std::filesystem::path& tmp) {
      std::ofstream out(tmp, std::ios::binary);
      out.write(magic, 8);
      const std::uint64_t size = bytes_.size(), sum = fnv1a(bytes_);
      out.write(reinterpret_cast<const char*>(&version), sizeof(version));
      out.write(reinterpret_cast<const char*>(&size), sizeof(size));
      out.write(reinterpret_cast<const char*>(&sum), sizeof(sum));
      out.write(bytes_.data(), static_cast<std::streamsize>(bytes_.size()));
      out.close();
      if (!out) throw IoError(path.string(), "write failed");
    });
  }

 private:
  std::string bytes_;
};

class BinaryReader {
 public:
  /// Opens and verifies a file written by BinaryWriter::save with this magic and version.
  BinaryReader(const std::filesystem::path& path, const char (&magic)[9], std::uint32_t version, const char* what)
      : source_(path.string()) {
    if (!std::filesystem::is_regular_file(path)) throw InputError(source_, "", std::string(what) + " not found");
    io::check_file_size(path);
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(source_, "cannot be read");
    char head[8] = {};
    std::uint32_t file_version = 0;
    std::uint64_t size = 0, sum = 0;
    in.read(head, 8);
    if (!in || std::memcmp(head, magic, 8) != 0) throw InputError(source_, "", std::string("not a ") + what);
    in.read(reinterpret_cast<char*>(&file_version), sizeof(file_version));
    in.read(reinterpret_cast<char*>(&size), sizeof(size));
    in.read(reinterpret_cast<char*>(&sum), sizeof(sum));
    if (!in) throw InputError(source_, "", std::string("truncated ") + what);
    if (file_version != version)
      throw InputError(source_, "version", "is " + std::to_string(file_version) + ", this binpick reads " +
                                               std::to_string(version) + " (rebuild the file)");
    const auto available = std::filesystem::file_size(path) - 28;
    if (size != available) throw InputError(source_, "", std::string("corrupt ") + what + " (size mismatch)");
    bytes_.resize(size);
    in.read(bytes_.data(), static_cast<std::streamsize>(size));
    if (!in || fnv1a(bytes_) != sum) throw InputError(source_, "", std::string("corrupt ") + what + " (checksum mismatch)");
  }

  template <typename T>
  T get(const char* field) {
    static_assert(std::is_standard_layout_v<T>, "plain data only (Eigen fixed-size types are)");
    T value;
    take(&value, sizeof(T), field);
    return value;
  }

  /// An array written by put_array; `max` bounds its length.
  template <typename T>
  std::vector<T> get_array(const char* field, std::uint64_t max) {
    const auto n = get<std::uint64_t>(field);
    if (n > max || n * sizeof(T) > bytes_.size() - offset_)
      throw InputError(source_, field, "length " + std::to_string(n) + " is out of range");
    std::vector<T> values(n);
    take(values.data(), n * sizeof(T), field);
    return values;
  }

  bool done() const { return offset_ == bytes_.size(); }
  const std::string& source() const { return source_; }

 private:
  void take(void* out, std::size_t n, const char* field) {
    if (n > bytes_.size() - offset_) throw InputError(source_, field, "truncated");
    if (n == 0) return;  // an empty array's data() may be null, which memcpy must not get
    std::memcpy(out, bytes_.data() + offset_, n);
    offset_ += n;
  }

  std::string source_;
  std::string bytes_;
  std::size_t offset_ = 0;
};

}  // namespace binpick::internal

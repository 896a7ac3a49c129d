#include "lzf.hpp"

#include <algorithm>
#include <cstring>
#include <vector>

namespace binpick::io::detail {
namespace {

constexpr std::size_t kMaxLiterals = 32;
constexpr std::size_t kMaxDistance = 8192;
constexpr std::size_t kMinMatch = 3, kMaxMatch = 264;  // (7 + 255) + 2
constexpr int kHashBits = 14;

std::uint32_t hash3(const unsigned char* p) {
  const std::uint32_t v = p[0] | (p[1] << 8) | (p[2] << 16);
  return (v * 2654435761u) >> (32 - kHashBits);
}

}  // namespace

std::string lzf_compress(const std::string& data) {
  const auto* in = reinterpret_cast<const unsigned char*>(data.data());
  const std::size_t n = data.size();
  std::string out;
  out.reserve(n + n / kMaxLiterals + 1);
  std::size_t literal_start = 0;
  const auto flush_literals = [&](std::size_t end) {
    while (literal_start < end) {
      const std::size_t run = std::min(kMaxLiterals, end - literal_start);
      out.push_back(static_cast<char>(run - 1));
      out.append(reinterpret_cast<const char*>(in + literal_start), run);
      literal_start += run;
    }
  };
  // Greedy: the last position each 3-byte hash was seen at is the one candidate tried.
  std::vector<std::size_t> last(std::size_t{1} << kHashBits, SIZE_MAX);
  std::size_t i = 0;
  while (i + kMinMatch <= n) {
    const std::uint32_t h = hash3(in + i);
    const std::size_t candidate = last[h];
    last[h] = i;
    if (candidate != SIZE_MAX && i - candidate <= kMaxDistance && std::memcmp(in + candidate, in + i, kMinMatch) == 0) {
      std::size_t length = kMinMatch;
      const std::size_t max_length = std::min(kMaxMatch, n - i);
      while (length < max_length && in[candidate + length] == in[i + length]) ++length;
      flush_literals(i);
      const std::size_t distance = i - candidate - 1, code = length - 2;
      if (code < 7) {
        out.push_back(static_cast<char>((code << 5) | (distance >> 8)));
      } else {
        out.push_back(static_cast<char>((7 << 5) | (distance >> 8)));
        out.push_back(static_cast<char>(code - 7));
      }
      out.push_back(static_cast<char>(distance & 0xff));
      // The positions inside the match are entered too, so that runs find their repeats.
      for (std::size_t j = i + 1; j < i + length && j + kMinMatch <= n; ++j) last[hash3(in + j)] = j;
      i += length;
      literal_start = i;
    } else {
      ++i;
    }
  }
  flush_literals(n);
  return out;
}

std::optional<std::string> lzf_decompress(const char* block, std::size_t block_size, std::size_t size) {
  const auto* in = reinterpret_cast<const unsigned char*>(block);
  std::string out(size, '\0');
  std::size_t ip = 0, op = 0;
  while (ip < block_size) {
    const std::size_t ctrl = in[ip++];
    if (ctrl < kMaxLiterals) {
      const std::size_t run = ctrl + 1;
      if (run > block_size - ip || run > size - op) return std::nullopt;
      std::memcpy(&out[op], in + ip, run);
      ip += run, op += run;
    } else {
      std::size_t length = ctrl >> 5;
      if (length == 7) {
        if (ip >= block_size) return std::nullopt;
        length += in[ip++];
      }
      length += 2;
      if (ip >= block_size) return std::nullopt;
      const std::size_t distance = ((ctrl & 31) << 8 | in[ip++]) + 1;
      if (distance > op || length > size - op) return std::nullopt;
      if (distance >= length) {
        std::memcpy(&out[op], &out[op - distance], length);
      } else {  // the reference overlaps what it writes: a repeating pattern
        for (std::size_t k = 0; k < length; ++k) out[op + k] = out[op + k - distance];
      }
      op += length;
    }
  }
  if (op != size) return std::nullopt;
  return out;
}

}  // namespace binpick::io::detail

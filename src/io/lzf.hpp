#pragma once
// Internal: the LZF block format that PCD's binary_compressed data uses (Marc Lehmann's
// liblzf; PCL reads and writes it). A block is a sequence of runs: a control byte below 32
// starts ctrl+1 literal bytes; any other is a back reference of length (ctrl >> 5) + 2
// (7 means: plus the next byte) at distance ((ctrl & 31) << 8 | next byte) + 1.
#include <cstdint>
#include <optional>
#include <string>

namespace binpick::io::detail {

/// `data` compressed; always succeeds (incompressible data grows by 1/32 at most).
std::string lzf_compress(const std::string& data);

/// The block decoded, when it decodes to exactly `size` bytes; nullopt when it is malformed
/// (a run past its end, a reference before the start) or decodes to another size.
std::optional<std::string> lzf_decompress(const char* block, std::size_t block_size, std::size_t size);

}  // namespace binpick::io::detail

#include "write_png.hpp"

#include <cstdint>
#include <fstream>
#include <stdexcept>
#include <string>

#include <zlib.h>

#include "binpick/error.hpp"
#include "binpick/io/atomic_file.hpp"

namespace binpick::pipeline::detail {
namespace {

void put_u32(std::string& out, std::uint32_t v) {  // PNG is big-endian
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<char>((v >> shift) & 0xff));
}

// A chunk: length, type, data, CRC-32 of type and data.
void put_chunk(std::string& out, const char* type, const std::string& data) {
  put_u32(out, static_cast<std::uint32_t>(data.size()));
  const std::string body = std::string(type, 4) + data;
  out += body;
  put_u32(out, static_cast<std::uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size()))));
}

}  // namespace

void write_png(const cv::Mat& image, const std::filesystem::path& path) {
  if (image.type() != CV_8UC3 || image.empty()) throw std::invalid_argument("write_png: an 8-bit BGR image");
  // Each row: filter type 0 (none), then R G B per pixel.
  std::string rows;
  rows.reserve(static_cast<std::size_t>(image.rows) * (1 + 3 * static_cast<std::size_t>(image.cols)));
  for (int r = 0; r < image.rows; ++r) {
    rows.push_back('\0');
    const auto* row = image.ptr<cv::Vec3b>(r);
    for (int c = 0; c < image.cols; ++c) rows += {static_cast<char>(row[c][2]), static_cast<char>(row[c][1]), static_cast<char>(row[c][0])};
  }
  uLongf deflated_size = compressBound(static_cast<uLong>(rows.size()));
  std::string deflated(deflated_size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(deflated.data()), &deflated_size, reinterpret_cast<const Bytef*>(rows.data()),
                static_cast<uLong>(rows.size()), Z_DEFAULT_COMPRESSION) != Z_OK)
    throw Error(path.string() + ": PNG encoding failed");
  deflated.resize(deflated_size);

  std::string png = "\x89PNG\r\n\x1a\n";
  std::string header;
  put_u32(header, static_cast<std::uint32_t>(image.cols));
  put_u32(header, static_cast<std::uint32_t>(image.rows));
  header += {8, 2, 0, 0, 0};  // 8 bits, truecolour, deflate, adaptive filtering, no interlace
  put_chunk(png, "IHDR", header);
  put_chunk(png, "IDAT", deflated);
  put_chunk(png, "IEND", "");
  io::write_atomically(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out.write(png.data(), static_cast<std::streamsize>(png.size()));
    out.close();
    if (!out) throw IoError(path.string(), "write failed");
  });
}

}  // namespace binpick::pipeline::detail

#pragma once
// Internal: an OpenCV image written as PNG, atomically (temporary file, then rename).
#include <filesystem>
#include <fstream>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "binpick/error.hpp"
#include "binpick/io/atomic_file.hpp"

namespace binpick::pipeline::detail {

inline void write_png(const cv::Mat& image, const std::filesystem::path& path) {
  io::write_atomically(path, [&](const std::filesystem::path& tmp) {
    std::vector<unsigned char> png;
    if (!cv::imencode(".png", image, png)) throw Error(path.string() + ": PNG encoding failed");
    std::ofstream out(tmp, std::ios::binary);
    out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
    out.close();
    if (!out) throw IoError(path.string(), "write failed");
  });
}

}  // namespace binpick::pipeline::detail

#pragma once
// Internal: an 8-bit BGR OpenCV image written as PNG (RGB, zlib-deflated rows), atomically.
// binpick's own encoder: OpenCV's imgcodecs would load some 130 libraries (GDAL among them)
// into every process that draws a picture.
#include <filesystem>

#include <opencv2/core/mat.hpp>

namespace binpick::pipeline::detail {

/// @throws IoError when the file cannot be written
void write_png(const cv::Mat& image_bgr8, const std::filesystem::path& path);

}  // namespace binpick::pipeline::detail

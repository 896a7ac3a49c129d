#include "binpick/io/pcd_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "binpick/error.hpp"
#include "pcd_format.hpp"

namespace binpick::io {
namespace {

detail::PcdHeader header_of(std::initializer_list<detail::PcdField> fields, std::uint64_t width, std::uint64_t height) {
  detail::PcdHeader header;
  header.fields = fields;
  header.width = width;
  header.height = height;
  header.encoding = detail::PcdEncoding::kBinaryCompressed;
  return header;
}

// The file, with its fields `names` required and the cloud not empty.
detail::PcdFile read_with(const std::filesystem::path& path, std::initializer_list<const char*> names,
                          const InputLimits& limits, std::vector<int>& fields) {
  auto file = detail::PcdFile::read(path, limits);
  for (const char* name : names) {
    fields.push_back(file.field_index(name));
    if (fields.back() < 0) throw InputError(path.string(), name, "field missing from the PCD");
  }
  if (file.header().points() == 0) throw InputError(path.string(), "POINTS", "the cloud is empty");
  return file;
}

}  // namespace

void save_capture(const CapturedCloud& capture, const std::filesystem::path& path) {
  const auto& points = capture.points;
  if (points.empty()) throw InputError(path.string(), "points", "an empty cloud is not saved");
  const bool shaped = std::uint64_t{capture.width} * capture.height == points.size();
  auto header = header_of({{"x"}, {"y"}, {"z"}}, shaped ? capture.width : points.size(), shaped ? capture.height : 1);
  const Eigen::Quaterniond q(capture.T_world_camera.linear());
  const Vec3 t = capture.T_world_camera.translation();
  header.viewpoint = {t.x(), t.y(), t.z(), q.w(), q.x(), q.y(), q.z()};
  std::string columns(points.size() * 3 * sizeof(float), '\0');
  float* values = reinterpret_cast<float*>(columns.data());
  for (std::size_t i = 0, n = points.size(); i < n; ++i)
    for (int k = 0; k < 3; ++k) values[static_cast<std::size_t>(k) * n + i] = points[i][k];
  detail::write_pcd_compressed(path, header, columns);
}

CapturedCloud load_capture(const std::filesystem::path& path, const InputLimits& limits) {
  const std::string source = path.string();
  std::vector<int> xyz;
  const auto file = read_with(path, {"x", "y", "z"}, limits, xyz);
  const auto& header = file.header();
  CapturedCloud capture;
  capture.points.resize(header.points());
  capture.width = static_cast<std::uint32_t>(header.width);
  capture.height = static_cast<std::uint32_t>(header.height);
  static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "Eigen::Vector3f: x, y, z");
  for (int k = 0; k < 3; ++k) file.column(xyz[static_cast<std::size_t>(k)], capture.points.data()->data() + k, 3);
  // An empty or all-NaN cloud is a valid capture (nothing seen): recognition finds nothing.
  for (const auto& p : capture.points)
    if (std::isinf(p.x()) || std::isinf(p.y()) || std::isinf(p.z()))
      throw InputError(source, "x/y/z", "holds an infinite coordinate");
  const auto& v = header.viewpoint;
  const Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
  if (!std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); }) || std::abs(q.norm() - 1.0) > 1e-3)
    throw InputError(source, "VIEWPOINT", "is not a rigid transform (translation, unit quaternion)");
  capture.T_world_camera = Pose::Identity();
  capture.T_world_camera.translation() = Vec3(v[0], v[1], v[2]);
  capture.T_world_camera.linear() = q.normalized().toRotationMatrix();
  return capture;
}

void save_labels(const std::vector<int>& ids, int width, int height, const std::filesystem::path& path) {
  if (width <= 0 || height <= 0 || ids.size() != static_cast<std::size_t>(width) * height)
    throw InputError(path.string(), "labels", "size does not match width x height");
  const auto header = header_of({{"label", 4, 'U'}}, static_cast<std::uint64_t>(width), static_cast<std::uint64_t>(height));
  std::string columns(ids.size() * sizeof(std::uint32_t), '\0');
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const auto label = static_cast<std::uint32_t>(ids[i]);  // two's complement
    std::memcpy(&columns[i * sizeof(label)], &label, sizeof(label));
  }
  detail::write_pcd_compressed(path, header, columns);
}

std::vector<int> load_labels(const std::filesystem::path& path, int* width, int* height, const InputLimits& limits) {
  std::vector<int> field;
  const auto file = read_with(path, {"label"}, limits, field);
  std::vector<double> labels(file.header().points());
  file.column(field[0], labels.data());
  std::vector<int> ids(labels.size());
  for (std::size_t i = 0; i < ids.size(); ++i) {
    // uint32 as PCL stores labels (binpick's negative ids in two's complement), or int32.
    if (!(labels[i] >= -2147483648.0 && labels[i] < 4294967296.0) || labels[i] != std::floor(labels[i]))
      throw InputError(path.string(), "label", "point " + std::to_string(i) + " holds " + std::to_string(labels[i]) + ", not a 32-bit label");
    ids[i] = static_cast<int>(static_cast<std::uint32_t>(static_cast<std::int64_t>(labels[i])));
  }
  if (width) *width = static_cast<int>(file.header().width);
  if (height) *height = static_cast<int>(file.header().height);
  return ids;
}

}  // namespace binpick::io

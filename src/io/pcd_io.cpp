#include "binpick/io/pcd_io.hpp"

#include <cmath>

#include <pcl/io/pcd_io.h>

#include "binpick/error.hpp"
#include "binpick/io/atomic_file.hpp"

namespace binpick::io {
namespace {

bool has_field(const pcl::PCLPointCloud2& header, const std::string& name) {
  for (const auto& f : header.fields)
    if (f.name == name) return true;
  return false;
}

// Reads the header, checking the file exists, parses and holds the fields we need.
pcl::PCLPointCloud2 read_header(const std::filesystem::path& path, const std::vector<std::string>& fields,
                                Eigen::Vector4f& origin, Eigen::Quaternionf& orientation) {
  const std::string source = path.string();
  if (!std::filesystem::is_regular_file(path)) throw InputError(source, "", "PCD file not found");
  pcl::PCDReader reader;
  pcl::PCLPointCloud2 header;
  int version = 0, type = 0;
  unsigned data_index = 0;
  int status = -1;
  try {
    status = reader.readHeader(source, header, origin, orientation, version, type, data_index);
  } catch (const std::exception& e) {  // PCL's parser throws on some malformed headers
    throw InputError(source, "", std::string("malformed PCD header: ") + e.what());
  }
  if (status != 0) throw InputError(source, "", "malformed PCD header");
  if (header.fields.empty()) throw InputError(source, "", "not a PCD file (no FIELDS in its header)");
  for (const auto& f : fields)
    if (!has_field(header, f)) throw InputError(source, f, "field missing from the PCD");
  if (static_cast<std::uint64_t>(header.width) * header.height == 0) throw InputError(source, "POINTS", "the cloud is empty");
  return header;
}

template <typename CloudT>
void read_data(const std::filesystem::path& path, CloudT& cloud) {
  int status = -1;
  try {
    status = pcl::PCDReader().read(path.string(), cloud);
  } catch (const std::exception& e) {
    throw InputError(path.string(), "", std::string("malformed PCD data: ") + e.what());
  }
  if (status != 0) throw InputError(path.string(), "", "malformed PCD data");
}

}  // namespace

void save_capture(const CapturedCloud& capture, const std::filesystem::path& path) {
  Cloud cloud = capture.cloud;
  cloud.sensor_origin_ = Eigen::Vector4f(0, 0, 0, 0);
  cloud.sensor_origin_.head<3>() = capture.T_world_camera.translation().cast<float>();
  cloud.sensor_orientation_ = Eigen::Quaternionf(capture.T_world_camera.linear().cast<float>());
  write_atomically(path, [&](const std::filesystem::path& tmp) {
    if (pcl::PCDWriter().writeBinaryCompressed(tmp.string(), cloud) != 0)
      throw InputError(path.string(), "", "cannot write PCD");
  });
}

CapturedCloud load_capture(const std::filesystem::path& path) {
  const std::string source = path.string();
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  read_header(path, {"x", "y", "z"}, origin, orientation);
  CapturedCloud capture;
  read_data(path, capture.cloud);
  // An empty or all-NaN cloud is a valid capture (nothing seen): recognition finds nothing.
  for (const auto& p : capture.cloud)
    if (std::isinf(p.x) || std::isinf(p.y) || std::isinf(p.z))
      throw InputError(source, "x/y/z", "holds an infinite coordinate");
  if (!origin.head<3>().allFinite() || !orientation.coeffs().allFinite() ||
      std::abs(orientation.norm() - 1.0f) > 1e-3f)
    throw InputError(source, "VIEWPOINT", "is not a rigid transform (translation, unit quaternion)");
  capture.T_world_camera = Pose::Identity();
  capture.T_world_camera.translation() = origin.head<3>().cast<double>();
  capture.T_world_camera.linear() = orientation.normalized().toRotationMatrix().cast<double>();
  return capture;
}

void save_labels(const std::vector<int>& ids, int width, int height, const std::filesystem::path& path) {
  if (width <= 0 || height <= 0 || ids.size() != static_cast<std::size_t>(width) * height)
    throw InputError(path.string(), "labels", "size does not match width x height");
  pcl::PointCloud<pcl::Label> labels(static_cast<std::uint32_t>(width), static_cast<std::uint32_t>(height));
  for (std::size_t i = 0; i < ids.size(); ++i) labels[i].label = static_cast<std::uint32_t>(ids[i]);
  write_atomically(path, [&](const std::filesystem::path& tmp) {
    if (pcl::PCDWriter().writeBinaryCompressed(tmp.string(), labels) != 0)
      throw InputError(path.string(), "", "cannot write PCD");
  });
}

std::vector<int> load_labels(const std::filesystem::path& path, int* width, int* height) {
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  read_header(path, {"label"}, origin, orientation);
  pcl::PointCloud<pcl::Label> labels;
  read_data(path, labels);
  std::vector<int> ids(labels.size());
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = static_cast<int>(labels[i].label);
  if (width) *width = static_cast<int>(labels.width);
  if (height) *height = static_cast<int>(labels.height);
  return ids;
}

}  // namespace binpick::io

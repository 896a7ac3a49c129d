#include "binpick/io/pcd_io.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <pcl/common/io.h>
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

// A header number as a stream reads it (leading digits); a sign or more than 18 digits counts
// as too large, so that the limits refuse it.
std::uint64_t to_count(const std::string& token) {
  const auto digits = token.find_first_not_of("0123456789");
  if (digits == 0 && !token.empty() && (token[0] == '-' || token[0] == '+')) return ~std::uint64_t{0};
  const std::string number = token.substr(0, digits);
  if (number.empty()) return 0;
  return number.size() > 18 ? ~std::uint64_t{0} : std::stoull(number);
}

// PCL's header keywords, matched as it does: by prefix.
bool is_keyword(const std::string& key, const char* word) { return key.rfind(word, 0) == 0; }

std::uint64_t saturating_product(std::uint64_t a, std::uint64_t b) {
  const std::uint64_t max = ~std::uint64_t{0};
  return a != 0 && b > max / a ? max : a * b;
}

// Bytes per point: the sizes times the counts (none: 1 each; as many as the sizes, else PCL
// refuses the header), saturating.
std::uint64_t point_size(const std::vector<std::uint64_t>& sizes, const std::vector<std::uint64_t>& counts) {
  std::uint64_t total = 0;
  for (std::size_t i = 0; i < sizes.size(); ++i)
    total = std::min(total + saturating_product(sizes[i], i < counts.size() ? counts[i] : 1), ~std::uint64_t{0} / 2);
  return total;
}

// PCL allocates what a header (and a compressed file's size fields) claims before it reads
// the data, so we check the claim against the file and the limits first: the points, the
// decoded bytes, and that the data the header promises is there (binary: every byte;
// binary_compressed: the compressed block, which LZF expands at most 88-fold (a 3-byte back
// reference copies 264 bytes); ascii: at least 2 characters per value).
void check_pcd_layout(const std::filesystem::path& path, const InputLimits& limits) {
  const std::string source = path.string();
  check_file_size(path, limits);
  const std::uint64_t file_bytes = std::filesystem::file_size(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(source, "cannot be read");
  std::uint64_t points = 0, width = 0, height = 1, fields = 0, point_step = 0, allocated_step = 0;
  bool has_points = false;
  std::vector<std::uint64_t> sizes, counts;
  std::string line, data;
  // As PCL's reader: header lines (keywords by prefix, '#' comments, empty lines) until the
  // first other line; the last DATA line before it says where the data starts (none: ASCII,
  // which PCL reads all the same). PCL sizes its buffer at every POINTS line, from the point
  // size the lines before gave (FIELDS: 4 bytes a field, then SIZE, then COUNT).
  std::uint64_t data_offset = 0;
  while (std::getline(in, line)) {
    if (data.empty() && in.tellg() > 65536) throw InputError(source, "DATA", "no DATA line in the first 64 KiB (not a PCD header)");
    std::istringstream tokens(line);
    std::string key, token;
    tokens >> key;
    if (key.empty() || key[0] == '#') continue;
    std::vector<std::uint64_t> numbers;
    std::vector<std::string> words;
    while (tokens >> token) words.push_back(token), numbers.push_back(to_count(token));
    if (is_keyword(key, "FIELDS") || is_keyword(key, "COLUMNS")) fields = words.size(), point_step = 4 * fields;
    else if (is_keyword(key, "SIZE")) sizes = numbers, point_step = point_size(sizes, {});
    else if (is_keyword(key, "COUNT")) counts = numbers, point_step = point_size(sizes, counts);
    else if (is_keyword(key, "WIDTH")) width = numbers.empty() ? 0 : numbers[0];
    else if (is_keyword(key, "HEIGHT")) height = numbers.empty() ? 0 : numbers[0];
    else if (is_keyword(key, "POINTS")) {
      points = numbers.empty() ? 0 : numbers[0], has_points = true, allocated_step = point_step;
      check_count(path, "POINTS", points, "points", limits.max_points, "max_points");
      check_count(path, "POINTS", saturating_product(points, point_step), "bytes of point data", limits.max_file_bytes, "max_file_bytes");
    }
    else if (is_keyword(key, "DATA")) data = words.empty() ? "ascii" : words[0], data_offset = static_cast<std::uint64_t>(in.tellg());
    else if (!is_keyword(key, "VERSION") && !is_keyword(key, "TYPE") && !is_keyword(key, "VIEWPOINT"))
      break;
  }
  // PCL writes the points with the final point size into the buffer it sized at POINTS.
  if (has_points && allocated_step != point_step)
    throw InputError(source, "POINTS", "comes before a FIELDS, SIZE or COUNT line that changes the point size");
  // PCL's reading of the type: by prefix, anything else is ascii.
  data = data.rfind("binary_compressed", 0) == 0 ? "binary_compressed" : data.rfind("binary", 0) == 0 ? "binary" : "ascii";
  if (counts.empty()) counts.assign(sizes.size(), 1);
  std::uint64_t values = sizes.empty() ? fields : 0;  // without SIZE, PCL takes one float per field
  for (std::size_t i = 0; i < sizes.size() && i < counts.size(); ++i) {
    if (sizes[i] > 8 || counts[i] > (std::uint64_t{1} << 20)) throw InputError(source, "SIZE/COUNT", "out of range");
    values += counts[i];
  }
  if (!has_points) points = saturating_product(width, height);
  check_count(path, "POINTS", points, "points", limits.max_points, "max_points");
  const std::uint64_t decoded = saturating_product(points, point_step);
  check_count(path, "POINTS", decoded, "bytes of point data", limits.max_file_bytes, "max_file_bytes");
  const std::uint64_t remaining = file_bytes > data_offset ? file_bytes - data_offset : 0;
  const auto short_data = [&](const std::string& what) {
    throw InputError(source, "DATA", "the header claims " + std::to_string(points) + " points, " + what);
  };
  if (data == "binary" && decoded > remaining)
    short_data(std::to_string(decoded) + " bytes, the file holds " + std::to_string(remaining));
  if (data == "binary_compressed") {
    std::uint32_t sizes_field[2] = {0, 0};  // compressed, uncompressed
    in.clear();
    in.seekg(static_cast<std::streamoff>(data_offset));
    if (remaining < 8 || !in.read(reinterpret_cast<char*>(sizes_field), sizeof(sizes_field)))
      short_data("the compressed block is missing");
    if (sizes_field[0] > remaining - 8) short_data("its compressed block is larger than the file");
    if (sizes_field[1] != decoded) short_data("its compressed block decodes to " + std::to_string(sizes_field[1]) + " bytes");
    if (decoded > 88 * std::uint64_t{sizes_field[0]}) short_data("more than its compressed block can hold");
  }
  if (data == "ascii" && saturating_product(points, 2 * values) > remaining + 1) short_data("the file holds fewer values");
}

// Reads the header, checking the file exists, parses and holds the fields we need.
pcl::PCLPointCloud2 read_header(const std::filesystem::path& path, const std::vector<std::string>& fields,
                                Eigen::Vector4f& origin, Eigen::Quaternionf& orientation, const InputLimits& limits) {
  const std::string source = path.string();
  if (!std::filesystem::is_regular_file(path)) throw InputError(source, "", "PCD file not found");
  check_pcd_layout(path, limits);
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
  // PCL copies each field by its type's size from its offset, trusting both to lie inside the
  // point; SIZE, TYPE and COUNT may say otherwise (a SIZE it cannot parse reads as 0).
  for (const auto& f : header.fields) {
    const std::uint64_t size = pcl::getFieldSize(f.datatype);
    if (size == 0 || std::uint64_t{f.offset} + size * f.count > header.point_step)
      throw InputError(source, "SIZE", "field '" + f.name + "' does not fit the point: its SIZE, TYPE and COUNT disagree");
  }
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
      throw IoError(path.string(), "cannot write PCD");
  });
}

CapturedCloud load_capture(const std::filesystem::path& path, const InputLimits& limits) {
  const std::string source = path.string();
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  read_header(path, {"x", "y", "z"}, origin, orientation, limits);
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
      throw IoError(path.string(), "cannot write PCD");
  });
}

std::vector<int> load_labels(const std::filesystem::path& path, int* width, int* height, const InputLimits& limits) {
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  read_header(path, {"label"}, origin, orientation, limits);
  pcl::PointCloud<pcl::Label> labels;
  read_data(path, labels);
  std::vector<int> ids(labels.size());
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = static_cast<int>(labels[i].label);
  if (width) *width = static_cast<int>(labels.width);
  if (height) *height = static_cast<int>(labels.height);
  return ids;
}

}  // namespace binpick::io

#include "pcd_format.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <type_traits>

#include "binpick/error.hpp"
#include "binpick/io/atomic_file.hpp"
#include "lzf.hpp"

namespace binpick::io::detail {
namespace {

constexpr std::uint64_t kMaxValuesPerField = std::uint64_t{1} << 20;
constexpr std::size_t kMaxHeaderBytes = 65536;

std::uint64_t saturating_product(std::uint64_t a, std::uint64_t b) {
  const std::uint64_t max = std::numeric_limits<std::uint64_t>::max();
  return a != 0 && b > max / a ? max : a * b;
}

std::vector<std::string> split(const std::string& line) {
  std::istringstream tokens(line);
  std::vector<std::string> words;
  for (std::string word; tokens >> word;) words.push_back(word);
  return words;
}

class HeaderParser {
 public:
  explicit HeaderParser(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw InputError(source_, key, problem);
  }

  std::uint64_t count(const std::string& key, const std::string& word) const {
    if (word.empty() || word.size() > 18 || word.find_first_not_of("0123456789") != std::string::npos)
      fail(key, "'" + word + "' is not a count");
    return std::stoull(word);
  }

  double number(const std::string& key, const std::string& word) const {
    char* end = nullptr;
    errno = 0;
    const double value = std::strtod(word.c_str(), &end);
    if (word.empty() || *end != '\0' || errno == ERANGE) fail(key, "'" + word + "' is not a number");
    return value;
  }

  // One entry per field, the FIELDS line given first.
  void expect_entries(const std::string& key, const std::vector<std::string>& words, const PcdHeader& header) const {
    if (header.fields.empty()) fail(key, "comes before FIELDS");
    if (words.size() != header.fields.size())
      fail(key, "has " + std::to_string(words.size()) + " entries for " + std::to_string(header.fields.size()) + " FIELDS");
  }

 private:
  std::string source_;
};

void check_field_types(const HeaderParser& parser, const PcdHeader& header) {
  for (const auto& f : header.fields) {
    const bool valid = f.type == 'F' ? (f.size == 4 || f.size == 8)
                                     : (f.type == 'I' || f.type == 'U') && (f.size == 1 || f.size == 2 || f.size == 4 || f.size == 8);
    if (!valid) parser.fail("TYPE", "field '" + f.name + "': TYPE " + f.type + " with SIZE " + std::to_string(f.size) + " is not a PCD type");
    if (f.count == 0 || f.count > kMaxValuesPerField) parser.fail("COUNT", "field '" + f.name + "': out of range");
  }
}

// Reads the header lines up to and including DATA; returns the offset of the data.
std::size_t parse_header(const std::string& bytes, const HeaderParser& parser, PcdHeader& header) {
  bool has_size = false, has_type = false, has_width = false, has_data = false;
  std::uint64_t points = 0;
  bool has_points = false;
  std::size_t at = 0;
  while (!has_data) {
    if (at >= bytes.size() || at > kMaxHeaderBytes) parser.fail("DATA", "no DATA line ends the header (not a PCD file?)");
    std::size_t end = bytes.find('\n', at);
    if (end == std::string::npos) end = bytes.size();
    const auto words = split(bytes.substr(at, end - at));
    at = end + 1;
    if (words.empty() || words[0][0] == '#') continue;
    const std::string& key = words[0];
    const std::vector<std::string> values(words.begin() + 1, words.end());
    if (key == "VERSION") {
    } else if (key == "FIELDS") {
      if (values.empty()) parser.fail(key, "names no field");
      header.fields.assign(values.size(), PcdField{});
      for (std::size_t i = 0; i < values.size(); ++i) header.fields[i].name = values[i];
    } else if (key == "SIZE") {
      parser.expect_entries(key, values, header);
      for (std::size_t i = 0; i < values.size(); ++i) header.fields[i].size = parser.count(key, values[i]);
      has_size = true;
    } else if (key == "TYPE") {
      parser.expect_entries(key, values, header);
      for (std::size_t i = 0; i < values.size(); ++i) {
        if (values[i].size() != 1) parser.fail(key, "'" + values[i] + "' is not F, I or U");
        header.fields[i].type = values[i][0];
      }
      has_type = true;
    } else if (key == "COUNT") {
      parser.expect_entries(key, values, header);
      for (std::size_t i = 0; i < values.size(); ++i) header.fields[i].count = parser.count(key, values[i]);
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      if (values.size() != 1) parser.fail(key, "needs one count");
      const std::uint64_t n = parser.count(key, values[0]);
      if (key == "WIDTH") header.width = n, has_width = true;
      else if (key == "HEIGHT") header.height = n;
      else points = n, has_points = true;
    } else if (key == "VIEWPOINT") {
      if (values.size() != 7) parser.fail(key, "needs 7 numbers (tx ty tz qw qx qy qz)");
      for (std::size_t i = 0; i < 7; ++i) header.viewpoint[i] = parser.number(key, values[i]);
    } else if (key == "DATA") {
      if (values.size() != 1) parser.fail(key, "needs one of ascii, binary, binary_compressed");
      if (values[0] == "ascii") header.encoding = PcdEncoding::kAscii;
      else if (values[0] == "binary") header.encoding = PcdEncoding::kBinary;
      else if (values[0] == "binary_compressed") header.encoding = PcdEncoding::kBinaryCompressed;
      else parser.fail(key, "'" + values[0] + "' is not ascii, binary or binary_compressed");
      has_data = true;
    } else {
      parser.fail("", "not a PCD header: a line starts with '" + key.substr(0, 32) + "'");
    }
  }
  if (header.fields.empty()) parser.fail("", "not a PCD file (no FIELDS in its header)");
  if (!has_size) parser.fail("SIZE", "missing from the header");
  if (!has_type) parser.fail("TYPE", "missing from the header");
  if (!has_width) parser.fail("WIDTH", "missing from the header");
  check_field_types(parser, header);
  if (saturating_product(header.width, header.height) > std::numeric_limits<std::uint32_t>::max())
    parser.fail("WIDTH", "width x height is out of range");
  if (has_points && points != header.points())
    parser.fail("POINTS", std::to_string(points) + " is not WIDTH x HEIGHT = " + std::to_string(header.points()));
  return std::min(at, bytes.size());
}

// Writes one ASCII value into its binary slot.
bool parse_value(const char* word, char* end_of_word, const PcdField& f, char* slot) {
  char* end = nullptr;
  if (f.type == 'F' && f.size == 4) {
    const float v = std::strtof(word, &end);  // not through double: one rounding, as PCL's
    std::memcpy(slot, &v, 4);
    return end == end_of_word;
  }
  if (f.type == 'F') {
    const double v = std::strtod(word, &end);
    std::memcpy(slot, &v, 8);
    return end == end_of_word;
  }
  errno = 0;
  std::uint64_t bits = 0;
  if (f.type == 'I') bits = static_cast<std::uint64_t>(std::strtoll(word, &end, 10));
  else if (*word != '-') bits = std::strtoull(word, &end, 10);
  if (end != end_of_word || errno == ERANGE) return false;
  std::memcpy(slot, &bits, f.size);  // little-endian: the low bytes
  return true;
}

// The ascii data parsed into binary points (point after point, each field at its offset).
std::string parse_ascii(const char* data, std::size_t remaining, const PcdHeader& header, const std::vector<std::uint64_t>& point_offsets,
                        const HeaderParser& parser) {
  const std::uint64_t points = header.points(), step = header.point_step();
  const auto short_data = [&](const std::string& what) {
    parser.fail("DATA", "the header claims " + std::to_string(points) + " points, " + what);
  };
  std::string text(data, remaining);  // a copy that ends in '\0' for strtod
  std::uint64_t values = 0;
  for (const auto& f : header.fields) values += f.count;
  // At least 2 characters a value: checked before the data is allocated.
  if (saturating_product(points, 2 * values) > remaining + 1) short_data("the file holds fewer values");
  std::string parsed(saturating_product(points, step), '\0');
  char* cursor = text.data();
  const auto next_word = [&](char*& end) {
    while (*cursor == ' ' || *cursor == '\t' || *cursor == '\r' || *cursor == '\n') ++cursor;
    end = cursor;
    while (*end != '\0' && *end != ' ' && *end != '\t' && *end != '\r' && *end != '\n') ++end;
    return cursor != end;
  };
  for (std::uint64_t p = 0; p < points; ++p)
    for (std::size_t f = 0; f < header.fields.size(); ++f)
      for (std::uint64_t k = 0; k < header.fields[f].count; ++k) {
        char* end = nullptr;
        if (!next_word(end)) short_data("the file holds fewer values");
        const char saved = *end;
        *end = '\0';
        char* slot = &parsed[p * step + point_offsets[f] + k * header.fields[f].size];
        if (!parse_value(cursor, end, header.fields[f], slot))
          parser.fail("DATA", "point " + std::to_string(p) + ", field '" + header.fields[f].name + "': '" +
                                  std::string(cursor).substr(0, 32) + "' is not a value of its TYPE");
        *end = saved;
        cursor = end;
      }
  char* end = nullptr;
  if (next_word(end)) parser.fail("DATA", "holds more values than the header's " + std::to_string(points) + " points");
  return parsed;
}

}  // namespace

std::uint64_t PcdHeader::point_step() const {
  std::uint64_t step = 0;
  for (const auto& f : fields) step += f.size * f.count;
  return step;
}

PcdFile PcdFile::read(const std::filesystem::path& path, const InputLimits& limits) {
  const std::string source = path.string();
  if (!std::filesystem::is_regular_file(path)) throw InputError(source, "", "PCD file not found");
  check_file_size(path, limits);
  std::string bytes(std::filesystem::file_size(path), '\0');
  {
    std::ifstream in(path, std::ios::binary);
    if (!in || !in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()))) throw IoError(source, "cannot be read");
  }
  const HeaderParser parser(source);
  PcdFile file;
  PcdHeader& header = file.header_;
  const std::size_t data_offset = parse_header(bytes, parser, header);
  const std::uint64_t points = header.points(), step = header.point_step();
  check_count(path, "POINTS", points, "points", limits.max_points, "max_points");
  const std::uint64_t decoded = saturating_product(points, step);
  check_count(path, "POINTS", decoded, "bytes of point data", limits.max_file_bytes, "max_file_bytes");
  // Within a point (binary, ascii) and within the data (field after field).
  std::vector<std::uint64_t> point_offsets;
  std::uint64_t offset = 0;
  for (const auto& f : header.fields) {
    point_offsets.push_back(offset);
    file.column_starts_.push_back(offset * points);
    offset += f.size * f.count;
  }

  const char* data = bytes.data() + data_offset;
  const std::size_t remaining = bytes.size() - data_offset;
  const auto short_data = [&](const std::string& what) {
    parser.fail("DATA", "the header claims " + std::to_string(points) + " points, " + what);
  };
  // Point after point (binary, and ascii once parsed) to field after field.
  const auto transpose = [&](const char* points_data) {
    file.data_.resize(decoded);
    for (std::size_t f = 0; f < header.fields.size(); ++f) {
      const std::uint64_t width = header.fields[f].size * header.fields[f].count;
      char* column = &file.data_[file.column_starts_[f]];
      for (std::uint64_t p = 0; p < points; ++p) std::memcpy(column + p * width, points_data + p * step + point_offsets[f], width);
    }
  };
  switch (header.encoding) {
    case PcdEncoding::kBinary:
      if (decoded > remaining) short_data(std::to_string(decoded) + " bytes, the file holds " + std::to_string(remaining));
      transpose(data);
      break;
    case PcdEncoding::kBinaryCompressed: {
      std::uint32_t sizes[2] = {0, 0};  // compressed, uncompressed
      if (remaining < sizeof(sizes)) short_data("the compressed block is missing");
      std::memcpy(sizes, data, sizeof(sizes));
      if (sizes[0] > remaining - sizeof(sizes)) short_data("its compressed block is larger than the file");
      if (sizes[1] != decoded) short_data("its compressed block decodes to " + std::to_string(sizes[1]) + " bytes");
      auto columns = lzf_decompress(data + sizeof(sizes), sizes[0], decoded);
      if (!columns) parser.fail("DATA", "the compressed block is corrupt");
      file.data_ = std::move(*columns);
      break;
    }
    case PcdEncoding::kAscii:
      transpose(parse_ascii(data, remaining, header, point_offsets, parser).data());
      break;
  }
  return file;
}

int PcdFile::field_index(const std::string& name) const {
  for (std::size_t i = 0; i < header_.fields.size(); ++i)
    if (header_.fields[i].name == name) return static_cast<int>(i);
  return -1;
}

namespace {

// A double beyond float's range becomes an infinity of its sign (a plain cast is undefined).
template <typename Out, typename In>
Out narrow(In value) {
  if constexpr (std::is_same_v<Out, float> && std::is_same_v<In, double>) {
    constexpr float kInf = std::numeric_limits<float>::infinity();
    if (std::abs(value) > std::numeric_limits<float>::max()) return value > 0 ? kInf : -kInf;
  }
  return static_cast<Out>(value);
}

template <typename Out>
void convert_column(const PcdField& f, const char* values, std::uint64_t points, Out* out, std::size_t stride) {
  const auto convert = [&](auto type) {
    const std::size_t step = sizeof(type) * f.count;
    for (std::uint64_t p = 0; p < points; ++p) {
      std::memcpy(&type, values + p * step, sizeof(type));
      out[p * stride] = narrow<Out>(type);
    }
  };
  if (f.type == 'F') {
    if (f.size == 4) convert(float{});
    else convert(double{});
  } else if (f.type == 'I') {
    if (f.size == 1) convert(std::int8_t{});
    else if (f.size == 2) convert(std::int16_t{});
    else if (f.size == 4) convert(std::int32_t{});
    else convert(std::int64_t{});
  } else {
    if (f.size == 1) convert(std::uint8_t{});
    else if (f.size == 2) convert(std::uint16_t{});
    else if (f.size == 4) convert(std::uint32_t{});
    else convert(std::uint64_t{});
  }
}

}  // namespace

void PcdFile::column(int field, float* out, std::size_t stride) const {
  const auto i = static_cast<std::size_t>(field);
  convert_column(header_.fields[i], data_.data() + column_starts_[i], header_.points(), out, stride);
}

void PcdFile::column(int field, double* out, std::size_t stride) const {
  const auto i = static_cast<std::size_t>(field);
  convert_column(header_.fields[i], data_.data() + column_starts_[i], header_.points(), out, stride);
}

void write_pcd_compressed(const std::filesystem::path& path, const PcdHeader& header, const std::string& columns) {
  std::ostringstream text;
  text << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS";
  for (const auto& f : header.fields) text << ' ' << f.name;
  text << "\nSIZE";
  for (const auto& f : header.fields) text << ' ' << f.size;
  text << "\nTYPE";
  for (const auto& f : header.fields) text << ' ' << f.type;
  text << "\nCOUNT";
  for (const auto& f : header.fields) text << ' ' << f.count;
  text << "\nWIDTH " << header.width << "\nHEIGHT " << header.height << "\nVIEWPOINT";
  text << std::setprecision(std::numeric_limits<double>::max_digits10);
  for (const double v : header.viewpoint) text << ' ' << v;
  text << "\nPOINTS " << header.points() << "\nDATA binary_compressed\n";
  const std::string block = lzf_compress(columns);
  const std::uint32_t sizes[2] = {static_cast<std::uint32_t>(block.size()), static_cast<std::uint32_t>(columns.size())};
  write_atomically(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out << text.str();
    out.write(reinterpret_cast<const char*>(sizes), sizeof(sizes));
    out.write(block.data(), static_cast<std::streamsize>(block.size()));
    if (!out.flush()) throw IoError(path.string(), "cannot write PCD");
  });
}

}  // namespace binpick::io::detail

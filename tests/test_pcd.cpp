// PCD captures and labels: binpick's own reader and writer against PCL's (the reference), on
// the real scans and on every encoding PCL writes; round trips; every bad input.
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include "../src/io/lzf.hpp"
#include "binpick/error.hpp"
#include "binpick/io/pcd_io.hpp"
#include "test_paths.hpp"
#include "test_util.hpp"

namespace bio = binpick::io;
using binpick::Pose;
using binpick::Vec3;

namespace {

std::string read_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

Pose some_pose() {
  Pose T = Pose::Identity();
  T.rotate(Eigen::AngleAxisd(2.5, Vec3(0.3, -1, 0.2).normalized()));
  T.pretranslate(Vec3(0.1, -0.2, 0.9));
  return T;
}

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof(float)) == 0 || (std::isnan(a) && std::isnan(b)); }

// Our capture against PCL's reading of the same file: organization, every coordinate bit for
// bit (NaN as NaN), the viewpoint.
void expect_same_as_pcl(const std::filesystem::path& path) {
  SCOPED_TRACE(path.string());
  const auto ours = bio::load_capture(path);
  pcl::PointCloud<pcl::PointXYZ> theirs;
  ASSERT_EQ(pcl::io::loadPCDFile(path.string(), theirs), 0);
  ASSERT_EQ(ours.width, theirs.width);
  ASSERT_EQ(ours.height, theirs.height);
  ASSERT_EQ(ours.points.size(), theirs.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < theirs.size(); ++i)
    differing += !same_bits(ours.points[i].x(), theirs[i].x) || !same_bits(ours.points[i].y(), theirs[i].y) ||
                 !same_bits(ours.points[i].z(), theirs[i].z);
  EXPECT_EQ(differing, 0u);
  EXPECT_TRUE((ours.T_world_camera.translation() - theirs.sensor_origin_.head<3>().cast<double>()).norm() < 1e-6);
  EXPECT_TRUE(ours.T_world_camera.linear().isApprox(theirs.sensor_orientation_.toRotationMatrix().cast<double>(), 1e-6));
}

// A cloud of `w` x `h` points with values of every magnitude and some NaN, seeded.
template <typename PointT>
pcl::PointCloud<PointT> random_cloud(std::uint32_t w, std::uint32_t h, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  pcl::PointCloud<PointT> cloud(w, h);
  for (auto& p : cloud) {
    p.x = unit(rng) * 3.0f, p.y = unit(rng) * 1e-3f, p.z = std::exp(unit(rng) * 10.0f);
    if (unit(rng) > 0.8f) p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
  }
  cloud.is_dense = false;
  cloud.sensor_origin_ = Eigen::Vector4f(0.1f, -0.2f, 0.9f, 0.0f);
  cloud.sensor_orientation_ = Eigen::Quaternionf(some_pose().linear().cast<float>());
  return cloud;
}

void expect_input_error(const std::filesystem::path& path, const std::string& field, const std::string& message,
                        const bio::InputLimits& limits = {}) {
  try {
    bio::load_capture(path, limits);
    ADD_FAILURE() << path << ": no error";
  } catch (const binpick::InputError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
  }
}

const std::string kXyzHeader = "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";

}  // namespace

TEST(Lzf, RoundTripsAndCompressesRepeats) {
  std::mt19937 rng(5);
  std::string noise(10000, '\0'), repeats;
  for (auto& c : noise) c = static_cast<char>(rng());
  for (int i = 0; i < 2000; ++i) repeats += "abcdefgh" + std::to_string(i % 7);
  for (const std::string& data : {std::string(), std::string("a"), noise, repeats, std::string(100000, 'z')}) {
    const std::string block = binpick::io::detail::lzf_compress(data);
    EXPECT_LE(block.size(), data.size() + data.size() / 32 + 1);
    const auto back = binpick::io::detail::lzf_decompress(block.data(), block.size(), data.size());
    ASSERT_TRUE(back.has_value());
    EXPECT_EQ(*back, data);
  }
  EXPECT_LT(binpick::io::detail::lzf_compress(repeats).size(), repeats.size() / 10);
  EXPECT_LT(binpick::io::detail::lzf_compress(std::string(100000, 'z')).size(), 100000u / 264u * 3u + 8u);  // 264-byte references
  // Malformed: a literal run past the end, a reference before the start, the wrong size.
  const std::string block = binpick::io::detail::lzf_compress(repeats);
  EXPECT_FALSE(binpick::io::detail::lzf_decompress("\x05" "ab", 3, 6).has_value());
  EXPECT_FALSE(binpick::io::detail::lzf_decompress("\x00" "a" "\x20\x05", 4, 4).has_value());
  EXPECT_FALSE(binpick::io::detail::lzf_decompress(block.data(), block.size(), repeats.size() - 1).has_value());
  EXPECT_FALSE(binpick::io::detail::lzf_decompress(block.data(), block.size(), repeats.size() + 1).has_value());
  EXPECT_FALSE(binpick::io::detail::lzf_decompress(block.data(), block.size() - 1, repeats.size()).has_value());
}

TEST(PcdIo, ReadsWhatPclReadsFromTheRealScans) {
  BINPICK_REQUIRE_REAL_DATA("pcl");
  std::size_t files = 0;
  for (const char* name : {"milk.pcd", "milk_cartoon_all_small_clorox.pcd", "mOSD/test16.pcd", "mOSD/test60.pcd",
                           "grabber_sequences/frame_20121214T142255.814212.pcd"}) {
    if (!std::filesystem::exists(external_path / name)) continue;
    expect_same_as_pcl(external_path / name);
    ++files;
  }
  EXPECT_GE(files, 4u);
  // mOSD's per-pixel labels (uint32 beside x y z rgba, binary_compressed).
  const auto labelled = external_path / "mOSD/test16.pcd";
  pcl::PointCloud<pcl::PointXYZL> theirs;
  ASSERT_EQ(pcl::io::loadPCDFile(labelled.string(), theirs), 0);
  int w = 0, h = 0;
  const auto ours = bio::load_labels(labelled, &w, &h);
  ASSERT_EQ(ours.size(), theirs.size());
  EXPECT_EQ(w, 640);
  EXPECT_EQ(h, 480);
  std::size_t differing = 0;
  for (std::size_t i = 0; i < ours.size(); ++i) differing += static_cast<std::uint32_t>(ours[i]) != theirs[i].label;
  EXPECT_EQ(differing, 0u);
}

TEST(PcdIo, RealKinectSceneLoads) {
  BINPICK_REQUIRE_REAL_DATA("pcl/milk_cartoon_all_small_clorox.pcd");
  const auto capture = bio::load_capture(external_path);
  EXPECT_EQ(capture.width, 640u);
  EXPECT_EQ(capture.height, 480u);
  std::size_t finite = 0;
  for (const auto& p : capture.points) finite += std::isfinite(p.z());
  EXPECT_EQ(finite, 241407u);  // the count data/third_party/README.md's source gives
}

// Every encoding PCL writes, other fields around x y z, unorganized and organized clouds.
TEST(PcdIo, ReadsEveryEncodingPclWrites) {
  const binpick::test::TempDir dir;
  const auto organized = random_cloud<pcl::PointXYZ>(37, 11, 1);
  const auto unorganized = random_cloud<pcl::PointXYZ>(500, 1, 2);
  auto with_fields = random_cloud<pcl::PointXYZRGBNormal>(23, 7, 3);
  for (auto& p : with_fields) p.rgba = 0xff102030u, p.normal_x = 0.5f, p.curvature = 0.25f;
  pcl::PCDWriter writer;
  for (const int encoding : {0, 1, 2}) {
    const auto path = [&](const char* name) { return dir.path() / (std::string(name) + std::to_string(encoding) + ".pcd"); };
    const auto write = [&](const auto& cloud, const std::filesystem::path& p) {
      const int status = encoding == 0   ? writer.writeASCII(p.string(), cloud, 9)
                         : encoding == 1 ? writer.writeBinary(p.string(), cloud)
                                         : writer.writeBinaryCompressed(p.string(), cloud);
      ASSERT_EQ(status, 0);
    };
    write(organized, path("organized"));
    write(unorganized, path("unorganized"));
    write(with_fields, path("fields"));
    expect_same_as_pcl(path("organized"));
    expect_same_as_pcl(path("unorganized"));
    expect_same_as_pcl(path("fields"));
  }
}

// What binpick writes, PCL reads bit for bit; and binpick reads it back the same.
TEST(PcdIo, PclReadsWhatBinpickWrites) {
  const binpick::test::TempDir dir;
  bio::CapturedCloud capture;
  const auto cloud = random_cloud<pcl::PointXYZ>(64, 48, 4);
  for (const auto& p : cloud) capture.points.push_back(p.getVector3fMap());
  capture.width = 64, capture.height = 48;
  capture.T_world_camera = some_pose();
  const auto path = dir.path() / "c.pcd";
  bio::save_capture(capture, path);
  expect_same_as_pcl(path);
  const auto back = bio::load_capture(path);
  EXPECT_EQ(back.width, 64u);
  EXPECT_EQ(back.height, 48u);
  for (std::size_t i = 0; i < back.points.size(); ++i) ASSERT_TRUE(same_bits(back.points[i].z(), capture.points[i].z())) << i;
  EXPECT_TRUE(back.T_world_camera.isApprox(capture.T_world_camera, 1e-12));
  // Compressed: 64 x 48 random floats do not shrink, a depth image with few returns does.
  EXPECT_LT(std::filesystem::file_size(path), 64u * 48u * 12u * 33u / 32u + 400u);

  const std::vector<int> ids{0, 1, binpick::kNoReturn, binpick::kBackground, 17, 3};
  bio::save_labels(ids, 3, 2, dir.path() / "l.pcd");
  pcl::PointCloud<pcl::Label> labels;
  ASSERT_EQ(pcl::io::loadPCDFile((dir.path() / "l.pcd").string(), labels), 0);
  ASSERT_EQ(labels.size(), ids.size());
  EXPECT_EQ(labels.width, 3u);
  for (std::size_t i = 0; i < ids.size(); ++i) EXPECT_EQ(labels[i].label, static_cast<std::uint32_t>(ids[i]));
  int w = 0, h = 0;
  EXPECT_EQ(bio::load_labels(dir.path() / "l.pcd", &w, &h), ids);
  EXPECT_EQ(w, 3);
  EXPECT_EQ(h, 2);
  EXPECT_THROW(bio::save_labels(ids, 4, 2, dir.path() / "bad.pcd"), binpick::InputError);
  EXPECT_THROW(bio::save_capture(bio::CapturedCloud{}, dir.path() / "empty.pcd"), binpick::InputError);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "empty.pcd"));

  // The demo's capture, written by PCL: binpick's compression within 5 % of PCL's size.
  const auto demo = binpick::test::kDataDir / "sequences/demo/frame_000.pcd";
  bio::save_capture(bio::load_capture(demo), dir.path() / "demo.pcd");
  expect_same_as_pcl(dir.path() / "demo.pcd");
  EXPECT_LT(static_cast<double>(std::filesystem::file_size(dir.path() / "demo.pcd")),
            1.05 * static_cast<double>(std::filesystem::file_size(demo)));
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "empty.pcd"));
}

TEST(PcdIo, BadFilesNameFileAndFieldAllNanLoads) {
  const binpick::test::TempDir dir;
  const auto bad = [&](const std::string& name, const std::string& text, const std::string& field, const std::string& message) {
    write_bytes(dir.path() / name, text);
    expect_input_error(dir.path() / name, field, message);
  };
  expect_input_error(dir.path() / "missing.pcd", "", "not found");
  bad("garbage.pcd", "this is not a point cloud\n", "", "a line starts with 'this'");
  bad("noz.pcd", "VERSION .7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2\n", "z", "missing");
  bad("empty.pcd", kXyzHeader + "WIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA ascii\n", "POINTS", "empty");
  // Every point NaN: a valid capture in which nothing was seen.
  const std::string two = kXyzHeader + "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n";
  write_bytes(dir.path() / "nan.pcd", two + "nan nan nan\nnan nan nan\n");
  const auto nan = bio::load_capture(dir.path() / "nan.pcd");
  ASSERT_EQ(nan.points.size(), 2u);
  EXPECT_TRUE(std::isnan(nan.points[0].z()) && std::isnan(nan.points[1].z()));
  bad("inf.pcd", two + "1 2 inf\n1 2 3\n", "x/y/z", "infinite");
  bad("viewpoint.pcd", kXyzHeader + "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 2 0 0 0\nPOINTS 2\nDATA ascii\n1 2 3\n1 2 3\n", "VIEWPOINT", "rigid");
  // Each header line checked, and named.
  bad("size.pcd", "FIELDS x y z\nSIZE 4 4 x\nTYPE F F F\nWIDTH 2\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n", "SIZE", "'x' is not a count");
  bad("type.pcd", "FIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n", "TYPE", "field 'z'");
  bad("entries.pcd", "FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n", "SIZE", "2 entries for 3 FIELDS");
  bad("order.pcd", "SIZE 4 4 4\nFIELDS x y z\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n", "SIZE", "before FIELDS");
  bad("points.pcd", kXyzHeader + "WIDTH 2\nHEIGHT 2\nPOINTS 3\nDATA ascii\n1 2 3\n", "POINTS", "not WIDTH x HEIGHT");
  bad("no_width.pcd", kXyzHeader + "POINTS 1\nDATA ascii\n1 2 3\n", "WIDTH", "missing");
  bad("vp_nan.pcd", kXyzHeader + "WIDTH 1\nVIEWPOINT 0 nan 0 1 0 0 0\nDATA ascii\n1 2 3\n", "VIEWPOINT", "rigid");
  bad("vp.pcd", kXyzHeader + "WIDTH 1\nVIEWPOINT 0 0 0 1 0 0\nDATA ascii\n1 2 3\n", "VIEWPOINT", "7 numbers");
  bad("encoding.pcd", kXyzHeader + "WIDTH 1\nDATA binary_c\n" + std::string(12, '\0'), "DATA", "'binary_c' is not");
  bad("no_data.pcd", "FIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 5555555555555\n", "DATA", "no DATA line");
  bad("value.pcd", two + "1 2 3\n1 two 3\n", "DATA", "point 1, field 'y': 'two'");
  bad("extra.pcd", two + "1 2 3\n1 2 3 4\n", "DATA", "more values");
  bad("huge.pcd", "FIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nWIDTH 1\nDATA ascii\n1e300 0 0\n", "x/y/z", "infinite");
  for (const char* value : {"nan", "0.5", "1e12"}) {
    write_bytes(dir.path() / "label.pcd", std::string("FIELDS label\nSIZE 8\nTYPE F\nWIDTH 1\nDATA ascii\n") + value + "\n");
    try {
      bio::load_labels(dir.path() / "label.pcd");
      ADD_FAILURE() << value;
    } catch (const binpick::InputError& e) {
      EXPECT_EQ(e.field(), "label") << e.what();
    }
  }
  bad("unsigned.pcd", "FIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F U\nWIDTH 1\nDATA ascii\n1 2 3 -1\n", "DATA", "field 'label'");
}

// The header's claims are checked against the file and the limits before anything is
// allocated (the fuzzer's 2.85 GB allocation from a 1 KB file, when PCL read the files).
TEST(PcdIo, HeadersClaimingMoreThanTheFileOrTheLimitsAreRefused) {
  const binpick::test::TempDir dir;
  bio::CapturedCloud capture;
  capture.points.assign(12, Eigen::Vector3f(0.1f, 0.2f, 0.5f));
  capture.width = 4, capture.height = 3;
  const auto path = dir.path() / "c.pcd";
  bio::save_capture(capture, path);
  bio::InputLimits limits;
  limits.max_points = 12;
  EXPECT_EQ(bio::load_capture(path, limits).points.size(), 12u);
  limits.max_points = 11;
  expect_input_error(path, "POINTS", "limits.max_points", limits);
  limits = {};
  limits.max_file_bytes = std::filesystem::file_size(path) - 1;
  expect_input_error(path, "", "limits.max_file_bytes", limits);
  limits = {};
  limits.max_file_bytes = 1 << 20;
  write_bytes(dir.path() / "big.pcd", "FIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nWIDTH 100000\nDATA binary\n");
  expect_input_error(dir.path() / "big.pcd", "POINTS", "limits.max_file_bytes", limits);

  // binary_compressed: the two sizes after the DATA line (compressed, uncompressed), and the block.
  const std::string bytes = read_bytes(path);
  const auto block = bytes.find("DATA binary_compressed\n") + 23;
  auto patched = [&](std::size_t at, std::uint32_t value) {
    std::string b = bytes;
    b.replace(at, 4, reinterpret_cast<const char*>(&value), 4);
    const auto out = dir.path() / ("patched" + std::to_string(at) + "_" + std::to_string(value) + ".pcd");
    write_bytes(out, b);
    return out;
  };
  expect_input_error(patched(block + 4, 0xaa010240u), "DATA", "decodes to 2852192832 bytes");
  expect_input_error(patched(block, 1u << 30), "DATA", "larger than the file");
  expect_input_error(patched(block + 8, 0xffffffffu), "DATA", "corrupt");

  // binary: 3 points promised, 2 there; ascii: 1000 points promised, 2 there.
  write_bytes(dir.path() / "short.pcd", kXyzHeader + "WIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary\n" + std::string(24, '\0'));
  expect_input_error(dir.path() / "short.pcd", "DATA", "36 bytes, the file holds 24");
  write_bytes(dir.path() / "short_ascii.pcd", kXyzHeader + "WIDTH 1000\nHEIGHT 1\nPOINTS 1000\nDATA ascii\n1 2 3\n4 5 6\n");
  expect_input_error(dir.path() / "short_ascii.pcd", "DATA", "fewer values");
  write_bytes(dir.path() / "short_ascii2.pcd", kXyzHeader + "WIDTH 3\nHEIGHT 1\nDATA ascii\n1 2 3\n4 5 6\n7\n");
  expect_input_error(dir.path() / "short_ascii2.pcd", "DATA", "fewer values");
}

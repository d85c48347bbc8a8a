// gtbuild's PCD reader (src/io/pcd_read.cpp) against PCL's reader, the
// reference: clouds of several point types written by PCL's writer in each of
// its three data forms must give the depth and colour PCL reads, bit for bit;
// and the malformed files PCL misreads or half-reads are refused with a reason.
#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <sys/stat.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/pcd_io.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

constexpr int kW = 40, kH = 30;

/// Points of a pinhole camera (fx 50, cx 20, cy 15) looking at a tilted
/// plane, one in seven undefined (NaN), colours random; `T` any PCL type with
/// x y z (and rgb when it has one).
template <class T>
pcl::PointCloud<T> make_cloud(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  pcl::PointCloud<T> cloud(kW, kH);
  cloud.is_dense = false;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      T& p = cloud.at(u, v);
      const float z = 0.8f + 0.013f * static_cast<float>(u) + 0.007f * static_cast<float>(v) +
                      1e-4f * static_cast<float>(byte(rng));
      const bool undefined = (u * 7 + v * 3) % 7 == 0;
      p.x = undefined ? nan : (static_cast<float>(u) - 20.0f) / 50.0f * z;
      p.y = undefined ? nan : (static_cast<float>(v) - 15.0f) / 50.0f * z;
      p.z = undefined ? nan : z;
      if constexpr (pcl::traits::has_color_v<T>) {
        p.r = static_cast<std::uint8_t>(byte(rng));
        p.g = static_cast<std::uint8_t>(byte(rng));
        p.b = static_cast<std::uint8_t>(byte(rng));
        p.a = 255;
      }
    }
  return cloud;
}

/// What PCL's reader makes of a file, as read_organized_pcd reported it before it had its own reader.
PcdFrame read_with_pcl(const std::filesystem::path& file, bool colour) {
  pcl::PointCloud<pcl::PointXYZRGBA> cloud;
  EXPECT_EQ(pcl::io::loadPCDFile(file.string(), cloud), 0) << file;
  PcdFrame f;
  f.depth = DepthImage(static_cast<int>(cloud.width), static_cast<int>(cloud.height), 0.0f);
  if (colour) f.rgb = RgbImage(static_cast<int>(cloud.width), static_cast<int>(cloud.height));
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float z = cloud[i].z;
    f.depth[i] = (std::isfinite(z) && z > 0.0f) ? z : 0.0f;
    if (colour) f.rgb[i] = {cloud[i].r, cloud[i].g, cloud[i].b};
  }
  return f;
}

void expect_same(const PcdFrame& ours, const PcdFrame& pcl, const std::string& what) {
  ASSERT_EQ(ours.depth.width(), pcl.depth.width()) << what;
  ASSERT_EQ(ours.depth.height(), pcl.depth.height()) << what;
  EXPECT_EQ(std::memcmp(ours.depth.data(), pcl.depth.data(), ours.depth.size() * sizeof(float)), 0) << what;
  ASSERT_EQ(ours.rgb.empty(), pcl.rgb.empty()) << what;
  for (std::size_t i = 0; i < ours.rgb.size(); ++i) {
    ASSERT_EQ(ours.rgb[i].r, pcl.rgb[i].r) << what << " point " << i;
    ASSERT_EQ(ours.rgb[i].g, pcl.rgb[i].g) << what << " point " << i;
    ASSERT_EQ(ours.rgb[i].b, pcl.rgb[i].b) << what << " point " << i;
  }
}

template <class T>
void check_type(const test::TempDir& dir, const std::string& type, bool colour, unsigned seed) {
  const pcl::PointCloud<T> cloud = make_cloud<T>(seed);
  pcl::PCDWriter writer;
  for (const std::string form : {"ascii", "binary", "binary_compressed"}) {
    const std::filesystem::path file = dir.path() / (type + "-" + form + ".pcd");
    const int written = form == "ascii"    ? writer.writeASCII(file.string(), cloud)
                        : form == "binary" ? writer.writeBinary(file.string(), cloud)
                                           : writer.writeBinaryCompressed(file.string(), cloud);
    ASSERT_EQ(written, 0) << file;
    const PcdFrame ours = read_organized_pcd(file);
    expect_same(ours, read_with_pcl(file, colour), type + " " + form);
    // The camera behind the points is recovered from them.
    ASSERT_TRUE(ours.fitted.has_value()) << type << " " << form;
    EXPECT_NEAR(ours.fitted->fx, 50.0, 1e-3) << type << " " << form;
    EXPECT_NEAR(ours.fitted->fy, 50.0, 1e-3) << type << " " << form;
    EXPECT_NEAR(ours.fitted->cx, 20.0, 1e-3) << type << " " << form;
    EXPECT_NEAR(ours.fitted->cy, 15.0, 1e-3) << type << " " << form;
  }
}

TEST(PcdReader, ReadsWhatPclReadsForEveryPointTypeAndDataForm) {
  const test::TempDir dir;
  check_type<pcl::PointXYZ>(dir, "xyz", false, 1);
  check_type<pcl::PointXYZI>(dir, "xyzi", false, 2);
  check_type<pcl::PointXYZRGB>(dir, "xyzrgb", true, 3);              // rgb, TYPE F
  check_type<pcl::PointXYZRGBA>(dir, "xyzrgba", true, 4);            // rgba, TYPE U
  check_type<pcl::PointXYZRGBL>(dir, "xyzrgbl", true, 5);            // our own output
  check_type<pcl::PointXYZRGBNormal>(dir, "xyzrgbnormal", true, 6);  // padding fields "_" in binary
  // The result does not depend on the data form.
  const PcdFrame a = read_organized_pcd(dir.path() / "xyzrgb-ascii.pcd");
  expect_same(read_organized_pcd(dir.path() / "xyzrgb-binary_compressed.pcd"), a, "compressed vs ascii");
}

std::filesystem::path write(const test::TempDir& dir, const std::string& name, const std::string& bytes) {
  const std::filesystem::path file = dir.path() / name;
  std::ofstream(file, std::ios::binary) << bytes;
  return file;
}

std::string header(const std::string& fields, const std::string& size, const std::string& type, int width, int height,
                   const std::string& data) {
  return "# .PCD v0.7\nVERSION 0.7\nFIELDS " + fields + "\nSIZE " + size + "\nTYPE " + type + "\nWIDTH " +
         std::to_string(width) + "\nHEIGHT " + std::to_string(height) + "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
         std::to_string(width * height) + "\nDATA " + data + "\n";
}

/// The reason read_organized_pcd gives for `bytes`, or "" when it reads them.
std::string refusal(const test::TempDir& dir, const std::string& bytes) {
  const auto file = write(dir, "case.pcd", bytes);
  try {
    read_organized_pcd(file);
    return "";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), file.string());
    return e.reason();
  }
}

TEST(PcdReader, HandWrittenAsciiWithDoublesColoursAndNan) {
  const test::TempDir dir;
  // x y z as doubles, a packed rgb written as its integer on one line and as
  // the float of the same bits (PCL's old writers) on the other; blank lines
  // and CRLF are tolerated.
  float bits_as_float = 0.0f;
  const std::uint32_t packed = 0x00102030u;  // r 0x10, g 0x20, b 0x30
  std::memcpy(&bits_as_float, &packed, 4);
  char as_float[64];
  std::snprintf(as_float, sizeof as_float, "%.9g", static_cast<double>(bits_as_float));
  const std::string text = header("x y z rgb", "8 8 8 4", "F F F F", 1, 3, "ascii") + "0.1 0.2 1.25 1056816\r\n\n" +
                           "0 0 nan " + as_float + "\n+0.5 -0.5 2.5 0\n";
  const PcdFrame f = read_organized_pcd(write(dir, "hand.pcd", text));
  ASSERT_EQ(f.depth.width(), 1);
  ASSERT_EQ(f.depth.height(), 3);
  EXPECT_FLOAT_EQ(f.depth[0], 1.25f);
  EXPECT_EQ(f.depth[1], 0.0f);  // nan: undefined
  EXPECT_FLOAT_EQ(f.depth[2], 2.5f);
  for (int i : {0, 1}) {
    EXPECT_EQ(f.rgb[i].r, 0x10) << i;
    EXPECT_EQ(f.rgb[i].g, 0x20) << i;
    EXPECT_EQ(f.rgb[i].b, 0x30) << i;
  }
}

TEST(PcdReader, MalformedFilesAreRefusedWithTheirReason) {
  const test::TempDir dir;
  const std::string xyz = header("x y z", "4 4 4", "F F F", 2, 2, "ascii");
  const std::string rows = "0.0 0.0 1.0\n0.0 0.0 1.0\n0.0 0.0 1.0\n";
  EXPECT_EQ(refusal(dir, xyz + rows + "0 0 1\n"), "");
  EXPECT_EQ(refusal(dir, xyz + "0 0 1\n0 0 1\n0 0 1\n"),
            "cannot read PCD data (corrupt or truncated): the ascii data of 18 bytes cannot hold 4 points of 3 values");
  EXPECT_EQ(refusal(dir, xyz + rows),
            "cannot read PCD data (corrupt or truncated): the ascii data holds 3 of the 4 points");
  EXPECT_EQ(refusal(dir, xyz + rows + "0 0\n"),
            "cannot read PCD data (corrupt or truncated): point 4 (data line 4) has 2 values, the fields need 3");
  EXPECT_EQ(refusal(dir, xyz + rows + "0 0 one\n"),
            "cannot read PCD data (corrupt or truncated): point 4 (data line 4): 'one' is not a value of field 'z'");
  EXPECT_EQ(refusal(dir, xyz + rows + "0 0 1e99\n"),
            "cannot read PCD data (corrupt or truncated): point 4 (data line 4): '1e99' is not a value of field 'z'");
  // A binary body must hold every point.
  EXPECT_EQ(refusal(dir, header("x y z", "4 4 4", "F F F", 2, 2, "binary") + std::string(47, '\0')),
            "cannot read PCD data (corrupt or truncated): the binary data holds 47 of the 48 bytes of the points");
  // Damaged LZF: a back reference before the start of the data.
  std::string lzf = header("x y z", "4 4 4", "F F F", 1, 2, "binary_compressed");
  const std::uint32_t sizes[2] = {2, 24};
  lzf.append(reinterpret_cast<const char*>(sizes), 8);
  lzf += std::string("\xe0\x05", 2);
  EXPECT_EQ(refusal(dir, lzf), "cannot read PCD data (corrupt or truncated): the LZF data does not unpack to 24 bytes");
  // Header mistakes PCL reads on from.
  EXPECT_EQ(refusal(dir, header("x y z", "4 4 4", "U U U", 2, 2, "ascii") + rows + "0 0 1\n"),
            "PCD field 'x' is not one float (TYPE F, COUNT 1)");
  EXPECT_EQ(refusal(dir, header("x y z", "4 4 2", "F F F", 2, 2, "ascii") + rows + "0 0 1\n"),
            "not a readable PCD file (bad header): field 3 ('z'): TYPE F with SIZE 2");
  EXPECT_EQ(refusal(dir, header("x y z rgb", "4 4 4 2", "F F F U", 2, 2, "ascii")),
            "PCD field 'rgb' is not a packed colour (SIZE 4, COUNT 1)");
  EXPECT_EQ(refusal(dir, header("x y z", "4 4 4", "F F F", 2, 2, "text")),
            "not a readable PCD file (bad header): line 10 ('DATA'): 'text' is not ascii, binary or binary_compressed");
  std::string points = xyz;
  points.replace(points.find("POINTS 4"), 8, "POINTS 5");
  EXPECT_EQ(refusal(dir, points + rows + "0 0 1\n"),
            "not a readable PCD file (bad header): POINTS 5 is not WIDTH x HEIGHT (4)");
  EXPECT_EQ(refusal(dir, "VERSION 0.7\nFIELDS x y z\n" + std::string(70000, 'x') + "\n"),
            "not a readable PCD file (bad header): line 3 is longer than 64 KiB");
  EXPECT_EQ(refusal(dir, header("x y z", "4 4 4", "F F F", 2, 1, "ascii") + rows),
            "PCD cloud is not organized (height 1)");
}

TEST(PcdReader, SizesTheFileCannotHoldAreRefusedBeforeAllocating) {
  const test::TempDir dir;
  // 16 Mi points of 12 bytes in a file of a few hundred bytes.
  EXPECT_EQ(refusal(dir, header("x y z", "4 4 4", "F F F", 4096, 4096, "binary") + std::string(100, '\0')),
            "cannot read PCD data (corrupt or truncated): the binary data holds 100 of the 201326592 bytes of the "
            "points");
  EXPECT_EQ(refusal(dir, header("x y z", "4 4 4", "F F F", 4096, 4096, "ascii") + "0 0 1\n"),
            "cannot read PCD data (corrupt or truncated): the ascii data of 6 bytes cannot hold 16777216 points of 3 "
            "values");
  // 10 bytes of LZF cannot unpack to 2400 (LZF expands by 88x at most).
  std::string lzf = header("x y z", "4 4 4", "F F F", 100, 2, "binary_compressed");
  const std::uint32_t sizes[2] = {10, 2400};
  lzf.append(reinterpret_cast<const char*>(sizes), 8);
  lzf += std::string(10, '\0');
  EXPECT_EQ(refusal(dir, lzf),
            "not a readable PCD file (bad binary_compressed data): 10 compressed bytes cannot unpack to 2400");
  // A frame's binary data is at most 1 GiB (64 Mi points of 20 bytes: 1.34 GB).
  EXPECT_EQ(refusal(dir, header("x y z a b", "4 4 4 4 4", "F F F F F", 8192, 8192, "binary")),
            "PCD data of 1342177280 bytes exceeds the limit of 1 GiB per frame");
}

TEST(PcdReader, OtherFilesAndLongTextAreRefusedBriefly) {
  const test::TempDir dir;
  const std::filesystem::path fifo = dir.path() / "fifo.pcd";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  try {
    read_organized_pcd(fifo);  // would block in the open without the check
    FAIL() << "read a FIFO";
  } catch (const InputError& e) {
    EXPECT_EQ(e.reason(), "not a regular file");
  }
  std::string no_width = header("x y z", "4 4 4", "F F F", 2, 2, "ascii");
  no_width.erase(no_width.find("WIDTH 2\n"), 8);
  EXPECT_EQ(refusal(dir, no_width), "not a readable PCD file (bad header): no WIDTH");
  // The file's text is quoted in 40 characters at most.
  const std::string reason = refusal(dir, header("x y z", "4 4 4", "F F " + std::string(5000, 'G'), 2, 2, "ascii"));
  EXPECT_EQ(reason, "not a readable PCD file (bad header): line 5 ('TYPE'): '" + std::string(40, 'G') +
                        "...' is not F, U or I");
}

}  // namespace
}  // namespace gtbuild

// gtbuild's PCD writer (src/io/pcd_io.cpp: its own, LZF from liblzf) against
// PCL's PCDWriter::writeBinaryCompressed, which it replaces and which is the
// reference: the same header byte for byte, the same body once unpacked (the
// LZF compressors may choose other back references), and PCL's reader reads
// the very points PCL's writer was given. gtbuild's reader reads the file
// back too. The bytes do not depend on what the thread compressed before
// (liblzf does not clear its hash table between calls).
#include <gtest/gtest.h>
#include <lzf.h>
#include <pcl/io/lzf.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <thread>

#include "gtbuild/io/pcd_io.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

using test::TempDir;
namespace fs = std::filesystem;

struct Frame {
  DepthImage depth;
  RgbImage rgb;
  LabelImage labels;
  CameraIntrinsics camera;
};

/// A tilted plane with objects and holes (undefined depth), random colours and labels.
Frame make_frame(int w, int h, unsigned seed, bool colour = true, bool labelled = true) {
  std::mt19937 rng(seed);
  Frame f;
  f.camera.fx = 60.0 + seed % 7;
  f.camera.fy = 61.0;
  f.camera.cx = w / 2.0 - 0.5;
  f.camera.cy = h / 2.0 - 0.5;
  f.depth = DepthImage(w, h);
  if (colour) f.rgb = RgbImage(w, h);
  if (labelled) f.labels = LabelImage(w, h);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const bool hole = (u * 5 + v * 3 + static_cast<int>(seed)) % 11 == 0;
      const bool object = u > w / 3 && u < w / 2 && v > h / 4;
      f.depth(u, v) = hole ? 0.0f : object ? 0.9f : 1.2f + 0.002f * static_cast<float>(u + (rng() % 5));
      if (colour)
        f.rgb(u, v) = {static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(object ? 200 : rng()),
                       static_cast<std::uint8_t>(u)};
      if (labelled) f.labels(u, v) = object ? static_cast<std::uint16_t>(1000 + seed) : 0;
    }
  return f;
}

/// The cloud as gtbuild built it for PCL's writer before it had its own.
pcl::PointCloud<pcl::PointXYZRGBL> pcl_cloud(const Frame& f) {
  const int w = f.depth.width(), h = f.depth.height();
  pcl::PointCloud<pcl::PointXYZRGBL> cloud(static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h));
  cloud.is_dense = false;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      pcl::PointXYZRGBL& p = cloud[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) +
                                   static_cast<std::size_t>(u)];  // at(u, v) refuses a 1-row cloud
      const float z = f.depth(u, v);
      if (z > 0.0f) {
        const Eigen::Vector3f q = f.camera.unproject(u, v, z);
        p.x = q.x();
        p.y = q.y();
        p.z = q.z();
      } else {
        p.x = p.y = p.z = nan;
      }
      const Rgb c = f.rgb.empty() ? Rgb{128, 128, 128} : f.rgb(u, v);
      p.r = c.r;
      p.g = c.g;
      p.b = c.b;
      p.a = 255;
      p.label = f.labels.empty() ? 0u : f.labels(u, v);
    }
  return cloud;
}

struct Parts {
  std::string header;  ///< through "DATA binary_compressed\n"
  std::uint32_t packed = 0, raw = 0;
  std::vector<unsigned char> body;  ///< unpacked
};

std::uint32_t le32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(s[at + static_cast<std::size_t>(i)]);
  return v;
}

Parts parts(const fs::path& file) {
  const Bytes b = read_file(file);
  const std::string s(b.begin(), b.end());
  const std::string data = "DATA binary_compressed\n";
  Parts p;
  const std::size_t end = s.find(data);
  if (end == std::string::npos) return p;
  p.header = s.substr(0, end + data.size());
  p.packed = le32(s, p.header.size());
  p.raw = le32(s, p.header.size() + 4);
  EXPECT_EQ(s.size(), p.header.size() + 8 + p.packed) << file;
  p.body.resize(p.raw);
  const unsigned int got =
      lzf_decompress(s.data() + p.header.size() + 8, p.packed, p.body.data(), static_cast<unsigned int>(p.raw));
  EXPECT_EQ(got, p.raw) << file;
  // PCL's decompressor reads it alike.
  std::vector<unsigned char> again(p.raw);
  EXPECT_EQ(pcl::lzfDecompress(s.data() + p.header.size() + 8, p.packed, again.data(), p.raw), p.raw) << file;
  EXPECT_TRUE(again == p.body) << file;
  return p;
}

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(PcdWriter, PclsHeaderPclsBodyAndPclReadsThePoints) {
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  TempDir t;
  int n = 0;
  for (const auto& [w, h] : {std::pair{64, 48}, std::pair{1, 1}, std::pair{37, 5}})
    for (const bool colour : {true, false})
      for (const bool labelled : {true, false}) {
        SCOPED_TRACE(std::to_string(w) + "x" + std::to_string(h) + (colour ? " rgb" : "") +
                     (labelled ? " labels" : ""));
        const Frame f = make_frame(w, h, static_cast<unsigned>(w + h), colour, labelled);
        const fs::path ours = t / ("ours" + std::to_string(n) + ".pcd"),
                       pcls = t / ("pcl" + std::to_string(n) + ".pcd");
        ++n;
        write_labelled_pcd(ours, f.depth, f.rgb, f.labels, f.camera);
        const pcl::PointCloud<pcl::PointXYZRGBL> expected = pcl_cloud(f);
        ASSERT_EQ(pcl::PCDWriter().writeBinaryCompressed(pcls.string(), expected), 0);
        const Parts a = parts(ours), b = parts(pcls);
        EXPECT_EQ(a.header, b.header);
        EXPECT_EQ(a.raw, b.raw);
        EXPECT_TRUE(a.body == b.body);

        pcl::PointCloud<pcl::PointXYZRGBL> read;
        ASSERT_EQ(pcl::io::loadPCDFile(ours.string(), read), 0);
        ASSERT_EQ(read.width, expected.width);
        ASSERT_EQ(read.height, expected.height);
        for (std::size_t i = 0; i < read.size(); ++i) {
          const auto &p = read[i], &q = expected[i];
          ASSERT_TRUE(same_bits(p.x, q.x) && same_bits(p.y, q.y) && same_bits(p.z, q.z)) << "point " << i;
          ASSERT_EQ(p.rgba, q.rgba) << "point " << i;
          ASSERT_EQ(p.label, q.label) << "point " << i;
        }

        // gtbuild's reader (organized clouds only, SPEC §1): the depth (z, 0 where undefined) and the colour given.
        if (h == 1) continue;
        const PcdFrame back = read_organized_pcd(ours);
        ASSERT_TRUE(back.depth.same_size(f.depth));
        for (std::size_t i = 0; i < f.depth.size(); ++i) ASSERT_EQ(back.depth[i], f.depth[i]) << "pixel " << i;
        ASSERT_FALSE(back.rgb.empty());
        for (std::size_t i = 0; i < f.depth.size(); ++i)
          ASSERT_TRUE(back.rgb[i] == (colour ? f.rgb[i] : Rgb{128, 128, 128})) << "pixel " << i;
      }
}

TEST(PcdWriter, BytesDoNotDependOnWhatTheThreadCompressedBefore) {
  TempDir t;
  const Frame a = make_frame(160, 120, 1), b = make_frame(160, 120, 2);
  auto write = [&](const Frame& f, const fs::path& file) {
    write_labelled_pcd(file, f.depth, f.rgb, f.labels, f.camera);
  };
  // b alone on a fresh thread (a stack of zeros under liblzf's hash table) ...
  std::thread([&] { write(b, t / "b-alone.pcd"); }).join();
  // ... and after a, and after a and b, on one thread (the table left as they left it).
  std::thread([&] {
    write(a, t / "a.pcd");
    write(b, t / "b-after-a.pcd");
    write(a, t / "a-again.pcd");
    write(b, t / "b-again.pcd");
  }).join();
  EXPECT_EQ(read_file(t / "b-alone.pcd"), read_file(t / "b-after-a.pcd"));
  EXPECT_EQ(read_file(t / "b-alone.pcd"), read_file(t / "b-again.pcd"));
  EXPECT_EQ(read_file(t / "a.pcd"), read_file(t / "a-again.pcd"));
  EXPECT_NE(read_file(t / "a.pcd"), read_file(t / "b-alone.pcd"));
}

TEST(PcdWriter, RefusesImagesOfOtherSizes) {
  TempDir t;
  const Frame f = make_frame(8, 6, 3);
  EXPECT_THROW(write_labelled_pcd(t / "x.pcd", f.depth, RgbImage(7, 6), f.labels, f.camera), std::invalid_argument);
  EXPECT_THROW(write_labelled_pcd(t / "x.pcd", f.depth, f.rgb, LabelImage(8, 5), f.camera), std::invalid_argument);
  EXPECT_FALSE(fs::exists(t / "x.pcd"));
}

}  // namespace
}  // namespace gtbuild

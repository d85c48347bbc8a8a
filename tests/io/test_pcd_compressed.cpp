// binary_compressed PCD bodies: PCL 1.13 resizes the cloud to the size the
// body states and then unpacks WIDTH x HEIGHT points from it, so a body that
// states (and decompresses to) fewer bytes than the header's points need is
// read past its buffer inside PCL. read_organized_pcd (gtbuild's own reader
// since) refuses such a body. The files are made by hand: a header for 1 x 2 XYZ
// points (24 bytes) and an LZF stream of literals (control byte n - 1, then n
// bytes), which PCL decompresses without complaint.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/pcd_io.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

/// A 1 x 2 organized XYZ cloud whose body states `uncompressed` bytes and
/// holds an LZF literal run of `literal` bytes (the floats of the points, cut
/// to that length); `stated_compressed` overrides the compressed size.
std::string compressed_pcd(std::uint32_t uncompressed, std::uint32_t literal, long stated_compressed = -1) {
  std::string s =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 2\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA binary_compressed\n";
  // PCL's compressed layout is per field: x x y y z z.
  const float values[6] = {0.1f, -0.1f, 0.05f, 0.05f, 1.0f, 1.2f};
  std::string lzf(1, static_cast<char>(literal - 1));
  lzf.append(reinterpret_cast<const char*>(values), literal);
  const std::uint32_t compressed =
      stated_compressed >= 0 ? static_cast<std::uint32_t>(stated_compressed) : static_cast<std::uint32_t>(lzf.size());
  s.append(reinterpret_cast<const char*>(&compressed), 4);
  s.append(reinterpret_cast<const char*>(&uncompressed), 4);
  return s + lzf;
}

std::filesystem::path write(const test::TempDir& dir, const std::string& name, const std::string& bytes) {
  const std::filesystem::path file = dir.path() / name;
  std::ofstream(file, std::ios::binary) << bytes;
  return file;
}

TEST(PcdCompressed, AWellFormedBodyIsRead) {
  const test::TempDir dir;
  const PcdFrame f = read_organized_pcd(write(dir, "good.pcd", compressed_pcd(24, 24)));
  ASSERT_EQ(f.depth.width(), 1);
  ASSERT_EQ(f.depth.height(), 2);
  EXPECT_FLOAT_EQ(f.depth(0, 0), 1.0f);
  EXPECT_FLOAT_EQ(f.depth(0, 1), 1.2f);
}

TEST(PcdCompressed, ABodyShorterThanThePointsIsRefused) {
  const test::TempDir dir;
  // States and holds 12 bytes (one point): PCL read the second point past its buffer.
  const auto file = write(dir, "short.pcd", compressed_pcd(12, 12));
  try {
    read_organized_pcd(file);
    FAIL() << "read a body of 12 bytes for 24";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad binary_compressed data): the data unpacks to 12 bytes, the header's "
                                         "points need 24"),
              std::string::npos)
        << e.what();
  }
  // A larger stated size than the points need is refused as well.
  EXPECT_THROW(read_organized_pcd(write(dir, "long.pcd", compressed_pcd(48, 24))), InputError);
}

TEST(PcdCompressed, MissingSizesOrCompressedBytesAreRefused) {
  const test::TempDir dir;
  std::string header_only = compressed_pcd(24, 24);
  header_only.resize(header_only.find("binary_compressed\n") + 18 + 5);  // 5 of the 8 size bytes
  EXPECT_THROW(read_organized_pcd(write(dir, "cut.pcd", header_only)), InputError);
  EXPECT_THROW(read_organized_pcd(write(dir, "big.pcd", compressed_pcd(24, 24, 4000))), InputError);
}

}  // namespace
}  // namespace gtbuild

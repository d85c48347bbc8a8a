// Dataset discovery and frame loading (SPEC §1), including every loader error.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/dataset.hpp"
#include "gtbuild/io/frame_loader.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

using test::TempDir;
using test::write_depth;
using test::write_text;
namespace fs = std::filesystem;

const std::vector<std::string> kStems = {"0000", "0001", "0002"};

void make_png_sequence(const fs::path& seq, int w = 16, int h = 12) {
  for (const auto& s : kStems) write_depth(seq / "depth" / (s + ".png"), test::flat(w, h, 1.0f));
}

TEST(Discovery, FindsNestedSequencesSorted) {
  TempDir t;
  make_png_sequence(t / "outdoor/stones/seq03");
  make_png_sequence(t / "indoor/seq01");
  make_png_sequence(t / "indoor/seq10");
  fs::create_directories(t / "notes");  // not a sequence
  const Discovery d = discover_dataset(t.path());
  ASSERT_EQ(d.sequences.size(), 3u);
  EXPECT_EQ(d.sequences[0].id, "indoor/seq01");
  EXPECT_EQ(d.sequences[1].id, "indoor/seq10");
  EXPECT_EQ(d.sequences[2].id, "outdoor/stones/seq03");
  EXPECT_EQ(d.sequences[0].frames.size(), 3u);
  EXPECT_EQ(d.sequences[0].frames[1].stem, "0001");
  EXPECT_TRUE(d.failures.empty());
}

TEST(Discovery, FramesAreSortedByteWise) {
  TempDir t;
  for (const char* s : {"b", "B", "a10", "a9", "_x"}) write_depth(t / "s/depth" / (std::string(s) + ".png"), test::flat(4, 4, 1.0f));
  const Discovery d = discover_dataset(t.path());
  ASSERT_EQ(d.sequences.size(), 1u);
  std::vector<std::string> got;
  for (const auto& f : d.sequences[0].frames) got.push_back(f.stem);
  EXPECT_EQ(got, (std::vector<std::string>{"B", "_x", "a10", "a9", "b"}));
}

TEST(Discovery, RootItselfIsASequence) {
  TempDir t;
  make_png_sequence(t / "myseq");
  const Discovery d = discover_dataset(t / "myseq");
  ASSERT_EQ(d.sequences.size(), 1u);
  EXPECT_EQ(d.sequences[0].id, "myseq");
}

TEST(Discovery, SymlinkLoopDoesNotHang) {
  TempDir t;
  make_png_sequence(t / "a/seq");
  fs::create_directory_symlink(t / "a", t / "a/loop");   // a/loop -> a
  fs::create_directory_symlink(t.path(), t / "a/up");   // a/up -> root
  const Discovery d = discover_dataset(t.path());
  ASSERT_EQ(d.sequences.size(), 1u);
  EXPECT_EQ(d.sequences[0].id, "a/seq");
  EXPECT_FALSE(d.warnings.empty());
}

TEST(Discovery, CameraJsonIsLookedUpTheTree) {
  TempDir t;
  make_png_sequence(t / "g/s1");
  make_png_sequence(t / "g/s2");
  make_png_sequence(t / "h/s3");
  write_text(t / "g/camera.json", R"({"fx": 580, "fy": 581, "cx": 7.5, "cy": 5.5, "depth_scale": 0.0001})");
  write_text(t / "g/s2/camera.json", R"({"fx": 600, "fy": 600, "cx": 8, "cy": 6})");
  const Discovery d = discover_dataset(t.path());
  ASSERT_EQ(d.sequences.size(), 3u);
  EXPECT_DOUBLE_EQ(d.sequences[0].camera.fx, 580);
  EXPECT_DOUBLE_EQ(d.sequences[0].camera.depth_scale, 0.0001);
  EXPECT_DOUBLE_EQ(d.sequences[1].camera.fx, 600);
  EXPECT_DOUBLE_EQ(d.sequences[1].camera.depth_scale, 0.001);
  EXPECT_DOUBLE_EQ(d.sequences[2].camera.fx, 525);  // Kinect default
  EXPECT_TRUE(d.sequences[2].camera_file.empty());
}

TEST(Discovery, StructuralErrorsFailTheSequenceAlone) {
  TempDir t;
  make_png_sequence(t / "good");
  make_png_sequence(t / "extra_rgb");
  test::write_rgb(t / "extra_rgb/rgb/0000.png", RgbImage(16, 12));
  test::write_rgb(t / "extra_rgb/rgb/0001.png", RgbImage(16, 12));
  test::write_rgb(t / "extra_rgb/rgb/0002.png", RgbImage(16, 12));
  test::write_rgb(t / "extra_rgb/rgb/0003.png", RgbImage(16, 12));
  make_png_sequence(t / "missing_rgb");
  test::write_rgb(t / "missing_rgb/rgb/0000.png", RgbImage(16, 12));
  make_png_sequence(t / "missing_filtered");
  write_depth(t / "missing_filtered/filtered/0000.png", test::flat(16, 12, 1.0f));
  make_png_sequence(t / "bad_camera");
  write_text(t / "bad_camera/camera.json", R"({"fx": 0, "fy": 525, "cx": 1, "cy": 1})");
  make_png_sequence(t / "nan_camera");
  write_text(t / "nan_camera/camera.json", R"({"fx": 525, "fy": 525, "cx": 1})");
  fs::create_directories(t / "empty/depth");
  const Discovery d = discover_dataset(t.path());
  ASSERT_EQ(d.sequences.size(), 1u);
  EXPECT_EQ(d.sequences[0].id, "good");
  ASSERT_EQ(d.failures.size(), 6u);
  auto msg = [&](const std::string& id) {
    for (const auto& f : d.failures)
      if (f.id == id) return f.message;
    return std::string("<none>");
  };
  EXPECT_NE(msg("extra_rgb").find("rgb/0003.png: has no depth frame"), std::string::npos) << msg("extra_rgb");
  EXPECT_NE(msg("missing_rgb").find("rgb/0001.png: missing"), std::string::npos) << msg("missing_rgb");
  EXPECT_NE(msg("missing_filtered").find("filtered/0001.png: missing"), std::string::npos);
  EXPECT_NE(msg("bad_camera").find("camera.json: fx must be a positive"), std::string::npos) << msg("bad_camera");
  EXPECT_NE(msg("nan_camera").find("missing field 'cy'"), std::string::npos) << msg("nan_camera");
  EXPECT_NE(msg("empty").find("no depth frames"), std::string::npos);
}

TEST(Discovery, MissingRootIsAnError) {
  EXPECT_THROW(discover_dataset("/nonexistent/dataset"), InputError);
}

TEST(Loader, FilteredIsUsedInsteadOfDepth) {
  TempDir t;
  make_png_sequence(t / "s");
  for (const auto& s : kStems) write_depth(t / "s/filtered" / (s + ".png"), test::flat(16, 12, 1.25f));
  const Discovery d = discover_dataset(t.path());
  const Frame f = load_frame(d.sequences.at(0), 1, FilterConfig{});
  EXPECT_EQ(f.depth_source, "filtered");
  EXPECT_FLOAT_EQ(f.depth(3, 3), 1.25f);
}

TEST(Loader, RawBurstIsAveraged) {
  TempDir t;
  make_png_sequence(t / "s");
  for (const auto& s : kStems)
    for (int n = 0; n < 5; ++n) {
      DepthImage d = test::flat(16, 12, 1.0f + 0.002f * static_cast<float>(n));  // 1.000 .. 1.008
      d(0, 0) = n < 3 ? 0.0f : 1.0f;  // only 2 of 5 defined: undefined after filtering
      write_depth(t / "s/raw" / s / (std::to_string(n) + ".png"), d);
    }
  const Discovery d = discover_dataset(t.path());
  const Frame f = load_frame(d.sequences.at(0), 2, FilterConfig{});
  EXPECT_EQ(f.depth_source, "raw");
  EXPECT_NEAR(f.depth(5, 5), 1.004, 1e-6);
  EXPECT_EQ(f.depth(0, 0), 0.0f);
}

TEST(Loader, RgbPngAndJpeg) {
  TempDir t;
  make_png_sequence(t / "s");
  RgbImage rgb(16, 12, Rgb{200, 30, 10});
  test::write_rgb(t / "s/rgb/0000.png", rgb);
  write_file_atomic(t / "s/rgb/0001.jpg", encode_rgb_jpeg(rgb, 95));
  test::write_rgb(t / "s/rgb/0002.png", rgb);
  const Discovery d = discover_dataset(t.path());
  const SequenceSource& s = d.sequences.at(0);
  EXPECT_EQ(load_frame(s, 0, {}).rgb(2, 2), (Rgb{200, 30, 10}));
  const Rgb j = load_frame(s, 1, {}).rgb(2, 2);
  EXPECT_NEAR(j.r, 200, 6);
  EXPECT_NEAR(j.g, 30, 6);
}

std::string load_error(const fs::path& seq_root, std::size_t index) {
  const Discovery d = discover_dataset(seq_root);
  try {
    load_frame(d.sequences.at(0), index, FilterConfig{});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Loader, CorruptPngNamesTheFile) {
  TempDir t;
  make_png_sequence(t / "s");
  Bytes b = read_file(t / "s/depth/0001.png");
  b.resize(b.size() / 2);
  write_file_atomic(t / "s/depth/0001.png", b);
  const std::string e = load_error(t / "s", 1);
  EXPECT_NE(e.find("depth/0001.png"), std::string::npos) << e;
  EXPECT_NE(e.find("corrupt"), std::string::npos) << e;
}

TEST(Loader, EightBitDepthIsRejected) {
  TempDir t;
  make_png_sequence(t / "s");
  test::write_rgb(t / "s/depth/0002.png", RgbImage(16, 12));  // 8-bit, 3 channels
  EXPECT_NE(load_error(t / "s", 2).find("depth must have one channel"), std::string::npos);
  write_file_atomic(t / "s/depth/0001.png", encode_grey8_png(Mask(16, 12, 100), 1));  // 8-bit grey
  const std::string e = load_error(t / "s", 1);
  EXPECT_NE(e.find("depth/0001.png: depth must be 16-bit, got 8-bit"), std::string::npos) << e;
}

TEST(Loader, NotAnImage) {
  TempDir t;
  make_png_sequence(t / "s");
  write_text(t / "s/depth/0001.png", "hello");
  EXPECT_NE(load_error(t / "s", 1).find("not a PNG, JPEG or TIFF"), std::string::npos);
  write_text(t / "s/depth/0001.png", "");
  EXPECT_NE(load_error(t / "s", 1).find("empty file"), std::string::npos);
}

TEST(Loader, HugeHeaderIsRefusedBeforeAllocation) {
  TempDir t;
  make_png_sequence(t / "s");
  Bytes b = read_file(t / "s/depth/0001.png");
  // IHDR width/height (big-endian) at bytes 16..23: 100000 x 100000.
  for (int off : {16, 20}) {
    b[off] = 0x00; b[off + 1] = 0x01; b[off + 2] = 0x86; b[off + 3] = 0xA0;
  }
  write_file_atomic(t / "s/depth/0001.png", b);
  const std::string e = load_error(t / "s", 1);
  EXPECT_NE(e.find("100000x100000"), std::string::npos) << e;
  EXPECT_NE(e.find("exceeds the limit"), std::string::npos) << e;
}

TEST(Loader, HugeFileIsRefusedBeforeReading) {
  TempDir t;
  make_png_sequence(t / "s");
  // A sparse file of 2 GiB (a damaged copy): read whole, it would take 2 GiB of memory.
  fs::resize_file(t / "s/depth/0001.png", std::uintmax_t{2} << 30);
  const std::string e = load_error(t / "s", 1);
  EXPECT_NE(e.find("depth/0001.png: a file of 2147483648 bytes, more than the 1 GiB an input file may have"),
            std::string::npos)
      << e;
}

TEST(Loader, RgbSizeMismatch) {
  TempDir t;
  make_png_sequence(t / "s");
  for (const auto& s : kStems) test::write_rgb(t / "s/rgb" / (s + ".png"), RgbImage(s == "0001" ? 15 : 16, 12));
  const std::string e = load_error(t / "s", 1);
  EXPECT_NE(e.find("rgb/0001.png: size 15x12 differs from the depth's 16x12"), std::string::npos) << e;
}

TEST(Loader, UnreadableFile) {
  if (::geteuid() == 0) GTEST_SKIP() << "root reads any file";
  TempDir t;
  make_png_sequence(t / "s");
  fs::permissions(t / "s/depth/0001.png", fs::perms::none);
  EXPECT_NE(load_error(t / "s", 1).find("cannot open"), std::string::npos);
}

}  // namespace
}  // namespace gtbuild

// Issue 24, cases 4, 5, 10 and 11: bounded resources and the smaller holes.
// JSON nesting has a limit (a named error, never a stack overflow), camera
// values have ranges (gtbuild can always read back its own statistics), an
// image is refused from its header when decoding it would exceed the budget,
// and the small items of case 11 each get their documented error.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include <nlohmann/json.hpp>

#include "fault_support.hpp"
#include "gtbuild/config/json_checks.hpp"

namespace gtbuild::test {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using json = nlohmann::json;

std::string nested(int depth) {
  return std::string(static_cast<std::size_t>(depth), '[') + std::string(static_cast<std::size_t>(depth), ']');
}

// ---------------------------------------------------------------- case 4

TEST(FaultLimits, JsonDepthIsCheckedBeforeAnyDocumentIsBuilt) {
  EXPECT_NO_THROW(check_json_depth(nested(kMaxJsonDepth)));
  EXPECT_THROW(check_json_depth(nested(kMaxJsonDepth + 1)), JsonDepthError);
  // Brackets inside strings do not count; escaped quotes do not end a string.
  EXPECT_NO_THROW(check_json_depth("{\"a\": \"" + std::string(2000, '[') + "\\\"[[[\"}"));
  try {
    const auto doc = parse_json("{\"x\":\n" + nested(600) + "}");
    FAIL() << "no error: " << doc.size();
  } catch (const nlohmann::json::exception& e) {  // what every reader of nlohmann's errors catches
    EXPECT_STREQ(e.what(),
                 "nesting deeper than 512 levels at line 2, column 512 (arrays and objects within each other)");
  }
}

TEST(FaultLimits, DeeplyNestedEditsFailTheirSequenceOnlyWithANamedError) {
  // 100,000 nested arrays in an edits.json made the build exit 139 (stack overflow), taking every sequence with it.
  TempDir t;
  make_fault_dataset(t / "data", {"seqA", "seqB"});
  const std::string deep = "{\"edits\": " + nested(100000) + "}";
  write_text(t / "data" / "seqA" / "edits.json", deep);
  RunResult r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + kFaultSets);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output,
              HasSubstr("seqA/edits.json: invalid JSON: nesting deeper than 512 levels at line 1, column 522"));
  EXPECT_TRUE(fs::exists(t / "out" / "seqB" / "stats.json"));
  EXPECT_TRUE(fs::exists(t / "out" / "dataset_stats.json"));
  // edits check, and --edits DIR.
  r = run_gtbuild("edits check " + q(t / "data"));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("nesting deeper than 512 levels"));
  fs::remove(t / "data" / "seqA" / "edits.json");
  write_text(t / "edits" / "seqB.json", deep);
  r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out2") + " --edits " + q(t / "edits") + kFaultSets);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("seqB.json: invalid JSON: nesting deeper than 512 levels"));
  EXPECT_TRUE(fs::exists(t / "out2" / "seqA" / "stats.json"));
}

TEST(FaultLimits, DeeplyNestedConfigurationCameraAndManifestAreNamedErrors) {
  TempDir t;
  make_fault_dataset(t / "data", {"seqA", "seqB"});
  write_text(t / "deep.json", "{\"GT\": " + nested(100000) + "}");
  RunResult r = run_gtbuild("config --config " + q(t / "deep.json"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("deep.json: invalid JSON: nesting deeper than 512 levels"));
  write_text(t / "data" / "seqA" / "camera.json", "{\"fx\": " + nested(100000) + "}");
  const std::string build = "build " + q(t / "data") + " --out " + q(t / "out") + kFaultSets;
  r = run_gtbuild(build);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("seqA/camera.json: invalid JSON: nesting deeper than 512 levels"));
  write_text(t / "out" / "manifest.json", nested(100000));
  r = run_gtbuild(build);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("manifest.json: corrupt manifest"));
  EXPECT_THAT(r.output, HasSubstr("nesting deeper than 512 levels"));
}

// ---------------------------------------------------------------- case 5

TEST(FaultLimits, CameraValuesOutsideTheirRangesFailTheSequenceAndTheNextRunStillReadsBack) {
  // fx = 1e29, cx = 1e300 or 1e308 everywhere were built, then gtbuild could not read its own stats.json.
  TempDir t;
  make_fault_dataset(t / "data", {"fx", "cx", "all", "scale", "good"});
  write_text(t / "data" / "fx" / "camera.json", R"({"fx": 1e29, "fy": 525, "cx": 319.5, "cy": 239.5})");
  write_text(t / "data" / "cx" / "camera.json", R"({"fx": 525, "fy": 525, "cx": 1e300, "cy": 239.5})");
  write_text(t / "data" / "all" / "camera.json",
             R"({"fx": 1e308, "fy": 1e308, "cx": 1e308, "cy": 1e308, "depth_scale": 1e308})");
  write_text(t / "data" / "scale" / "camera.json", R"({"fx": 525, "fy": 525, "cx": 32, "cy": 24, "depth_scale": 2})");
  write_text(t / "data" / "good" / "camera.json", R"({"fx": 60, "fy": 60, "cx": 32, "cy": 24, "depth_scale": 0.001})");
  const std::string build = "build " + q(t / "data") + " --out " + q(t / "out") + kFaultSets;
  for (int run = 0; run < 2; ++run) {
    SCOPED_TRACE("run " + std::to_string(run));
    const RunResult r = run_gtbuild(build);
    EXPECT_EQ(r.status, 1) << r.output;
    EXPECT_THAT(r.output, HasSubstr("fx/camera.json: fx must lie in [1, 1e+06] px, got 1e+29"));
    EXPECT_THAT(r.output, HasSubstr("cx/camera.json: cx must lie in [-1e+06, 1e+06] px, got 1e+300"));
    EXPECT_THAT(r.output, HasSubstr("all/camera.json: fx must lie in [1, 1e+06] px, got 1e+308"));
    EXPECT_THAT(r.output, HasSubstr("scale/camera.json: depth_scale must lie in [0, 1] m per unit, got 2"));
    EXPECT_THAT(r.output, Not(HasSubstr("out of range")));
    EXPECT_THAT(r.output, HasSubstr("1 of 5 sequences complete"));
    const json coco = json::parse(slurp(t / "out" / "coco.json"));
    EXPECT_GT(coco["images"].size(), 0u);  // good's frames
  }
}

// ---------------------------------------------------------------- case 10

/// A 16-bit grey PNG of w x h zeros, written row by row (never whole in memory):
/// 8000 x 8000 is 128 MB decoded and about 124 KB on disk.
void write_zero_png(const fs::path& file, std::uint32_t w, std::uint32_t h) {
  std::string png("\x89PNG\r\n\x1a\n", 8);
  auto chunk = [&](const char* type, const std::string& data) {
    std::string c;
    for (int s = 24; s >= 0; s -= 8) c += static_cast<char>((data.size() >> s) & 0xff);
    std::string body = std::string(type, 4) + data;
    const uLong crc = crc32(0, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size()));
    c += body;
    for (int s = 24; s >= 0; s -= 8) c += static_cast<char>((crc >> s) & 0xff);
    png += c;
  };
  std::string ihdr;
  for (std::uint32_t v : {w, h})
    for (int s = 24; s >= 0; s -= 8) ihdr += static_cast<char>((v >> s) & 0xff);
  ihdr += std::string("\x10\x00\x00\x00\x00", 5);  // 16-bit, grey, deflate, no filter method, no interlace
  chunk("IHDR", ihdr);
  z_stream z{};
  deflateInit(&z, 9);
  const std::string row(1 + 2 * w, '\0');
  std::string out;
  std::vector<unsigned char> buf(1 << 16);
  for (std::uint32_t y = 0; y <= h; ++y) {
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(row.data()));
    z.avail_in = y < h ? static_cast<uInt>(row.size()) : 0;
    const int flush = y < h ? Z_NO_FLUSH : Z_FINISH;
    do {
      z.next_out = buf.data();
      z.avail_out = static_cast<uInt>(buf.size());
      deflate(&z, flush);
      out.append(reinterpret_cast<char*>(buf.data()), buf.size() - z.avail_out);
    } while (z.avail_out == 0);
  }
  deflateEnd(&z);
  chunk("IDAT", out);
  chunk("IEND", "");
  write_text(file, png);
}

TEST(FaultLimits, ADecompressionBombIsRefusedFromItsHeader) {
  // Three 124 KB depth PNGs of 8000 x 8000 px took 6.0 GB and 37 s, exit 0.
  TempDir t;
  for (const char* stem : {"0000", "0001", "0002"})
    write_zero_png(t / "data" / "bomb" / "depth" / (std::string(stem) + ".png"), 8000, 8000);
  ASSERT_LT(fs::file_size(t / "data" / "bomb" / "depth" / "0000.png"), 200000u);
  make_fault_dataset(t / "data", {"fine"});
  const std::string build = "build " + q(t / "data") + " --out " + q(t / "out") + kFaultSets;
  RunResult r = run_gtbuild(build);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("bomb/depth/0000.png: image of 8000x8000 = 64000000 pixels exceeds "
                                  "Input.MaxPixels = 16777216 (refused before decoding"));
  EXPECT_TRUE(fs::exists(t / "out" / "fine" / "stats.json"));
  // The memory budget, when the pixel count is allowed.
  r = run_gtbuild(build + " --set Input.MaxPixels=67108864");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("decoding the 8000x8000 image takes 123 MiB (1 channels of 16 bits), more than "
                                  "Input.MaxImageMiB = 64"));
  // Out of the items' ranges.
  r = run_gtbuild(build + " --set Input.MaxPixels=0");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("config item 'Input.MaxPixels': 0 is out of range [1, 67108864]"));
}

// ---------------------------------------------------------------- case 11

bool valid_utf8(const std::string& s) {
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    const std::size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
    if (n == 0 || i + n > s.size()) return false;
    for (std::size_t k = 1; k < n; ++k)
      if ((static_cast<unsigned char>(s[i + k]) >> 6) != 0x2) return false;
    i += n;
  }
  return true;
}

TEST(FaultLimits, TheReportIsValidUtf8WhenAMessageQuotesInvalidBytes) {
  TempDir t;
  make_fault_dataset(t / "data", {"seqA", "seqB"});
  write_text(t / "data" / "seqA" / "edits.json", "{\"edits\": [\xff\xfe]}");
  const RunResult r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + kFaultSets);
  EXPECT_EQ(r.status, 1) << r.output;
  const std::string html = slurp(t / "out" / "report" / "index.html");
  EXPECT_THAT(html, HasSubstr("seqA/edits.json"));
  EXPECT_TRUE(valid_utf8(html));
  EXPECT_THAT(html, HasSubstr("\xEF\xBF\xBD"));  // U+FFFD for each invalid byte
}

TEST(FaultLimits, ATruncatedJpegIsRefused) {
  TempDir t;
  make_fault_dataset(t / "data", {"cut", "whole"});
  RgbImage rgb(kFaultW, kFaultH);
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = {static_cast<std::uint8_t>(i * 7), 80, 200};
  const Bytes jpg = encode_rgb_jpeg(rgb, 90);
  for (const char* seq : {"cut", "whole"})
    for (const char* stem : {"0000", "0001", "0002"}) {
      Bytes b = jpg;
      if (std::string(seq) == "cut" && std::string(stem) == "0001") b.resize(b.size() / 2);
      write_file_atomic(t / "data" / seq / "rgb" / (std::string(stem) + ".jpg"), b);
    }
  const RunResult r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + kFaultSets);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("cut/rgb/0001.jpg: truncated JPEG: no end-of-image marker"));
  EXPECT_TRUE(fs::exists(t / "out" / "whole" / "stats.json")) << r.output;
}

TEST(FaultLimits, SynthRefusesZeroSequences) {
  TempDir t;
  const RunResult r = run_gtbuild("synth --out " + q(t / "d") + " --reference " + q(t / "r") + " --sequences 0 -q");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("synth: --sequences must be >= 1, got 0"));
  EXPECT_FALSE(fs::exists(t / "d"));
}

TEST(FaultLimits, ConfigListChecksTheSetValues) {
  for (const char* flag : {"--list", "--markdown", ""}) {
    SCOPED_TRACE(flag);
    const RunResult r = run_gtbuild(std::string("config ") + flag + " --set GT.MaxDist=-1");
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("config item 'GT.MaxDist': -1 is out of range (0, 100]"));
  }
}

TEST(FaultLimits, AnIncompleteRawBesideFilteredFailsTheSequence) {
  TempDir t;
  make_fault_dataset(t / "data", {"seqA", "seqB"});
  const fs::path seq = t / "data" / "seqA";
  fs::create_directories(seq / "filtered");
  for (const char* stem : {"0000", "0001", "0002"})
    fs::copy_file(seq / "depth" / (std::string(stem) + ".png"), seq / "filtered" / (std::string(stem) + ".png"));
  fs::create_directories(t / "data" / "seqA" / "raw" / "0000");
  fs::copy_file(t / "data" / "seqA" / "depth" / "0000.png", t / "data" / "seqA" / "raw" / "0000" / "0.png");
  const RunResult r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + kFaultSets);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("seqA/raw/0001: missing burst (raw/ lacks this frame)"));
  EXPECT_TRUE(fs::exists(t / "out" / "seqB" / "stats.json"));
}

TEST(FaultLimits, EvalBoundsHaveTheDocumentedMessages) {
  TempDir t;
  fs::create_directories(t / "ref");
  fs::create_directories(t / "labels");
  const std::string base = "eval --reference " + q(t / "ref") + " --labels " + q(t / "labels");
  for (const char* v : {"0", "-1"}) {
    const RunResult r = run_gtbuild(base + " --max-dist " + v);
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr(std::string("--max-dist ") + v + ": must be > 0 (metres)"));
    EXPECT_LT(r.output.size(), 300u) << r.output;
  }
  for (const char* v : {"inf", "nan", "1e999", "x"}) {
    const RunResult r = run_gtbuild(base + " --max-dist " + v);
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr(std::string("--max-dist ") + v + ": must be a finite number of metres > 0"));
  }
  const RunResult w = run_gtbuild(base + " --worst -1");
  EXPECT_EQ(w.status, 2) << w.output;
  EXPECT_THAT(w.output, HasSubstr("--worst -1: must be an integer from 0 to 1000000 (frames to list)"));
  EXPECT_THAT(w.output, Not(HasSubstr("e+308")));
}

}  // namespace
}  // namespace gtbuild::test

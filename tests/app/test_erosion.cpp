// No erosion (issue 18): in a static 10-object synthetic sequence with the
// realistic (kinect) noise, built from its single frames (depth/, the noisiest
// input) with the defaults, the pixels of object 1 (label 2) that are defined
// but labelled 0 in the last frame are no more than in the frame after its
// placement plus an allowance of 0.5% of its pixels. The report's rule
// (GT.LabelMemory false) exceeds it: the test tells the two apart.
#include <gtest/gtest.h>

#include <cstdio>

#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"
#include "gtbuild/synth/synth.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {
namespace fs = std::filesystem;
using test::q;
using test::TempDir;

struct Lost {
  std::int64_t pixels = 0;  ///< reference pixels of object 1 in the frame
  std::int64_t lost = 0;    ///< of those, defined in the frame's depth and labelled 0
};

Lost lost_of_object_1(const fs::path& data, const fs::path& ref, const fs::path& out, const std::string& stem) {
  const LabelImage r = test::read_labels(ref / (stem + ".png"));
  const LabelImage s = test::read_labels(out / "labels" / (stem + ".png"));
  const fs::path depth_file = data / "depth" / (stem + ".png");
  const DepthImage d = decode_depth_png(read_file(depth_file), 0.001, depth_file.string());
  Lost l;
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (r[i] != 2) continue;
    ++l.pixels;
    if (d[i] > 0.0f && s[i] == kLabelNone) ++l.lost;
  }
  return l;
}

class Erosion : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    synth::SynthConfig c;
    c.seed = 4;
    c.sequences = 1;  // sequence 0 is a table scene
    c.objects_min = c.objects_max = 10;
    c.raw_share = 0.0;
    c.bump_probability = 0.0;  // static: nothing moves but what is placed
    synth::write_corpus(c, *dir_ / "data", *dir_ / "ref");
    for (const auto& e : fs::recursive_directory_iterator(*dir_ / "data"))
      if (e.is_directory() && e.path().filename() == "filtered") seq_ = e.path().parent_path();
    ASSERT_FALSE(seq_.empty());
    fs::remove_all(seq_ / "filtered");  // build from the single frames
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }

  /// Object 1's losses in frame 3 (the frame after its placement) and the last frame (11).
  std::pair<Lost, Lost> run(const std::string& out, const std::string& sets) {
    const auto r =
        test::run_gtbuild("-q build " + q(*dir_ / "data") + " --out " + q(*dir_ / out) +
                          " --set Output.Overlay=false --set Output.Coco=false --set Output.Report=false" + sets);
    EXPECT_EQ(r.status, 0) << r.output;
    const fs::path rel = fs::relative(seq_, *dir_ / "data");
    const fs::path ref = *dir_ / "ref" / rel, built = *dir_ / out / rel;
    return {lost_of_object_1(seq_, ref, built, "0002"), lost_of_object_1(seq_, ref, built, "0010")};
  }

  static TempDir* dir_;
  static fs::path seq_;
};
TempDir* Erosion::dir_ = nullptr;
fs::path Erosion::seq_;

TEST_F(Erosion, EarlierObjectsDoNotErode) {
  const auto [after, last] = run("out", "");
  std::printf("object 1: %lld px in frame 3, %lld lost; %lld px in frame 11, %lld lost\n",
              static_cast<long long>(after.pixels), static_cast<long long>(after.lost),
              static_cast<long long>(last.pixels), static_cast<long long>(last.lost));
  ASSERT_GT(after.pixels, 300);
  ASSERT_GT(last.pixels, 300);
  const double allowance = 0.005 * static_cast<double>(after.pixels);
  EXPECT_LE(static_cast<double>(last.lost), static_cast<double>(after.lost) + allowance);
}

TEST_F(Erosion, TheReportsRuleErodes) {
  const auto [after, last] = run("out-report", " --set GT.LabelMemory=false");
  std::printf("report's rule, object 1: %lld px in frame 3, %lld lost; %lld px in frame 11, %lld lost\n",
              static_cast<long long>(after.pixels), static_cast<long long>(after.lost),
              static_cast<long long>(last.pixels), static_cast<long long>(last.lost));
  const double allowance = 0.005 * static_cast<double>(after.pixels);
  EXPECT_GT(static_cast<double>(last.lost), static_cast<double>(after.lost) + allowance);
}

}  // namespace
}  // namespace gtbuild

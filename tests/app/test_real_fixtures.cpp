// The real fixtures with the default configuration (their READMEs say what a
// correct build does with them):
//   - kinect-static-pairs: in frame 0001 of every pair, >= 99.95% of the marked
//     background pixels keep label 1 (none lost to 0 by noise, none given to
//     an object); the report's rule (GT.LabelMemory false) does not;
//   - kinect-moved: refused as camera motion, in both input forms.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdio>

#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"
#include "gtbuild/io/pcd_io.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {
namespace fs = std::filesystem;
using json = nlohmann::json;
using test::q;
using test::TempDir;

const char* const kPairs[] = {"learn17-learn18", "learn2-learn3", "learn27-learn28",
                              "learn33-learn34", "test36-test37", "test51-test52"};

struct Kept {
  std::int64_t marked = 0, background = 0, none = 0, object = 0;
  double share() const { return static_cast<double>(background) / static_cast<double>(marked); }
};

/// Frame 0001's labels on the marked pixels of every pair, built with `sets`.
std::vector<Kept> build_pairs(const TempDir& t, const std::string& out, const std::string& sets) {
  const fs::path data = fs::path(GTBUILD_SOURCE_DIR) / "tests/data/kinect-static-pairs";
  const auto r = test::run_gtbuild("-q build " + q(data) + " --out " + q(t / out) +
                                   " --set Motion.Action=ignore --set Output.Overlay=false --set Output.Coco=false"
                                   " --set Output.Report=false" +
                                   sets);
  EXPECT_EQ(r.status, 0) << r.output;
  std::vector<Kept> kept;
  for (const char* name : kPairs) {
    const LabelImage marks = test::read_labels(data / name / "background.png");
    const LabelImage labels = test::read_labels(t / out / name / "labels/0001.png");
    Kept k;
    for (std::size_t i = 0; i < marks.size(); ++i) {
      if (marks[i] != 255) continue;
      ++k.marked;
      if (labels[i] == kLabelBackground)
        ++k.background;
      else if (labels[i] == kLabelNone)
        ++k.none;
      else
        ++k.object;
    }
    kept.push_back(k);
  }
  return kept;
}

TEST(RealFixtures, StaticPairsKeepTheirBackground) {
  TempDir t;
  const std::vector<Kept> kept = build_pairs(t, "out", "");
  for (std::size_t i = 0; i < kept.size(); ++i) {
    const Kept& k = kept[i];
    std::printf("%-16s marked %lld: kept %.4f%%, to 0 %.4f%%, to an object %.4f%%\n", kPairs[i],
                static_cast<long long>(k.marked), 100.0 * k.share(), 100.0 * k.none / k.marked,
                100.0 * k.object / k.marked);
    EXPECT_GT(k.marked, 100000) << kPairs[i];
    EXPECT_GE(k.share(), 0.9995) << kPairs[i];
  }
}

TEST(RealFixtures, StaticPairsLoseBackgroundWithTheReportsRule) {
  // The same build with the report's S_k = S_{k-1} rule: noise sets some pair's
  // pixels to 0 for good (the erosion that the label memory removes).
  TempDir t;
  const std::vector<Kept> kept = build_pairs(t, "out", " --set GT.LabelMemory=false");
  double worst = 1.0;
  for (const Kept& k : kept) worst = std::min(worst, k.share());
  EXPECT_LT(worst, 0.9995);
}

}  // namespace
}  // namespace gtbuild

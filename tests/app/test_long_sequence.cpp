// Resource limits (issue 9): the per-frame statistics of a long sequence grow
// with its frames, not with frames squared. Each frame lists the labels present
// in it; before, it listed every object label 2..k, so a 10,000-frame sequence
// needed 5·10^7 entries (about 2 GB while writing stats.json). Measured for
// real in docs/performance.md ("Memory").
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace gtbuild::test {
namespace {

using json = nlohmann::json;

TEST(LongSequence, FrameStatisticsListOnlyTheLabelsPresent) {
  TempDir t;
  const int w = 16, h = 12, frames = 600;
  // Frame 0 the empty scene, frame 1 a box that stays: labels 1 and 2 only, in every later frame.
  DepthImage empty(w, h, 1.0f), box(w, h, 1.0f);
  for (int v = 3; v < 9; ++v)
    for (int u = 4; u < 10; ++u) box(u, v) = 0.8f;
  const fs::path depth = t / "data" / "seq" / "depth";
  write_depth(depth / "00000.png", empty);
  write_depth(depth / "00001.png", box);
  for (int i = 2; i < frames; ++i) {
    char name[16];
    std::snprintf(name, sizeof name, "%05d.png", i);
    fs::create_hard_link(depth / "00001.png", depth / name);
  }
  const RunResult r = run_gtbuild("build " + (t / "data").string() + " --out " + (t / "out").string() +
                                  " -q --threads 2" + test::handmade() + " --set Motion.Action=ignore"
                                  " --set GT.minConnectedComponentSize=4");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string text = slurp(t / "out" / "seq" / "stats.json");
  const json stats = json::parse(text);
  ASSERT_EQ(stats.at("frame_stats").size(), static_cast<std::size_t>(frames));
  for (const json& f : stats.at("frame_stats")) {
    const json& per = f.at("pixels_per_label");
    EXPECT_LE(per.size(), 2u) << f.at("stem");
    for (const auto& [label, n] : per.items()) EXPECT_GT(n.get<std::int64_t>(), 0) << f.at("stem") << " " << label;
  }
  EXPECT_EQ(stats["frame_stats"][1]["pixels_per_label"]["2"], 36);
  EXPECT_EQ(stats["frame_stats"][frames - 1]["pixels_per_label"]["2"], 36);
  // Linear in the frames: about 1 KB per frame (it was ~4 KB per frame at frame 600 and growing).
  EXPECT_LT(text.size(), static_cast<std::size_t>(frames) * 1500);
  // An incremental run reads it back and writes the corpus statistics as the first run did.
  const std::string csv = slurp(t / "out" / "frames.csv");
  const RunResult again = run_gtbuild("build " + (t / "data").string() + " --out " + (t / "out").string() +
                                      " --threads 2" + test::handmade() + " --set Motion.Action=ignore"
                                      " --set GT.minConnectedComponentSize=4");
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(slurp(t / "out" / "seq" / "stats.json"), text);
  EXPECT_NE(again.output.find("1 skipped"), std::string::npos) << again.output;
  EXPECT_EQ(slurp(t / "out" / "frames.csv"), csv);  // from the statistics read back
}

}  // namespace
}  // namespace gtbuild::test

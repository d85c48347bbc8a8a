// A failing frame in the middle of a sequence: the stages keep the earliest
// frame's error instead of throwing through TBB (which leaks the frames in
// flight, found by LeakSanitizer), and the reason a build gives is that of
// the earliest broken frame whatever the thread count.
#include <gtest/gtest.h>

#include <tbb/parallel_for.h>

#include <nlohmann/json.hpp>

#include <stdexcept>
#include <string>

#include "pipeline/failures.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {
namespace fs = std::filesystem;
using test::q;
using test::TempDir;

TEST(PipelineFailure, KeepsTheEarliestFrameAndSkipsTheFramesAfterIt) {
  for (int trial = 0; trial < 20; ++trial) {
    PipelineFailure failure;
    std::atomic<int> ran{0};
    tbb::parallel_for(0, 200, [&](int i) {
      failure.run(static_cast<std::size_t>(i), [&] {
        ++ran;
        if (i == 150 || i == 37 || i == 71) throw std::runtime_error("frame " + std::to_string(i));
      });
    });
    EXPECT_FALSE(failure.skip(36));
    EXPECT_TRUE(failure.skip(37));
    EXPECT_TRUE(failure.skip(199));
    EXPECT_GE(ran.load(), 38);  // every frame before the failure ran
    try {
      failure.rethrow();
      ADD_FAILURE() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "frame 37");
    }
  }
  PipelineFailure none;
  EXPECT_FALSE(none.skip(1000000));
  EXPECT_NO_THROW(none.rethrow());
}

TEST(PipelineFailure, BuildNamesTheEarliestBrokenFrameForAnyThreadCount) {
  TempDir t;
  DepthImage empty = test::flat(64, 48, 1.5f);
  std::vector<DepthImage> frames(8, empty);
  for (std::size_t k = 1; k < frames.size(); ++k)
    test::paint(frames[k], 2 + 6 * static_cast<int>(k), 10, 6 + 6 * static_cast<int>(k), 20, 1.2f);
  test::write_sequence(t / "data/seq", frames);
  for (const char* broken : {"0003.png", "0006.png"}) {
    Bytes b = read_file(t / "data/seq/depth" / broken);
    b.resize(b.size() / 2);  // truncated PNG
    write_file_atomic(t / "data/seq/depth" / broken, b);
  }
  for (const char* threads : {"1", "2"}) {
    const fs::path out = t / (std::string("out") + threads);
    const test::RunResult r = test::run_gtbuild(std::string("--threads ") + threads + " -q build " + q(t / "data") +
                                                test::handmade() + " --out " + q(out));
    EXPECT_EQ(r.status, 1) << r.output;
    const auto stats = nlohmann::json::parse(test::slurp(out / "dataset_stats.json"));
    const std::string reason = stats.dump();
    EXPECT_NE(reason.find("0003.png"), std::string::npos) << reason;
    EXPECT_EQ(reason.find("0006.png"), std::string::npos) << reason;
    EXPECT_FALSE(fs::exists(out / "seq")) << "a failed sequence leaves nothing behind";
  }
}

}  // namespace
}  // namespace gtbuild

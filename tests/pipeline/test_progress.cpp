// The progress line: frames done, share, frames per second, elapsed time and,
// while a build runs, the time left at that rate (ETA).
#include <gtest/gtest.h>

#include "pipeline/progress.hpp"

namespace gtbuild {
namespace {

TEST(Progress, LineGivesRateAndTimeLeftAtThatRate) {
  // 50 of 200 frames in 10 s: 5 frames/s, 150 frames left -> 30 s.
  EXPECT_EQ(progress_line(50, 200, 10.0, false), "gtbuild: 50/200 frames (25%), 5.0 frames/s, 10.0 s, ETA 30 s");
  // 10 of 1000 in 4 s: 2.5 frames/s, 990 left -> 396 s = 6 min 36 s.
  EXPECT_EQ(progress_line(10, 1000, 4.0, false), "gtbuild: 10/1000 frames (1%), 2.5 frames/s, 4.0 s, ETA 6 min 36 s");
  // 1 of 10000 in 2 s: 9999 frames left at 0.5 frames/s -> 19998 s = 5 h 33 min (18 s left over).
  EXPECT_EQ(progress_line(1, 10000, 2.0, false), "gtbuild: 1/10000 frames (0%), 0.5 frames/s, 2.0 s, ETA 5 h 33 min");
  // A fraction of a second left is rounded up: never "ETA 0 s" before the end.
  EXPECT_EQ(progress_line(99, 100, 9.9, false), "gtbuild: 99/100 frames (99%), 10.0 frames/s, 9.9 s, ETA 1 s");
}

TEST(Progress, NoTimeLeftBeforeTheFirstFrameNorInTheFinalLine) {
  EXPECT_EQ(progress_line(0, 40, 3.0, false), "gtbuild: 0/40 frames (0%), 0.0 frames/s, 3.0 s");
  EXPECT_EQ(progress_line(40, 40, 8.0, true), "gtbuild: 40/40 frames (100%), 5.0 frames/s, 8.0 s");
  EXPECT_EQ(progress_line(0, 0, 0.0, true), "gtbuild: 0/0 frames (100%), 0.0 frames/s, 0.0 s");
}

}  // namespace
}  // namespace gtbuild

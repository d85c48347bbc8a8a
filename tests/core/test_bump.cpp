// Bumped objects (Bump.Recover) on hand-made frames whose truth is known: a
// box on a wall-like support is shifted (or turned) while a new object is
// placed. The reference is the geometry itself: where the box is now.
#include <gtest/gtest.h>

#include <cmath>

#include "gtbuild/core/bump.hpp"
#include "gtbuild/core/clustering.hpp"
#include "gtbuild/core/labeler.hpp"
#include "gtbuild/core/sequence_labeler.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

using test::count;
using test::flat;
using test::paint;

constexpr int W = 160, H = 120;
constexpr float kSupport = 1.5f, kBox = 1.4f, kNew = 1.3f;

CameraIntrinsics small_camera() {
  CameraIntrinsics c;
  c.fx = c.fy = 131.25;
  c.cx = 79.5;
  c.cy = 59.5;
  return c;
}

LabelConfig config(bool recover) {
  LabelConfig c;
  c.min_component_size = 10;
  c.bump.recover = recover;
  return c;
}

ClusterMap pixel_clusters(const DepthImage& d, double dmax) {
  const Mask valid = valid_mask(d, dmax);
  const CameraIntrinsics cam = small_camera();
  const RgbImage no_rgb;
  return make_clusterer(test::handmade_config().cluster)->cluster(FrameView{d, no_rgb, cam, valid});
}

struct BumpRun {
  LabelImage s2, s3;
  FrameCounters c3;
};

/// Frames 1 (empty), 2 (box placed), 3 (`f3`: box moved, new object placed).
BumpRun run(const DepthImage& f1, const DepthImage& f2, const DepthImage& f3, const LabelConfig& cfg) {
  MotionConfig motion;
  motion.action = MotionAction::ignore;
  const CameraIntrinsics cam = small_camera();
  BumpRun r;
  LabelImage s1 = first_labels(classify_first(f1, cfg));
  DepthImage background;
  update_background_depth(background, s1, f1);
  LabelStep step2 = label_step(s1, f1, f2, pixel_clusters(f2, cfg.max_dist), cfg, motion, 2, cam, background);
  r.s2 = step2.labels;
  update_background_depth(background, r.s2, f2);
  LabelStep step3 = label_step(r.s2, f2, f3, pixel_clusters(f3, cfg.max_dist), cfg, motion, 3, cam, background);
  r.s3 = std::move(step3.labels);
  r.c3 = step3.counters;
  return r;
}

/// Pixels where `labels` == value inside [u0, u1) x [v0, v1).
std::int64_t count_in(const LabelImage& labels, std::uint16_t value, int u0, int v0, int u1, int v1) {
  std::int64_t n = 0;
  for (int v = v0; v < v1; ++v)
    for (int u = u0; u < u1; ++u) n += labels(u, v) == value;
  return n;
}

TEST(Bump, ShiftedBoxKeepsItsLabelAndItsOldPlaceIsBackgroundAgain) {
  const DepthImage f1 = flat(W, H, kSupport);
  DepthImage f2 = f1, f3 = f1;
  paint(f2, 40, 40, 70, 70, kBox);
  paint(f3, 46, 40, 76, 70, kBox);    // shifted by 6 px: 6 * 1.4 m / 131.25 px = 6.4 cm
  paint(f3, 110, 40, 140, 70, kNew);  // the new object
  const BumpRun r = run(f1, f2, f3, config(true));
  ASSERT_EQ(count(r.s2, 2), 900);
  ASSERT_EQ(r.c3.bumps.size(), 1u);
  EXPECT_TRUE(r.c3.bumps[0].accepted);
  EXPECT_EQ(r.c3.bumps[0].label, 2);
  EXPECT_NEAR(r.c3.bumps[0].shift_m, 6 * 1.4 / 131.25, 0.004);
  // The box where it is now, the new object where it was put, the vacated strip background.
  EXPECT_EQ(count_in(r.s3, 2, 46, 40, 76, 70), 900);
  EXPECT_EQ(count(r.s3, 2), 900);
  EXPECT_EQ(count_in(r.s3, 3, 110, 40, 140, 70), 900);
  EXPECT_EQ(count(r.s3, 3), 900);
  EXPECT_EQ(count_in(r.s3, 1, 40, 40, 46, 70), 180);
  EXPECT_EQ(count(r.s3, 0), 0);
  EXPECT_EQ(r.c3.bumps[0].moved_pixels, 900);
  EXPECT_EQ(r.c3.bumps[0].restored_background, 180);
}

TEST(Bump, ABumpedObjectKeepsItsPixelsInTheLabelMemory) {
  // A box with a slanted top (4 mm nearer per column) shifted by 6 px: where
  // its new place overlaps the old one its depth got 24 mm farther (beyond the
  // noise, a disturbance, not a change), but the pixel's owner did not change. With GT.LabelMemory the box
  // keeps all its pixels in frame 3 and in the frame after (its owner surface
  // follows it), as in the report's rule with bump recovery.
  auto box = [](DepthImage& d, int u0) {
    for (int v = 40; v < 70; ++v)
      for (int u = u0; u < u0 + 30; ++u) d(u, v) = kBox - 0.004f * static_cast<float>(u - u0);
  };
  const DepthImage f1 = flat(W, H, kSupport);
  DepthImage f2 = f1, f3 = f1;
  box(f2, 40);
  box(f3, 46);
  paint(f3, 110, 40, 140, 70, kNew);
  const std::vector<DepthImage> frames{f1, f2, f3, f3};
  MotionConfig motion;
  motion.action = MotionAction::ignore;
  for (const bool memory : {true, false}) {
    LabelConfig cfg = config(true);
    cfg.label_memory = memory;
    SequenceLabeler seq(cfg, motion);
    std::vector<LabelImage> s;
    std::vector<FrameCounters> c;
    for (const DepthImage& d : frames) {
      const ClusterMap m = pixel_clusters(d, cfg.max_dist);
      SequenceStep step = seq.push({d, &m, small_camera()});
      s.push_back(std::move(step.labels));
      c.push_back(step.counters);
    }
    ASSERT_EQ(c[2].bumps.size(), 1u) << memory;
    EXPECT_TRUE(c[2].bumps[0].accepted) << memory;
    EXPECT_EQ(count_in(s[2], 2, 46, 40, 76, 70), 900) << memory;
    EXPECT_EQ(count_in(s[3], 2, 46, 40, 76, 70), 900) << memory;
    EXPECT_EQ(count(s[3], 3), 900) << memory;
  }
}

TEST(Bump, ReportRuleGivesTheVacatedPixelsZeroAndTheMovedIntoPixelsToTheNewObject) {
  const DepthImage f1 = flat(W, H, kSupport);
  DepthImage f2 = f1, f3 = f1;
  paint(f2, 40, 40, 70, 70, kBox);
  paint(f3, 46, 40, 76, 70, kBox);
  paint(f3, 110, 40, 140, 70, kNew);
  const BumpRun r = run(f1, f2, f3, config(false));
  EXPECT_TRUE(r.c3.bumps.empty());
  EXPECT_EQ(count_in(r.s3, 0, 40, 40, 46, 70), 180);  // disturbed
  EXPECT_EQ(count_in(r.s3, 3, 70, 40, 76, 70), 180);  // changed: voted for the new object
  EXPECT_EQ(count(r.s3, 2), 900 - 180);
  EXPECT_EQ(count(r.s3, 3), 900 + 180);
}

TEST(Bump, TurnedBoxIsFoundAtItsNewPose) {
  // The box turned by 8 degrees about its centre (in the support plane) and shifted.
  const DepthImage f1 = flat(W, H, kSupport);
  DepthImage f2 = f1, f3 = f1;
  paint(f2, 40, 40, 70, 70, kBox);
  const double a = 8.0 * 3.14159265358979 / 180.0, cu = 54.5 + 6, cv = 54.5;
  LabelImage truth(W, H, 0);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      // Inverse rotation of the pixel centre into the box's frame.
      const double du = u - cu, dv = v - cv;
      const double x = std::cos(a) * du + std::sin(a) * dv, y = -std::sin(a) * du + std::cos(a) * dv;
      if (std::abs(x) < 15.0 && std::abs(y) < 15.0) {
        f3(u, v) = kBox;
        truth(u, v) = 2;
      }
    }
  paint(f3, 110, 40, 140, 70, kNew);
  const BumpRun r = run(f1, f2, f3, config(true));
  ASSERT_EQ(r.c3.bumps.size(), 1u);
  ASSERT_TRUE(r.c3.bumps[0].accepted);
  EXPECT_NEAR(std::abs(r.c3.bumps[0].rotation_deg), 8.0, 1.5);
  std::int64_t inter = 0, uni = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    inter += truth[i] == 2 && r.s3[i] == 2;
    uni += truth[i] == 2 || r.s3[i] == 2;
  }
  EXPECT_GE(static_cast<double>(inter) / static_cast<double>(uni), 0.95);
  EXPECT_EQ(count(r.s3, 3), 900);  // nothing of the box went to the new object
}

TEST(Bump, RemovedObjectIsNotFoundElsewhere) {
  // The box is taken away (its pixels see the support again) while a new
  // object is placed: no motion explains it; the report's rule applies.
  const DepthImage f1 = flat(W, H, kSupport);
  DepthImage f2 = f1, f3 = f1;
  paint(f2, 40, 40, 70, 70, kBox);
  paint(f3, 110, 40, 140, 70, kNew);
  const BumpRun r = run(f1, f2, f3, config(true));
  ASSERT_EQ(r.c3.bumps.size(), 1u);
  EXPECT_FALSE(r.c3.bumps[0].accepted);
  EXPECT_EQ(count_in(r.s3, 0, 40, 40, 70, 70), 900);
  EXPECT_EQ(count(r.s3, 2), 0);
  EXPECT_EQ(count(r.s3, 3), 900);
}

TEST(Bump, ObjectThatDidNotMoveIsNotExamined) {
  const DepthImage f1 = flat(W, H, kSupport);
  DepthImage f2 = f1, f3 = f1;
  paint(f2, 40, 40, 70, 70, kBox);
  paint(f3, 40, 40, 70, 70, kBox);
  paint(f3, 110, 40, 140, 70, kNew);
  const BumpRun r = run(f1, f2, f3, config(true));
  EXPECT_TRUE(r.c3.bumps.empty());
  EXPECT_EQ(count(r.s3, 2), 900);
  EXPECT_EQ(count(r.s3, 3), 900);
}

TEST(Bump, BackgroundDepthMemoryKeepsTheLastBackgroundDepth) {
  DepthImage memory;
  DepthImage d1 = flat(4, 1, 1.0f);
  LabelImage s1(4, 1, 1);
  s1[3] = 0;
  update_background_depth(memory, s1, d1);
  EXPECT_FLOAT_EQ(memory[0], 1.0f);
  EXPECT_FLOAT_EQ(memory[3], 0.0f);  // not background: unknown
  DepthImage d2 = flat(4, 1, 0.8f);
  LabelImage s2(4, 1, 1);
  s2[0] = 2;  // an object now: the memory keeps the background's depth
  update_background_depth(memory, s2, d2);
  EXPECT_FLOAT_EQ(memory[0], 1.0f);
  EXPECT_FLOAT_EQ(memory[1], 0.8f);
  EXPECT_FLOAT_EQ(memory[3], 0.8f);
}

TEST(Bump, InvalidSettingsAreRefused) {
  const DepthImage d = flat(8, 8, 1.0f);
  const LabelImage s(8, 8, 1);
  const Changes ch = detect_changes(d, d, LabelConfig{});
  const CameraIntrinsics cam = small_camera();
  BumpConfig b;
  b.min_fit = 0.0;
  EXPECT_THROW(find_bumped_objects({s, d, d, ch, cam}, LabelConfig{}, b), std::invalid_argument);
  b = BumpConfig{};
  b.max_shift = -1;
  EXPECT_THROW(find_bumped_objects({s, d, d, ch, cam}, LabelConfig{}, b), std::invalid_argument);
}

}  // namespace
}  // namespace gtbuild

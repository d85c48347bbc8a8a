// Algorithm 1 on small hand-made frames whose labels are known exactly.
#include <gtest/gtest.h>

#include "gtbuild/core/changes.hpp"
#include "gtbuild/core/clustering.hpp"
#include "gtbuild/core/labeler.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

using test::count;
using test::flat;
using test::paint;

constexpr int W = 64, H = 48;

// The hand-made sequences of the foundation: the report's rules (arp3d-tr4).
LabelConfig small_cc() {
  LabelConfig c = test::report_rules();
  c.min_component_size = 10;
  return c;
}

ClusterMap pixel_clusters(const DepthImage& d, double dmax) {
  const Mask valid = valid_mask(d, dmax);
  const CameraIntrinsics cam;
  const RgbImage no_rgb;
  return make_clusterer(test::handmade_config().cluster)->cluster(FrameView{d, no_rgb, cam, valid});
}

/// Run Algorithm 1 with the pixel method over `frames`; returns S_K.
LabelImage run(const std::vector<DepthImage>& frames, const LabelConfig& cfg,
               std::vector<FrameCounters>* out = nullptr) {
  MotionConfig motion;
  motion.action = MotionAction::ignore;
  LabelImage s = first_labels(classify_first(frames[0], cfg));
  for (std::size_t i = 1; i < frames.size(); ++i) {
    LabelStep step = label_step(s, frames[i - 1], frames[i], pixel_clusters(frames[i], cfg.max_dist), cfg, motion,
                                static_cast<std::uint16_t>(i + 1));
    s = std::move(step.labels);
    if (out) out->push_back(step.counters);
  }
  return s;
}

TEST(Labeler, FirstFrameIsBackgroundOnValidPixels) {
  DepthImage d = flat(W, H, 1.5f);
  paint(d, 0, 0, 5, 5, 0.0f);    // undefined
  paint(d, 10, 0, 15, 5, 2.5f);  // beyond d_max
  const LabelImage s = first_labels(classify_first(d, test::report_rules()));
  EXPECT_EQ(count(s, 0), 50);
  EXPECT_EQ(count(s, 1), W * H - 50);
  EXPECT_EQ(s(2, 2), 0);
  EXPECT_EQ(s(12, 2), 0);
}

TEST(Labeler, ObjectInFrontOfBackground) {
  DepthImage f1 = flat(W, H, 1.5f), f2 = f1;
  paint(f2, 10, 10, 30, 25, 1.2f);
  std::vector<FrameCounters> c;
  const LabelImage s = run({f1, f2}, small_cc(), &c);
  EXPECT_EQ(count(s, 2), 20 * 15);
  EXPECT_EQ(count(s, 1), W * H - 20 * 15);
  for (int v = 10; v < 25; ++v)
    for (int u = 10; u < 30; ++u) ASSERT_EQ(s(u, v), 2) << u << "," << v;
  EXPECT_EQ(c[0].changes.changed, 300);
  EXPECT_EQ(c[0].object_pixels, 300);
  EXPECT_EQ(c[0].changes.disturbed, 0);
}

TEST(Labeler, LaterObjectOccludesEarlierOne) {
  DepthImage f1 = flat(W, H, 1.5f), f2 = f1;
  paint(f2, 10, 10, 30, 25, 1.2f);
  DepthImage f3 = f2;
  paint(f3, 20, 15, 40, 35, 1.0f);  // in front of object 2 and of the background
  const LabelImage s = run({f1, f2, f3}, small_cc());
  EXPECT_EQ(s(15, 12), 2);  // object 2 where not occluded
  EXPECT_EQ(s(25, 20), 3);  // occluded part of object 2 is object 3 now
  EXPECT_EQ(s(35, 30), 3);  // object 3 over background
  EXPECT_EQ(count(s, 3), 20 * 20);
  EXPECT_EQ(count(s, 2), 20 * 15 - 10 * 10);
}

TEST(Labeler, UndefinedPixelsAreNone) {
  DepthImage f1 = flat(W, H, 1.5f), f2 = f1;
  paint(f2, 10, 10, 30, 25, 1.2f);
  paint(f2, 0, 40, 64, 48, 0.0f);  // a band that became undefined
  paint(f1, 40, 0, 50, 5, 0.0f);   // undefined before, defined (unchanged background) now
  const LabelImage s = run({f1, f2}, small_cc());
  EXPECT_EQ(s(5, 45), 0);
  // Newly defined pixels: not changed under the report's rule, S_{k-1} was 0 there.
  EXPECT_EQ(s(45, 2), 0);
  EXPECT_EQ(count(s, 2), 300);
}

TEST(Labeler, NewlyDefinedPixelsCountAsChangedWhenConfigured) {
  DepthImage f1 = flat(W, H, 1.5f), f2 = f1;
  paint(f1, 10, 10, 30, 25, 0.0f);  // a dark patch of the background: no depth in frame 1
  paint(f2, 10, 10, 30, 25, 1.2f);  // an object placed on it is seen
  LabelConfig cfg = small_cc();
  EXPECT_EQ(count(run({f1, f2}, cfg), 2), 0) << "report's rule: newly defined pixels are not changed";
  cfg.newly_defined_changed = true;
  EXPECT_EQ(count(run({f1, f2}, cfg), 2), 300);
}

TEST(Labeler, MaxDistanceCut) {
  DepthImage f1 = flat(W, H, 2.5f), f2 = f1;
  paint(f2, 0, 0, 64, 24, 1.5f);    // upper half: a near wall appears (changed, valid)
  paint(f2, 40, 30, 60, 40, 2.2f);  // an object beyond d_max = 2.0
  LabelConfig cfg = small_cc();
  const LabelImage s = run({f1, f2}, cfg);
  EXPECT_EQ(count(s, 1), 0) << "frame 1 lies beyond d_max entirely";
  EXPECT_EQ(count(s, 2), 64 * 24);
  EXPECT_EQ(s(50, 35), 0);
  cfg.max_dist = 3.0;
  const LabelImage s3 = run({f1, f2}, cfg);
  EXPECT_EQ(s3(50, 35), 2);
  EXPECT_EQ(s3(5, 45), 1);
}

TEST(Labeler, DisturbedPixelsGetNone) {
  DepthImage f1 = flat(W, H, 1.5f), f2 = f1;
  paint(f2, 10, 10, 30, 25, 1.2f);
  DepthImage f3 = f1;               // object 2 removed again: depth increases there
  paint(f3, 40, 30, 50, 40, 1.3f);  // and object 3 placed elsewhere
  std::vector<FrameCounters> c;
  const LabelImage s = run({f1, f2, f3}, small_cc(), &c);
  EXPECT_EQ(count(s, 2), 0);
  EXPECT_EQ(s(15, 15), 0);
  EXPECT_EQ(count(s, 0), 300);
  EXPECT_EQ(count(s, 3), 100);
  EXPECT_EQ(c[1].changes.disturbed, 300);
}

TEST(Labeler, ThresholdIsStrictAtExactlyTau) {
  // 16-bit mm depths: a change of exactly 10 mm is not larger than τ = 10 mm.
  DepthImage f1 = flat(W, H, 1.500f), f2 = f1;
  paint(f2, 0, 0, 20, 20, 1.490f);   // -10 mm
  paint(f2, 30, 0, 50, 20, 1.489f);  // -11 mm
  LabelConfig cfg = small_cc();
  const LabelImage s = run({f1, f2}, cfg);
  EXPECT_EQ(s(5, 5), 1);
  EXPECT_EQ(s(35, 5), 2);
}

TEST(Labeler, DepthDependentThreshold) {
  DepthImage f1 = flat(W, H, 1.0f), f2 = f1;
  paint(f1, 32, 0, 64, 48, 3.0f);
  paint(f2, 0, 0, 20, 20, 0.985f);   // 15 mm nearer at 1 m
  paint(f2, 40, 0, 60, 20, 2.985f);  // 15 mm nearer at 3 m
  LabelConfig cfg = small_cc();
  cfg.max_dist = 4.0;
  cfg.depth_quadratic = 0.001;  // τ(1 m) = 11 mm, τ(3 m) = 19 mm
  const LabelImage s = run({f1, f2}, cfg);
  EXPECT_EQ(s(5, 5), 2);
  EXPECT_EQ(s(45, 5), 1);
  EXPECT_NEAR(noise_model(cfg).tau(3.0), 0.019, 1e-12);
}

TEST(Labeler, SmallComponentsAreRemoved) {
  DepthImage f1 = flat(W, H, 1.5f), f2 = f1;
  paint(f2, 0, 0, 10, 10, 1.2f);   // 100 px
  paint(f2, 30, 0, 39, 11, 1.2f);  // 99 px
  LabelConfig cfg = test::report_rules();
  cfg.min_component_size = 100;
  std::vector<FrameCounters> c;
  const LabelImage s = run({f1, f2}, cfg, &c);
  EXPECT_EQ(s(5, 5), 2);
  EXPECT_EQ(s(35, 5), 1) << "the 99-pixel component is dropped and stays background";
  EXPECT_EQ(c[0].cc.removed_components, 1);
  EXPECT_EQ(c[0].cc.removed_pixels, 99);
  EXPECT_EQ(c[0].cc.kept_components, 1);
}

TEST(Labeler, DiagonalNeighboursJoinOnlyWithEightConnectivity) {
  DepthImage f1 = flat(W, H, 1.5f), f2 = f1;
  paint(f2, 0, 0, 6, 6, 1.2f);    // 36 px
  paint(f2, 6, 6, 12, 12, 1.2f);  // 36 px touching at a corner
  LabelConfig cfg = test::report_rules();
  cfg.min_component_size = 50;
  EXPECT_EQ(count(run({f1, f2}, cfg), 2), 72);
  cfg.connectivity = 4;
  EXPECT_EQ(count(run({f1, f2}, cfg), 2), 0);
}

// Cluster voting with a hand-made clustering: one cluster of 20 pixels.
struct VoteCase {
  int changed;  // of the cluster's 20 comparable pixels
  bool votes;
};

class ClusterVote : public ::testing::TestWithParam<VoteCase> {};

TEST_P(ClusterVote, AlphaDecides) {
  const VoteCase p = GetParam();
  DepthImage f1 = flat(W, H, 1.5f), f2 = f1;
  // Cluster 0: row 0, u = 0..19; the first `changed` pixels got nearer.
  for (int u = 0; u < p.changed; ++u) f2(u, 0) = 1.2f;
  ClusterMap m;
  m.ids = Image<std::int32_t>(W, H, -1);
  std::int32_t next = 1;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) m.ids(u, v) = (v == 0 && u < 20) ? 0 : next++;
  m.count = next;
  LabelConfig cfg = test::report_rules();
  cfg.min_component_size = 1;
  MotionConfig motion;
  const LabelImage s1 = first_labels(classify_first(f1, cfg));
  const LabelStep step = label_step(s1, f1, f2, m, cfg, motion, 2);
  const std::int64_t expected = p.votes ? 20 : 0;
  std::int64_t got = 0;
  for (int u = 0; u < 20; ++u) got += step.labels(u, 0) == 2;
  EXPECT_EQ(got, expected);
  EXPECT_EQ(step.counters.voting_clusters, p.votes ? 1 : 0);
}

// α = 0.8 of 20 pixels = 16.
INSTANTIATE_TEST_SUITE_P(JustAboveAndBelowAlpha, ClusterVote,
                         ::testing::Values(VoteCase{15, false}, VoteCase{16, true}, VoteCase{17, true},
                                           VoteCase{20, true}, VoteCase{0, false}));

TEST(Labeler, VotingClusterTakesItsNewlyDefinedPixels) {
  // A cluster of 10 comparable pixels (9 changed) and 5 pixels undefined in k-1.
  DepthImage f1 = flat(W, H, 1.5f), f2 = f1;
  for (int u = 0; u < 15; ++u) f2(u, 0) = 1.2f;
  f2(0, 0) = 1.5f;                                // one comparable pixel unchanged
  for (int u = 10; u < 15; ++u) f1(u, 0) = 0.0f;  // newly defined
  ClusterMap m;
  m.ids = Image<std::int32_t>(W, H, -1);
  std::int32_t next = 1;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) m.ids(u, v) = (v == 0 && u < 15) ? 0 : next++;
  m.count = next;
  LabelConfig cfg = test::report_rules();
  cfg.min_component_size = 1;
  const LabelImage s1 = first_labels(classify_first(f1, cfg));
  const LabelStep step = label_step(s1, f1, f2, m, cfg, MotionConfig{}, 2);
  for (int u = 0; u < 15; ++u) EXPECT_EQ(step.labels(u, 0), 2) << u;
  EXPECT_EQ(step.counters.voted_unchanged, 6);  // 1 unchanged + 5 newly defined taken along
}

TEST(Labeler, CameraMotionIsDetected) {
  DepthImage f1(W, H), f2(W, H);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      f1(u, v) = 1.0f + 0.02f * static_cast<float>(u % 8);        // a ridged surface
      f2(u, v) = 1.0f + 0.02f * static_cast<float>((u + 1) % 8);  // shifted by one pixel
    }
  LabelConfig cfg = small_cc();
  MotionConfig motion;
  const LabelImage s1 = first_labels(classify_first(f1, cfg));
  const LabelStep step = label_step(s1, f1, f2, pixel_clusters(f2, 2.0), cfg, motion, 2);
  EXPECT_TRUE(step.counters.motion.moved);
  EXPECT_NE(step.counters.motion.reason.find("Motion.MaxDisturbedShare"), std::string::npos);
  EXPECT_GT(step.counters.motion.disturbed_share, 0.1);
  // A placed object is not motion.
  DepthImage f3 = f1;
  paint(f3, 10, 10, 30, 30, 0.8f);
  const LabelStep ok = label_step(s1, f1, f3, pixel_clusters(f3, 2.0), cfg, motion, 2);
  EXPECT_FALSE(ok.counters.motion.moved);
}

TEST(Labeler, RejectsMismatchedSizes) {
  const DepthImage a = flat(W, H, 1.0f), b = flat(W + 1, H, 1.0f);
  EXPECT_THROW(detect_changes(a, b, LabelConfig{}), std::invalid_argument);
}

}  // namespace
}  // namespace gtbuild

namespace gtbuild {
namespace {
TEST(Labeler, BumpedObjectIsNotCameraMotion) {
  // A large object (a quarter of the frame) is pushed aside by 10 px when the
  // next one is placed: many disturbed pixels, all on the earlier object.
  DepthImage f1 = test::flat(W, H, 1.5f), f2 = f1;
  test::paint(f2, 10, 10, 40, 34, 1.2f);
  DepthImage f3 = f1;
  test::paint(f3, 20, 10, 50, 34, 1.2f);  // object 2 moved right
  test::paint(f3, 52, 36, 60, 44, 1.3f);  // object 3
  LabelConfig cfg = test::report_rules();
  cfg.min_component_size = 10;
  MotionConfig motion;
  const LabelImage s1 = first_labels(classify_first(f1, cfg));
  const LabelStep s2 = label_step(s1, f1, f2, pixel_clusters(f2, 2.0), cfg, motion, 2);
  const LabelStep s3 = label_step(s2.labels, f2, f3, pixel_clusters(f3, 2.0), cfg, motion, 3);
  EXPECT_EQ(s3.counters.changes.disturbed, 10 * 24);
  EXPECT_GT(static_cast<double>(s3.counters.changes.disturbed) / (W * H), motion.max_disturbed_share);
  EXPECT_FALSE(s3.counters.motion.moved) << s3.counters.motion.reason;
  EXPECT_EQ(s3.counters.motion.disturbed_share, 0.0);
  // The same depth change on the background is motion.
  DepthImage g1 = test::flat(W, H, 1.2f);
  test::paint(g1, 0, 0, W, H / 2, 1.5f);
  DepthImage g2 = test::flat(W, H, 1.2f);
  test::paint(g2, 0, 0, W, H / 2 + 8, 1.5f);  // the edge moved down by 8 rows: background moved away
  const LabelImage b1 = first_labels(classify_first(g1, cfg));
  const LabelStep m = label_step(b1, g1, g2, pixel_clusters(g2, 2.0), cfg, motion, 2);
  EXPECT_TRUE(m.counters.motion.moved);
}
}  // namespace
}  // namespace gtbuild

namespace gtbuild {
namespace {

TEST(Labeler, GrowthTakesTheRimBelowTauButNotDetachedShallowChanges) {
  // A box 18 mm nearer with a rim 6 mm nearer around it (where it meets the
  // support: the rim continues the box's surface, 12 mm < 4 σ(1.48 m) = 15 mm);
  // elsewhere a patch 6 mm nearer that touches nothing changed.
  DepthImage f1 = test::flat(W, H, 1.5f), f2 = f1;
  test::paint(f2, 8, 8, 22, 22, 1.494f);    // rim: 6 mm, below τ = 10 mm
  test::paint(f2, 10, 10, 20, 20, 1.482f);  // box: 18 mm
  test::paint(f2, 40, 10, 50, 20, 1.494f);  // detached 6 mm patch
  LabelConfig cfg = small_cc();
  const LabelImage plain = run({f1, f2}, cfg);
  EXPECT_EQ(count(plain, 2), 100);
  cfg.grow_threshold = 0.004;
  std::vector<FrameCounters> c;
  const LabelImage grown = run({f1, f2}, cfg, &c);
  EXPECT_EQ(count(grown, 2), 14 * 14);  // box and rim
  EXPECT_EQ(c[0].grown_pixels, 14 * 14 - 100);
  EXPECT_EQ(grown(45, 15), 1);  // the detached patch is not grown into
  cfg.grow_threshold = 0.007;   // above the rim's change: nothing to grow into
  EXPECT_EQ(count(run({f1, f2}, cfg), 2), 100);
  // Across a depth jump there is no growth: a box 40 mm nearer whose
  // neighbours are 6 mm nearer is a background the sensor's edge fattening
  // pulled nearer, not a rim of the box (34 mm > 15 mm).
  test::paint(f2, 10, 10, 20, 20, 1.46f);
  cfg.grow_threshold = 0.004;
  EXPECT_EQ(count(run({f1, f2}, cfg), 2), 100);
}

TEST(Labeler, LastObservationKeepsTheLabelOfAPixelThatDroppedOut) {
  // Object 2 placed in frame 2; in frame 3 a pixel block of it has no depth, in
  // frame 4 it is back at the same depth, and object 4 is placed elsewhere.
  DepthImage f1 = test::flat(W, H, 1.5f), f2 = f1;
  test::paint(f2, 10, 10, 20, 20, 1.2f);
  DepthImage f3 = f2;
  test::paint(f3, 12, 12, 16, 16, 0.0f);  // dropout of 16 px
  test::paint(f3, 40, 10, 50, 20, 1.3f);  // object 3
  DepthImage f4 = f3;
  test::paint(f4, 12, 12, 16, 16, 1.2f);  // back
  test::paint(f4, 40, 30, 50, 40, 1.3f);  // object 4
  LabelConfig cfg = small_cc();
  cfg.newly_defined_changed = true;
  MotionConfig motion;
  motion.action = MotionAction::ignore;
  auto label_all = [&](bool fill) {
    LabelImage s = first_labels(classify_first(f1, cfg));
    LastObservation last;
    last.update(s, f1);
    const std::vector<const DepthImage*> frames{&f1, &f2, &f3, &f4};
    for (std::size_t i = 1; i < frames.size(); ++i) {
      const LabelStep step =
          label_step(fill ? last.labels : s, fill ? last.depth : *frames[i - 1], *frames[i],
                     pixel_clusters(*frames[i], cfg.max_dist), cfg, motion, static_cast<std::uint16_t>(i + 1));
      s = step.labels;
      last.update(s, *frames[i]);
    }
    return s;
  };
  // Without the last observation the returning block is "newly defined" and,
  // counted as changed, goes to object 4.
  EXPECT_EQ(label_all(false)(13, 13), 4);
  const LabelImage filled = label_all(true);
  EXPECT_EQ(filled(13, 13), 2);
  EXPECT_EQ(count(filled, 2), 100);
  EXPECT_EQ(count(filled, 4), 100);
}

TEST(Labeler, LastObservationRecordsOnlyDefinedPixels) {
  LastObservation last;
  LabelImage s1(3, 1, 1);
  DepthImage d1 = test::flat(3, 1, 1.0f);
  last.update(s1, d1);
  LabelImage s2(3, 1, 2);
  s2[1] = 0;
  DepthImage d2 = test::flat(3, 1, 0.9f);
  d2[1] = 0.0f;  // undefined: keeps frame 1's observation
  last.update(s2, d2);
  EXPECT_EQ(last.labels[0], 2);
  EXPECT_FLOAT_EQ(last.depth[0], 0.9f);
  EXPECT_EQ(last.labels[1], 1);
  EXPECT_FLOAT_EQ(last.depth[1], 1.0f);
}

}  // namespace
}  // namespace gtbuild

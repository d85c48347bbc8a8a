// The colour refinement of the new object's outline (refine.hpp): on
// hand-made frame pairs whose right answer is known (a fattened depth edge is
// trimmed, a frayed one extended, a cast shadow is not taken, a change of
// exposure leaves the frame alone), in a whole label_step, and against a
// plain reference implementation on random frames.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <random>
#include <vector>

#include "gtbuild/core/changes.hpp"
#include "gtbuild/core/clustering.hpp"
#include "gtbuild/core/labeler.hpp"
#include "gtbuild/core/refine.hpp"

namespace gtbuild {
namespace {

constexpr int W = 40, H = 30;
const Rgb kFloor{120, 110, 100};  // the background's colour
const Rgb kRed{200, 40, 30};      // the object's colour

/// Frame k-1: a floor at 1.2 m. Frame k: a red box at 1.0 m over [u0, u1) x [v0, v1),
/// whose depth edge is fattened by `fat` px (the floor next to it shows the box's depth).
struct Pair {
  DepthImage d0{W, H, 1.2f}, d1{W, H, 1.2f};
  RgbImage c0{W, H, kFloor}, c1{W, H, kFloor};
  Mask truth{W, H, 0};
};

Pair box_pair(int u0, int v0, int u1, int v1, int fat) {
  Pair p;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const bool in = u >= u0 && u < u1 && v >= v0 && v < v1;
      const bool near = u >= u0 - fat && u < u1 + fat && v >= v0 - fat && v < v1 + fat;
      if (in) p.c1(u, v) = kRed, p.truth(u, v) = 1;
      if (near) p.d1(u, v) = 1.0f;
    }
  return p;
}

Mask changed_mask(const Changes& ch) {
  Mask m(W, H, 0);
  for (std::size_t i = 0; i < m.size(); ++i) m[i] = (ch.map[i] & kChanged) ? 1 : 0;
  return m;
}

TEST(Refine, AFattenedDepthEdgeIsTrimmedToTheColourOutline) {
  const Pair p = box_pair(10, 8, 22, 20, 2);
  LabelConfig cfg;
  const Changes ch = detect_changes(p.d0, p.d1, cfg);
  Mask object = changed_mask(ch);
  ASSERT_EQ(16 * 16, std::count(object.data(), object.data() + object.size(), 1));  // 12x12 box + 2 px rim
  const RefineCounters r = refine_by_colour(object, ch, {&p.c0, &p.c1}, cfg.refine);
  EXPECT_TRUE(r.applied);
  EXPECT_EQ(16 * 16 - 12 * 12, r.trimmed);
  EXPECT_EQ(0, r.extended);
  EXPECT_TRUE(object == p.truth);
}

TEST(Refine, AFrayedDepthEdgeIsExtendedWhereTheColourChanged) {
  // The depth shows the box one column short on each side: the colour shows it whole.
  Pair p = box_pair(10, 8, 22, 20, 0);
  for (int v = 8; v < 20; ++v) p.d1(10, v) = 1.2f, p.d1(21, v) = 1.2f;
  LabelConfig cfg;
  const Changes ch = detect_changes(p.d0, p.d1, cfg);
  Mask object = changed_mask(ch);
  const RefineCounters r = refine_by_colour(object, ch, {&p.c0, &p.c1}, cfg.refine);
  EXPECT_EQ(2 * 12, r.extended);
  EXPECT_EQ(0, r.trimmed);
  EXPECT_TRUE(object == p.truth);
}

TEST(Refine, ACastShadowIsNotTakenButAColourChangeIs) {
  Pair p = box_pair(10, 8, 22, 20, 0);
  // A shadow right of the box: the floor darkened to 60% (its hue kept), depth unchanged.
  for (int v = 8; v < 20; ++v)
    for (int u = 22; u < 24; ++u) p.c1(u, v) = Rgb{72, 66, 60};
  // Below the box a green pixel row at the floor's depth (a frayed edge of a box with a green band).
  for (int u = 10; u < 22; ++u) p.c1(u, 20) = Rgb{40, 180, 60};
  LabelConfig cfg;
  const Changes ch = detect_changes(p.d0, p.d1, cfg);
  Mask object = changed_mask(ch);
  const RefineCounters r = refine_by_colour(object, ch, {&p.c0, &p.c1}, cfg.refine);
  EXPECT_EQ(12, r.extended);
  for (int v = 8; v < 20; ++v)
    for (int u = 22; u < 24; ++u) EXPECT_EQ(0, object(u, v)) << u << "," << v;
  for (int u = 10; u < 22; ++u) EXPECT_EQ(1, object(u, 20)) << u;
}

TEST(Refine, FarFromTheOutlineNothingChangesAndNoColourMeansNoRefinement) {
  const Pair p = box_pair(10, 8, 22, 20, 2);
  LabelConfig cfg;
  const Changes ch = detect_changes(p.d0, p.d1, cfg);
  // A camouflaged object (the floor's colour), or a frozen rgb stream: the colour
  // does not show the new object, and the frame is not refined at all.
  RgbImage same = p.c0;
  Mask object = changed_mask(ch);
  const RefineCounters r = refine_by_colour(object, ch, {&p.c0, &same}, cfg.refine);
  EXPECT_FALSE(r.applied);
  EXPECT_EQ("the colour does not show the new object", r.skipped);
  EXPECT_TRUE(object == changed_mask(ch));
  // Half of the object changed colour (above Refine.MinObjectChangedShare): refined, and
  // never beyond the band: the unchanged inside of the box stays.
  RgbImage half = p.c0;
  for (int v = 6; v < 22; ++v)
    for (int u = 8; u < 24; ++u)
      if (v < 16) half(u, v) = kRed;
  Mask object2 = changed_mask(ch);
  const RefineCounters r2 = refine_by_colour(object2, ch, {&p.c0, &half}, cfg.refine);
  EXPECT_TRUE(r2.applied);
  for (int v = 10; v < 18; ++v)
    for (int u = 12; u < 20; ++u) EXPECT_EQ(1, object2(u, v)) << u << "," << v;  // the inside, 2 px from the outline
  // No colour in either frame: skipped, the mask as it was.
  Mask untouched = changed_mask(ch);
  const RgbImage none;
  const RefineCounters s = refine_by_colour(untouched, ch, {&p.c0, &none}, cfg.refine);
  EXPECT_FALSE(s.applied);
  EXPECT_FALSE(s.skipped.empty());
  EXPECT_TRUE(untouched == changed_mask(ch));
}

TEST(Refine, AChangeOfExposureLeavesTheFrameAlone) {
  Pair p = box_pair(10, 8, 22, 20, 2);
  for (std::size_t i = 0; i < p.c1.size(); ++i)
    if (!p.truth[i]) p.c1[i] = Rgb{150, 138, 125};  // the whole floor brighter
  LabelConfig cfg;
  const Changes ch = detect_changes(p.d0, p.d1, cfg);
  Mask object = changed_mask(ch);
  const RefineCounters r = refine_by_colour(object, ch, {&p.c0, &p.c1}, cfg.refine);
  EXPECT_FALSE(r.applied);
  EXPECT_GT(r.background_changed_share, 0.9);
  EXPECT_TRUE(object == changed_mask(ch));
}

TEST(Refine, InLabelStepTheNewObjectIsTheColourOutline) {
  const Pair p = box_pair(10, 8, 22, 20, 2);
  LabelConfig cfg;
  cfg.min_component_size = 10;
  cfg.min_component_area = 0.0;
  const LabelImage s1(W, H, kLabelBackground);
  ClusterConfig per_pixel;
  per_pixel.method = ClusterMethod::pixel;
  const ClusterMap clusters =
      cluster_frame(*make_clusterer(per_pixel), p.d1, RgbImage(), CameraIntrinsics::kinect_v1(), per_pixel, cfg.max_dist);
  const LabelStep with = label_step(s1, p.d0, p.d1, clusters, cfg, MotionConfig{}, 2, CameraIntrinsics::kinect_v1(),
                                    DepthImage(), DepthImage(), {&p.c0, &p.c1});
  const LabelStep without = label_step(s1, p.d0, p.d1, clusters, cfg, MotionConfig{}, 2);
  EXPECT_EQ(12 * 12, with.counters.object_pixels);
  EXPECT_EQ(16 * 16, without.counters.object_pixels);
  EXPECT_EQ(16 * 16 - 12 * 12, with.counters.refine.trimmed);
  for (std::size_t i = 0; i < p.truth.size(); ++i) EXPECT_EQ(p.truth[i] ? 2 : 1, with.labels[i]) << i;
}

/// The rules written out plainly: each pixel looks at its (2r+1)² window.
Mask reference_refine(const Mask& object, const Changes& ch, const RgbImage& a, const RgbImage& b,
                      const RefineConfig& c) {
  Mask out = object;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      bool near_in = false, near_out = false;
      for (int y = v - c.radius; y <= v + c.radius; ++y)
        for (int x = u - c.radius; x <= u + c.radius; ++x) {
          if (x < 0 || y < 0 || x >= W || y >= H) continue;
          (object(x, y) ? near_in : near_out) = true;
        }
      const int dc = colour_change(a(u, v), b(u, v));
      const std::uint8_t f = ch.map(u, v);
      if (object(u, v) && near_out && dc <= c.colour_threshold) out(u, v) = 0;
      if (!object(u, v) && near_in && (f & kValid) && !(f & kDisturbed) && dc > c.colour_threshold &&
          chroma_change(a(u, v), b(u, v)) > c.chroma_threshold)
        out(u, v) = 1;
    }
  return out;
}

TEST(Refine, MatchesAPlainReferenceOnRandomFrames) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    Pair p = box_pair(5 + trial % 7, 4, 25, 22 - trial % 5, trial % 3);
    std::uniform_int_distribution<int> level(0, 255), coin(0, 9);
    for (std::size_t i = 0; i < p.c1.size(); ++i) {
      if (coin(rng) == 0) p.c1[i] = Rgb{static_cast<std::uint8_t>(level(rng)), static_cast<std::uint8_t>(level(rng)),
                                        static_cast<std::uint8_t>(level(rng))};
      if (coin(rng) == 0) p.d1[i] = coin(rng) < 5 ? 0.0f : 1.3f;  // dropouts, disturbed pixels
    }
    LabelConfig cfg;
    cfg.refine.radius = 1 + trial % 3;
    cfg.refine.max_changed_share = 1.0;
    const Changes ch = detect_changes(p.d0, p.d1, cfg);
    Mask object = changed_mask(ch);
    const Mask expected = reference_refine(object, ch, p.c0, p.c1, cfg.refine);
    refine_by_colour(object, ch, {&p.c0, &p.c1}, cfg.refine);
    EXPECT_TRUE(object == expected) << "trial " << trial;
  }
}

TEST(Refine, NoNewObjectNothingToRefine) {
  const Pair p = box_pair(10, 8, 22, 20, 0);
  LabelConfig cfg;
  const Changes ch = detect_changes(p.d0, p.d1, cfg);
  Mask none(W, H, 0);
  const RefineCounters r = refine_by_colour(none, ch, {&p.c0, &p.c1}, cfg.refine);
  EXPECT_FALSE(r.applied);
  EXPECT_EQ(0, r.extended);  // the box's colour changed, but no outline from depth to start from
  EXPECT_EQ(0, std::count(none.data(), none.data() + none.size(), 1));
}

TEST(Refine, RejectsOutOfRangeSettings) {
  RefineConfig c;
  c.radius = 0;
  EXPECT_THROW(validate(c), std::invalid_argument);
  c = RefineConfig{};
  c.colour_threshold = -1;
  EXPECT_THROW(validate(c), std::invalid_argument);
  c = RefineConfig{};
  c.max_changed_share = 1.5;
  EXPECT_THROW(validate(c), std::invalid_argument);
}

}  // namespace
}  // namespace gtbuild

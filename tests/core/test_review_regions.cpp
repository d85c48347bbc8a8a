// The regions the review queue outlines (components.hpp PixelRegion, the
// regions of FrameCounters): against a brute-force reference, and on a
// hand-made frame where each region is known.
#include <gtest/gtest.h>

#include <map>
#include <random>

#include "gtbuild/core/changes.hpp"
#include "gtbuild/core/clustering.hpp"
#include "gtbuild/core/components.hpp"
#include "gtbuild/core/labeler.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

using test::flat;
using test::paint;

TEST(ReviewRegions, ComponentRegionsMatchABruteForceReference) {
  std::mt19937 rng(7);
  Mask m(53, 41, 0);
  DepthImage z(53, 41, 0.0f);
  for (std::size_t i = 0; i < m.size(); ++i) {
    m[i] = (rng() % 3) == 0;
    z[i] = (rng() % 5) == 0 ? 0.0f : 1.0f + static_cast<float>(rng() % 1000) * 1e-3f;
  }
  const Components cc = connected_components(m, 8);
  const Image<std::int32_t> ids = cc.ids();
  ASSERT_GT(cc.sizes.size(), 20u);
  std::vector<char> take(cc.sizes.size(), 0);
  for (std::size_t c = 0; c < take.size(); c += 2) take[c] = 1;
  const double fx = 500.0, fy = 520.0;
  const std::vector<PixelRegion> got = component_regions(cc, take, z, fx, fy, 1000);
  // The reference: every pixel of every taken component, summed independently.
  struct Ref {
    int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
    std::int64_t n = 0, nz = 0;
    double area = 0.0, depth = 0.0;
  };
  std::map<int, Ref> ref;
  for (int v = 0; v < m.height(); ++v)
    for (int u = 0; u < m.width(); ++u) {
      const int c = ids(u, v);
      if (c < 0 || !take[static_cast<std::size_t>(c)]) continue;
      Ref& r = ref[c];
      r.x0 = std::min(r.x0, u), r.y0 = std::min(r.y0, v), r.x1 = std::max(r.x1, u), r.y1 = std::max(r.y1, v);
      ++r.n;
      if (z(u, v) > 0.0f) ++r.nz, r.area += double(z(u, v)) * z(u, v) / (fx * fy), r.depth += z(u, v);
    }
  ASSERT_EQ(got.size(), ref.size());
  // Largest first; equal sizes in id order.
  std::vector<int> order;
  for (const auto& [c, r] : ref) order.push_back(c);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return ref[a].n > ref[b].n; });
  for (std::size_t i = 0; i < got.size(); ++i) {
    const Ref& r = ref[order[i]];
    EXPECT_EQ(got[i].x, r.x0);
    EXPECT_EQ(got[i].y, r.y0);
    EXPECT_EQ(got[i].width, r.x1 - r.x0 + 1);
    EXPECT_EQ(got[i].height, r.y1 - r.y0 + 1);
    EXPECT_EQ(got[i].pixels, r.n);
    EXPECT_NEAR(got[i].area_m2, r.area, 1e-12);
    EXPECT_NEAR(got[i].depth_m, r.nz ? r.depth / double(r.nz) : 0.0, 1e-9);
  }
  // The limit keeps the largest.
  const std::vector<PixelRegion> top = component_regions(cc, take, z, fx, fy, 3);
  ASSERT_EQ(top.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(top[i].pixels, got[i].pixels);
}

ClusterMap pixel_clusters(const DepthImage& d, double dmax) {
  const Mask valid = valid_mask(d, dmax);
  const CameraIntrinsics cam;
  const RgbImage no_rgb;
  return make_clusterer(test::handmade_config().cluster)->cluster(FrameView{d, no_rgb, cam, valid});
}

TEST(ReviewRegions, LabelStepRecordsWhatItDroppedAndWhereTheSceneMoved) {
  LabelConfig cfg = test::handmade_config().label;  // d_max 2 m, tau 1 cm, pixel clusters, report's rules
  cfg.min_component_size = 10;
  DepthImage f1 = flat(64, 48, 1.5f);
  paint(f1, 40, 0, 64, 20, 3.0f);  // a far wall beyond d_max
  DepthImage f2 = f1;
  paint(f2, 5, 5, 15, 15, 1.2f);    // the new object: 100 px
  paint(f2, 20, 30, 22, 33, 1.2f);  // 6 px: below n_cc
  paint(f2, 44, 4, 52, 10, 2.5f);   // 48 px nearer, beyond d_max
  paint(f2, 30, 40, 36, 45, 1.8f);  // 30 px of background moved away
  paint(f2, 0, 47, 3, 48, 1.9f);    // 3 px moved away: no region of object size
  const LabelImage s1 = first_labels(classify_first(f1, cfg));
  MotionConfig motion;
  motion.action = MotionAction::ignore;
  const CameraIntrinsics cam;
  const LabelStep step = label_step(s1, f1, f2, pixel_clusters(f2, cfg.max_dist), cfg, motion, 2, cam);
  const FrameCounters& c = step.counters;
  EXPECT_EQ(c.object_pixels, 100);
  ASSERT_EQ(c.size_dropped.size(), 1u);
  EXPECT_EQ(c.size_dropped[0].pixels, 6);
  EXPECT_EQ(c.size_dropped[0].x, 20);
  EXPECT_EQ(c.size_dropped[0].y, 30);
  EXPECT_EQ(c.size_dropped[0].width, 2);
  EXPECT_EQ(c.size_dropped[0].height, 3);
  EXPECT_NEAR(c.size_dropped[0].depth_m, 1.2, 1e-4);
  EXPECT_NEAR(c.size_dropped[0].area_m2, 6 * 1.2 * 1.2 / (cam.fx * cam.fy), 1e-6);
  EXPECT_TRUE(c.insignificant_dropped.empty());
  ASSERT_EQ(c.beyond_max_dist.size(), 1u);
  EXPECT_EQ(c.beyond_max_dist_pixels, 48);
  EXPECT_EQ(c.beyond_max_dist[0].x, 44);
  EXPECT_EQ(c.beyond_max_dist[0].width, 8);
  EXPECT_NEAR(c.beyond_max_dist[0].depth_m, 2.5, 1e-4);
  ASSERT_EQ(c.disturbed_background.size(), 1u);
  EXPECT_EQ(c.disturbed_background_pixels, 30);
  EXPECT_EQ(c.disturbed_background[0].x, 30);
  EXPECT_EQ(c.disturbed_background[0].y, 40);
  // Its surface is frame k-1's (the pixels are farther in frame k).
  EXPECT_NEAR(c.disturbed_background[0].depth_m, 1.5, 1e-4);
  EXPECT_TRUE(c.unassigned.empty());  // every changed pixel within d_max voted (one cluster per pixel)
  EXPECT_EQ(c.unassigned_pixels, 0);
}

}  // namespace
}  // namespace gtbuild

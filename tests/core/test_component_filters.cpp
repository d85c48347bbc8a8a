// The significance filter of step 4 (GT.MinSignificance), and the one
// connected-component labelling that label_step shares between the size/area
// filter and the significance filter: same result as two separate labellings.
#include <gtest/gtest.h>

#include <random>

#include "gtbuild/core/components.hpp"
#include "gtbuild/core/labeler.hpp"

namespace gtbuild {
namespace {

void fill(Mask& m, DepthImage& prev, DepthImage& cur, int u0, int v0, int w, int h, float before, float after) {
  for (int v = v0; v < v0 + h; ++v)
    for (int u = u0; u < u0 + w; ++u) {
      m(u, v) = 1;
      prev(u, v) = before;
      cur(u, v) = after;
    }
}

TEST(SignificanceFilter, DropsComponentsWhoseDepthDecreaseIsWithinTheNoise) {
  Mask m(40, 20, 0);
  DepthImage prev(40, 20, 1.0f), cur(40, 20, 1.0f);
  // σ_z(1 m) = 0.0012 + 0.0019·0.36 = 1.88 mm; 2σ = 3.8 mm.
  fill(m, prev, cur, 1, 1, 6, 6, 1.0f, 0.98f);    // 20 mm closer: an object
  fill(m, prev, cur, 10, 1, 6, 6, 1.0f, 0.998f);  // 2 mm: noise
  fill(m, prev, cur, 20, 1, 6, 6, 0.0f, 0.9f);    // newly defined only: no evidence, kept
  fill(m, prev, cur, 30, 1, 6, 6, 1.0f, 0.995f);  // 5 mm at 1 m: above 2σ, kept
  LabelConfig cfg;
  cfg.min_significance = 2.0;
  const ComponentFilterResult r = remove_insignificant_components(m, prev, cur, cfg);
  EXPECT_EQ(r.removed_components, 1);
  EXPECT_EQ(r.kept_components, 3);
  EXPECT_EQ(r.removed_pixels, 36);
  EXPECT_EQ(m(12, 3), 0);
  EXPECT_EQ(m(3, 3), 1);
  EXPECT_EQ(m(22, 3), 1);
  EXPECT_EQ(m(32, 3), 1);
  // Off: nothing removed, nothing counted.
  cfg.min_significance = 0.0;
  Mask again(40, 20, 0);
  fill(again, prev, cur, 10, 1, 6, 6, 1.0f, 0.998f);
  EXPECT_EQ(remove_insignificant_components(again, prev, cur, cfg).removed_components, 0);
  EXPECT_EQ(again(12, 3), 1);
}

TEST(SignificanceFilter, SharedLabellingEqualsTwoSeparateLabellings) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> decrease(-0.002f, 0.02f), depth(0.6f, 2.5f);
  std::int32_t small_removed = 0, insignificant_removed = 0;  // the data exercises both filters
  for (int trial = 0; trial < 30; ++trial) {
    const int w = 61, h = 43;
    Mask m(w, h, 0);
    DepthImage prev(w, h, 0.0f), cur(w, h, 0.0f);
    // Random rectangles of random size and depth decrease, some touching.
    std::uniform_int_distribution<int> x(0, w - 1), y(0, h - 1), s(1, 9);
    for (int r = 0; r < 25; ++r) {
      const int u0 = x(rng), v0 = y(rng), rw = std::min(s(rng), w - u0), rh = std::min(s(rng), h - v0);
      const float z = depth(rng), d = decrease(rng);
      fill(m, prev, cur, u0, v0, rw, rh, trial % 3 == 0 && r % 4 == 0 ? 0.0f : z + d, z);
    }
    LabelConfig cfg;
    cfg.min_significance = 2.0;
    cfg.connectivity = trial % 2 ? 4 : 8;
    const std::int64_t min_size = 1 + trial % 20;
    const double min_area = trial % 5 == 0 ? 0.0 : 2e-4;  // [m²]
    const double fx = 525.0, fy = 525.0;

    Mask separate = m;
    const ComponentFilterResult a1 =
        remove_small_components(separate, min_size, min_area, cur, fx, fy, cfg.connectivity);
    const ComponentFilterResult a2 = remove_insignificant_components(separate, prev, cur, cfg);

    Mask shared = m;
    Components cc = connected_components(shared, cfg.connectivity);
    const ComponentFilterResult b1 = remove_small_components(shared, cc, min_size, min_area, cur, fx, fy);
    const ComponentFilterResult b2 = remove_insignificant_components(shared, cc, prev, cur, cfg);

    ASSERT_TRUE(separate == shared) << "trial " << trial;
    EXPECT_EQ(a1.removed_components, b1.removed_components);
    EXPECT_EQ(a1.kept_components, b1.kept_components);
    EXPECT_EQ(a1.removed_pixels, b1.removed_pixels);
    EXPECT_EQ(a2.removed_components, b2.removed_components) << "trial " << trial;
    EXPECT_EQ(a2.kept_components, b2.kept_components) << "trial " << trial;
    EXPECT_EQ(a2.removed_pixels, b2.removed_pixels);
    small_removed += a1.removed_components;
    insignificant_removed += a2.removed_components;
  }
  EXPECT_GT(small_removed, 20);
  EXPECT_GT(insignificant_removed, 20);
}

}  // namespace
}  // namespace gtbuild

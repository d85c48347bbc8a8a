// Steps 1-2 of Algorithm 1 (detect_changes) against a plain reference of the
// rules written as SPEC §3 states them, pixel by pixel with if/else, on random
// depth pairs that hit the edge cases: undefined pixels in either frame,
// depths exactly at d_max, changes exactly at τ (mm-encoded depths), both
// signs, with and without the depth-quadratic term.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "gtbuild/core/changes.hpp"

namespace gtbuild {
namespace {

Changes reference_changes(const DepthImage& previous, const DepthImage& current, const LabelConfig& config) {
  Changes out{ChangeMap(current.width(), current.height(), 0), {}};
  const float dmax = static_cast<float>(config.max_dist);
  for (std::size_t i = 0; i < current.size(); ++i) {
    const float p = previous[i], k = current[i];
    std::uint8_t f = 0;
    if (p > 0.0f) f |= kDefinedPrev;
    if (p > 0.0f && p <= dmax) f |= kValidPrev;
    if (k > 0.0f) {
      f |= kDefined;
      ++out.counts.defined;
      if (k <= dmax) {
        f |= kValid;
        ++out.counts.valid;
      }
    }
    if (k > 0.0f && p > 0.0f) {
      f |= kComparable;
      ++out.counts.comparable;
      const double z = std::max(p, k);
      const double tau = config.difference_threshold + 1e-6 + config.depth_quadratic * z * z;
      const double diff = static_cast<double>(p) - static_cast<double>(k);
      if (diff > tau && (f & kValid)) {
        f |= kChanged;
        ++out.counts.changed;
      } else if (-diff > tau) {
        f |= kDisturbed;
        ++out.counts.disturbed;
      }
    } else if (p <= 0.0f && (f & kValid)) {
      f |= kNewlyDefined;
      ++out.counts.newly_defined;
    }
    out.map[i] = f;
  }
  return out;
}

/// Depths in whole millimetres (as decoded from 16-bit PNGs) around 0.5-3.5 m,
/// a tenth undefined; the current frame differs by -30..+30 mm, often by
/// exactly ±τ, sometimes lands exactly on d_max.
void random_pair(std::mt19937& rng, DepthImage& previous, DepthImage& current, double tau, double dmax) {
  std::uniform_int_distribution<int> depth_mm(500, 3500), delta_mm(-30, 30), pick(0, 9);
  const int tau_mm = static_cast<int>(tau * 1000.0 + 0.5), dmax_mm = static_cast<int>(dmax * 1000.0 + 0.5);
  for (std::size_t i = 0; i < previous.size(); ++i) {
    const int p = pick(rng) == 0 ? 0 : depth_mm(rng);
    int k = p + delta_mm(rng);
    switch (pick(rng)) {
      case 0:
        k = 0;
        break;
      case 1:
        k = p + tau_mm;
        break;
      case 2:
        k = p - tau_mm;
        break;
      case 3:
        k = dmax_mm;
        break;
      default:
        break;
    }
    previous[i] = static_cast<float>(p * 0.001);
    current[i] = static_cast<float>(std::max(0, k) * 0.001);
  }
}

TEST(Changes, FlagsAndCountsEqualThePlainReference) {
  std::mt19937 rng(7);
  DepthImage previous(97, 61), current(97, 61);  // odd sizes: no row is special
  std::int64_t changed = 0, disturbed = 0, newly = 0;
  for (const double quadratic : {0.0, 0.0055})
    for (const double tau : {0.005, 0.010, 0.020})
      for (const double dmax : {1.4, 2.0, 3.0}) {
        random_pair(rng, previous, current, tau, dmax);
        LabelConfig config;
        config.difference_threshold = tau;
        config.max_dist = dmax;
        config.depth_quadratic = quadratic;
        const Changes fast = detect_changes(previous, current, config);
        const Changes ref = reference_changes(previous, current, config);
        const std::string where =
            "tau " + std::to_string(tau) + " dmax " + std::to_string(dmax) + " quadratic " + std::to_string(quadratic);
        ASSERT_TRUE(std::equal(ref.map.data(), ref.map.data() + ref.map.size(), fast.map.data())) << where;
        EXPECT_EQ(fast.counts.defined, ref.counts.defined) << where;
        EXPECT_EQ(fast.counts.valid, ref.counts.valid) << where;
        EXPECT_EQ(fast.counts.comparable, ref.counts.comparable) << where;
        EXPECT_EQ(fast.counts.changed, ref.counts.changed) << where;
        EXPECT_EQ(fast.counts.disturbed, ref.counts.disturbed) << where;
        EXPECT_EQ(fast.counts.newly_defined, ref.counts.newly_defined) << where;
        changed += ref.counts.changed, disturbed += ref.counts.disturbed, newly += ref.counts.newly_defined;
      }
  // Every kind of pixel occurred.
  EXPECT_GT(changed, 0);
  EXPECT_GT(disturbed, 0);
  EXPECT_GT(newly, 0);
}

TEST(Changes, ChangeOfExactlyTauIsNotAChange) {
  // 10 mm in a mm-encoded depth is not "more than τ = 10 mm", whatever the
  // float rounding: 1.001 m and 0.991 m as floats differ by 10.00005 mm.
  const float near = static_cast<float>(991 * 0.001), far = static_cast<float>(1001 * 0.001);
  ASSERT_GT(static_cast<double>(far) - static_cast<double>(near), 0.010);  // the case the margin is for
  DepthImage previous(2, 1, far), current(2, 1, 0.0f);
  current[0] = near;  // nearer by exactly 10 mm
  previous[1] = near;
  current[1] = far;  // farther by exactly 10 mm
  LabelConfig config;
  config.difference_threshold = 0.010;
  const Changes c = detect_changes(previous, current, config);
  EXPECT_EQ(c.counts.changed, 0);
  EXPECT_EQ(c.counts.disturbed, 0);
  EXPECT_EQ(c.counts.comparable, 2);
}

TEST(Changes, DifferencesThatRoundToTauAreDecidedExactly) {
  // The exact (double) difference decides, also where the float difference is float(τ) itself (a float
  // comparison would decide these wrongly on one side). Pairs whose float difference is float(τ) while
  // the exact one is above or below τ, nearer and farther, among ordinary pixels in the same and in other
  // rows.
  LabelConfig config;
  config.difference_threshold = 0.010;
  config.max_dist = 3.0;
  const double tau = config.difference_threshold + 1e-6;  // detect_changes' margin, as in the reference
  const float t = static_cast<float>(tau);
  std::vector<std::pair<float, float>> open;  // (p, k) with float(p - k) == float(τ)
  std::int64_t above = 0, below = 0;
  auto consider = [&](float p, float k) {
    if (p - k != t) return;
    const double exact = static_cast<double>(p) - static_cast<double>(k);
    if (exact == tau) return;
    (exact > tau ? above : below) += 1;
    open.emplace_back(p, k);
  };
  // Near 1 cm the floats are finer than float(τ)'s rounding interval: both sides of τ occur there.
  std::vector<float> depths;
  for (float p = 0.0105f; p < 0.0156f; p += 0.0002f) depths.push_back(p);
  for (float p = 0.6f; p < 2.9f; p += 0.137f) depths.push_back(p);
  for (const float p : depths) {
    float lower = p - t, upper = p - t;  // the floats k around p - τ, 40 steps either way
    consider(p, lower);
    for (int step = 0; step < 40; ++step) {
      lower = std::nextafter(lower, 0.0f);
      upper = std::nextafter(upper, 10.0f);
      consider(p, lower);
      consider(p, upper);
    }
  }
  ASSERT_GT(above, 0);
  ASSERT_GT(below, 0);
  std::mt19937 rng(3);
  DepthImage previous(53, 9), current(53, 9);
  random_pair(rng, previous, current, config.difference_threshold, config.max_dist);
  for (std::size_t j = 0; j < open.size(); ++j) {
    const std::size_t i = (j * 7) % (previous.size() / 2);  // rows 0-3 get them, rows 5-8 do not
    const bool farther = j % 2;
    previous[i] = farther ? open[j].second : open[j].first;
    current[i] = farther ? open[j].first : open[j].second;
  }
  const Changes fast = detect_changes(previous, current, config);
  const Changes ref = reference_changes(previous, current, config);
  EXPECT_TRUE(std::equal(ref.map.data(), ref.map.data() + ref.map.size(), fast.map.data()));
  EXPECT_EQ(fast.counts.changed, ref.counts.changed);
  EXPECT_EQ(fast.counts.disturbed, ref.counts.disturbed);
  EXPECT_EQ(fast.counts.comparable, ref.counts.comparable);
  EXPECT_GT(ref.counts.changed, 0);
  EXPECT_GT(ref.counts.disturbed, 0);
}

}  // namespace
}  // namespace gtbuild

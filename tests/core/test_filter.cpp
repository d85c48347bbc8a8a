// Burst filtering against a direct per-pixel reference.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "gtbuild/core/filter.hpp"

namespace gtbuild {
namespace {

float reference_pixel(std::vector<float> s, const FilterConfig& c, std::size_t burst) {
  s.erase(std::remove_if(s.begin(), s.end(), [](float z) { return z <= 0.0f; }), s.end());
  const auto need = static_cast<std::size_t>(std::ceil(c.min_valid_fraction * static_cast<double>(burst) - 1e-9));
  if (s.size() < std::max<std::size_t>(need, 1)) return 0.0f;
  std::vector<float> sorted = s;
  std::sort(sorted.begin(), sorted.end());
  const float med = sorted[(sorted.size() - 1) / 2];
  double sum = 0;
  std::size_t n = 0;
  for (float z : s)
    if (std::fabs(z - med) <= static_cast<float>(c.outlier_distance)) {
      sum += z;
      ++n;
    }
  if (n < std::max<std::size_t>(need, 1)) return 0.0f;
  return static_cast<float>(sum / static_cast<double>(n));
}

TEST(Filter, MatchesReferenceOnNoisyBurst) {
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.004f);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  const int w = 40, h = 30;
  std::vector<DepthImage> burst(15, DepthImage(w, h));
  for (auto& f : burst)
    for (std::size_t i = 0; i < f.size(); ++i) {
      const float r = u01(rng);
      f[i] = r < 0.25f * static_cast<float>(i % 4) / 3.0f ? 0.0f  // dropouts, up to 25%
             : r > 0.97f                                  ? 3.5f  // flying outliers
                                                          : 1.2f + noise(rng);
    }
  FilterConfig cfg;
  FilterCounters counters;
  const DepthImage out = filter_burst(burst, cfg, &counters);
  std::int64_t undefined = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    std::vector<float> s;
    for (const auto& f : burst) s.push_back(f[i]);
    ASSERT_FLOAT_EQ(out[i], reference_pixel(s, cfg, burst.size())) << i;
    undefined += out[i] == 0.0f;
  }
  EXPECT_GT(counters.outliers_rejected, 0);
  // Averaging 15 frames reduces the noise: the filtered image is far closer to 1.2 m.
  double err = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < out.size(); ++i)
    if (out[i] > 0) {
      err += std::pow(out[i] - 1.2, 2);
      ++n;
    }
  EXPECT_LT(std::sqrt(err / static_cast<double>(n)), 0.002);
  EXPECT_LT(undefined, static_cast<std::int64_t>(out.size()));
}

// Bursts whose samples all lie within Filter.OutlierDistance of each other
// (no median needed) beside bursts with outliers, spreads just above and at
// the distance, and dropouts: each pixel and both counters exactly the plain rule's.
TEST(Filter, EveryPixelAndCounterIsThePlainRulesWhetherOrNotItsSamplesSpreadBeyondTheDistance) {
  std::mt19937 rng(11);
  std::normal_distribution<float> noise(0.0f, 0.004f);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  const int w = 64, h = 40;
  FilterConfig cfg;
  const float d = static_cast<float>(cfg.outlier_distance);
  // The least depth above 1.5 m + d whose float distance from 1.5 m exceeds d.
  float above = 1.5f + d;
  while (above - 1.5f <= d) above = std::nextafter(above, 2.0f);
  ASSERT_EQ(2.0f * d - d, d);  // kind 2's spread is d exactly
  std::vector<DepthImage> burst(15, DepthImage(w, h));
  for (std::size_t i = 0; i < burst.front().size(); ++i) {
    const int kind = static_cast<int>(i % 6);
    for (std::size_t f = 0; f < burst.size(); ++f) {
      float z = 1.0f + 0.01f * static_cast<float>(i % 97) + noise(rng);  // tight: within the distance
      if (kind == 1 && u01(rng) < 0.1f) z = 2.8f;                        // outliers
      if (kind == 2) z = f % 2 == 0 ? d : 2.0f * d;                      // a spread of exactly d (in float)
      if (kind == 3) z = f % 3 == 0 ? above : 1.5f;                      // a spread just above d
      if (kind == 4 && u01(rng) < 0.6f) z = 0.0f;                        // dropouts: often too few
      if (kind == 5) z = f < 7 ? 1.2f : 1.2f + 2.0f * d;                 // two clusters, median in the larger
      burst[f][i] = z;
    }
  }
  FilterCounters counters;
  const DepthImage out = filter_burst(burst, cfg, &counters);
  std::int64_t rejected = 0, too_few = 0;
  const auto need = static_cast<std::size_t>(std::ceil(cfg.min_valid_fraction * 15.0 - 1e-9));
  for (std::size_t i = 0; i < out.size(); ++i) {
    std::vector<float> s;
    for (const auto& f : burst) s.push_back(f[i]);
    ASSERT_EQ(out[i], reference_pixel(s, cfg, burst.size())) << "pixel " << i << " kind " << i % 6;
    std::vector<float> defined;
    for (float z : s)
      if (z > 0.0f) defined.push_back(z);
    if (defined.empty()) continue;
    if (defined.size() < need) {
      ++too_few;
      continue;
    }
    std::vector<float> sorted = defined;
    std::sort(sorted.begin(), sorted.end());
    const float med = sorted[(sorted.size() - 1) / 2];
    std::size_t kept = 0;
    for (float z : defined) kept += std::fabs(z - med) <= d;
    rejected += static_cast<std::int64_t>(defined.size() - kept);
    too_few += kept < need;
  }
  EXPECT_EQ(counters.outliers_rejected, rejected);
  EXPECT_EQ(counters.too_few_samples, too_few);
  EXPECT_GT(rejected, 0);
  EXPECT_GT(too_few, 0);
}

TEST(Filter, TooFewDefinedSamplesGiveUndefined) {
  std::vector<DepthImage> burst(10, DepthImage(1, 1, 0.0f));
  for (int i = 0; i < 4; ++i) burst[static_cast<std::size_t>(i)][0] = 1.0f;
  FilterConfig cfg;  // needs 5 of 10
  EXPECT_EQ(filter_burst(burst, cfg)[0], 0.0f);
  burst[4][0] = 1.0f;
  EXPECT_FLOAT_EQ(filter_burst(burst, cfg)[0], 1.0f);
}

TEST(Filter, OutliersDoNotShiftTheMean) {
  std::vector<DepthImage> burst(15, DepthImage(1, 1, 1.0f));
  burst[0][0] = 2.0f;
  burst[1][0] = 0.5f;
  EXPECT_FLOAT_EQ(filter_burst(burst, FilterConfig{})[0], 1.0f);
}

TEST(Filter, RejectsBadInput) {
  EXPECT_THROW(filter_burst({}, FilterConfig{}), std::invalid_argument);
  std::vector<DepthImage> mixed{DepthImage(2, 2), DepthImage(3, 2)};
  EXPECT_THROW(filter_burst(mixed, FilterConfig{}), std::invalid_argument);
  FilterConfig bad;
  bad.min_valid_fraction = 0.0;
  EXPECT_THROW(filter_burst({DepthImage(1, 1)}, bad), std::invalid_argument);
}

}  // namespace
}  // namespace gtbuild

#include "gtbuild/core/filter.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace gtbuild {

DepthImage filter_burst(const std::vector<DepthImage>& burst, const FilterConfig& config, FilterCounters* counters) {
  if (burst.empty()) throw std::invalid_argument("filter_burst: empty burst");
  if (!(config.outlier_distance > 0.0)) throw std::invalid_argument("Filter.OutlierDistance must be > 0");
  if (!(config.min_valid_fraction > 0.0 && config.min_valid_fraction <= 1.0))
    throw std::invalid_argument("Filter.MinValidFraction must be in (0, 1]");
  for (const DepthImage& d : burst) require_same_size(burst.front(), d, "filter_burst");

  const int w = burst.front().width();
  const int h = burst.front().height();
  const std::size_t n = burst.size();
  const std::size_t min_count = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::ceil(config.min_valid_fraction * static_cast<double>(n) - 1e-9)));
  const float max_dev = static_cast<float>(config.outlier_distance);
  DepthImage out(w, h, 0.0f);

  const FilterCounters total = tbb::parallel_reduce(
      tbb::blocked_range<int>(0, h, 16), FilterCounters{},
      [&](const tbb::blocked_range<int>& rows, FilterCounters acc) {
        std::vector<float> samples(n), sorted(n);
        for (int v = rows.begin(); v != rows.end(); ++v) {
          float* dst = out.row(v);
          for (int u = 0; u < w; ++u) {
            std::size_t m = 0;
            float lo = std::numeric_limits<float>::max(), hi = 0.0f;
            for (std::size_t i = 0; i < n; ++i) {
              const float z = burst[i].row(v)[u];
              if (z > 0.0f) {
                samples[m++] = z;
                lo = std::min(lo, z);
                hi = std::max(hi, z);
              }
            }
            if (m < min_count) {
              if (m > 0) ++acc.too_few_samples;
              continue;
            }
            if (hi - lo <= max_dev) {
              // Every sample within max_dev of every other, so of the median
              // (which lies in [lo, hi]; float subtraction rounds monotonically,
              // so |z - median| <= hi - lo holds in float too): all are kept,
              // the same sum in the same order, no median needed.
              double sum = 0.0;
              for (std::size_t i = 0; i < m; ++i) sum += samples[i];
              dst[u] = static_cast<float>(sum / static_cast<double>(m));
              continue;
            }
            // Median of the defined samples (lower median for even counts).
            std::copy(samples.begin(), samples.begin() + static_cast<std::ptrdiff_t>(m), sorted.begin());
            auto mid = sorted.begin() + static_cast<std::ptrdiff_t>((m - 1) / 2);
            std::nth_element(sorted.begin(), mid, sorted.begin() + static_cast<std::ptrdiff_t>(m));
            const float median = *mid;
            double sum = 0.0;
            std::size_t kept = 0;
            for (std::size_t i = 0; i < m; ++i) {  // burst order: deterministic sum
              if (std::fabs(samples[i] - median) <= max_dev) {
                sum += samples[i];
                ++kept;
              }
            }
            acc.outliers_rejected += static_cast<std::int64_t>(m - kept);
            if (kept < min_count) {
              ++acc.too_few_samples;
              continue;
            }
            dst[u] = static_cast<float>(sum / static_cast<double>(kept));
          }
        }
        return acc;
      },
      [](FilterCounters a, const FilterCounters& b) {
        a.outliers_rejected += b.outliers_rejected;
        a.too_few_samples += b.too_few_samples;
        return a;
      });
  if (counters) *counters = total;
  return out;
}

}  // namespace gtbuild

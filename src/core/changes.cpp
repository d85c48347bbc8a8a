#include "gtbuild/core/changes.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace gtbuild {
namespace {

// Depths are float metres; a change exactly at τ (e.g. 10 mm in mm-encoded
// PNGs) must not count, whatever the float rounding: compare with a margin far
// below any sensor's resolution.
constexpr double kCompareMargin = 1e-6;  // [m]

void validate(const LabelConfig& c) {
  if (!(c.difference_threshold >= 0.0)) throw std::invalid_argument("GT.DifferenceThreshold must be >= 0");
  if (!(c.max_dist > 0.0)) throw std::invalid_argument("GT.MaxDist must be > 0");
  if (!(c.depth_quadratic >= 0.0)) throw std::invalid_argument("GT.DepthQuadraticThreshold must be >= 0");
}

ChangeCounts& operator+=(ChangeCounts& a, const ChangeCounts& b) {
  a.defined += b.defined;
  a.valid += b.valid;
  a.comparable += b.comparable;
  a.changed += b.changed;
  a.disturbed += b.disturbed;
  a.newly_defined += b.newly_defined;
  return a;
}

// Rows are independent: classify in parallel blocks and sum the counters in a
// fixed order (integer sums: the result does not depend on the split).
template <class RowFn>
ChangeCounts for_rows(int height, RowFn&& fn) {
  return tbb::parallel_reduce(
      tbb::blocked_range<int>(0, height, 32), ChangeCounts{},
      [&](const tbb::blocked_range<int>& r, ChangeCounts acc) {
        for (int v = r.begin(); v != r.end(); ++v) acc += fn(v);
        return acc;
      },
      [](ChangeCounts a, const ChangeCounts& b) { return a += b; });
}

}  // namespace

Changes classify_first(const DepthImage& depth, const LabelConfig& config) {
  validate(config);
  Changes out{ChangeMap(depth.width(), depth.height(), 0), {}};
  const float dmax = static_cast<float>(config.max_dist);
  out.counts = for_rows(depth.height(), [&](int v) {
    ChangeCounts c;
    const float* d = depth.row(v);
    std::uint8_t* m = out.map.row(v);
    for (int u = 0; u < depth.width(); ++u) {
      if (d[u] > 0.0f) {
        ++c.defined;
        std::uint8_t f = kDefined;
        if (d[u] <= dmax) {
          f |= kValid;
          ++c.valid;
        }
        m[u] = f;
      }
    }
    return c;
  });
  return out;
}

Changes detect_changes(const DepthImage& previous, const DepthImage& current, const LabelConfig& config) {
  validate(config);
  require_same_size(previous, current, "detect_changes");
  Changes out{ChangeMap(current.width(), current.height(), 0), {}};
  const float dmax = static_cast<float>(config.max_dist);
  const NoiseModel noise = noise_model(config);
  const bool quadratic = config.depth_quadratic > 0.0;
  const double tau0 = noise.tau(0.0) + kCompareMargin;
  out.counts = for_rows(current.height(), [&](int v) {
    ChangeCounts c;
    const float* dp = previous.row(v);
    const float* dk = current.row(v);
    std::uint8_t* m = out.map.row(v);
    for (int u = 0; u < current.width(); ++u) {
      const bool def_prev = dp[u] > 0.0f;
      const bool def = dk[u] > 0.0f;
      std::uint8_t f = 0;
      if (def_prev) f |= kDefinedPrev;
      if (def_prev && dp[u] <= dmax) f |= kValidPrev;
      if (def) {
        f |= kDefined;
        ++c.defined;
        if (dk[u] <= dmax) {
          f |= kValid;
          ++c.valid;
        }
      }
      if (def && def_prev) {
        f |= kComparable;
        ++c.comparable;
        const double diff = static_cast<double>(dp[u]) - static_cast<double>(dk[u]);
        // τ(z) is constant unless GT.DepthQuadraticThreshold is set: no per-pixel depth then.
        const double tau = quadratic ? noise.tau(dp[u], dk[u]) + kCompareMargin : tau0;
        if (diff > tau && (f & kValid)) {
          f |= kChanged;
          ++c.changed;
        } else if (-diff > tau) {
          f |= kDisturbed;
          ++c.disturbed;
        }
      } else if (!def_prev && (f & kValid)) {
        f |= kNewlyDefined;
        ++c.newly_defined;
      }
      m[u] = f;
    }
    return c;
  });
  return out;
}

Mask valid_mask(const DepthImage& depth, double max_dist) {
  Mask mask(depth.width(), depth.height(), 0);
  const float dmax = static_cast<float>(max_dist);
  const float* d = depth.data();
  std::uint8_t* m = mask.data();
  for (std::size_t i = 0; i < depth.size(); ++i) m[i] = (d[i] > 0.0f && d[i] <= dmax) ? 1 : 0;
  return mask;
}

}  // namespace gtbuild

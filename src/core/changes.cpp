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

namespace {

/// One row of detect_changes. Branch-free (every flag and count is a
/// comparison, summed as an integer), so that the compiler vectorises the
/// row; SPEC §3's if/else form is the reference in tests/core/test_changes.cpp.
/// `Quadratic`: τ per pixel from the larger of the two depths, else `tau0`.
/// τ > 0 always (kCompareMargin), so "nearer by more than τ" and "farther by
/// more than τ" exclude each other, as the if/else of the rules has them.
template <bool Quadratic>
ChangeCounts change_row(const float* dp, const float* dk, std::uint8_t* m, int width, float dmax,
                        const NoiseModel& noise, double tau0) {
  std::int32_t defined = 0, valid = 0, comparable = 0, changed = 0, disturbed = 0, newly = 0;
  for (int u = 0; u < width; ++u) {
    const float p = dp[u], k = dk[u];
    const bool def_prev = p > 0.0f, def = k > 0.0f;
    const bool valid_prev = def_prev & (p <= dmax), valid_now = def & (k <= dmax);
    const bool comp = def_prev & def;
    const double diff = static_cast<double>(p) - static_cast<double>(k);
    const double tau = Quadratic ? noise.tau(p, k) + kCompareMargin : tau0;
    const bool nearer = comp & valid_now & (diff > tau);
    const bool farther = comp & (-diff > tau);
    const bool appeared = !def_prev & valid_now;
    m[u] =
        static_cast<std::uint8_t>((def_prev ? kDefinedPrev : 0) | (valid_prev ? kValidPrev : 0) | (def ? kDefined : 0) |
                                  (valid_now ? kValid : 0) | (comp ? kComparable : 0) | (nearer ? kChanged : 0) |
                                  (farther ? kDisturbed : 0) | (appeared ? kNewlyDefined : 0));
    defined += def;
    valid += valid_now;
    comparable += comp;
    changed += nearer;
    disturbed += farther;
    newly += appeared;
  }
  return ChangeCounts{defined, valid, comparable, changed, disturbed, newly};
}

}  // namespace

Changes detect_changes(const DepthImage& previous, const DepthImage& current, const LabelConfig& config) {
  validate(config);
  require_same_size(previous, current, "detect_changes");
  Changes out{ChangeMap(current.width(), current.height(), 0), {}};
  const float dmax = static_cast<float>(config.max_dist);
  const NoiseModel noise = noise_model(config);
  // τ(z) is constant unless GT.DepthQuadraticThreshold is set: no per-pixel depth then.
  const bool quadratic = config.depth_quadratic > 0.0;
  const double tau0 = noise.tau(0.0) + kCompareMargin;
  const int w = current.width();
  out.counts = for_rows(current.height(), [&](int v) {
    return quadratic ? change_row<true>(previous.row(v), current.row(v), out.map.row(v), w, dmax, noise, tau0)
                     : change_row<false>(previous.row(v), current.row(v), out.map.row(v), w, dmax, noise, tau0);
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

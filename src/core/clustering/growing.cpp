#include "growing.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>

namespace gtbuild::growing {

float squared_bound(float k) {
  if (!(k > 0.0f) || !std::isfinite(k)) throw std::invalid_argument("squared_bound: k must be > 0 and finite");
  auto within = [k](std::uint32_t bits) {
    float s;
    std::memcpy(&s, &bits, sizeof s);
    return std::sqrt(s) * k <= 1.0f;
  };
  // Bisection over the bit patterns of the non-negative floats, which are
  // ordered as the floats are: within(0) holds, within(+inf) does not.
  std::uint32_t lo = 0, hi = 0x7f800000u;
  while (hi - lo > 1) {
    const std::uint32_t mid = lo + (hi - lo) / 2;
    (within(mid) ? lo : hi) = mid;
  }
  float s;
  std::memcpy(&s, &lo, sizeof s);
  return s;
}

Mask work_mask(const FrameView& frame) {
  Mask work = frame.valid;
  if (frame.roi) {
    require_same_size(*frame.roi, frame.valid, "clustering region of interest");
    const std::uint8_t* roi = frame.roi->data();
    std::uint8_t* m = work.data();
    for (std::size_t i = 0; i < work.size(); ++i) m[i] = (m[i] && roi[i]) ? 1 : 0;
  }
  return work;
}

std::vector<std::int32_t> seeds_by_flatness(const SurfaceMaps& maps, const Mask& work) {
  constexpr int kBuckets = 256;
  const std::size_t n = work.size();
  std::vector<std::uint8_t> bucket(n, 0);
  std::vector<std::int32_t> start(kBuckets + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!work[i] || !maps.has_normal(i)) continue;
    // sqrt spreads the small variations of flat surfaces over many buckets.
    const float t = std::sqrt(std::clamp(0.5f * maps.variation[i], 0.0f, 1.0f));
    const int b = std::min(kBuckets - 1, static_cast<int>(t * static_cast<float>(kBuckets)));
    bucket[i] = static_cast<std::uint8_t>(b);
    ++start[static_cast<std::size_t>(b) + 1];
  }
  for (int b = 0; b < kBuckets; ++b) start[b + 1] += start[b];
  std::vector<std::int32_t> order(static_cast<std::size_t>(start[kBuckets]));
  for (std::size_t i = 0; i < n; ++i)
    if (work[i] && maps.has_normal(i))
      order[static_cast<std::size_t>(start[bucket[i]]++)] = static_cast<std::int32_t>(i);
  return order;
}

ClusterMap finish(Image<std::int32_t>&& ids, std::int32_t count, const FrameView& frame, const Mask& work) {
  ClusterMap map;
  map.ids = std::move(ids);
  map.count = count;
  if (frame.roi) {
    bool rest = false;
    for (std::size_t i = 0; i < work.size(); ++i) {
      if (frame.valid[i] && !work[i]) {
        map.ids[i] = count;
        rest = true;
      }
    }
    if (rest) ++map.count;
  }
  canonicalize(map, frame.valid);
  return map;
}

}  // namespace gtbuild::growing

// Helpers shared by the region-growing methods (`planar`, `multimodal`);
// private to the core.
#pragma once

#include <cstdint>
#include <vector>

#include "gtbuild/core/clustering.hpp"
#include "gtbuild/core/normals.hpp"

namespace gtbuild::growing {

/// Pixels to cluster: valid, and inside frame.roi when one is given.
Mask work_mask(const FrameView& frame);

/// Pixels of `work` that have a normal, flattest first (normal variation,
/// 256 buckets; pixel order within a bucket): seeds start inside surfaces.
std::vector<std::int32_t> seeds_by_flatness(const SurfaceMaps& maps, const Mask& work);

/// Turn per-pixel segment ids (>= 0 on every `work` pixel, count ids in use)
/// into the method's ClusterMap: valid pixels outside the roi form one more
/// cluster (it holds no changed pixel, so it never votes), then canonical ids.
ClusterMap finish(Image<std::int32_t>&& ids, std::int32_t count, const FrameView& frame, const Mask& work);

/// The largest float s >= 0 with std::sqrt(s) * k <= 1 in float arithmetic
/// (k > 0 finite): both roundings are monotonic, so for every float s,
/// sqrt(s) * k <= 1 exactly when s <= squared_bound(k) - a distance tested
/// against its threshold without its square root.
float squared_bound(float k);

/// The 4-neighbours of pixel index i (row width w) that it is linked to
/// (SurfaceMaps::links: both valid, no depth jump), written to out; returns
/// their number. The last pixel of a row has no right link, so i − 1 across a
/// row start is never linked.
inline int linked4(std::int32_t i, int w, const Mask& links, std::int32_t out[4]) {
  const std::size_t k = static_cast<std::size_t>(i);
  const std::uint8_t l = links[k];
  int n = 0;
  if (i > 0 && (links[k - 1] & kLinkRight)) out[n++] = i - 1;
  if (l & kLinkRight) out[n++] = i + 1;
  if (i >= w && (links[k - static_cast<std::size_t>(w)] & kLinkDown)) out[n++] = i - w;
  if (l & kLinkDown) out[n++] = i + w;
  return n;
}

}  // namespace gtbuild::growing

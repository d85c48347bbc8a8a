// Helpers shared by the region-growing methods (`planar`, `multimodal`);
// private to the core.
#pragma once

#include <cstdint>
#include <vector>

#include "gtbuild/clustering.hpp"
#include "gtbuild/normals.hpp"

namespace gtbuild::growing {

/// Pixels to cluster: valid, and inside frame.roi when one is given.
Mask work_mask(const FrameView& frame);

/// Pixels of `work` that have a normal, flattest first (surface variation,
/// 256 buckets; pixel order within a bucket): seeds start inside surfaces.
std::vector<std::int32_t> seeds_by_flatness(const SurfaceMaps& maps, const Mask& work);

/// Turn per-pixel segment ids (>= 0 on every `work` pixel, count ids in use)
/// into the method's ClusterMap: valid pixels outside the roi form one more
/// cluster (it holds no changed pixel, so it never votes), then canonical ids.
ClusterMap finish(Image<std::int32_t>&& ids, std::int32_t count, const FrameView& frame, const Mask& work);

/// 4-neighbours of pixel index i in a w x h image, written to out; returns their number.
inline int neighbours4(std::int32_t i, int w, int h, std::int32_t out[4]) {
  const int u = i % w, v = i / w;
  int n = 0;
  if (u > 0) out[n++] = i - 1;
  if (u + 1 < w) out[n++] = i + 1;
  if (v > 0) out[n++] = i - w;
  if (v + 1 < h) out[n++] = i + w;
  return n;
}

}  // namespace gtbuild::growing

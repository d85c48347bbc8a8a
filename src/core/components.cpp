#include "gtbuild/core/components.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace gtbuild {

Components connected_components(const Mask& mask, int connectivity) {
  if (connectivity != 4 && connectivity != 8)
    throw std::invalid_argument("connectivity must be 4 or 8, got " + std::to_string(connectivity));
  Components out;
  out.ids = Image<std::int32_t>(mask.width(), mask.height(), -1);
  if (mask.empty()) return out;
  // Only the box around the non-zero pixels is labelled (an object mask is a
  // small part of the frame): the same components, in the same raster order.
  const int w = mask.width(), h = mask.height();
  int u0 = w, u1 = -1, v0 = h, v1 = -1;
  for (int v = 0; v < h; ++v) {
    const std::uint8_t* row = mask.row(v);
    int first = 0;
    while (first < w && !row[first]) ++first;
    if (first == w) continue;
    int last = w - 1;
    while (!row[last]) --last;
    v0 = std::min(v0, v), v1 = v;
    u0 = std::min(u0, first), u1 = std::max(u1, last);
  }
  if (v1 < 0) {  // no component
    out.row0 = out.row1 = 0;
    return out;
  }
  out.row0 = v0;
  out.row1 = v1 + 1;
  // Views on our buffers: no copies. OpenCV labels background 0, components 1..n
  // in raster order of their first pixel (sequential algorithm: CCL_WU).
  const cv::Rect box(u0, v0, u1 - u0 + 1, v1 - v0 + 1);
  const cv::Mat src = cv::Mat(h, w, CV_8U, const_cast<std::uint8_t*>(mask.data()))(box);
  cv::Mat labels = cv::Mat(h, w, CV_32S, out.ids.data())(box);
  cv::Mat stats, centroids;
  const int n = cv::connectedComponentsWithStats(src, labels, stats, centroids, connectivity, CV_32S, cv::CCL_WU);
  if (labels.data != reinterpret_cast<uchar*>(&out.ids(u0, v0)))
    throw std::logic_error("connected_components: OpenCV did not label in place");
  out.sizes.resize(static_cast<std::size_t>(n > 0 ? n - 1 : 0));
  for (int i = 1; i < n; ++i) out.sizes[static_cast<std::size_t>(i - 1)] = stats.at<int>(i, cv::CC_STAT_AREA);
  for (int v = v0; v <= v1; ++v) {
    std::int32_t* id = out.ids.row(v);
    for (int u = u0; u <= u1; ++u) id[u] -= 1;  // 0 -> -1, k -> k-1
  }
  return out;
}

ComponentFilterResult remove_small_components(Mask& mask, std::int64_t min_size, int connectivity) {
  return remove_small_components(mask, min_size, 0.0, Image<float>(), 1.0, 1.0, connectivity);
}

ComponentFilterResult remove_small_components(Mask& mask, std::int64_t min_size, double min_area,
                                              const Image<float>& depth, double fx, double fy, int connectivity) {
  Components cc = connected_components(mask, connectivity);
  return remove_small_components(mask, cc, min_size, min_area, depth, fx, fy);
}

ComponentFilterResult remove_small_components(Mask& mask, Components& cc, std::int64_t min_size, double min_area,
                                              const Image<float>& depth, double fx, double fy) {
  require_same_size(mask, cc.ids, "remove_small_components");
  const bool by_area = min_area > 0.0;
  if (by_area) {
    require_same_size(mask, depth, "remove_small_components");
    if (!(fx > 0.0 && fy > 0.0)) throw std::invalid_argument("remove_small_components: focal lengths must be > 0");
  }
  const std::int32_t* id = cc.ids.data();
  std::vector<double> area;
  if (by_area) {
    // Per-component sums in raster order: deterministic.
    area.assign(cc.sizes.size(), 0.0);
    const float* z = depth.data();
    const double inv = 1.0 / (fx * fy);
    for (std::size_t i = cc.begin_index(), end = cc.end_index(); i < end; ++i)
      if (id[i] >= 0 && z[i] > 0.0f) area[static_cast<std::size_t>(id[i])] += static_cast<double>(z[i]) * z[i] * inv;
  }
  // min_size <= 1 without an area: every component stays, counted.
  return remove_components_if(mask, cc,
                              [&](std::size_t c) { return cc.sizes[c] < min_size || (by_area && area[c] < min_area); });
}

std::vector<PixelRegion> component_regions(const Image<std::int32_t>& ids, std::size_t count,
                                           const std::vector<char>& take, const Image<float>& depth, double fx,
                                           double fy, std::size_t limit) {
  if (take.size() != count) throw std::invalid_argument("component_regions: one flag per component");
  const bool with_depth = !depth.empty();
  if (with_depth) require_same_size(ids, depth, "component_regions");
  std::vector<RegionSums> sums(count);
  for (int v = 0; v < ids.height(); ++v) {
    const std::int32_t* id = ids.row(v);
    const float* z = with_depth ? depth.row(v) : nullptr;
    for (int u = 0; u < ids.width(); ++u) {
      const std::int32_t c = id[u];
      if (c < 0 || static_cast<std::size_t>(c) >= count || !take[static_cast<std::size_t>(c)]) continue;
      sums[static_cast<std::size_t>(c)].add(u, v, z ? z[u] : 0.0f);
    }
  }
  std::vector<std::size_t> order;
  for (std::size_t c = 0; c < count; ++c)
    if (sums[c].pixels() > 0) order.push_back(c);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return sums[a].pixels() > sums[b].pixels(); });
  if (order.size() > limit) order.resize(limit);
  std::vector<PixelRegion> out;
  out.reserve(order.size());
  for (std::size_t c : order) out.push_back(sums[c].region(fx, fy));
  return out;
}

}  // namespace gtbuild

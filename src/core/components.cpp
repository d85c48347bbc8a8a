#include "gtbuild/core/components.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

namespace gtbuild {

namespace {

/// The first index in [u, w) of `row` whose byte is non-zero (w: none); 8
/// bytes at a time over zeros, the sparse masks' common case.
int next_set(const std::uint8_t* row, int u, int w) {
  while (u + 8 <= w) {
    std::uint64_t word;
    std::memcpy(&word, row + u, sizeof word);
    if (word != 0) break;
    u += 8;
  }
  while (u < w && !row[u]) ++u;
  return u;
}

/// The first index in [u, w) of `row` whose byte is zero (w: none).
int next_clear(const std::uint8_t* row, int u, int w) {
  while (u < w && row[u]) ++u;
  return u;
}

/// The root of run i, halving the path on the way (parents point to lower indices).
std::int32_t find_root(std::vector<std::int32_t>& parent, std::int32_t i) {
  while (parent[static_cast<std::size_t>(i)] != i) {
    const std::int32_t up = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    parent[static_cast<std::size_t>(i)] = up;
    i = up;
  }
  return i;
}

/// Joins the sets of runs a and b under the lower root (the run met first in raster order).
void join(std::vector<std::int32_t>& parent, std::int32_t a, std::int32_t b) {
  a = find_root(parent, a), b = find_root(parent, b);
  if (a < b) parent[static_cast<std::size_t>(b)] = a;
  if (b < a) parent[static_cast<std::size_t>(a)] = b;
}

}  // namespace

// Run-based labelling: the mask's runs row by row, each joined to the runs of
// the row above it touches (4: overlapping columns; 8: also diagonally), a
// union-find over the runs, ids by the first run of each set. Runs are met in
// raster order and a set's root is its lowest run, so ids follow the raster
// order of the components' first pixels (what OpenCV's CCL_WU gave before;
// tests/core/test_components.cpp checks both). Cost: one pass over the mask,
// 8 bytes at a time over zeros, then work per run, not per pixel.
Components connected_components(const Mask& mask, int connectivity) {
  if (connectivity != 4 && connectivity != 8)
    throw std::invalid_argument("connectivity must be 4 or 8, got " + std::to_string(connectivity));
  Components out;
  out.width = mask.width(), out.height = mask.height();
  if (mask.empty()) return out;
  const int w = mask.width(), h = mask.height();
  const int reach = connectivity == 8 ? 1 : 0;  // a run above touches columns [begin - reach, end + reach)
  std::vector<ComponentRun>& runs = out.runs;   // their ids set at the end
  std::vector<std::int32_t> parent;
  std::size_t above = 0, above_end = 0;  // the runs of the previous row: [above, above_end)
  int previous_row = -2;
  for (int v = 0; v < h; ++v) {
    const std::uint8_t* row = mask.row(v);
    const std::size_t first = runs.size();
    if (previous_row != v - 1) above = above_end = first;  // no runs in row v - 1
    for (int u = next_set(row, 0, w); u < w; u = next_set(row, u, w)) {
      const int e = next_clear(row, u, w);
      const auto id = static_cast<std::int32_t>(runs.size());
      runs.push_back({v, u, e, -1});
      parent.push_back(id);
      // The runs above it that touch it, in column order.
      while (above < above_end && runs[above].end + reach <= u) ++above;
      // (`above` stays at the first of them: it may touch the next run of this row too.)
      for (std::size_t a = above; a < above_end && runs[a].begin < e + reach; ++a)
        join(parent, static_cast<std::int32_t>(a), id);
      u = e;
    }
    if (runs.size() > first) {
      above = first, above_end = runs.size(), previous_row = v;
    }
  }
  // Ids by the first run of each set (a root: its own parent, met before the
  // runs it holds), sizes summed over its runs.
  for (std::size_t i = 0; i < runs.size(); ++i) {
    ComponentRun& r = runs[i];
    const std::int32_t root = find_root(parent, static_cast<std::int32_t>(i));
    if (root == static_cast<std::int32_t>(i)) {
      r.id = static_cast<std::int32_t>(out.sizes.size());
      out.sizes.push_back(0);
    } else {
      r.id = runs[static_cast<std::size_t>(root)].id;
    }
    out.sizes[static_cast<std::size_t>(r.id)] += r.end - r.begin;
  }
  return out;
}

Image<std::int32_t> Components::ids() const {
  Image<std::int32_t> out(width, height, -1);
  for (const ComponentRun& r : runs) std::fill(out.row(r.row) + r.begin, out.row(r.row) + r.end, r.id);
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
  require_same_size(cc, mask, "remove_small_components");
  const bool by_area = min_area > 0.0;
  if (by_area) {
    require_same_size(mask, depth, "remove_small_components");
    if (!(fx > 0.0 && fy > 0.0)) throw std::invalid_argument("remove_small_components: focal lengths must be > 0");
  }
  std::vector<double> area;
  if (by_area) {
    // Per-component sums in raster order: deterministic.
    area.assign(cc.sizes.size(), 0.0);
    const double inv = 1.0 / (fx * fy);
    for (const ComponentRun& run : cc.runs) {
      const float* z = depth.row(run.row);
      double& a = area[static_cast<std::size_t>(run.id)];
      for (int u = run.begin; u < run.end; ++u)
        if (z[u] > 0.0f) a += static_cast<double>(z[u]) * z[u] * inv;
    }
  }
  // min_size <= 1 without an area: every component stays, counted.
  return remove_components_if(mask, cc,
                              [&](std::size_t c) { return cc.sizes[c] < min_size || (by_area && area[c] < min_area); });
}

std::vector<PixelRegion> component_regions(const Components& cc, const std::vector<char>& take,
                                           const Image<float>& depth, double fx, double fy, std::size_t limit) {
  const std::size_t count = cc.sizes.size();
  if (take.size() != count) throw std::invalid_argument("component_regions: one flag per component");
  const bool with_depth = !depth.empty();
  if (with_depth) require_same_size(cc, depth, "component_regions");
  std::vector<RegionSums> sums(count);
  for (const ComponentRun& run : cc.runs) {
    if (!take[static_cast<std::size_t>(run.id)]) continue;
    RegionSums& sum = sums[static_cast<std::size_t>(run.id)];
    const float* z = with_depth ? depth.row(run.row) : nullptr;
    for (int u = run.begin; u < run.end; ++u) sum.add(u, run.row, z ? z[u] : 0.0f);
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

#include "gtbuild/refine.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace gtbuild {

void validate(const RefineConfig& c) {
  if (c.radius < 1 || c.radius > 16) throw std::invalid_argument("Refine.Radius must be in [1, 16] px");
  if (!(c.colour_threshold >= 0.0 && c.colour_threshold <= 255.0))
    throw std::invalid_argument("Refine.ColourThreshold must be in [0, 255]");
  if (!(c.chroma_threshold >= 0.0 && c.chroma_threshold <= 1.0))
    throw std::invalid_argument("Refine.ChromaThreshold must be in [0, 1]");
  if (!(c.max_changed_share >= 0.0 && c.max_changed_share <= 1.0))
    throw std::invalid_argument("Refine.MaxChangedShare must be in [0, 1]");
}

double chroma_change(const Rgb& a, const Rgb& b) {
  const int sa = a.r + a.g + a.b, sb = b.r + b.g + b.b;
  if (sa == 0 || sb == 0) return 0.0;
  const double ia = 1.0 / sa, ib = 1.0 / sb;
  const double dr = std::abs(a.r * ia - b.r * ib), dg = std::abs(a.g * ia - b.g * ib), db = std::abs(a.b * ia - b.b * ib);
  return std::max(dr, std::max(dg, db));
}

namespace {

/// Square dilation of a 0/1 mask by `r` px (Chebyshev distance), separable.
Mask dilate(const Mask& in, int r, bool value) {
  const int w = in.width(), h = in.height();
  Mask rows(w, h, 0), out(w, h, 0);
  for (int v = 0; v < h; ++v) {
    // Distance to the last set pixel on the left, then on the right.
    int last = -1000000;
    for (int u = 0; u < w; ++u) {
      if ((in(u, v) != 0) == value) last = u;
      if (u - last <= r) rows(u, v) = 1;
    }
    last = 1000000;
    for (int u = w - 1; u >= 0; --u) {
      if ((in(u, v) != 0) == value) last = u;
      if (last - u <= r) rows(u, v) = 1;
    }
  }
  for (int u = 0; u < w; ++u) {
    int last = -1000000;
    for (int v = 0; v < h; ++v) {
      if (rows(u, v)) last = v;
      if (v - last <= r) out(u, v) = 1;
    }
    last = 1000000;
    for (int v = h - 1; v >= 0; --v) {
      if (rows(u, v)) last = v;
      if (last - v <= r) out(u, v) = 1;
    }
  }
  return out;
}

}  // namespace

RefineCounters refine_by_colour(Mask& object, const Changes& changes, const FrameColour& colour,
                                const RefineConfig& config) {
  RefineCounters c;
  if (!config.trim && !config.extend) return c;
  if (!colour.previous || !colour.current || colour.previous->empty() || colour.current->empty()) {
    c.skipped = "no colour in frame k-1 or k";
    return c;
  }
  validate(config);
  require_same_size(object, changes.map, "refine_by_colour");
  require_same_size(*colour.previous, changes.map, "refine_by_colour");
  require_same_size(*colour.current, changes.map, "refine_by_colour");
  const RgbImage& a = *colour.previous;
  const RgbImage& b = *colour.current;
  const int t = static_cast<int>(std::floor(config.colour_threshold));
  const std::size_t n = object.size();

  // The band: pixels within Refine.Radius of the other side of the outline.
  const Mask near_outside = dilate(object, config.radius, false);
  const Mask near_object = dilate(object, config.radius, true);

  // The frame's own colour stability, away from the new object.
  std::int64_t quiet = 0, quiet_changed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t f = changes.map[i];
    if (near_object[i] || !(f & kComparable) || !(f & kValid) || (f & (kChanged | kDisturbed))) continue;
    ++quiet;
    quiet_changed += colour_change(a[i], b[i]) > t;
  }
  c.background_changed_share = quiet > 0 ? static_cast<double>(quiet_changed) / static_cast<double>(quiet) : 0.0;
  if (c.background_changed_share > config.max_changed_share) {
    c.skipped = "the colour of the unchanged scene changed (exposure or light)";
    return c;
  }
  c.applied = true;
  std::vector<std::size_t> add;
  for (std::size_t i = 0; i < n; ++i) {
    if (object[i]) {
      if (config.trim && near_outside[i] && colour_change(a[i], b[i]) <= t) {
        object[i] = 0;
        ++c.trimmed;
      }
    } else if (config.extend && near_object[i]) {
      const std::uint8_t f = changes.map[i];
      if (!(f & kValid) || (f & kDisturbed)) continue;
      if (colour_change(a[i], b[i]) > t && chroma_change(a[i], b[i]) > config.chroma_threshold) add.push_back(i);
    }
  }
  for (std::size_t i : add) object[i] = 1;
  c.extended = static_cast<std::int64_t>(add.size());
  return c;
}

}  // namespace gtbuild

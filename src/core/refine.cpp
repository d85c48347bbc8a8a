#include "gtbuild/core/refine.hpp"

#include "byte_words.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>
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
  if (!(c.min_object_changed_share >= 0.0 && c.min_object_changed_share <= 1.0))
    throw std::invalid_argument("Refine.MinObjectChangedShare must be in [0, 1]");
}

double chroma_change(const Rgb& a, const Rgb& b) {
  const int sa = a.r + a.g + a.b, sb = b.r + b.g + b.b;
  if (sa == 0 || sb == 0) return 0.0;
  const double ia = 1.0 / sa, ib = 1.0 / sb;
  const double dr = std::abs(a.r * ia - b.r * ib), dg = std::abs(a.g * ia - b.g * ib),
               db = std::abs(a.b * ia - b.b * ib);
  return std::max(dr, std::max(dg, db));
}

namespace {

/// A window of the image: columns [u0, u1), rows [v0, v1).
struct Window {
  int u0 = 0, v0 = 0, u1 = 0, v1 = 0;
  int width() const { return u1 - u0; }
  int height() const { return v1 - v0; }
};

/// Square dilation (Chebyshev distance `r`) of the pixels of `in` equal to
/// `value` (0 or 1), over the window `w` only: out(u - w.u0, v - w.v0) = 1 when
/// such a pixel of the window lies within r of (u, v). Separable.
Mask dilate(const Mask& in, const Window& w, int r, bool value) {
  const int ww = w.width(), wh = w.height();
  Mask rows(ww, wh, 0), out(ww, wh, 0);
  for (int v = 0; v < wh; ++v) {
    const std::uint8_t* src = in.row(w.v0 + v) + w.u0;
    std::uint8_t* dst = rows.row(v);
    int last = -1000000;  // the nearest such pixel on the left, then on the right
    for (int u = 0; u < ww; ++u) {
      if ((src[u] != 0) == value) last = u;
      dst[u] = u - last <= r;
    }
    last = 1000000;
    for (int u = ww - 1; u >= 0; --u) {
      if ((src[u] != 0) == value) last = u;
      dst[u] |= last - u <= r;
    }
  }
  for (int u = 0; u < ww; ++u) {
    int last = -1000000;
    for (int v = 0; v < wh; ++v) {
      if (rows(u, v)) last = v;
      out(u, v) = v - last <= r;
    }
    last = 1000000;
    for (int v = wh - 1; v >= 0; --v) {
      if (rows(u, v)) last = v;
      out(u, v) |= last - v <= r;
    }
  }
  return out;
}

}  // namespace

RefineCounters refine_by_colour(Mask& object, const Changes& changes, const FrameColour& colour,
                                const RefineConfig& config, std::vector<std::size_t>* trimmed) {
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
  const int width = object.width(), height = object.height(), r = config.radius;

  // The object's bounding box grown by the band: nothing outside it is refined.
  Window box{width, height, -1, -1};
  for (int v = 0; v < height; ++v) {
    const std::uint8_t* o = object.row(v);
    const std::size_t n = static_cast<std::size_t>(width);
    const std::size_t first = bytes::first_nonzero(o, n);
    if (first == n) continue;
    box.u0 = std::min(box.u0, static_cast<int>(first));
    box.u1 = std::max(box.u1, static_cast<int>(bytes::last_nonzero(o, n)));
    box.v0 = std::min(box.v0, v);
    box.v1 = std::max(box.v1, v);
  }
  if (box.u1 < 0) {
    c.skipped = "no new object";
    return c;
  }
  const Window w{std::max(0, box.u0 - r), std::max(0, box.v0 - r), std::min(width, box.u1 + r + 1),
                 std::min(height, box.v1 + r + 1)};
  const Mask near_outside = dilate(object, w, r, false);  // the band: within r of the other side of the outline
  const Mask near_object = dilate(object, w, r, true);
  auto in_band = [&](int u, int v) {
    return u >= w.u0 && u < w.u1 && v >= w.v0 && v < w.v1 && near_object(u - w.u0, v - w.v0);
  };

  // The frame's own colour stability away from the new object, on every second
  // row and column (a share, not a per-pixel decision).
  std::int64_t quiet = 0, quiet_changed = 0;
  for (int v = 0; v < height; v += 2)
    for (int u = 0; u < width; u += 2) {
      const std::uint8_t f = changes.map(u, v);
      if (!(f & kComparable) || !(f & kValid) || (f & (kChanged | kDisturbed)) || in_band(u, v)) continue;
      ++quiet;
      quiet_changed += colour_change(a(u, v), b(u, v)) > t;
    }
  c.background_changed_share = quiet > 0 ? static_cast<double>(quiet_changed) / static_cast<double>(quiet) : 0.0;
  if (c.background_changed_share > config.max_changed_share) {
    c.skipped = "the colour of the unchanged scene changed (exposure or light)";
    return c;
  }
  // The colour must show the new object: a frozen or unregistered rgb stream
  // (or an object the colour of its background) would trim it for nothing.
  std::int64_t object_pixels = 0, object_changed = 0;
  for (int v = box.v0; v <= box.v1; ++v)
    for (int u = box.u0; u <= box.u1; ++u)
      if (object(u, v)) {
        ++object_pixels;
        object_changed += colour_change(a(u, v), b(u, v)) > t;
      }
  if (static_cast<double>(object_changed) < config.min_object_changed_share * static_cast<double>(object_pixels)) {
    c.skipped = "the colour does not show the new object";
    return c;
  }
  c.applied = true;
  std::vector<std::pair<int, int>> add;
  for (int v = w.v0; v < w.v1; ++v)
    for (int u = w.u0; u < w.u1; ++u) {
      if (object(u, v)) {
        if (config.trim && near_outside(u - w.u0, v - w.v0) && colour_change(a(u, v), b(u, v)) <= t) {
          object(u, v) = 0;
          ++c.trimmed;
          if (trimmed) trimmed->push_back(static_cast<std::size_t>(v) * width + u);
        }
      } else if (config.extend && near_object(u - w.u0, v - w.v0)) {
        const std::uint8_t f = changes.map(u, v);
        if (!(f & kValid) || (f & kDisturbed)) continue;
        if (colour_change(a(u, v), b(u, v)) > t && chroma_change(a(u, v), b(u, v)) > config.chroma_threshold)
          add.emplace_back(u, v);
      }
    }
  for (const auto& [u, v] : add) object(u, v) = 1;
  c.extended = static_cast<std::int64_t>(add.size());
  return c;
}

}  // namespace gtbuild

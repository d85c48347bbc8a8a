#include <algorithm>
#include <cmath>

#include "pipeline_internal.hpp"

namespace gtbuild {

Rgb label_colour(std::uint16_t label) {
  // Golden-ratio hue steps: neighbouring labels get far-apart hues; the colour
  // depends only on the label, so an object keeps it across frames.
  const double h = std::fmod(0.13 + 0.618033988749895 * label, 1.0) * 6.0;
  const double s = (label % 2) ? 0.85 : 0.65, val = 1.0;
  const int i = static_cast<int>(h);
  const double f = h - i, p = val * (1 - s), q = val * (1 - s * f), t = val * (1 - s * (1 - f));
  double r = 0, g = 0, b = 0;
  switch (i % 6) {
    case 0: r = val; g = t; b = p; break;
    case 1: r = q; g = val; b = p; break;
    case 2: r = p; g = val; b = t; break;
    case 3: r = p; g = q; b = val; break;
    case 4: r = t; g = p; b = val; break;
    default: r = val; g = p; b = q; break;
  }
  auto c = [](double x) { return static_cast<std::uint8_t>(std::lround(std::clamp(x, 0.0, 1.0) * 255.0)); };
  return {c(r), c(g), c(b)};
}

RgbImage make_overlay(const LabelImage& labels, const RgbImage& rgb, const DepthImage& depth) {
  const int w = labels.width(), h = labels.height();
  RgbImage out(w, h);
  const bool has_rgb = !rgb.empty();
  // Without colour, shade by depth (near = bright) so the scene is still readable.
  float zmin = 0.0f, zmax = 0.0f;
  if (!has_rgb) {
    bool first = true;
    for (std::size_t i = 0; i < depth.size(); ++i) {
      const float z = depth[i];
      if (z <= 0.0f) continue;
      if (first) {
        zmin = zmax = z;
        first = false;
      }
      zmin = std::min(zmin, z);
      zmax = std::max(zmax, z);
    }
  }
  const float zspan = zmax > zmin ? zmax - zmin : 1.0f;
  for (int v = 0; v < h; ++v) {
    const std::uint16_t* l = labels.row(v);
    Rgb* o = out.row(v);
    for (int u = 0; u < w; ++u) {
      int grey;
      if (has_rgb) {
        const Rgb c = rgb(u, v);
        grey = (77 * c.r + 150 * c.g + 29 * c.b) >> 8;
      } else {
        const float z = depth(u, v);
        grey = z > 0.0f ? static_cast<int>(230.0f - 180.0f * (z - zmin) / zspan) : 0;
      }
      if (l[u] == kLabelNone) {
        const auto g = static_cast<std::uint8_t>(grey * 3 / 10);  // not considered: darker
        o[u] = {g, g, g};
      } else if (l[u] == kLabelBackground) {
        const auto g = static_cast<std::uint8_t>(70 + grey * 7 / 10);  // background: brighter grey
        o[u] = {g, g, g};
      } else {
        const Rgb c = label_colour(l[u]);
        const int g = 40 + grey * 4 / 10;
        o[u] = {static_cast<std::uint8_t>((c.r * 6 + g * 4) / 10), static_cast<std::uint8_t>((c.g * 6 + g * 4) / 10),
                static_cast<std::uint8_t>((c.b * 6 + g * 4) / 10)};
      }
    }
  }
  // Object outlines in full colour: a pixel whose 4-neighbour has another label.
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::uint16_t l = labels(u, v);
      if (l < 2) continue;
      const bool edge = (u > 0 && labels(u - 1, v) != l) || (u + 1 < w && labels(u + 1, v) != l) ||
                        (v > 0 && labels(u, v - 1) != l) || (v + 1 < h && labels(u, v + 1) != l);
      if (edge) out(u, v) = label_colour(l);
    }
  }
  return out;
}

}  // namespace gtbuild

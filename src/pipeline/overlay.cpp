#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "overlay.hpp"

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
    case 0:
      r = val;
      g = t;
      b = p;
      break;
    case 1:
      r = q;
      g = val;
      b = p;
      break;
    case 2:
      r = p;
      g = val;
      b = t;
      break;
    case 3:
      r = p;
      g = q;
      b = val;
      break;
    case 4:
      r = t;
      g = p;
      b = val;
      break;
    default:
      r = val;
      g = p;
      b = q;
      break;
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
  std::uint16_t max_label = kLabelBackground;
  for (std::size_t i = 0; i < labels.size(); ++i) max_label = std::max(max_label, labels[i]);
  std::vector<Rgb> colour(max_label + 1u);  // label_colour() of each label present, computed once
  for (std::uint16_t l = 2; l <= max_label && l != 0; ++l) colour[l] = label_colour(l);
  // The three shades of a grey value: not considered (darker), background
  // (brighter), and 4 x the grey that an object's colour is mixed with.
  std::array<std::uint8_t, 256> dark{}, bright{};
  std::array<int, 256> tint{};
  for (int g = 0; g < 256; ++g) {
    dark[g] = static_cast<std::uint8_t>(g * 3 / 10);
    bright[g] = static_cast<std::uint8_t>(70 + g * 7 / 10);
    tint[g] = (40 + g * 4 / 10) * 4;
  }
  std::vector<int> grey(static_cast<std::size_t>(w));
  for (int v = 0; v < h; ++v) {
    if (has_rgb) {
      const Rgb* c = rgb.row(v);
      for (int u = 0; u < w; ++u) grey[u] = (77 * c[u].r + 150 * c[u].g + 29 * c[u].b) >> 8;
    } else {
      const float* d = depth.row(v);
      for (int u = 0; u < w; ++u)
        grey[u] = d[u] > 0.0f ? std::clamp(static_cast<int>(230.0f - 180.0f * (d[u] - zmin) / zspan), 0, 255) : 0;
    }
    const std::uint16_t* l = labels.row(v);
    const std::uint16_t* up = v > 0 ? labels.row(v - 1) : nullptr;
    const std::uint16_t* down = v + 1 < h ? labels.row(v + 1) : nullptr;
    Rgb* o = out.row(v);
    for (int u = 0; u < w; ++u) {
      const std::uint16_t lab = l[u];
      const int g = grey[u];
      if (lab == kLabelNone) {
        o[u] = {dark[g], dark[g], dark[g]};
      } else if (lab == kLabelBackground) {
        o[u] = {bright[g], bright[g], bright[g]};
      } else {
        const Rgb c = colour[lab];
        // Object outlines in full colour: a pixel whose 4-neighbour has another label.
        const bool edge = (u > 0 && l[u - 1] != lab) || (u + 1 < w && l[u + 1] != lab) || (up && up[u] != lab) ||
                          (down && down[u] != lab);
        if (edge) {
          o[u] = c;
        } else {
          const int t = tint[g];
          o[u] = {static_cast<std::uint8_t>((c.r * 6 + t) / 10), static_cast<std::uint8_t>((c.g * 6 + t) / 10),
                  static_cast<std::uint8_t>((c.b * 6 + t) / 10)};
        }
      }
    }
  }
  return out;
}

}  // namespace gtbuild

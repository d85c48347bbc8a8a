// The overlay image of a labelled frame (overlay.cpp).
#pragma once

#include <cstdint>

#include "gtbuild/core/image.hpp"

namespace gtbuild {

/// Fig. 1(b) of the report: the scene greyed, valid pixels brighter, objects in
/// a distinct, stable colour per label.
RgbImage make_overlay(const LabelImage& labels, const RgbImage& rgb, const DepthImage& depth);

/// Stable colour of object label k >= 2.
Rgb label_colour(std::uint16_t label);

}  // namespace gtbuild

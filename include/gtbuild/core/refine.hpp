// Boundary refinement by colour change (SPEC §3, after the growth step; docs/labelling.md).
//
// The depth of a structured-light sensor does not end where the object ends:
// the correlation window pulls background pixels next to a nearer surface to
// the surface's depth (edge fattening), and the projector's offset shifts and
// frays the depth edge by a pixel or two, while the registered colour image
// shows the true outline. Differential colour is the cue that separates them,
// as differential depth is for the object itself: where an object was placed,
// the colour of the pixel changed; where the background is still seen, it did
// not. The refinement acts only in a band of `Refine.Radius` px around the
// outline found from depth:
//   - trim: a pixel of the new object near its outline whose colour did not
//     change (beyond the rgb noise) is background seen through a fattened
//     depth edge, and leaves the object;
//   - extend: a pixel next to the object whose colour changed in chromaticity
//     (a cast shadow darkens a surface but keeps its hue) and that did not get
//     farther joins it.
// A frame whose unchanged background changed colour in more than
// `Refine.MaxChangedShare` of its pixels (exposure, lighting), or whose new
// object changed colour in less than `Refine.MinObjectChangedShare` of its
// pixels (a frozen or unregistered rgb stream, a camouflaged object), is left
// as it is.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "gtbuild/core/changes.hpp"
#include "gtbuild/core/image.hpp"

namespace gtbuild {

// RefineConfig (Refine.* items) is in config.hpp with the other stages' settings.


/// Throws std::invalid_argument naming the item when a value is out of range.
void validate(const RefineConfig& config);

/// The colour of frames k-1 and k, registered to depth; either may be null or
/// empty (no colour: nothing is refined).
struct FrameColour {
  const RgbImage* previous = nullptr;
  const RgbImage* current = nullptr;
};

/// What the refinement of one frame did.
struct RefineCounters {
  bool applied = false;                  ///< false: off, no colour, or the colour of the whole frame changed
  std::string skipped;                   ///< why it was not applied ("" when applied or off)
  std::int64_t trimmed = 0;              ///< pixels removed from the new object
  std::int64_t extended = 0;             ///< pixels added to it
  double background_changed_share = 0;   ///< share of unchanged comparable pixels whose colour changed
};

/// Refines `object` (the new object of frame k after growth) in place.
/// `changes` = the frame's classes; the colour images must have its size.
/// `trimmed` (optional) receives the indices of the pixels trimmed: the object's
/// edge, which got nearer in depth (the camera-motion check counts them as explained).
RefineCounters refine_by_colour(Mask& object, const Changes& changes, const FrameColour& colour,
                                const RefineConfig& config, std::vector<std::size_t>* trimmed = nullptr);

/// The colour change of one pixel: max over r, g, b of |a − b| [8-bit levels].
inline int colour_change(const Rgb& a, const Rgb& b) {
  const int dr = a.r > b.r ? a.r - b.r : b.r - a.r;
  const int dg = a.g > b.g ? a.g - b.g : b.g - a.g;
  const int db = a.b > b.b ? a.b - b.b : b.b - a.b;
  return dr > dg ? (dr > db ? dr : db) : (dg > db ? dg : db);
}

/// The chromaticity change of one pixel: max over the components of
/// |(r, g, b)/(r + g + b)| between a and b (0 when either is black).
double chroma_change(const Rgb& a, const Rgb& b);

}  // namespace gtbuild

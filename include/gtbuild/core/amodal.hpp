// Occlusion-aware (amodal) object masks from the label sequence (issue 20).
// Pure computation on label images: no files, no threads.
//
// Objects are placed one at a time, so an object placed earlier is often
// partly hidden by later ones, never the other way round. The extent of
// object k is its mask in S_k, the frame it was placed in (or the frame of
// its last accepted bump: it then moved, and its old extent says nothing). In
// a later frame j its
//   visible mask  V = {S_j = k};
//   amodal mask   A = V ∪ (extent ∩ {S_j > k}):  its extent with the later
//                 objects removed. Extent pixels that are unlabelled or
//                 background in frame j are not added (the object is not
//                 known to be there: it may have been moved, or the pixel
//                 was lost);
//   occluded      A \ V,  occlusion rate = |A \ V| / |A|.
// What hid part of k already when it was placed (an earlier object in front
// of it) is not known and is not in A.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "gtbuild/core/image.hpp"

namespace gtbuild {

/// A binary mask held in its bounding box (row-major bits of width × height at (u0, v0)).
struct RegionMask {
  int u0 = 0, v0 = 0, width = 0, height = 0;
  std::vector<std::uint8_t> bits;  ///< 0 / 1
  std::int64_t pixels = 0;         ///< set bits

  bool empty() const { return pixels == 0; }
  /// Whether image pixel (u, v) is set (false outside the box).
  bool at(int u, int v) const {
    return u >= u0 && v >= v0 && u < u0 + width && v < v0 + height &&
           bits[static_cast<std::size_t>(v - v0) * static_cast<std::size_t>(width) + static_cast<std::size_t>(u - u0)];
  }
  /// The whole-image mask (0 / 1) of an image of width × height.
  Mask to_mask(int image_width, int image_height) const;
};

/// The pixels of `labels` equal to `label`, in their tight bounding box (empty when none).
RegionMask label_region(const LabelImage& labels, std::uint16_t label);

/// The set pixels of a whole-image mask, in their tight bounding box.
RegionMask mask_region(const Mask& mask);

/// One object of a frame with its visible and amodal masks.
struct AmodalObject {
  std::uint16_t label = 0;
  RegionMask amodal;          ///< V ∪ (extent ∩ later objects), tight box
  std::int64_t visible = 0;   ///< |V|
  std::int64_t occluded = 0;  ///< |A \ V|
  double occlusion_rate() const {
    return amodal.pixels > 0 ? static_cast<double>(occluded) / static_cast<double>(amodal.pixels) : 0.0;
  }
};

/// The extents of the objects of a sequence as its frames are labelled (in order).
class AmodalTracker {
 public:
  /// Extents by label (null where an object has none): what amodal_objects() of a frame needs.
  using Extents = std::vector<std::shared_ptr<const RegionMask>>;

  /// After frame k is labelled (its edits applied): object k's extent is its
  /// mask in S_k; the objects in `bumped` (accepted bumps of frame k) take
  /// their mask in S_k as their new extent.
  void frame_labelled(const LabelImage& labels, std::uint16_t k, const std::vector<std::uint16_t>& bumped = {});
  /// The extents as of the last frame_labelled() (shared: later frames do not change them).
  const Extents& extents() const { return extents_; }

 private:
  Extents extents_;
};

/// Every object label >= 2 present in `labels` (S_j), by label, with its
/// amodal mask from `extents` (indexed by label; an object without extent
/// has A = V).
std::vector<AmodalObject> amodal_objects(const LabelImage& labels, const AmodalTracker::Extents& extents);

/// A predicted mask against a reference mask, on the pixels where `domain` is
/// not 0 (the reference's visible labels: pixels without reference are ignored).
struct MaskOverlap {
  std::int64_t reference = 0, predicted = 0, intersection = 0;
  double iou() const {
    const std::int64_t u = reference + predicted - intersection;
    return u > 0 ? static_cast<double>(intersection) / static_cast<double>(u) : 1.0;
  }
};
/// Throws std::invalid_argument when the sizes differ.
MaskOverlap compare_masks(const Mask& reference, const Mask& predicted, const LabelImage& domain);

}  // namespace gtbuild

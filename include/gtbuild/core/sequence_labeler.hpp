// The per-sequence recurrence of Algorithm 1 (SPEC §3): the labelling core's
// state from frame to frame. label_step() is one frame; SequenceLabeler holds
// everything that runs from one frame to the next:
//   - the label memory M_k (each pixel's owner) and the emitted S_k, with each
//     pixel's owner surface (the depth at which it was last seen on its owner);
//   - the last observation of every pixel (GT.FillDropouts);
//   - the background's last observed depth (Bump.Recover);
//   - the camera-motion policy (Motion.Action).
// Frames go in, labelled frames and their counters come out; no file, no
// format. docs/labelling.md writes the rules down.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>

#include "gtbuild/core/camera.hpp"
#include "gtbuild/core/clustering.hpp"
#include "gtbuild/core/config.hpp"
#include "gtbuild/core/image.hpp"
#include "gtbuild/core/labeler.hpp"

namespace gtbuild {

/// What the core needs of frame k.
struct SequenceFrame {
  const DepthImage& depth;         ///< D_k [m], 0 = undefined
  const ClusterMap* clusters;      ///< the clustering of frame k's valid pixels (cluster_frame); required for k >= 2
  const CameraIntrinsics& camera;  ///< the sequence's intrinsics
  bool burst = false;              ///< D_k is a burst mean (filtered/, raw/): σ(z) is scaled by Noise.BurstScale
  const RgbImage* rgb = nullptr;   ///< the colour of frame k registered to depth (null or empty: none; Refine.*)
  BumpMemo* bump_memo = nullptr;   ///< motions other labellings of this frame found (a sweep's points; null: none)
  /// The owner of *rgb, when the caller shares it: the labeler then keeps it
  /// for frame k+1's colour step instead of copying the image (null: copied).
  std::shared_ptr<const RgbImage> rgb_owner = nullptr;
};

/// Step 6: the frame's edits, applied to `memory` = M_k after the automatic
/// steps; `previous` = M_{k-1} as edited (null for k = 1). Throws to stop the sequence.
using EditHook = std::function<void(LabelImage& memory, const LabelImage* previous)>;

/// One labelled frame.
struct SequenceStep {
  LabelImage labels;       ///< S_k, after the frame's edits (empty when refused)
  FrameCounters counters;  ///< zero for k = 1 except changes.defined / valid
  bool refused = false;    ///< the camera or the scene moved and Motion.Action = fail: the sequence stops here
  std::string warning;  ///< with Motion.Action = warn: the reason the frame was flagged ("camera or scene moved: ...")
};

class SequenceLabeler {
 public:
  /// Validates the configuration (throws std::invalid_argument naming the item).
  SequenceLabeler(const LabelConfig& label, const MotionConfig& motion);

  /// Label frame k = frames() + 1. Throws std::invalid_argument when its size
  /// differs from frame 1's or k >= 2 has no clustering. A refused frame
  /// leaves the state as it was.
  SequenceStep push(const SequenceFrame& frame, const EditHook& edits = {});

  /// Frames labelled so far.
  std::uint16_t frames() const { return k_; }
  /// M_k of the last frame (with GT.LabelMemory off: S_k).
  const LabelImage& memory() const { return memory_; }

 private:
  void keep_colour(const SequenceFrame& frame);  ///< frame k's colour for the colour step of k+1

  LabelConfig label_;
  MotionConfig motion_;
  std::uint16_t k_ = 0;
  LabelImage memory_;                             ///< M_k (memory off: S_k)
  DepthImage previous_depth_;                     ///< D_k as given (the report's comparison)
  LastObservation last_;                          ///< GT.FillDropouts: last defined depth (and label, memory off)
  DepthImage surface_;                            ///< GT.LabelMemory: the owner surface of each pixel [m], 0 = unknown
  DepthImage background_;                         ///< Bump.Recover: the background's last observed depth
  std::shared_ptr<const RgbImage> previous_rgb_;  ///< Refine.*: the colour of frame k-1 (null or empty: none)
};

}  // namespace gtbuild

// One step of Algorithm 1 with cluster voting and CC filtering (SPEC §3).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "gtbuild/core/bump.hpp"
#include "gtbuild/core/camera.hpp"
#include "gtbuild/core/changes.hpp"
#include "gtbuild/core/clustering.hpp"
#include "gtbuild/core/components.hpp"
#include "gtbuild/core/config.hpp"
#include "gtbuild/core/image.hpp"
#include "gtbuild/core/refine.hpp"

namespace gtbuild {

/// Step 3: the cluster vote.
struct VoteResult {
  Mask object;                          ///< pixels of the clusters that voted for the new object
  std::int32_t clusters = 0;            ///< clusters in the frame
  std::int32_t candidate_clusters = 0;  ///< clusters with at least one changed pixel
  std::int32_t voting_clusters = 0;     ///< clusters that voted
  std::int64_t voted_pixels = 0;        ///< pixels of the voting clusters
  std::int64_t voted_unchanged = 0;     ///< of those, pixels that had not changed (taken along by the vote)
  std::int64_t rejected_changed = 0;    ///< changed pixels in clusters that did not vote
};

VoteResult vote(const ClusterMap& clusters, const Changes& changes, const LabelConfig& config);

/// After step 4 (GT.GrowThreshold > 0): the new object's mask grows into
/// 8-connected valid, comparable pixels nearer in frame k by more than
/// max(grow_threshold + c·z², GT.MinSignificance·σ(z)) (hysteresis: τ_GT
/// seeds, the lower threshold extends; never into what the noise explains).
/// Returns the pixels added.
std::int64_t grow_object(Mask& object, const Changes& changes, const DepthImage& previous_depth,
                         const DepthImage& depth, const LabelConfig& config);

/// Step 4, with GT.MinSignificance > 0: clear the components of the new
/// object whose median depth decrease D_{k-1} − D_k (over their pixels defined
/// in both frames) is below min_significance · σ(median D_k). Components
/// without such pixels (all newly defined) are kept.
ComponentFilterResult remove_insignificant_components(Mask& object, const DepthImage& previous_depth,
                                                      const DepthImage& depth, const LabelConfig& config);

/// The same on `cc`, the components of `object` as left by the size filter
/// (label_step labels the new object once for both filters).
ComponentFilterResult remove_insignificant_components(Mask& object, Components& cc, const DepthImage& previous_depth,
                                                      const DepthImage& depth, const LabelConfig& config);

/// Step 5: S_k = S_{k-1}; new object <- k; disturbed <- 0; not valid <- 0.
void update_labels(LabelImage& labels, const Mask& object, const Changes& changes, std::uint16_t k);

/// The components of `mask` of physical size, the others cleared: at least
/// `min_pixels` pixels and `min_area` [m²] of surface (Σ z²/(fx·fy) over their
/// pixels with depth `depth`). Returns the pixels kept.
std::int64_t keep_physical_regions(Mask& mask, const DepthImage& depth, std::int64_t min_pixels, double min_area,
                                   const CameraIntrinsics& camera, int connectivity);

/// GT.LabelMemory, step 2: the real disturbance of frame k. A pixel with an
/// owner (previous_labels = M_{k-1} >= 1) is disturbed when it lies farther
/// than its owner's surface (`surface`, 0 = unknown) by a significant amount
/// (more than max(τ(z), k·σ(z)), noise.hpp) and in a region of such pixels of
/// physical size (n_cc pixels and GT.MinDisturbedArea). A lone noisy pixel
/// keeps its owner, and so does a pixel whose depth returns to its surface.
Mask real_disturbance(const LabelImage& previous_labels, const DepthImage& surface, const DepthImage& depth,
                      const LabelConfig& config, const CameraIntrinsics& camera);

/// GT.LabelMemory, step 5: M_k = M_{k-1}; new object <- k; released <- 0.
/// Pixels not valid in frame k keep their owner.
void update_memory(LabelImage& memory, const Mask& object, const Mask& released, std::uint16_t k);

/// GT.LabelMemory: what frame k emits from the memory M_k.
struct Emission {
  LabelImage labels;  ///< S_k: M_k where valid and on the owner's surface, 0 elsewhere
  Mask off_surface;   ///< owned valid pixels in a region of physical size off their owner's surface
  std::int64_t off_surface_pixels = 0;
};

/// S_k from M_k: a valid pixel with an owner emits it unless it belongs to a
/// region of physical size (n_cc pixels, GT.MinDisturbedArea) whose depth
/// differs significantly (max(τ(z), k·σ(z))) from `surface`, each pixel's owner
/// surface (0 = unknown: emitted). `surface` may be empty (frame 1).
Emission emit_labels(const LabelImage& memory, const DepthImage& depth, const DepthImage& surface,
                     const LabelConfig& config, const CameraIntrinsics& camera);

/// Before emit_labels: a pixel that changed owner in frame k (M_k != M_{k-1})
/// takes its depth D_k (0 without one) as its new owner's surface.
/// `previous` null (frame 1): the surface is D_1.
void adopt_new_owners(DepthImage& surface, const LabelImage& memory, const LabelImage* previous,
                      const DepthImage& depth);

/// After emit_labels: the owner surface follows D_k where the pixel is
/// defined and not off its owner's surface (the noise of a static surface).
void follow_surface(DepthImage& surface, const DepthImage& depth, const Mask& off_surface);

/// Frame 1: S_1 = 1 on valid pixels, 0 elsewhere.
LabelImage first_labels(const Changes& first);

/// Camera / scene motion check of one frame.
struct MotionCheck {
  // Shares of the comparable pixels within d_max in frame k-1 or k. Only the
  // background (label 1 in S_{k-1}) counts as disturbed here: an earlier object
  // that was bumped or removed leaves disturbed pixels too, and is no motion.
  double disturbed_share = 0.0;    ///< disturbed background / comparable
  double unexplained_share = 0.0;  ///< changed outside the new object (after CC filtering) / comparable
  bool moved = false;
  std::string reason;  ///< empty unless moved
};

/// Pixels are judged against the noise model at their depth: a pixel counts as
/// disturbed (changed) when it got farther (nearer) by more than
/// max(τ(z), k·σ(z)) (NoiseModel::significant), so that the far field's noise
/// at a small τ is no motion. `moved`: pixels of earlier objects found at a
/// new place (BumpResult::moved; empty = none): changed, but explained.
MotionCheck check_motion(const Changes& changes, const Mask& object, const LabelImage& previous_labels,
                         const DepthImage& previous_depth, const DepthImage& depth, const NoiseModel& noise,
                         const MotionConfig& config, const LabelImage& moved = LabelImage());

/// The review queue's doubtful pixels of frame k, before they are grouped into
/// regions of object size (FrameCounters::beyond_max_dist, unassigned,
/// disturbed_background). Each mask is empty when it has no pixel.
struct DoubtfulPixels {
  Mask beyond;      ///< got nearer beyond the noise and lie beyond d_max in frame k
  Mask unassigned;  ///< changed, nearer beyond the noise, outside the new object and the moved objects
  Mask disturbed;   ///< disturbed background of frame k-1, farther beyond the noise
};

/// The rules of check_motion's pixels (the noise model's significant difference)
/// applied to every comparable pixel; `moved` as there.
DoubtfulPixels doubtful_pixels(const Changes& changes, const Mask& object, const LabelImage& previous_labels,
                               const DepthImage& previous_depth, const DepthImage& depth, const LabelConfig& config,
                               const LabelImage& moved = LabelImage());

/// The pixels of moved earlier objects leave the new object's mask.
void release_moved_pixels(Mask& object, const BumpResult& bumps);

/// The last observation of every pixel (GT.FillDropouts): the depth and label
/// of the last frame in which it was defined. Algorithm 1 then compares frame k
/// with this instead of frame k-1 alone, so a pixel that dropped out (no depth
/// in k-1) and comes back unchanged keeps its label instead of turning "newly
/// defined"; one that an object now covers is a changed pixel.
struct LastObservation {
  LabelImage labels;  ///< S of the last frame the pixel was defined in (0 if never)
  DepthImage depth;   ///< D of that frame (0 if never defined)

  /// Record frame k (labels after its edits).
  void update(const LabelImage& s, const DepthImage& d);
};

/// Counters of one labelled frame (stats.json).
struct FrameCounters {
  ChangeCounts changes;
  std::int32_t clusters = 0;
  std::int32_t candidate_clusters = 0;
  std::int32_t voting_clusters = 0;
  std::int64_t voted_pixels = 0;
  std::int64_t voted_unchanged = 0;
  std::int64_t rejected_changed = 0;
  ComponentFilterResult cc;             ///< step 4
  ComponentFilterResult insignificant;  ///< step 4, GT.MinSignificance
  std::int64_t grown_pixels = 0;        ///< added by grow_object (GT.GrowThreshold)
  RefineCounters refine;                ///< the colour refinement of the outline (Refine.*)
  std::vector<BumpedObject> bumps;      ///< earlier objects examined for a bump (Bump.Recover)
  std::int64_t object_pixels = 0;       ///< pixels labelled k in S_k before edits
  std::int64_t released_pixels = 0;     ///< GT.LabelMemory: owned pixels released by a real disturbance
  std::int64_t off_surface_pixels = 0;  ///< GT.LabelMemory: owned valid pixels emitted 0, off their owner's surface
  MotionCheck motion;
  // Where the frame's doubtful pixels are (the review queue, docs/review.md):
  // regions of at most kMaxRegions each, largest first, with their totals.
  std::vector<PixelRegion> size_dropped;           ///< components of the voted object cleared by the size filter
                                                   ///< (GT.MinComponentSize / GT.MinComponentArea)
  std::vector<PixelRegion> insignificant_dropped;  ///< components cleared by GT.MinSignificance
  std::vector<PixelRegion>
      beyond_max_dist;  ///< regions of object size beyond d_max in frame k that got nearer beyond the noise
  std::int64_t beyond_max_dist_pixels = 0;  ///< all their pixels
  std::vector<PixelRegion> unassigned;  ///< regions of object size of MotionCheck's unexplained pixels (nearer beyond
                                        ///< the noise, outside the new object)
  std::int64_t unassigned_pixels = 0;   ///< all their pixels
  std::vector<PixelRegion> disturbed_background;  ///< regions of object size of MotionCheck's disturbed background
  std::int64_t disturbed_background_pixels = 0;   ///< all their pixels
};

/// The regions of `mask` of object size (what step 4's size filter keeps:
/// GT.MinComponentSize px and GT.MinComponentArea of surface at `depth`),
/// largest first (at most kMaxRegions), and all their pixels in `total`.
std::vector<PixelRegion> object_size_regions(const Mask& mask, const DepthImage& depth, const LabelConfig& config,
                                             const CameraIntrinsics& camera, std::int64_t& total);

/// The result of labelling one frame k >= 2 (before its edits).
struct LabelStep {
  LabelImage labels;  ///< S_k; with GT.LabelMemory the memory M_k (emit_labels gives S_k)
  Changes changes;    ///< per-pixel classes (kept for edits and statistics)
  FrameCounters counters;
};

/// Algorithm 1, one frame: changed/disturbed -> vote -> bumped objects -> CC
/// filter -> update. With GT.LabelMemory `previous_labels` is M_{k-1}, only a
/// real disturbance releases pixels and invalid pixels keep their owner; the
/// sequence state around it is SequenceLabeler's (sequence_labeler.hpp).
/// `clusters` is the clustering of frame k's valid pixels;
/// `camera` gives the pixel's surface (GT.MinComponentArea) and the points of
/// moved objects; `background_depth` is the background's last observed depth
/// (update_background_depth; empty: vacated pixels stay 0); `surface` is each
/// pixel's owner surface for GT.LabelMemory (empty: previous_depth);
/// `colour` the rgb of frames k-1 and k for the outline's refinement (Refine.*;
/// none: not refined); `bump_memo` the motions other labellings of frame k
/// found (BumpMemo; null: none).
LabelStep label_step(const LabelImage& previous_labels, const DepthImage& previous_depth, const DepthImage& depth,
                     const ClusterMap& clusters, const LabelConfig& label_config, const MotionConfig& motion_config,
                     std::uint16_t k, const CameraIntrinsics& camera = CameraIntrinsics::kinect_v1(),
                     const DepthImage& background_depth = DepthImage(), const DepthImage& surface = DepthImage(),
                     const FrameColour& colour = FrameColour{}, BumpMemo* bump_memo = nullptr);

/// Pixel count per label value 0..max_label of `labels`.
std::vector<std::int64_t> label_histogram(const LabelImage& labels, std::uint16_t max_label);

}  // namespace gtbuild

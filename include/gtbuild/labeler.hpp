// One step of Algorithm 1 with cluster voting and CC filtering (SPEC §3).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "gtbuild/bump.hpp"
#include "gtbuild/camera.hpp"
#include "gtbuild/changes.hpp"
#include "gtbuild/clustering.hpp"
#include "gtbuild/components.hpp"
#include "gtbuild/config.hpp"
#include "gtbuild/image.hpp"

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
/// grow_threshold + c·z² (hysteresis: τ_GT seeds, the lower threshold extends).
/// Returns the pixels added.
std::int64_t grow_object(Mask& object, const Changes& changes, const DepthImage& previous_depth,
                         const DepthImage& depth, const LabelConfig& config);

/// Step 4, with GT.MinSignificance > 0: clear the components of the new
/// object whose median depth decrease D_{k-1} − D_k (over their pixels defined
/// in both frames) is below min_significance · σ_z(median D_k). Components
/// without such pixels (all newly defined) are kept.
ComponentFilterResult remove_insignificant_components(Mask& object, const DepthImage& previous_depth,
                                                      const DepthImage& depth, const LabelConfig& config);

/// The same on `cc`, the components of `object` as left by the size filter
/// (label_step labels the new object once for both filters).
ComponentFilterResult remove_insignificant_components(Mask& object, Components& cc, const DepthImage& previous_depth,
                                                      const DepthImage& depth, const LabelConfig& config);

/// Step 5: S_k = S_{k-1}; new object <- k; disturbed <- 0; not valid <- 0.
void update_labels(LabelImage& labels, const Mask& object, const Changes& changes, std::uint16_t k);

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

/// `moved`: pixels of earlier objects found at a new place (BumpResult::moved;
/// empty = none): changed, but explained.
MotionCheck check_motion(const Changes& changes, const Mask& object, const LabelImage& previous_labels,
                         const MotionConfig& config, const LabelImage& moved = LabelImage());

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
  std::vector<BumpedObject> bumps;      ///< earlier objects examined for a bump (Bump.Recover)
  std::int64_t object_pixels = 0;       ///< pixels labelled k in S_k before edits
  MotionCheck motion;
};

/// The result of labelling one frame k >= 2 (before its edits).
struct LabelStep {
  LabelImage labels;  ///< S_k
  Changes changes;    ///< per-pixel classes (kept for edits and statistics)
  FrameCounters counters;
};

/// Algorithm 1, one frame: changed/disturbed -> vote -> bumped objects -> CC
/// filter -> update. `clusters` is the clustering of frame k's valid pixels;
/// `camera` gives the pixel's surface (GT.MinComponentArea) and the points of
/// moved objects; `background_depth` is the background's last observed depth
/// (update_background_depth; empty: vacated pixels stay 0).
LabelStep label_step(const LabelImage& previous_labels, const DepthImage& previous_depth, const DepthImage& depth,
                     const ClusterMap& clusters, const LabelConfig& label_config, const MotionConfig& motion_config,
                     std::uint16_t k, const CameraIntrinsics& camera = CameraIntrinsics::kinect_v1(),
                     const DepthImage& background_depth = DepthImage());

/// Pixel count per label value 0..max_label of `labels`.
std::vector<std::int64_t> label_histogram(const LabelImage& labels, std::uint16_t max_label);

}  // namespace gtbuild

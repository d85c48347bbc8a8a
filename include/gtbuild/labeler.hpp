// One step of Algorithm 1 with cluster voting and CC filtering (SPEC §3).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "gtbuild/changes.hpp"
#include "gtbuild/clustering.hpp"
#include "gtbuild/components.hpp"
#include "gtbuild/config.hpp"
#include "gtbuild/image.hpp"

namespace gtbuild {

/// Step 3: the cluster vote.
struct VoteResult {
  Mask object;                         ///< pixels of the clusters that voted for the new object
  std::int32_t clusters = 0;           ///< clusters in the frame
  std::int32_t candidate_clusters = 0; ///< clusters with at least one changed pixel
  std::int32_t voting_clusters = 0;    ///< clusters that voted
  std::int64_t voted_pixels = 0;       ///< pixels of the voting clusters
  std::int64_t voted_unchanged = 0;    ///< of those, pixels that had not changed (taken along by the vote)
  std::int64_t rejected_changed = 0;   ///< changed pixels in clusters that did not vote
};

VoteResult vote(const ClusterMap& clusters, const Changes& changes, const LabelConfig& config);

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
  std::string reason;              ///< empty unless moved
};

MotionCheck check_motion(const Changes& changes, const Mask& object, const LabelImage& previous_labels,
                         const MotionConfig& config);

/// Counters of one labelled frame (stats.json).
struct FrameCounters {
  ChangeCounts changes;
  std::int32_t clusters = 0;
  std::int32_t candidate_clusters = 0;
  std::int32_t voting_clusters = 0;
  std::int64_t voted_pixels = 0;
  std::int64_t voted_unchanged = 0;
  std::int64_t rejected_changed = 0;
  ComponentFilterResult cc;        ///< step 4
  std::int64_t object_pixels = 0;  ///< pixels labelled k in S_k before edits
  MotionCheck motion;
};

/// The result of labelling one frame k >= 2 (before its edits).
struct LabelStep {
  LabelImage labels;       ///< S_k
  Changes changes;         ///< per-pixel classes (kept for edits and statistics)
  FrameCounters counters;
};

/// Algorithm 1, one frame: changed/disturbed -> vote -> CC filter -> update.
/// `clusters` is the clustering of frame k's valid pixels.
LabelStep label_step(const LabelImage& previous_labels, const DepthImage& previous_depth,
                     const DepthImage& depth, const ClusterMap& clusters, const LabelConfig& label_config,
                     const MotionConfig& motion_config, std::uint16_t k);

/// Pixel count per label value 0..max_label of `labels`.
std::vector<std::int64_t> label_histogram(const LabelImage& labels, std::uint16_t max_label);

}  // namespace gtbuild

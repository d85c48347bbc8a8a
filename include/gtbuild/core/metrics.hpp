// Label quality against a reference (SPEC §6): per-object IoU, precision and
// recall, pixel fates, and the over-segmentation measures of a clustering.
// Pure computation on images: no files, no threads.
//
// Both images use the label encoding of SPEC §3 and are comparable directly
// (label k is "the object placed before frame k" in both). Reference pixels
// with value 0 ("no reference / don't care") are ignored everywhere.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "gtbuild/core/image.hpp"

namespace gtbuild {

/// An object instance with IoU below this is "missed".
constexpr double kMissedIou = 0.5;

/// One reference object (label >= 2) in one frame and what the labels made of its pixels.
struct InstanceMetrics {
  std::uint16_t label = 0;
  std::int64_t ref_pixels = 0;       ///< |G|: reference pixels of the object
  std::int64_t pred_pixels = 0;      ///< |P|: non-ignored pixels labelled with the object's label
  std::int64_t true_positive = 0;    ///< |G ∩ P|
  std::int64_t unlabelled = 0;       ///< of G: labelled 0
  std::int64_t as_background = 0;    ///< of G: labelled 1
  std::int64_t as_other_object = 0;  ///< of G: labelled with another object's label

  double iou() const;        ///< |G∩P| / |G∪P|
  double precision() const;  ///< |G∩P| / |P|; 0 when nothing was labelled with this label
  double recall() const;     ///< |G∩P| / |G|
  bool missed() const { return iou() < kMissedIou; }
};

/// A label >= 2 of the labels that the reference does not have in the frame
/// (counted on non-ignored pixels only).
struct SpuriousObject {
  std::uint16_t label = 0;
  std::int64_t pixels = 0;
};

/// A label image compared with its reference.
struct FrameMetrics {
  std::int64_t pixels = 0;                 ///< all pixels of the image
  std::int64_t ignored = 0;                ///< reference 0
  std::int64_t labelled = 0;               ///< non-ignored pixels with a label > 0
  std::int64_t ref_background = 0;         ///< reference 1
  std::int64_t background_as_object = 0;   ///< reference 1, labelled >= 2
  std::int64_t background_unlabelled = 0;  ///< reference 1, labelled 0
  std::vector<InstanceMetrics> instances;  ///< every reference object of the frame, by label
  std::vector<SpuriousObject> spurious;    ///< by label

  /// Mean IoU over the object labels present in the reference or in the labels
  /// (a spurious object counts 0); 1 when there is none. Orders the worst frames.
  double score() const;
};

/// Compare `labels` with `reference`. Throws std::invalid_argument when the sizes differ.
FrameMetrics compare_labels(const LabelImage& reference, const LabelImage& labels);

/// Apply d_max to a reference: pixels whose true depth (metres) is beyond
/// `max_dist` become 0. Pixels of undefined true depth (0) are left as they are.
/// The comparison is the one of the build's valid mask (float depth <= float d_max).
void mask_beyond(LabelImage& reference, const DepthImage& true_depth, double max_dist);

/// Object size classes in reference pixels (issue 18): < 300, 300-1000, >= 1000.
constexpr std::size_t kSizeBuckets = 3;
std::size_t size_bucket(std::int64_t ref_pixels);
/// "<300", "300-1000", ">=1000".
const char* size_bucket_name(std::size_t bucket);

/// Age classes of an object instance in frame k (issue 18): placed in this
/// frame (its label is k) or earlier (label < k).
constexpr std::size_t kAgeClasses = 2;
std::size_t age_class(std::uint16_t label, std::size_t k);
/// "placed", "earlier".
const char* age_class_name(std::size_t age);

/// Pixel indices where `reference` and `labels` are both `label` (row-major, ascending).
std::vector<std::int32_t> correct_pixels(const LabelImage& reference, const LabelImage& labels, std::uint16_t label);

/// Erosion of one object over its sequence: of its pixels labelled correctly in
/// the frame it was placed in (k = label) that are still its pixels in the
/// reference of the last frame, how many the last frame's labels lost.
struct ObjectErosion {
  std::uint16_t label = 0;
  std::int64_t placed_correct = 0;           ///< reference pixels labelled `label` in its own frame
  std::int64_t tracked = 0;                  ///< of those, still `label` in the last frame's reference
  std::int64_t lost = 0;                     ///< of those, not labelled `label` in the last frame
  std::int64_t lost_to_none = 0;             ///< of the lost, labelled 0 (unlabelled)
  std::optional<double> lost_share() const;  ///< lost / tracked; none when nothing is tracked
};

/// A reference object pixel of a frame and its label there.
struct LabelledPixel {
  std::int32_t index = 0;       ///< row-major pixel index
  std::uint16_t reference = 0;  ///< >= 2
  std::uint16_t label = 0;
};

/// The pixels whose reference is an object (>= 2), ascending by index: all
/// object_erosion needs of the last frame.
std::vector<LabelledPixel> object_pixels(const LabelImage& reference, const LabelImage& labels);

/// `placed_correct` = correct_pixels() of the object's own frame; `last` =
/// object_pixels() of the last frame.
ObjectErosion object_erosion(std::uint16_t label, const std::vector<std::int32_t>& placed_correct,
                             const std::vector<LabelledPixel>& last);

/// Erosion summed over objects (those with tracked pixels), in the caller's fixed order.
struct ErosionTotals {
  std::int64_t objects = 0;  ///< objects with tracked pixels
  std::int64_t tracked = 0, lost = 0, lost_to_none = 0;
  double share_sum = 0.0;           ///< Σ lost_share over the objects
  std::int64_t eroded_objects = 0;  ///< objects that lost more than 1% of their tracked pixels
  void add(const ObjectErosion& o);
  void add(const ErosionTotals& o);
  std::optional<double> pooled_share() const;  ///< lost / tracked
  std::optional<double> mean_share() const;    ///< mean of the objects' lost shares
};

/// Sums over instances and frames, accumulated in the caller's (fixed) order.
struct QualityTotals {
  std::int64_t frames = 0;
  std::int64_t instances = 0;
  std::int64_t missed = 0;
  double iou_sum = 0.0, precision_sum = 0.0, recall_sum = 0.0;
  std::int64_t object_pixels = 0;  ///< reference object pixels (sum of |G|)
  std::int64_t object_correct = 0, object_unlabelled = 0, object_as_background = 0, object_as_other = 0;
  std::int64_t background_pixels = 0, background_as_object = 0, background_unlabelled = 0;
  std::int64_t ignored_pixels = 0, evaluated_pixels = 0, labelled_pixels = 0;
  std::int64_t spurious_objects = 0, spurious_pixels = 0;

  /// One instance: instances, missed, IoU/precision/recall sums, object pixel fates.
  void add(const InstanceMetrics& instance);
  /// A whole frame: its instances (in order) and its frame-level counts.
  void add(const FrameMetrics& frame);
  /// Another total (sequence into corpus): call in a fixed order.
  void add(const QualityTotals& other);

  std::optional<double> mean_iou() const;  ///< none without instances
  std::optional<double> mean_precision() const;
  std::optional<double> mean_recall() const;
  std::optional<double> missed_share() const;
  /// part / object_pixels (none without object pixels)
  std::optional<double> object_share(std::int64_t part) const;
  /// part / background_pixels (none without background pixels)
  std::optional<double> background_share(std::int64_t part) const;
  std::optional<double> labelled_share() const;  ///< labelled / evaluated pixels
};

/// Over-segmentation quality of one frame's clustering against the reference
/// segments (reference labels >= 1).
struct ClusteringMetrics {
  std::int64_t reference_pixels = 0;  ///< reference >= 1
  std::int64_t pixels = 0;            ///< N: reference >= 1 and in a cluster (the domain of the USE)
  std::int64_t use_sum = 0;           ///< Σ_g Σ_{s∩g≠∅} min(|s∩g|, |s\g|) over the domain
  std::int64_t boundary_pixels = 0;   ///< reference boundary pixels
  std::int64_t boundary_hits = 0;     ///< of those: a cluster boundary within the tolerance
  std::int32_t clusters = 0;          ///< distinct cluster ids (>= 0) in the map

  /// Neubert & Protzel 2012: use_sum / N (0 when N = 0).
  double undersegmentation_error() const;
  /// boundary_hits / boundary_pixels (none when the reference has no boundary).
  std::optional<double> boundary_recall() const;
  double coverage() const;  ///< N / reference_pixels: share of reference pixels in some cluster
};

/// Boundary-recall tolerance of the VCCS literature [px, Chebyshev distance].
constexpr int kBoundaryTolerance = 2;

/// A reference boundary pixel: reference >= 1 with a 4-neighbour of another
/// label >= 1 (edges against ignored pixels are no boundary).
/// A cluster boundary pixel: a 4-neighbour has another id (-1 = no cluster
/// counts as an id of its own).
/// Throws std::invalid_argument when the sizes differ or tolerance < 0.
ClusteringMetrics compare_clustering(const LabelImage& reference, const Image<std::int32_t>& clusters,
                                     int tolerance = kBoundaryTolerance);

/// Sums of per-frame clustering measures (means over frames, as in the literature).
struct ClusteringTotals {
  std::int64_t frames = 0;
  double use_sum = 0.0;                                              ///< Σ per-frame USE
  std::int64_t br_frames = 0;                                        ///< frames with a reference boundary
  double br_sum = 0.0;                                               ///< Σ per-frame boundary recall
  std::int64_t clusters_sum = 0;                                     ///< Σ per-frame cluster count
  std::int64_t boundary_pixels = 0, boundary_hits = 0;               ///< pooled over frames
  std::int64_t use_numerator = 0, pixels = 0, reference_pixels = 0;  ///< pooled over frames

  void add(const ClusteringMetrics& frame);
  void add(const ClusteringTotals& other);
  std::optional<double> mean_undersegmentation_error() const;
  std::optional<double> mean_boundary_recall() const;
  std::optional<double> mean_clusters() const;
};

}  // namespace gtbuild

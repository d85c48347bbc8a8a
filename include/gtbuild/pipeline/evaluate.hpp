// `gtbuild eval`: measure a labels tree (the output of a build) against a
// reference tree (SPEC §6). Walks both trees, reads the images, computes the
// metrics of metrics.hpp per frame in parallel and aggregates them in a fixed
// order (deterministic whatever the thread count). No CLI here.
//
// Reference tree: REFDIR/<sequence>/<stem>.png (16-bit labels, SPEC §3
// encoding, not cut at d_max), optionally REFDIR/<sequence>/depth/<stem>.png
// (true depth, 16-bit mm) and REFDIR/<sequence>/objects.json
// ({"objects": [{"label": 2, "kind": "box"}, ...]}).
// Labels tree: OUTDIR/<sequence>/labels/<stem>.png, OUTDIR/dataset_stats.json,
// optionally OUTDIR/<sequence>/clusters/<stem>.png and amodal/<stem>/<label>.png.
// The reference may also be a tree of OCID-layout sequences (<sequence>/label/,
// with OCID's label values) or a gtbuild output (<sequence>/labels/); instead of
// a labels tree, a predictions tree (a model's instance maps,
// PRED/<sequence>/<stem>.png) can be scored against it (docs/evaluation.md).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "gtbuild/core/metrics.hpp"
#include "gtbuild/core/segmentation_metrics.hpp"
#include "gtbuild/io/dataset.hpp"

namespace gtbuild {

struct EvalOptions {
  std::filesystem::path reference;  ///< REFDIR
  std::filesystem::path labels;     ///< OUTDIR (or, with `predictions`, PRED)
  std::optional<double>
      max_dist;  ///< d_max [m] for the reference depth; default: GT.MaxDist of OUTDIR/dataset_stats.json
  /// `labels` is a predictions tree: PRED/<sequence>/<stem>.png, instance ids
  /// >= segmentation.prediction_first_object are objects. Each frame's
  /// predicted objects are matched to the reference's (the Hungarian matching
  /// of the segmentation metrics) and then scored as labels.
  bool predictions = false;
  SegmentationMetricsConfig segmentation = {};  ///< the unseen-object segmentation metrics (boundary map, tolerance)
};

/// One object of a frame scored against the true amodal mask (issue 20).
struct AmodalInstance {
  std::uint16_t label = 0;
  std::size_t age = 0;                ///< frames since it was placed (0: placed in this frame)
  std::int64_t reference_pixels = 0;  ///< true amodal pixels (non-ignored)
  std::int64_t predicted_pixels = 0;  ///< predicted amodal pixels (non-ignored)
  std::int64_t intersection = 0;
  double iou = 0.0;                  ///< amodal IoU
  double visible_iou = 0.0;          ///< the instance's (visible) IoU
  double reference_occlusion = 0.0;  ///< true occluded share of the amodal mask
  double predicted_occlusion = 0.0;  ///< predicted occluded share
};

/// Occlusion classes of the true occluded share: 0, (0, 0.25), [0.25, 0.5), >= 0.5.
constexpr std::size_t kOcclusionBuckets = 4;
std::size_t occlusion_bucket(double occluded_share);
/// "none", "<25%", "25-50%", ">=50%".
const char* occlusion_bucket_name(std::size_t bucket);
/// Age classes [frames since placed]: 0, 1-2, >= 3.
constexpr std::size_t kAgeBuckets = 3;
std::size_t age_bucket(std::size_t age);
const char* age_bucket_name(std::size_t bucket);

/// Sums over amodal instances.
struct AmodalTotals {
  std::int64_t instances = 0;
  double iou_sum = 0.0, visible_iou_sum = 0.0;
  double occlusion_error_sum = 0.0;  ///< Σ |predicted − true occluded share|
  std::int64_t occluded_instances = 0;
  double occluded_iou_sum = 0.0;  ///< over the instances with a true occluded share > 0

  void add(const AmodalInstance& i);
  void add(const AmodalTotals& other);
};

/// Amodal figures with their breakdowns.
struct AmodalBreakdown {
  AmodalTotals all;
  std::array<AmodalTotals, kOcclusionBuckets> by_occlusion;
  std::array<AmodalTotals, kAgeBuckets> by_age;
  void add(const AmodalInstance& i);
  void add(const AmodalBreakdown& other);
};

/// Instance metrics split by object size, by object age and by object kind,
/// and the erosion of objects over their sequences.
struct QualityBreakdown {
  QualityTotals all;
  std::array<QualityTotals, kSizeBuckets> by_size;  ///< see size_bucket()
  std::array<QualityTotals, kAgeClasses> by_age;    ///< see age_class(): placed in this frame, earlier
  std::map<std::string, QualityTotals> by_kind;     ///< kind -> totals; "unknown" without objects.json entry
  ErosionTotals erosion;                            ///< objects placed before the last frame of their sequence

  /// Frame k (1-based); `kinds` maps its object labels to kinds.
  void add(const FrameMetrics& frame, std::size_t k, const std::map<std::uint16_t, std::string>& kinds);
  void add(const QualityBreakdown& other);
};

/// Kind of object `label` ("unknown" when objects.json does not name it).
const std::string& kind_of(const std::map<std::uint16_t, std::string>& kinds, std::uint16_t label);

struct FrameEval {
  std::string stem;
  std::size_t index = 0;  ///< k: position in the reference sequence, 1-based
  FrameMetrics metrics;
  std::optional<ClusteringMetrics> clustering;  ///< when OUTDIR/<seq>/clusters/<stem>.png exists
  SegmentationMetrics segmentation;             ///< the unseen-object segmentation metrics of the frame
  std::vector<AmodalInstance> amodal;           ///< when both trees have amodal masks
};

struct SequenceEval {
  std::string id;  ///< sequence path relative to REFDIR
  bool ok = false;
  std::string error;          ///< names the file and the reason when !ok
  bool depth_masked = false;  ///< the reference has depth/: d_max was applied
  bool has_objects_json = false;
  std::map<std::uint16_t, std::string> kinds;  ///< from objects.json
  std::string reference_layout;        ///< "reference" | "ocid" | "gtbuild": how the reference sequence was read
  std::vector<FrameEval> frames;       ///< in frame order; empty when !ok
  std::vector<ObjectErosion> erosion;  ///< per object placed before the last frame, by label
  std::vector<std::string> warnings;
  QualityBreakdown quality;
  ClusteringTotals clustering;
  SegmentationTotals segmentation;
  bool amodal_evaluated = false;  ///< both trees have amodal masks
  AmodalBreakdown amodal;
};

struct EvalResult {
  std::string reference, labels;   ///< the roots as given
  std::optional<double> max_dist;  ///< d_max applied to reference depth (none: no reference depth and no build stats)
  std::string max_dist_source;     ///< "--max-dist", the dataset_stats.json file, or "none"
  bool kinds_known = false;        ///< some sequence has objects.json
  std::vector<SequenceEval> sequences;    ///< every reference sequence (evaluated or failed), sorted by id
  std::vector<SequenceFailure> failures;  ///< the failed ones, sorted by id
  std::vector<std::string> warnings;
  QualityBreakdown quality;     ///< corpus
  ClusteringTotals clustering;  ///< corpus
  bool predictions = false;     ///< a predictions tree was scored (EvalOptions::predictions)
  SegmentationMetricsConfig segmentation_config;
  SegmentationTotals segmentation;  ///< corpus
  bool amodal_evaluated = false;    ///< some sequence had amodal masks in both trees
  AmodalBreakdown amodal;           ///< corpus

  std::size_t evaluated() const;  ///< sequences evaluated
  /// 0 when every reference sequence was evaluated, 1 otherwise.
  int exit_code() const;
};

/// Evaluate. Throws InputError (a root is missing or not a directory, the
/// reference holds no sequence) and ConfigError (bad --max-dist, an unreadable
/// dataset_stats.json, or reference depth without any d_max) before any work.
/// Problems of one sequence fail that sequence only (EvalResult::failures).
EvalResult run_eval(const EvalOptions& options);

/// Frames of the evaluated sequences, worst first: by FrameMetrics::score()
/// ascending, then sequence id, then stem. At most `n`.
struct FrameRef {
  const SequenceEval* sequence = nullptr;
  const FrameEval* frame = nullptr;
};
std::vector<FrameRef> worst_frames(const EvalResult& result, std::size_t n);

/// Everything as JSON (deterministic key order), with the `worst` worst frames.
std::string eval_json(const EvalResult& result, std::size_t worst);
/// The readable table: corpus summary, breakdowns, sequences, clustering, worst frames.
std::string eval_table(const EvalResult& result, std::size_t worst);

}  // namespace gtbuild

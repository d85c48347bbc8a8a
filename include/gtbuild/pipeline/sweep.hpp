// `gtbuild sweep`: build a dataset at every point of a grid of configuration
// values (issue 6), sharing the work that does not depend on the swept items:
// each sequence is decoded and burst-filtered once per distinct Filter.*
// setting, clustered once per distinct clustering (Cluster.*, VCCS.*,
// Planar.*, Multimodal.* and the depth the clustering covers), and only
// Algorithm 1 (vote, CC filter, update, edits) and the writing run per point.
// Every point's directory is what `gtbuild build` writes with that point's
// configuration, byte for byte. No CLI here.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "gtbuild/core/config.hpp"
#include "gtbuild/pipeline/build.hpp"

namespace gtbuild {

/// One axis of a grid: a configuration item and its values.
struct GridAxis {
  std::string item;                 ///< e.g. "GT.DifferenceThreshold"
  std::vector<std::string> values;  ///< as written (trimmed), e.g. {"0.005", "0.010"}: used in point names
};

/// Parse one --grid argument "ITEM=V1,V2,...". Spaces around the item and the
/// values are ignored. Throws ConfigError naming the item (and the value) for
/// a missing '=', an unknown item, an empty axis or value, a value the item
/// does not accept (type or range) and a value given twice (also as "0.01"
/// and "0.010"). Never throws anything else, whatever the text.
GridAxis parse_grid_axis(std::string_view text);

/// One point of a sweep.
struct SweepPoint {
  std::vector<std::string> values;  ///< one per axis, as written
  std::string name;                 ///< directory name, e.g. "tau=0.010_dmax=2.0"
  Config config;                    ///< the configuration a separate build of this point uses
  /// Items set on top of the base configuration, "ITEM=VALUE" (the axes, then
  /// Cluster.MaxDepth when the sweep set it to share one clustering over d_max).
  std::vector<std::string> sets;
};

/// The short name of an item in point names: tau (GT.DifferenceThreshold),
/// dmax (GT.MaxDist), alpha (GT.PercThreshold), ncc
/// (GT.minConnectedComponentSize), method (Cluster.Method); any other item
/// is named in full.
std::string grid_item_alias(const std::string& item);

/// The cartesian product of `axes` over `base`, first axis slowest. When GT.MaxDist
/// is an axis with several values, Cluster.MaxDepth is no axis and the base
/// Cluster.MaxDepth is 0 (= cluster up to d_max), `share_cluster_depth` sets
/// Cluster.MaxDepth to the largest d_max of the grid in every point, so that one
/// clustering serves them all (it is in the point's configuration and `sets`).
/// Throws ConfigError for no axis, the same item on two axes, a point whose
/// configuration is invalid (the point is named) and two points with the same name.
std::vector<SweepPoint> expand_grid(const Config& base, const std::vector<GridAxis>& axes, bool share_cluster_depth);

/// What each point writes.
enum class SweepWrite {
  all,     ///< the full output of a build (byte-identical to one, manifest included)
  labels,  ///< labels and statistics only: Output.Overlay/Clusters/Clouds/Meshes/Coco/Report = false
  stats,   ///< statistics only (labels written for --reference are removed after the evaluation); no manifest
};
/// "all" | "labels" | "stats"; throws ConfigError otherwise.
SweepWrite parse_sweep_write(const std::string& text);

struct SweepOptions {
  std::filesystem::path dataset;
  std::filesystem::path out;
  Config base;                 ///< defaults <- --config <- --set
  std::vector<GridAxis> axes;  ///< --grid, in order
  std::optional<std::filesystem::path> edits_root;
  std::optional<std::filesystem::path> reference;  ///< evaluate every point (gtbuild eval) and rank by mean IoU
  SweepWrite write = SweepWrite::all;
  bool share_cluster_depth = true;  ///< see expand_grid
  bool progress = true;
};

/// The figures of one point (summary row).
struct SweepPointResult {
  SweepPoint point;
  std::filesystem::path dir;  ///< OUT/<name>
  BuildResult build;          ///< as run_build would return it for this point
  std::int64_t sequences_complete = 0, sequences_failed = 0;
  std::int64_t objects_placed = 0, objects_found = 0;
  double labelled_share = 0.0;
  std::int64_t disturbed_pixels = 0, cc_removed_pixels = 0;
  double seconds = 0.0;  ///< this point's own work (Algorithm 1 + writing), summed over frames
  // --reference, evaluated within SweepResult::eval_max_dist (the point's own
  // d_max is in its dataset_stats.json "quality", as gtbuild build --reference writes it).
  std::optional<double> mean_iou;
  std::optional<std::int64_t> missed;             ///< object instances with IoU < 0.5
  std::optional<std::int64_t> reference_objects;  ///< object instances (objects x frames) of the reference
};

struct SweepResult {
  std::vector<SweepPointResult> points;  ///< in grid order
  std::vector<std::size_t> ranking;      ///< indices into points, best first (see rank_sweep)
  std::string ranked_by;                 ///< how the ranking was made (a sentence)
  std::size_t loads = 0;                 ///< distinct Filter.* settings: decodes per frame
  std::size_t clusterings = 0;           ///< distinct clusterings per frame
  StageTimes shared;                     ///< load + cluster seconds (summed over frames), done once for all points
  std::size_t sequences_found = 0;
  double eval_max_dist = 0.0;  ///< --reference: the largest d_max of the grid, applied to every point's evaluation
  double wall_seconds = 0.0;
  std::string started_utc, finished_utc;
  int threads = 0;
  /// 0 when every point built every sequence (and was evaluated, with --reference), 1 otherwise.
  int exit_code() const;
};

/// Best first. Fewer failed sequences first (a point that failed a sequence
/// ranks below every point that failed none); then, with a reference: mean
/// IoU (higher first; points without one last), then fewer missed objects;
/// without: more complete sequences, then more objects found. Ties keep the
/// grid order.
std::vector<std::size_t> rank_sweep(const std::vector<SweepPointResult>& points, bool by_reference);

/// Run the sweep: OUT/<point>/ per point, OUT/configs/<point>.json (the point's
/// configuration, for `gtbuild build --config`), OUT/summary.{csv,json,md,html}.
/// Throws ConfigError / InputError before any work for a bad grid, configuration
/// or path.
SweepResult run_sweep(const SweepOptions& options);

/// The summary files (deterministic apart from the seconds and times).
std::string sweep_summary_csv(const SweepResult& result, const SweepOptions& options);
std::string sweep_summary_json(const SweepResult& result, const SweepOptions& options);
std::string sweep_summary_md(const SweepResult& result, const SweepOptions& options);
std::string sweep_summary_html(const SweepResult& result, const SweepOptions& options);

}  // namespace gtbuild

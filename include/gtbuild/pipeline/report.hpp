// The HTML report of a build (issue 7) and the summary page of a sweep.
//
// Static pages with no external resource (inline CSS and SVG, images by
// relative path): they work from a file:// URL, offline. The plots are SVG
// drawn here. report/index.html depends only on the inputs, the parameters and
// the program (byte-identical between runs, like every other output); the facts
// of the run itself (times, durations, threads, the output path) are in
// report/run.html, which index.html shows in a frame - the one file besides
// the "run" section of dataset_stats.json that differs from run to run.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "gtbuild/core/image.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/pipeline/build.hpp"

namespace gtbuild {

/// Width of the gallery thumbnails [px] (never upscaled).
constexpr int kThumbnailWidth = 160;

/// The overlay downscaled to kThumbnailWidth (area averaging), as JPEG: the
/// build writes it as OUT/<sequence>/thumbs/<stem>.jpg (Output.Report), so an
/// incremental build keeps the thumbnails of the sequences it skips.
Bytes make_thumbnail(const RgbImage& overlay);

/// index.html of a build. `to_out` is the relative URL from the report's
/// directory to OUT ("../"): thumbnails at <to_out><sequence>/thumbs/<stem>.jpg
/// (shown when the file exists), full overlays at <to_out><sequence>/overlay/<stem>.png.
std::string build_report_html(const BuildResult& result, const BuildOptions& options, const std::string& to_out);

/// run.html: this run's times and facts (shown inside index.html).
std::string build_report_run_html(const BuildResult& result, const BuildOptions& options);

/// Write DIR/report/ (index.html, run.html; DIR = OUT, or a shard's state
/// directory): built beside it and renamed into place as a whole. Throws
/// std::runtime_error naming the directory.
void write_build_report(const std::filesystem::path& dir, const BuildResult& result, const BuildOptions& options);

// ---------------------------------------------------------------- sweeps

/// One point of a sweep: the values of the grid items and its figures.
struct SweepReportPoint {
  std::vector<std::string> values;             ///< one per SweepReport::axes, as written (e.g. "0.010")
  std::vector<std::optional<double>> figures;  ///< one per SweepReport::figures (none = not measured)
  std::string link;                            ///< relative URL of the point's report (empty: none)
};

/// A figure of the summary (a column and a plot).
struct SweepFigure {
  std::string name;  ///< e.g. "mean IoU", "objects found"
  bool higher_is_better = true;
  bool share = false;  ///< a fraction: shown as a percentage
};

/// The summary of a sweep.
struct SweepReport {
  std::string title;              ///< e.g. "sweep of DATASET"
  std::vector<std::string> axes;  ///< the grid items, e.g. {"GT.DifferenceThreshold", "GT.MaxDist"}
  std::vector<SweepFigure> figures;
  std::vector<SweepReportPoint> points;  ///< in grid order
  std::optional<std::size_t> rank_by;    ///< index into figures: rows ranked best first by it, the best named
  std::vector<std::string> notes;        ///< free lines shown under the title (the dataset, the reference...)
};

/// The summary page: the points ranked (when rank_by) with the best named, one
/// bar plot per figure over the points, and for two axes a heat map of the
/// ranking figure. Deterministic (no times). Throws std::invalid_argument when
/// a point's values or figures do not match the axes or figures.
std::string sweep_report_html(const SweepReport& report);

}  // namespace gtbuild

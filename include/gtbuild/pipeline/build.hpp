// The build pipeline: discover -> per sequence (in parallel) load, cluster,
// label, write -> aggregate statistics. Composes the core and io; no CLI here.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "gtbuild/core/camera.hpp"
#include "gtbuild/core/config.hpp"
#include "gtbuild/core/edits.hpp"
#include "gtbuild/core/labeler.hpp"
#include "gtbuild/io/dataset.hpp"
#include "gtbuild/pipeline/evaluate.hpp"

namespace gtbuild {

/// Wall-clock seconds spent per stage, summed over frames (threads overlap).
struct StageTimes {
  double discover = 0.0;
  double load = 0.0;  ///< read + decode + burst filter
  double cluster = 0.0;
  double label = 0.0;  ///< Algorithm 1 step (+ edits)
  double write = 0.0;  ///< encode + write
  StageTimes& operator+=(const StageTimes& o);
};

/// One labelled frame.
/// The segment descriptor (Stefańczyk & Kasprzak, describe_region) of the
/// object a frame placed, over its pixels in that frame's labels.
struct ObjectShape {
  double mean_deg = 0.0;    ///< mean angle between a point's normal and the vector to the object's centroid [deg]
  double std_deg = 0.0;     ///< its standard deviation [deg]
  std::string surface;      ///< planar | convex | concave (planar: mean within 5° of 90°)
  std::int64_t points = 0;  ///< points with a normal that entered the angles
};

/// An object's region in a frame (the review queue).
struct LabelledRegion {
  std::uint16_t label = 0;
  std::int64_t before = 0;  ///< lost pixels: the object's pixels in S_{k-1}
  PixelRegion region;       ///< lost pixels: its pixels of S_{k-1} that S_k gives neither to it nor to object k
};

/// What the review queue and the per-object account read of frame k >= 2
/// in its labels S_k after the edits (docs/review.md).
struct FrameReview {
  PixelRegion object;                     ///< object k: all its pixels
  std::int32_t object_components = 0;     ///< its connected components (GT.Connectivity)
  std::vector<PixelRegion> object_parts;  ///< the largest of them (at most kMaxRegions)
  std::int64_t object_border_pixels = 0;  ///< its pixels in the first or last row or column
  std::vector<LabelledRegion> lost;       ///< earlier objects that lost pixels, most pixels first (at most kMaxRegions)
  std::vector<LabelledRegion> bumped;     ///< the objects found at a new place (Bump.Recover), where they are now
};

struct FrameRecord {
  std::string stem;
  std::uint16_t index = 0;                 ///< k (1 = empty scene)
  std::string depth_source;                ///< filtered | raw | depth | pcd
  FrameCounters counters;                  ///< zero for k = 1 except changes.defined / valid
  std::vector<std::int64_t> label_pixels;  ///< pixels per label value 0..(largest label in S_k, at least 1)
  std::int64_t total_pixels = 0;
  std::int64_t filter_outliers = 0;      ///< raw/ bursts: samples rejected
  std::int32_t edits_applied = 0;        ///< edits of this frame that changed pixels (step 6)
  std::int32_t edits_stale = 0;          ///< edits of this frame that changed nothing
  std::int64_t edit_pixels_changed = 0;  ///< pixels changed by this frame's edits
  std::optional<ObjectShape> shape;      ///< k >= 2: object k's descriptor; none when it has no pixel with a normal
  FrameReview review;                    ///< k >= 2: the review queue's figures
};

/// The edits of one sequence as applied by its build (SPEC §4).
struct SequenceEdits {
  std::string file;                                    ///< the edit file; empty when the sequence has none
  std::vector<EditOutcome> outcomes;                   ///< one per edit, by index
  std::map<std::uint16_t, std::string> classes;        ///< object label -> class name (set_class)
  std::map<std::uint16_t, std::uint16_t> merged_into;  ///< object label -> the label it was merged into
};

struct SequenceResult {
  std::string id;
  bool ok = false;
  std::string error;  ///< names the file and the reason when !ok
  std::vector<std::string> warnings;
  std::vector<FrameRecord> frames;  ///< in frame order; complete only when ok
  CameraIntrinsics camera;
  std::string camera_source;  ///< camera.json path, "fitted to <file>" or "default (Kinect v1)"
  int width = 0, height = 0;
  StageTimes times;
  SequenceEdits edits;
  bool skipped = false;  ///< its output was already up to date (incremental build)
};

/// Shard I of N (0 <= I < N) of a scale-out build.
struct Shard {
  int index = 0;
  int count = 1;
};

struct BuildOptions {
  std::filesystem::path dataset;
  std::filesystem::path out;
  /// OUT as the outputs name it (dataset_stats.json run.out, report/run.html)
  /// when it is built elsewhere first (a sweep's point, in its staging
  /// directory); empty: `out`.
  std::filesystem::path out_name;
  Config config;
  std::optional<std::filesystem::path> edits_root;
  std::optional<std::filesystem::path>
      reference;               ///< --reference: evaluate the build (gtbuild eval) against it (not with a shard)
  bool progress = true;        ///< progress line on stderr
  bool force = false;          ///< rebuild every sequence, whatever the manifest says
  bool rehash = false;         ///< hash every input again instead of trusting unchanged size and mtime
  std::optional<Shard> shard;  ///< build only this shard's share (outputs in OUT, state in OUT/shards/I-of-N)
};

struct BuildResult {
  std::vector<SequenceResult> sequences;  ///< built or failed while building, sorted by id
  std::vector<SequenceFailure> failures;  ///< every failed sequence (discovery and build), sorted by id
  std::size_t sequences_found = 0;        ///< sequences discovered (built + failed)
  std::vector<std::string> warnings;
  std::vector<std::string> discovery_warnings;  ///< the part of `warnings` found while walking the dataset
  std::vector<std::string> run_notes;           ///< about this run only (e.g. resumed after a kill)
  std::size_t built = 0, skipped = 0, removed = 0, failed = 0;  ///< this run's work
  StageTimes times;
  double wall_seconds = 0.0;
  std::string started_utc, finished_utc;
  int threads = 0;
  std::optional<EvalResult> quality;  ///< --reference: the evaluation (dataset_stats.json "quality", report)
  std::string quality_error;          ///< --reference: why the evaluation could not run (also in warnings)
  std::string output_error;           ///< the output error that stopped the run (disk full); the run log's end says it

  /// 0 when every sequence was built, 1 when some failed (or none was found), 3 after an output error.
  int exit_code() const;
};

/// Run a whole build. Throws ConfigError for a bad configuration or output
/// path and InputError when the dataset root cannot be read: before any work.
/// Throws OutputError when an output cannot be written (disk full, I/O
/// error): the run stops, the sequences completed so far are kept (and in the
/// manifest), and no corpus file is replaced.
BuildResult run_build(const BuildOptions& options);

/// Merge the shards of OUT (OUT/shards/I-of-N, all N of them, same program and
/// configuration) into OUT's corpus statistics and manifest, as one build of
/// the whole dataset would have written them; removes outputs of sequences no
/// shard has. Throws InputError / ConfigError when shards are missing or differ.
BuildResult run_merge(const std::filesystem::path& out, bool progress);

/// Write frames.csv and dataset_stats.json of `result` into `dir` (atomic).
void write_corpus_outputs(BuildResult& result, const BuildOptions& options, const std::filesystem::path& dir);

/// Build one sequence into `out_dir` (replaced as a whole on success; left
/// untouched on failure). Never throws for bad input: the result says why.
SequenceResult build_sequence(const SequenceSource& sequence, const Config& config,
                              const std::filesystem::path& out_dir, const std::function<void()>& on_frame = {});

/// Provenance strings compiled into the binary.
struct Provenance {
  std::string version, git_commit, pcl, opencv, tbb;
};
Provenance provenance();

}  // namespace gtbuild

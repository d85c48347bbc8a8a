// Pieces of the pipeline shared by its translation units (not installed).
#pragma once

#include <atomic>
#include <cstddef>
#include <exception>
#include <filesystem>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "gtbuild/amodal.hpp"
#include "gtbuild/build.hpp"
#include "gtbuild/clustering.hpp"
#include "gtbuild/coco.hpp"
#include "gtbuild/corrections.hpp"
#include "gtbuild/edits.hpp"
#include "gtbuild/edits_io.hpp"
#include "gtbuild/files.hpp"
#include "gtbuild/frame_loader.hpp"
#include "gtbuild/image.hpp"
#include "gtbuild/labeler.hpp"
#include "gtbuild/manifest.hpp"
#include "gtbuild/sequence_labeler.hpp"

namespace gtbuild {

/// Fig. 1(b) of the report: the scene greyed, valid pixels brighter, objects in
/// a distinct, stable colour per label.
RgbImage make_overlay(const LabelImage& labels, const RgbImage& rgb, const DepthImage& depth);

/// Stable colour of object label k >= 2.
Rgb label_colour(std::uint16_t label);

std::string sequence_stats_json(const SequenceResult& result, const Config& config);
/// Inverse of sequence_stats_json for everything the corpus statistics use
/// (a skipped or merged sequence is aggregated from its stats.json). Throws
/// InputError(file).
SequenceResult parse_sequence_stats(const std::string& text, const std::string& file);
std::string dataset_stats_json(const BuildResult& result, const BuildOptions& options);
std::string frames_csv(const BuildResult& result);

// ---------------------------------------------------------------- the review queue (review.cpp, docs/review.md)

/// What became of one placed object (the per-object account).
struct ObjectAccount {
  std::uint16_t label = 0;        ///< k: placed before frame k
  std::string frame;              ///< the stem of frame k
  std::string status;             ///< found | corrected | merged | removed_by_edit | dropped | not_found
  std::string cause;              ///< dropped: max_dist | size | significance | motion; empty otherwise
  std::string reason;             ///< one sentence with the figures; empty when found
  PixelRegion region;             ///< found, corrected: its pixels in frame k; dropped: the dropped pixels
  std::uint16_t merged_into = 0;  ///< merged: the label it was merged into
  std::int32_t edits = 0;         ///< edits of frame k that changed pixels
};

/// One account per frame k >= 2 of a complete sequence, in frame order.
std::vector<ObjectAccount> object_account(const SequenceResult& sequence);

struct ReviewFigure {
  std::string name;
  double value = 0.0;
  bool integer = false;
};

/// One reason to look at a frame.
struct ReviewReason {
  std::string code;                   ///< the reason (docs/review.md lists them)
  double severity = 0.0;              ///< [0, 1]
  double weight = 0.0;                ///< its weight in the score
  std::string text;                   ///< one sentence with the figures
  std::vector<ReviewFigure> figures;  ///< the figures behind it
  std::string outline;                ///< what the regions are
  std::vector<PixelRegion> regions;   ///< the pixels it is about (bounding boxes)
};

struct ReviewEntry {
  std::string sequence, stem;
  std::uint16_t index = 0;
  int width = 0, height = 0;  ///< the frame's size
  double score = 0.0;         ///< Σ weight × severity over its reasons
  std::vector<ReviewReason> reasons;
};

struct ReviewQueue {
  std::vector<ReviewEntry> entries;  ///< highest score first (ties: sequence id, then frame index)
  std::int64_t frames = 0;           ///< frames of the complete sequences
  struct Sequence {
    std::string id;
    std::int64_t frames = 0, to_check = 0, placed = 0, found = 0;
    std::string failure;  ///< a failed sequence: why (nothing of it to check)
  };
  std::vector<Sequence> sequences;  ///< every sequence found, by id
  struct StaleEdit {
    std::string sequence, file, op, reason;
    std::size_t index = 0;
  };
  std::vector<StaleEdit> sequence_edits;  ///< stale edits of no frame (set_class)
};

/// The review queue of a build.
ReviewQueue review_queue(const BuildResult& result, const Config& config);
/// review.json (deterministic: no time, sorted). `overlays`: the entries name their overlay image.
std::string review_json(const ReviewQueue& queue, bool overlays);
/// The names and weights of the score's reasons, in the order of docs/review.md.
const std::vector<std::pair<std::string, double>>& review_weights();

/// The failure of the earliest frame of a tbb::parallel_pipeline, kept rather
/// than thrown through TBB: oneTBB 2021.8 does not destroy the items in flight
/// when a stage throws (LeakSanitizer found the frames of a failed sequence
/// leaked), so each stage runs its work through `run`, the stages after a
/// failure pass the frames through untouched, the input stage stops, and the
/// caller rethrows once the pipeline has drained. Keeping the earliest frame's
/// error (not the first in time) makes the message independent of threads.
class PipelineFailure {
 public:
  /// Whether frame `index` is to be passed through: a frame at or after the failed one.
  bool skip(std::size_t index) const { return index >= at_.load(std::memory_order_acquire); }
  /// Run `work` for frame `index` unless skipped; an exception is recorded, not thrown.
  template <class Work>
  void run(std::size_t index, Work&& work) {
    if (skip(index)) return;
    try {
      work();
    } catch (...) {
      record(index, std::current_exception());
    }
  }
  /// After the pipeline: throw the earliest frame's exception, if any.
  void rethrow() const {
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void record(std::size_t index, std::exception_ptr e) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (index < at_.load(std::memory_order_relaxed)) {
      error_ = std::move(e);
      at_.store(index, std::memory_order_release);
    }
  }
  std::atomic<std::size_t> at_{std::numeric_limits<std::size_t>::max()};
  std::mutex mutex_;
  std::exception_ptr error_;
};

/// The output error (OutputError: disk full, I/O error) that stops a run, from
/// its parallel work: the one of the smallest sequence id, so that the message
/// does not depend on the threads.
class OutputFailure {
 public:
  bool failed() const { return failed_.load(std::memory_order_acquire); }
  void record(const std::string& id, std::exception_ptr e) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!error_ || id < id_) {
      id_ = id;
      error_ = std::move(e);
    }
    failed_.store(true, std::memory_order_release);
  }
  std::string message() const {
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      if (error_) std::rethrow_exception(error_);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  }
  /// Throw the recorded error (after the parallel work has ended).
  void rethrow() const {
    if (error_) std::rethrow_exception(error_);
  }

 private:
  std::atomic<bool> failed_{false};
  mutable std::mutex mutex_;
  std::string id_;
  std::exception_ptr error_;
};

/// Worker threads this run may use: the task arena's concurrency, limited by
/// the tbb::global_control of main (--threads).
int worker_threads();

/// gtbuild merge: the options of the shards' build (configuration, dataset)
/// from shard 0's dataset_stats.json `stats`. Throws InputError(stats) when it
/// is not such a file, ConfigError naming it for a bad configuration.
BuildOptions shard_build_options(const std::filesystem::path& stats, const std::filesystem::path& out);

/// Step 6 of one sequence's build (edit_stage.cpp): its edit file, validated
/// before any output, replayed frame by frame in the serial labelling stage.
/// Every problem is an InputError naming the edit file, the edit and the field.
class EditStage {
 public:
  /// Read and validate the sequence's edit file against its frames and image
  /// size (load_sequence_edits); no edit file: nothing to do. With `import`
  /// (`gtbuild edits import`), the corrected frames' mask edits of the file
  /// are left out, and after a corrected frame's other edits the differences
  /// between its corrected and shown labels become new mask edits, applied
  /// and recorded in import->made.
  explicit EditStage(const SequenceSource& sequence, SequenceImport* import = nullptr);
  bool frame_has_edits(std::size_t frame) const;
  bool frame_needs_clusters(std::size_t frame) const;
  /// Apply frame `frame`'s edits to `labels` (S_k after the automatic steps) and count them in `record`.
  void apply(std::size_t frame, LabelImage& labels, const EditFrame& context, FrameRecord& record);
  /// The sequence-wide edits (set_class) and the result of all edits, once every frame is labelled.
  SequenceEdits finish(const std::vector<FrameRecord>& records);

 private:
  /// The corrected frame `frame`'s mask edits, made and applied.
  void import_frame(std::size_t frame, LabelImage& labels, const EditFrame& context, FrameRecord& record);

  EditFile file_;
  EditPlan plan_;
  SequenceEdits done_;
  SequenceImport* import_ = nullptr;
  std::vector<std::string> stems_;
};

/// What Algorithm 1 needs of frame `index` of a sequence: shared (read-only)
/// by every configuration that labels the same loaded frame (a sweep's points).
struct FrameInput {
  std::size_t index = 0;
  std::shared_ptr<const Frame> frame;
  std::shared_ptr<const Mask> valid;              ///< valid pixels (for the edits); null when the frame needs none
  std::shared_ptr<const ClusterMap> clusters;     ///< clustering within d_max; null when the frame needs none
  std::shared_ptr<BumpMemo> bump_memo = nullptr;  ///< shared with the other points of a sweep (same D_k); null: none
};

/// A frame of one configuration after the serial stage.
struct LabelledFrame {
  FrameInput input;
  LabelImage labels;  ///< S_k after the frame's edits
};

/// The images write() encodes from a labelled frame (empty where the output
/// is off). A function of the labels, the frame's colour and depth and the
/// output settings only: the points of a sweep whose labels of a frame are
/// the same share one encoding (SequenceWriter::encodes_like).
struct EncodedFrame {
  Bytes labels_png;      ///< labels/<stem>.png
  Bytes overlay_png;     ///< overlay/<stem>.png
  Bytes thumbnail_jpg;   ///< thumbs/<stem>.jpg (the report's gallery)
  double seconds = 0.0;  ///< encoding time, counted as writing by the labelers that write it (shared: split)
};

/// A new SequenceResult of `sequence` before any frame: id and camera.
SequenceResult start_sequence_result(const SequenceSource& sequence);

/// InputError: its message; anything else: "<sequence>: <what>" (a sequence's failure reason).
std::string sequence_failure_message(const SequenceSource& sequence, const std::exception& e);

/// The staging directory of one output directory (a sequence's, a sweep
/// point's): ".<name>.staging.<pid>" beside it. The output is built there and
/// put in place as a whole by commit() (commit_dir: the previous output stays
/// under the final name until the swap, so the name is never absent); a
/// staging directory destroyed before commit() is removed, and the previous
/// output stays as it was. Throws OutputError.
struct StagingDir {
  std::filesystem::path final_dir, dir;
  /// `subdirs` are created in it (e.g. "labels").
  explicit StagingDir(const std::filesystem::path& out_dir, const std::vector<std::string>& subdirs = {});
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;
  /// `sync_contents` false: every file in it is durable already (commit_dir).
  void commit(bool sync_contents = true);
  ~StagingDir();
};

/// One sequence labelled with one configuration into one output directory:
/// the Algorithm 1 stage (serial, in frame order: it feeds the core's
/// SequenceLabeler, sequence_labeler.hpp, which holds the recurrence) and the
/// writing stage (parallel over frames) of build_sequence - and of each point
/// of a sweep, which is what makes a point byte-identical to a build. The
/// output is staged and replaced as a whole by finish(); a writer destroyed
/// before finish() leaves the previous output untouched.
class SequenceWriter {
 public:
  /// Validates the edit file (throws InputError). `result` (from
  /// start_sequence_result) receives the frames, warnings and sizes.
  /// `write_labels` false: nothing per frame is written (a sweep's --write stats).
  /// `import`: EditStage's (`gtbuild edits import`).
  SequenceWriter(const SequenceSource& sequence, const Config& config, const std::filesystem::path& out_dir,
                 SequenceResult& result, bool write_labels = true, SequenceImport* import = nullptr);
  ~SequenceWriter();
  SequenceWriter(const SequenceWriter&) = delete;
  SequenceWriter& operator=(const SequenceWriter&) = delete;
  /// Frame 1 needs valid pixels / clusters only for its edits.
  bool frame_needs_valid(std::size_t index) const;
  bool frame_needs_clusters(std::size_t index) const;
  /// Algorithm 1 for one frame (steps 1-6, by the core's SequenceLabeler).
  /// Serial, in frame order. Throws InputError for a size mismatch or a
  /// camera motion that fails the sequence.
  std::shared_ptr<LabelledFrame> label(const FrameInput& input);
  /// The frame's images, encoded. Thread-safe.
  EncodedFrame encode(const LabelledFrame& frame) const;
  /// Whether encode() of `other` gives the same bytes for the same labelled frame.
  bool encodes_like(const SequenceWriter& other) const;
  /// Encode (unless `encoded` is given: encode() of this frame's labels, maybe
  /// by another labeler that encodes_like this one; its `seconds` are counted
  /// as this labeler's writing) and write the frame's files. Thread-safe
  /// between frames.
  void write(LabelledFrame& frame, const EncodedFrame* encoded = nullptr);
  /// After the last frame: stats.json, coco.json, output committed; result.ok.
  void finish();
  /// Seconds of the label / write stages so far (the caller adds load and cluster).
  StageTimes times() const;
  void add_times(const StageTimes& t);

 private:
  const SequenceSource& sequence_;
  const Config& config_;
  SequenceResult& result_;
  bool write_labels_;
  EditStage edits_;
  SequenceLabeler core_;  ///< Algorithm 1's recurrence (the labelling core)
  std::unique_ptr<StagingDir> staging_;
  const Mask no_valid_;  ///< the valid mask of a frame that needs none
  std::vector<FrameRecord> records_;
  std::vector<std::vector<ObjectMask>> masks_;   ///< by frame index (coco.json), filled by write()
  bool amodal_needed_ = false;                   ///< coco.json or amodal/ is written
  AmodalTracker amodal_;                         ///< object extents, updated by label()
  std::vector<AmodalTracker::Extents> extents_;  ///< by frame index: the extents as of that frame (label() -> write())
  std::vector<std::vector<AmodalAnnotation>> amodal_coco_;  ///< by frame index (coco.json), filled by write()
  std::vector<std::uint8_t> rgb_in_output_;                 ///< by frame index: write() wrote rgb/<stem>.png
  std::vector<std::uint8_t> depth_in_output_;               ///< by frame index: write() wrote depth/<stem>.png
  bool ocid_table_ = false;                                 ///< the OCID layout writes table-scene label values
  std::vector<std::optional<ObjectShape>> shapes_;  ///< by frame index (stats.json descriptors), filled by write()
  std::shared_ptr<const LabelledFrame> previous_;   ///< frame k-1 as labelled (the review's lost pixels)
  mutable std::mutex times_mutex_;
  StageTimes times_;
};

/// build_sequence, with `import` (`gtbuild edits import`: SequenceWriter's).
SequenceResult build_sequence_importing(const SequenceSource& sequence, const Config& config,
                                        const std::filesystem::path& out_dir, SequenceImport* import);

/// report/ of a build in `dir` (OUT or a shard's state directory), written
/// into its staging directory; commit() puts it in place. Throws OutputError.
std::unique_ptr<StagingDir> stage_build_report(const std::filesystem::path& dir, const BuildResult& result,
                                               const BuildOptions& options);

/// OUT/<id> for a sequence: the id is a name below OUT, not one of OUT's own
/// names (report, logs, ...), and no link on the way leads out of OUT.
/// Throws InputError (that sequence fails) otherwise.
std::filesystem::path sequence_output_dir(const std::filesystem::path& out, const SequenceSource& sequence);

/// Remove what a previous run wrote for sequence `id`, which no sequence of
/// the dataset has any more (`present`: the ids the dataset has now). Its
/// directory goes as a whole, unless a present sequence lies inside it (a
/// former sequence that became a group of sequences: then only the files its
/// manifest entry lists go) or it lies inside a present sequence's output
/// (replaced as a whole already: nothing to do). `id` is a validated manifest
/// id. Returns whether anything was removed.
bool remove_stale_output(const std::filesystem::path& out, const std::string& id, const SequenceEntry& entry,
                         const std::set<std::string>& present);

/// The first line of a manifest key: output format, program and configuration.
std::string manifest_key_prefix(const Config& config);

/// The run log OUT/logs/<time>-<pid>-<what>.jsonl: one JSON object per line
/// (start, one event per sequence: built / skipped / failed / removed, end),
/// flushed line by line so that a killed run's log says how far it got.
class RunLog {
 public:
  RunLog(const std::filesystem::path& dir, const std::string& what);
  ~RunLog();
  RunLog(const RunLog&) = delete;
  RunLog& operator=(const RunLog&) = delete;
  void start(const BuildOptions& options, const std::string& interrupted_holder);
  void sequence(const std::string& id, const std::string& status, double seconds, const std::string& reason,
                const std::vector<std::string>& warnings = {});
  void end(const BuildResult& result);
  const std::filesystem::path& path() const { return path_; }

 private:
  void line(const std::string& json_object);
  std::filesystem::path path_;
  struct Impl;
  Impl* impl_;
};

/// The progress line: frames done of `total`, the share, frames per second and
/// elapsed time; while not `final`, the time left at that rate ("ETA").
std::string progress_line(std::int64_t done, std::int64_t total, double elapsed_seconds, bool final);

/// Progress line on stderr (progress_line): at most twice a second on a
/// terminal, every 10 s in a log; nothing when not enabled (--quiet).
class Progress {
 public:
  Progress(std::int64_t total_frames, bool enabled);
  ~Progress();
  void frame_done();
  void finish();

 private:
  struct State;
  State* state_;
};

}  // namespace gtbuild

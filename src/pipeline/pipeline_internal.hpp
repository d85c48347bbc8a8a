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
#include <string>
#include <vector>

#include "gtbuild/build.hpp"
#include "gtbuild/clustering.hpp"
#include "gtbuild/coco.hpp"
#include "gtbuild/edits.hpp"
#include "gtbuild/edits_io.hpp"
#include "gtbuild/files.hpp"
#include "gtbuild/frame_loader.hpp"
#include "gtbuild/image.hpp"
#include "gtbuild/labeler.hpp"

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
  /// size (load_sequence_edits); no edit file: nothing to do.
  explicit EditStage(const SequenceSource& sequence);
  bool frame_has_edits(std::size_t frame) const;
  bool frame_needs_clusters(std::size_t frame) const;
  /// Apply frame `frame`'s edits to `labels` (S_k after the automatic steps) and count them in `record`.
  void apply(std::size_t frame, LabelImage& labels, const EditFrame& context, FrameRecord& record);
  /// The sequence-wide edits (set_class) and the result of all edits, once every frame is labelled.
  SequenceEdits finish(const std::vector<FrameRecord>& records);

 private:
  EditFile file_;
  EditPlan plan_;
  SequenceEdits done_;
};

/// What Algorithm 1 needs of frame `index` of a sequence: shared (read-only)
/// by every configuration that labels the same loaded frame (a sweep's points).
struct FrameInput {
  std::size_t index = 0;
  std::shared_ptr<const Frame> frame;
  std::shared_ptr<const Mask> valid;           ///< valid pixels (for the edits); null when the frame needs none
  std::shared_ptr<const ClusterMap> clusters;  ///< clustering within d_max; null when the frame needs none
};

/// A frame of one configuration after the serial stage.
struct LabelledFrame {
  FrameInput input;
  LabelImage labels;  ///< S_k after the frame's edits
};

/// The images write() encodes from a labelled frame (empty where the output
/// is off). A function of the labels, the frame's colour and depth and the
/// output settings only: the points of a sweep whose labels of a frame are
/// the same share one encoding (SequenceLabeler::encodes_like).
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

struct StagingDir;

/// One sequence labelled with one configuration into one output directory:
/// the Algorithm 1 stage (serial, in frame order) and the writing stage
/// (parallel over frames) of build_sequence - and of each point of a sweep,
/// which is what makes a point byte-identical to a build. The output is
/// staged and replaced as a whole by finish(); a labeler destroyed before
/// finish() leaves the previous output untouched.
class SequenceLabeler {
 public:
  /// Validates the edit file (throws InputError). `result` (from
  /// start_sequence_result) receives the frames, warnings and sizes.
  /// `write_labels` false: nothing per frame is written (a sweep's --write stats).
  SequenceLabeler(const SequenceSource& sequence, const Config& config, const std::filesystem::path& out_dir,
                  SequenceResult& result, bool write_labels = true);
  ~SequenceLabeler();
  SequenceLabeler(const SequenceLabeler&) = delete;
  SequenceLabeler& operator=(const SequenceLabeler&) = delete;
  /// Frame 1 needs valid pixels / clusters only for its edits.
  bool frame_needs_valid(std::size_t index) const;
  bool frame_needs_clusters(std::size_t index) const;
  /// Algorithm 1 for one frame (steps 1-6). Serial, in frame order. Throws
  /// InputError for a size mismatch or a camera motion that fails the sequence.
  std::shared_ptr<LabelledFrame> label(const FrameInput& input);
  /// The frame's images, encoded. Thread-safe.
  EncodedFrame encode(const LabelledFrame& frame) const;
  /// Whether encode() of `other` gives the same bytes for the same labelled frame.
  bool encodes_like(const SequenceLabeler& other) const;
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
  std::unique_ptr<StagingDir> staging_;
  std::shared_ptr<LabelledFrame> previous_;  ///< frame k-1 after labelling
  const Mask no_valid_;                      ///< the valid mask of a frame that needs none
  DepthImage background_;                    ///< the background's last observed depth (Bump.Recover)
  LastObservation last_;                     ///< each pixel's last defined depth and label (GT.FillDropouts)
  std::vector<FrameRecord> records_;
  std::vector<std::vector<ObjectMask>> masks_;      ///< by frame index (coco.json), filled by write()
  std::vector<std::optional<ObjectShape>> shapes_;  ///< by frame index (stats.json descriptors), filled by write()
  mutable std::mutex times_mutex_;
  StageTimes times_;
};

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

/// Progress line on stderr: frames done / total and rate, at most twice a second.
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

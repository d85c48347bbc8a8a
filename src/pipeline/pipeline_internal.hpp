// Pieces of the pipeline shared by its translation units (not installed).
#pragma once

#include <filesystem>
#include <string>

#include "gtbuild/build.hpp"
#include "gtbuild/edits.hpp"
#include "gtbuild/edits_io.hpp"
#include "gtbuild/files.hpp"
#include "gtbuild/image.hpp"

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
  void sequence(const std::string& id, const std::string& status, double seconds, const std::string& reason);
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

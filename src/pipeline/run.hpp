// The run skeleton of gtbuild build, sweep and merge (run.cpp): the clock, the
// checks of the paths, discovery, the parallel loop over the sequences, the
// manifest, the evaluation hook and the final statistics, each written once.
// Each run reads as its steps: build.cpp, sweep.cpp, merge.cpp.
#pragma once

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "failures.hpp"
#include "gtbuild/io/dataset.hpp"
#include "gtbuild/io/safe_paths.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "gtbuild/pipeline/manifest.hpp"
#include "progress.hpp"
#include "runlog.hpp"

namespace gtbuild {

using RunClock = std::chrono::steady_clock;

/// Worker threads this run may use: the task arena's concurrency, limited by
/// the tbb::global_control of main (--threads).
int worker_threads();

/// Seconds from `t0` to now.
double seconds_since(RunClock::time_point t0);
/// Now, as "YYYY-MM-DDTHH:MM:SSZ".
std::string utc_now();

// ---------------------------------------------------------------- the paths, before anything is created

/// --out is given, the dataset exists (a directory or a ROS .bag), --edits is
/// a directory; none of them lies inside another. Throws ConfigError / InputError.
void check_input_paths(const std::filesystem::path& out, const std::filesystem::path& dataset,
                       const std::optional<std::filesystem::path>& edits_root);
/// --reference, when given, is a directory apart from --out. Throws ConfigError.
void check_reference_path(const std::filesystem::path& out, const std::optional<std::filesystem::path>& reference);
/// The directories `subs` (e.g. "logs/x") the run writes into below `out` are
/// its own, not links out of it. Throws ConfigError("<shown>: ...").
void check_own_dirs(const std::filesystem::path& out, const std::vector<std::string>& subs, const std::string& shown);
/// Create OUT (ConfigError "--out OUT: cannot create: ...").
void create_out_dir(const std::filesystem::path& out);

// ---------------------------------------------------------------- discovery

/// The dataset's sequences as a run finds them.
struct RunDiscovery {
  Discovery found;
  double seconds = 0.0;               ///< discovery time
  std::vector<std::string> warnings;  ///< discovery's, then the edit files of no sequence
  /// Every sequence id found (complete or failed): what a previous run's outputs are kept for.
  std::set<std::string> present() const;
};
RunDiscovery discover_run(const std::filesystem::path& dataset, const std::filesystem::path& out,
                          const std::optional<std::filesystem::path>& edits_root, const BagConfig& bag);

/// The run note of what killed runs left (none when they left nothing).
void note_leftovers(std::vector<std::string>& notes, const LeftoverReport& leftovers);

// ---------------------------------------------------------------- the parallel loop over the sequences

/// The sequences of a run, in parallel, with the progress line and the output
/// error (disk full, I/O error) that stops the run.
class SequenceLoop {
 public:
  SequenceLoop(std::vector<const SequenceSource*> sequences, bool progress);
  /// work(i) for each sequence i, in parallel; once an output error was
  /// recorded, stopped(i, why) for the sequences not begun. The progress line ends after.
  void run(const std::function<void(std::size_t)>& work,
           const std::function<void(std::size_t, const std::string&)>& stopped);
  const std::vector<const SequenceSource*>& sequences() const { return sequences_; }
  void frame_done() { progress_.frame_done(); }
  OutputFailure& output_failure() { return output_failure_; }

 private:
  std::vector<const SequenceSource*> sequences_;
  Progress progress_;
  OutputFailure output_failure_;
};

/// Pointers to `sequences`, in order.
std::vector<const SequenceSource*> all_of(const std::vector<SequenceSource>& sequences);

// ---------------------------------------------------------------- the results and the manifest

/// Count one sequence into the run's result: its times; built (or skipped)
/// or failed; the warnings of a complete one (`failed_warnings`: a failed
/// one's too, as a sweep's points have counted them).
void count_sequence(BuildResult& out, const SequenceResult& s, bool failed_warnings = false);
/// The failure "no sequences found" when the dataset has none.
void note_no_sequences(BuildResult& out, const Discovery& found, const std::filesystem::path& dataset);
/// Sequence failures by id.
void sort_by_id(std::vector<SequenceFailure>& failures);

/// The manifest of a run with `config`: the program, the configuration's hash, discovery's warnings.
Manifest start_manifest(const Config& config, const std::vector<std::string>& warnings);
/// Its count of sequences found and its failures (sorted by id), once the run knows them.
void close_manifest(Manifest& manifest, std::size_t found, const std::vector<SequenceFailure>& failures);

/// Remove the outputs of the sequences of `previous` that are not `present`
/// any more (remove_stale_output), each logged with `reason`; counted in out.removed.
void remove_stale_outputs(const std::filesystem::path& out_dir, const Manifest& previous,
                          const std::set<std::string>& present, BuildResult& out, RunLog& log,
                          const std::string& reason);

// ---------------------------------------------------------------- the evaluation hook and the end

/// gtbuild eval of the labels in `labels` against `reference` within `max_dist`;
/// nullopt when it cannot run (`error`, when given, says why).
std::optional<EvalResult> evaluate_labels(const std::filesystem::path& reference, const std::filesystem::path& labels,
                                          double max_dist, std::string* error = nullptr);
/// --reference: the evaluation into out.quality, or why not into out.quality_error and a warning.
void evaluate_run(BuildResult& out, const std::filesystem::path& reference, const std::filesystem::path& labels,
                  double max_dist);

/// The end of a run into `dir`: its wall time from `t_start`, the manifest
/// (when given; first: it describes the sequences' outputs, complete now),
/// then the corpus statistics (write_corpus_outputs, build.hpp: in run.cpp
/// too), written once; the run log's end (when given).
void finish_run(BuildResult& out, RunClock::time_point t_start, const BuildOptions& options,
                const std::filesystem::path& dir, const Manifest* manifest, RunLog* log);

}  // namespace gtbuild

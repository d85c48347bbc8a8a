// The run skeleton of gtbuild build, sweep and merge (run.hpp).
#include "run.hpp"

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <ctime>
#include <utility>

#include "build_steps.hpp"
#include "gtbuild/config/config_io.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/edits_io.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/pipeline/coco.hpp"
#include "report_stage.hpp"
#include "review.hpp"
#include "runlog.hpp"
#include "staging.hpp"
#include "stats_json.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

double seconds_since(RunClock::time_point t0) { return std::chrono::duration<double>(RunClock::now() - t0).count(); }

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

int worker_threads() {
  const std::size_t allowed = tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
  return static_cast<int>(
      std::min<std::size_t>(static_cast<std::size_t>(tbb::this_task_arena::max_concurrency()), allowed));
}

// ---------------------------------------------------------------- the paths

void check_input_paths(const fs::path& out, const fs::path& dataset, const std::optional<fs::path>& edits_root) {
  std::error_code ec;
  if (out.empty()) throw ConfigError("--out: an output directory is required");
  // Before anything is created: a wrong dataset path must leave no output directory behind.
  if (!fs::exists(dataset, ec)) throw InputError(dataset.string(), "dataset directory does not exist");
  if (!fs::is_directory(dataset, ec) && !is_bag_file(dataset))
    throw InputError(dataset.string(), "dataset path is not a directory (nor a ROS .bag file)");
  // No output path may overlap an input: OUT/<sequence>, OUT/report, ... are
  // replaced as a whole, so a dataset inside OUT could be replaced by its own
  // labels (issue 24, case 1), and OUT inside the dataset writes into the recordings.
  require_apart(out, "--out", dataset, "the dataset");
  if (edits_root && !fs::is_directory(*edits_root, ec))
    throw ConfigError("--edits " + edits_root->string() + ": not a directory (no edit would be applied)");
  if (edits_root) require_apart(out, "--out", *edits_root, "--edits");
}

void check_reference_path(const fs::path& out, const std::optional<fs::path>& reference) {
  std::error_code ec;
  if (reference && !fs::is_directory(*reference, ec))
    throw ConfigError("--reference " + reference->string() + ": not a directory (nothing to evaluate against)");
  if (reference) require_apart(out, "--out", *reference, "--reference");
}

void check_own_dirs(const fs::path& out, const std::vector<std::string>& subs, const std::string& shown) {
  for (const std::string& sub : subs) {
    try {
      path_below(out, sub);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(shown + ": " + e.what());
    }
  }
}

void create_out_dir(const fs::path& out) {
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw ConfigError("--out " + out.string() + ": cannot create: " + ec.message());
}

// ---------------------------------------------------------------- discovery

std::set<std::string> RunDiscovery::present() const {
  std::set<std::string> ids;
  for (const auto& s : found.sequences) ids.insert(s.id);
  for (const auto& f : found.failures) ids.insert(f.id);
  return ids;
}

RunDiscovery discover_run(const fs::path& dataset, const fs::path& out, const std::optional<fs::path>& edits_root,
                          const BagConfig& bag) {
  RunDiscovery d;
  const auto t0 = RunClock::now();
  DiscoveryOptions dopt;
  dopt.exclude.push_back(out);
  dopt.edits_root = edits_root;
  dopt.bag = bag;
  d.found = discover_dataset(dataset, dopt);
  d.seconds = seconds_since(t0);
  d.warnings = d.found.warnings;
  if (edits_root)
    for (const fs::path& f : orphan_edit_files(*edits_root, d.found.sequences))
      d.warnings.push_back(f.string() + ": edit file of no sequence in " + dataset.string() +
                           " (renamed or removed?): not applied");
  return d;
}

void note_leftovers(std::vector<std::string>& notes, const LeftoverReport& leftovers) {
  if (!leftovers.removed.empty() || !leftovers.restored.empty())
    notes.push_back("leftovers of a killed run: " + std::to_string(leftovers.removed.size()) + " removed, " +
                    std::to_string(leftovers.restored.size()) + " previous outputs put back");
}

// ---------------------------------------------------------------- the parallel loop

namespace {
std::int64_t frames_of(const std::vector<const SequenceSource*>& sequences) {
  std::int64_t n = 0;
  for (const auto* s : sequences) n += static_cast<std::int64_t>(s->frames.size());
  return n;
}
}  // namespace

SequenceLoop::SequenceLoop(std::vector<const SequenceSource*> sequences, bool progress)
    : sequences_(std::move(sequences)), progress_(frames_of(sequences_), progress) {}

void SequenceLoop::run(const std::function<void(std::size_t)>& work,
                       const std::function<void(std::size_t, const std::string&)>& stopped) {
  tbb::parallel_for(std::size_t{0}, sequences_.size(), [&](std::size_t i) {
    if (output_failure_.failed())
      stopped(i, sequences_[i]->id + ": not built: the run stopped at an output error");
    else
      work(i);
  });
  progress_.finish();
}

std::vector<const SequenceSource*> all_of(const std::vector<SequenceSource>& sequences) {
  std::vector<const SequenceSource*> all;
  for (const SequenceSource& s : sequences) all.push_back(&s);
  return all;
}

// ---------------------------------------------------------------- the results and the manifest

void count_sequence(BuildResult& out, const SequenceResult& s, bool failed_warnings) {
  out.times += s.times;
  if (!s.ok) {
    out.failures.push_back({s.id, s.error});
    ++out.failed;
  } else {
    ++(s.skipped ? out.skipped : out.built);
  }
  // The statistics' warnings are those of the complete sequences (a failed one's are in the
  // run log with its failure): what a merge of shards can rebuild from their stats.json.
  if (s.ok || failed_warnings)
    for (const auto& w : s.warnings) out.warnings.push_back(s.id + ": " + w);
}

void note_no_sequences(BuildResult& out, const Discovery& found, const fs::path& dataset) {
  if (found.sequences.empty() && found.failures.empty())
    out.failures.push_back({".", dataset.string() + ": no sequences found (a sequence is a directory with "
                                                    "depth/ or organized .pcd files)"});
}

void sort_by_id(std::vector<SequenceFailure>& failures) {
  std::sort(failures.begin(), failures.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
}

Manifest start_manifest(const Config& config, const std::vector<std::string>& warnings) {
  Manifest m;
  const Provenance p = provenance();
  m.program = p.version + " " + p.git_commit;
  m.config_hash = content_hash(config_to_json(config, -1));
  m.warnings = warnings;
  return m;
}

void close_manifest(Manifest& manifest, std::size_t found, const std::vector<SequenceFailure>& failures) {
  manifest.found = found;
  manifest.failures = failures;
  sort_by_id(manifest.failures);
}

void remove_stale_outputs(const fs::path& out_dir, const Manifest& previous, const std::set<std::string>& present,
                          BuildResult& out, RunLog& log, const std::string& reason) {
  for (const auto& [id, entry] : previous.sequences) {
    if (present.count(id)) continue;
    if (!remove_stale_output(out_dir, id, entry, present)) continue;
    ++out.removed;
    log.sequence(id, "removed", 0.0, reason);
  }
}

// ---------------------------------------------------------------- the evaluation hook and the end

std::optional<EvalResult> evaluate_labels(const fs::path& reference, const fs::path& labels, double max_dist,
                                          std::string* error) {
  EvalOptions eval;
  eval.reference = reference;
  eval.labels = labels;
  eval.max_dist = max_dist;
  try {
    return run_eval(eval);
  } catch (const std::exception& e) {
    if (error) *error = e.what();
    return std::nullopt;
  }
}

void evaluate_run(BuildResult& out, const fs::path& reference, const fs::path& labels, double max_dist) {
  std::string error;
  out.quality = evaluate_labels(reference, labels, max_dist, &error);
  if (!out.quality) {
    out.quality_error = error;
    out.warnings.push_back("--reference: not evaluated: " + error);
  }
}

void write_corpus_outputs(BuildResult& result, const BuildOptions& options, const fs::path& dir) {
  sort_by_id(result.failures);
  result.finished_utc = utc_now();
  // Every file is written in full (durably) before any is put in place: a
  // full disk or a kill leaves the previous corpus files, never a truncated
  // or less complete one beside new ones.
  StagedFiles files;
  files.add(dir / "frames.csv", frames_csv(result));
  files.add(dir / "dataset_stats.json", dataset_stats_json(result, options));
  files.add(dir / "review.json", review_json(review_queue(result, options.config), options.config.output.overlay));
  if (options.config.output.coco) files.add(dir / "coco.json", corpus_coco_json(result, options));
  std::unique_ptr<StagingDir> report;
  if (options.config.output.report) report = stage_build_report(dir, result, options);
  fault_point("corpus-staged", dir);
  files.commit();
  if (report) report->commit();
}

void finish_run(BuildResult& out, RunClock::time_point t_start, const BuildOptions& options, const fs::path& dir,
                const Manifest* manifest, RunLog* log) {
  out.wall_seconds = seconds_since(t_start);
  // The manifest first: it describes the sequences' outputs, which are
  // complete now; the corpus files are made again by every run from them.
  if (manifest) write_file_atomic(dir / "manifest.json", manifest_json(*manifest));
  write_corpus_outputs(out, options, dir);
  if (log) log->end(out);
}

}  // namespace gtbuild

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <unistd.h>
#include <atomic>
#include <chrono>
#include <ctime>
#include <memory>
#include <mutex>
#include <set>

#include "gtbuild/build.hpp"
#include "gtbuild/changes.hpp"
#include "gtbuild/clustering.hpp"
#include "gtbuild/coco.hpp"
#include "gtbuild/config_io.hpp"
#include "gtbuild/errors.hpp"
#include "gtbuild/files.hpp"
#include "gtbuild/frame_loader.hpp"
#include "gtbuild/image_io.hpp"
#include "gtbuild/lock.hpp"
#include "gtbuild/manifest.hpp"
#include "gtbuild/pcd_io.hpp"
#include "gtbuild/ply_io.hpp"
#include "gtbuild/report.hpp"
#include "gtbuild/safe_paths.hpp"
#include "pipeline_internal.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

StageTimes& StageTimes::operator+=(const StageTimes& o) {
  discover += o.discover;
  load += o.load;
  cluster += o.cluster;
  label += o.label;
  write += o.write;
  return *this;
}

int BuildResult::exit_code() const {
  if (!output_error.empty()) return 3;
  return (failures.empty() && !sequences.empty()) ? 0 : 1;
}

std::string manifest_key_prefix(const Config& config) {
  const Provenance p = provenance();
  return "gtbuild output format 1\nprogram " + p.version + " " + p.git_commit + "\nconfig " +
         config_to_json(config, -1);
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

/// Thread-safe sum of the load and cluster times of one sequence.
struct TimeSink {
  std::mutex m;
  StageTimes t;
  void add(double load, double cluster) {
    std::lock_guard<std::mutex> lock(m);
    t.load += load;
    t.cluster += cluster;
  }
};

}  // namespace

namespace {
SequenceResult build_sequence_with(const SequenceSource& sequence, const Config& config, const fs::path& out_dir,
                                   const std::function<void()>& on_frame, SequenceImport* import);
}  // namespace

SequenceResult build_sequence(const SequenceSource& sequence, const Config& config, const fs::path& out_dir,
                              const std::function<void()>& on_frame) {
  return build_sequence_with(sequence, config, out_dir, on_frame, nullptr);
}

SequenceResult build_sequence_importing(const SequenceSource& sequence, const Config& config, const fs::path& out_dir,
                                        SequenceImport* import) {
  return build_sequence_with(sequence, config, out_dir, {}, import);
}

namespace {

SequenceResult build_sequence_with(const SequenceSource& sequence, const Config& config, const fs::path& out_dir,
                                   const std::function<void()>& on_frame, SequenceImport* import) {
  SequenceResult result = start_sequence_result(sequence);
  TimeSink times;
  std::optional<SequenceWriter> labeler;
  try {
    const std::unique_ptr<Clusterer> clusterer = make_clusterer(config.cluster, config.label.noise);
    labeler.emplace(sequence, config, out_dir, result, true, import);
    const std::size_t n = sequence.frames.size();
    std::size_t next = 0;
    const std::size_t tokens = 2 * static_cast<std::size_t>(worker_threads()) + 1;
    PipelineFailure failure;
    tbb::parallel_pipeline(
        tokens,
        tbb::make_filter<void, std::shared_ptr<FrameInput>>(tbb::filter_mode::serial_in_order,
                                                            [&](tbb::flow_control& fc) -> std::shared_ptr<FrameInput> {
                                                              if (next >= n || failure.skip(next)) {
                                                                fc.stop();
                                                                return nullptr;
                                                              }
                                                              auto w = std::make_shared<FrameInput>();
                                                              w->index = next++;
                                                              return w;
                                                            }) &
            // Load and cluster: independent per frame.
            tbb::make_filter<std::shared_ptr<FrameInput>, std::shared_ptr<FrameInput>>(
                tbb::filter_mode::parallel,
                [&](std::shared_ptr<FrameInput> w) {
                  failure.run(w->index, [&] {
                    auto t0 = Clock::now();
                    auto frame = std::make_shared<Frame>(load_frame(sequence, w->index, config.filter, config.input));
                    const double t_load = seconds_since(t0);
                    t0 = Clock::now();
                    // Frame 1 needs no clustering, unless its edits address clusters.
                    if (labeler->frame_needs_valid(w->index))
                      w->valid = std::make_shared<const Mask>(valid_mask(frame->depth, config.label.max_dist));
                    if (labeler->frame_needs_clusters(w->index)) {
                      const CameraIntrinsics camera = (sequence.camera_file.empty() && frame->fitted_camera)
                                                          ? *frame->fitted_camera
                                                          : sequence.camera;
                      w->clusters = std::make_shared<const ClusterMap>(cluster_frame(
                          *clusterer, frame->depth, frame->rgb, camera, config.cluster, config.label.max_dist));
                    }
                    times.add(t_load, w->clusters ? seconds_since(t0) : 0.0);
                    w->frame = std::move(frame);
                  });
                  return w;
                }) &
            // Algorithm 1: strictly in frame order.
            tbb::make_filter<std::shared_ptr<FrameInput>,
                             std::shared_ptr<LabelledFrame>>(tbb::filter_mode::serial_in_order,
                                                             [&](std::shared_ptr<FrameInput> w) {
                                                               std::shared_ptr<LabelledFrame> out;
                                                               failure.run(w->index, [&] { out = labeler->label(*w); });
                                                               return out;  // null after a failure: the frame passes
                                                                            // through
                                                             }) &
            // Encode and write: independent per frame.
            tbb::make_filter<std::shared_ptr<LabelledFrame>, void>(
                tbb::filter_mode::parallel, [&](std::shared_ptr<LabelledFrame> w) {
                  if (!w) return;
                  failure.run(w->input.index, [&] { labeler->write(*w); });
                  if (on_frame) on_frame();
                }));
    failure.rethrow();
    labeler->finish();
  } catch (const OutputError&) {
    throw;  // the machine, not the sequence: the run stops (its staging directory goes with the labeler)
  } catch (const std::exception& e) {
    result.ok = false;
    result.error = sequence_failure_message(sequence, e);
  }
  if (labeler) times.t += labeler->times();
  labeler.reset();  // a failed sequence's staging directory goes now
  result.times = times.t;
  if (!result.ok) result.frames.clear();
  return result;
}

}  // namespace

namespace {

/// Deterministic share of the sequences for shard I of N, balanced by frame
/// count: longest first, each to the least loaded shard (ties: lowest index).
std::vector<bool> shard_share(const std::vector<SequenceSource>& seqs, const Shard& shard) {
  std::vector<std::size_t> order(seqs.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return seqs[a].frames.size() > seqs[b].frames.size(); });
  std::vector<std::size_t> load(static_cast<std::size_t>(shard.count), 0);
  std::vector<bool> mine(seqs.size(), false);
  for (std::size_t i : order) {
    const auto best = static_cast<std::size_t>(std::min_element(load.begin(), load.end()) - load.begin());
    load[best] += seqs[i].frames.size();
    mine[i] = static_cast<int>(best) == shard.index;
  }
  return mine;
}

/// Discovery failures have no frame count: spread them by a hash of the id.
bool failure_is_mine(const std::string& id, const Shard& shard) {
  const std::string h = content_hash(id);
  return static_cast<int>(std::stoull(h.substr(0, 8), nullptr, 16) % static_cast<unsigned>(shard.count)) == shard.index;
}

/// What a shard's share is computed from: every sequence id with its frame
/// count, and the ids that failed discovery, in id order.
std::string dataset_hash(const Discovery& found) {
  std::vector<std::string> lines;
  for (const auto& s : found.sequences) lines.push_back(s.id + " " + std::to_string(s.frames.size()));
  for (const auto& f : found.failures) lines.push_back(f.id + " failed");
  std::sort(lines.begin(), lines.end());
  std::string all;
  for (const auto& l : lines) all += l + "\n";
  return content_hash(all);
}

std::string shard_dir_name(const Shard& s) { return std::to_string(s.index) + "-of-" + std::to_string(s.count); }

void check_paths(const BuildOptions& options) {
  std::error_code ec;
  if (options.out.empty()) throw ConfigError("--out: an output directory is required");
  // Before anything is created: a wrong dataset path must leave no output directory behind.
  if (!fs::exists(options.dataset, ec)) throw InputError(options.dataset.string(), "dataset directory does not exist");
  if (!fs::is_directory(options.dataset, ec) && !is_bag_file(options.dataset))
    throw InputError(options.dataset.string(), "dataset path is not a directory (nor a ROS .bag file)");
  // No output path may overlap an input: OUT/<sequence>, OUT/report, ... are
  // replaced as a whole, so a dataset inside OUT could be replaced by its own
  // labels (issue 24, case 1), and OUT inside the dataset writes into the recordings.
  require_apart(options.out, "--out", options.dataset, "the dataset");
  if (options.edits_root && !fs::is_directory(*options.edits_root, ec))
    throw ConfigError("--edits " + options.edits_root->string() + ": not a directory (no edit would be applied)");
  if (options.edits_root) require_apart(options.out, "--out", *options.edits_root, "--edits");
  if (options.reference && options.shard)
    throw ConfigError("--reference: a shard holds part of the corpus; evaluate after gtbuild merge (gtbuild eval)");
  if (options.reference && !fs::is_directory(*options.reference, ec))
    throw ConfigError("--reference " + options.reference->string() + ": not a directory (nothing to evaluate against)");
  if (options.reference) require_apart(options.out, "--out", *options.reference, "--reference");
  if (options.shard &&
      (options.shard->count < 1 || options.shard->index < 0 || options.shard->index >= options.shard->count))
    throw ConfigError("--shard " + std::to_string(options.shard->index) + "/" + std::to_string(options.shard->count) +
                      ": need 0 <= I < N");
  // The directories gtbuild writes into must be its own, not links out of OUT.
  for (const std::string sub : {"logs/x", "shards/x/x"}) {
    try {
      path_below(options.out, sub);
    } catch (const std::invalid_argument& e) {
      throw ConfigError("--out " + options.out.string() + ": " + e.what());
    }
  }
}

}  // namespace

fs::path sequence_output_dir(const fs::path& out, const SequenceSource& s) {
  const std::string own = own_name_of(s.id);
  if (!own.empty())
    throw InputError(s.dir.string(), "sequence id '" + s.id + "' starts with '" + own +
                                         "', a name gtbuild writes in OUT itself: rename or move the recording "
                                         "directory");
  try {
    return path_below(out, s.id);
  } catch (const std::invalid_argument& e) {
    throw InputError(s.dir.string(), std::string("no output directory for this sequence: ") + e.what());
  }
}

namespace {

/// Read back the stats.json of a complete sequence output.
SequenceResult read_sequence_result(const fs::path& dir) {
  const fs::path f = dir / "stats.json";
  return parse_sequence_stats(read_text_file(f), f.string());
}

/// Why the up-to-date output OUT/<id> (its manifest entry matches) cannot be
/// reused as it is, or "" when it can. A later build into a part of OUT
/// (`gtbuild build D/outdoor --out N/outdoor`) rewrites the sequence
/// directories below that part with its own ids ("seq1" for "outdoor/seq1"),
/// and a build of one sequence into its directory writes its corpus coco.json
/// over the sequence's: the manifest of OUT still matches (same inputs, same
/// configuration), but the files read back are another build's.
std::string foreign_output(const SequenceResult& stats, const SequenceSource& s, const fs::path& dir,
                           const Config& config) {
  if (stats.id != s.id)
    return (dir / "stats.json").string() + ": written for sequence '" + stats.id +
           "' by another build into this directory";
  if (config.output.coco) {
    const fs::path f = dir / "coco.json";
    const std::string scope = coco_scope(f);
    if (scope != "sequence " + s.id)
      return f.string() + ": written for " + (scope.empty() ? std::string("an unknown scope") : "'" + scope + "'") +
             " by another build into this directory";
  }
  return "";
}

}  // namespace

void write_corpus_outputs(BuildResult& result, const BuildOptions& options, const fs::path& dir) {
  std::sort(result.failures.begin(), result.failures.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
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

bool remove_stale_output(const fs::path& out, const std::string& id, const SequenceEntry& entry,
                         const std::set<std::string>& present) {
  const auto inside = [](const std::string& a, const std::string& b) {  // a lies below b
    return a.size() > b.size() && a.compare(0, b.size(), b) == 0 && a[b.size()] == '/';
  };
  std::error_code ec;
  fs::path dir;
  try {
    dir = path_below(out, id);
  } catch (const std::invalid_argument&) {
    return false;  // a link on the way out of OUT: not ours to follow
  }
  for (const std::string& p : present)
    if (inside(id, p)) return false;  // inside a present sequence's output, which was replaced as a whole
  bool group = false;
  for (const std::string& p : present) group = group || inside(p, id);
  if (!group) {
    recover_output_dir(dir);  // its staging leftovers too
    const std::uintmax_t n = fs::remove_all(dir, ec);
    return !ec && n > 0;
  }
  // Only the files the previous run wrote for it, then the directories they emptied.
  bool removed = false;
  std::set<fs::path, std::greater<fs::path>> dirs;
  for (const std::string& f : entry.outputs) {
    if (!relative_name_problem(f).empty()) continue;
    bool others = false;  // a file of a present sequence's output
    for (const std::string& p : present) others = others || inside(id + "/" + f, p);
    if (others) continue;
    const fs::path file = dir / f;
    removed = fs::remove(file, ec) || removed;
    for (fs::path d = file.parent_path(); d != dir && lies_within(d, dir); d = d.parent_path()) dirs.insert(d);
  }
  for (const fs::path& d : dirs) fs::remove(d, ec);  // only when empty
  return removed;
}

int worker_threads() {
  const std::size_t allowed = tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
  return static_cast<int>(
      std::min<std::size_t>(static_cast<std::size_t>(tbb::this_task_arena::max_concurrency()), allowed));
}

BuildResult run_build(const BuildOptions& options) {
  validate_config(options.config);
  check_paths(options);
  BuildResult out;
  out.started_utc = utc_now();
  out.threads = worker_threads();
  const auto t_start = Clock::now();

  std::error_code ec;
  fs::create_directories(options.out, ec);
  if (ec) throw ConfigError("--out " + options.out.string() + ": cannot create: " + ec.message());
  const fs::path state_dir = options.shard ? options.out / "shards" / shard_dir_name(*options.shard) : options.out;
  // The one writer lock of OUT: exclusive for a build, shared by the shards of one.
  std::unique_ptr<WriterLock> lock = options.shard
                                         ? std::make_unique<WriterLock>(options.out, shard_dir_name(*options.shard))
                                         : std::make_unique<WriterLock>(options.out);
  fs::create_directories(state_dir, ec);
  if (ec) throw OutputError(state_dir.string(), "cannot create: " + ec.message());
  // A corrupt manifest stops the run before it logs or builds anything (exit 2),
  // and is no interrupted run for the next one.
  Manifest previous;
  try {
    previous = load_manifest(state_dir / "manifest.json");
  } catch (...) {
    lock->release_cleanly();
    throw;
  }
  // What killed runs left: all of OUT when no other run can be writing into
  // it; a shard only its own state (its sequences' leftovers go below).
  const LeftoverReport leftovers = recover_leftovers({state_dir}, lock->exclusive());
  RunLog log(options.out / "logs", options.shard ? "shard-" + shard_dir_name(*options.shard) : "build");
  log.start(options, lock->interrupted() ? lock->previous_holder() : "");
  if (lock->interrupted())
    out.run_notes.push_back("the previous run (" + lock->previous_holder() + ") did not finish: its work is resumed");
  if (!leftovers.removed.empty() || !leftovers.restored.empty())
    out.run_notes.push_back("leftovers of a killed run: " + std::to_string(leftovers.removed.size()) + " removed, " +
                            std::to_string(leftovers.restored.size()) + " previous outputs put back");

  auto t0 = Clock::now();
  DiscoveryOptions dopt;
  dopt.exclude.push_back(options.out);
  dopt.edits_root = options.edits_root;
  dopt.bag = options.config.bag;
  Discovery found = discover_dataset(options.dataset, dopt);
  out.times.discover = seconds_since(t0);
  out.warnings = found.warnings;
  if (options.edits_root)
    for (const fs::path& f : orphan_edit_files(*options.edits_root, found.sequences))
      out.warnings.push_back(f.string() + ": edit file of no sequence in " + options.dataset.string() +
                             " (renamed or removed?): not applied");
  out.discovery_warnings = out.warnings;
  out.sequences_found = found.sequences.size() + found.failures.size();

  // This run's share of the sequences.
  std::vector<const SequenceSource*> share;
  {
    const std::vector<bool> mine =
        options.shard ? shard_share(found.sequences, *options.shard) : std::vector<bool>(found.sequences.size(), true);
    for (std::size_t i = 0; i < found.sequences.size(); ++i)
      if (mine[i]) share.push_back(&found.sequences[i]);
    for (const auto& f : found.failures)
      if (!options.shard || failure_is_mine(f.id, *options.shard)) out.failures.push_back(f);
  }
  const std::size_t discovery_failures = out.failures.size();
  if (options.shard) out.sequences_found = share.size() + discovery_failures;
  for (const auto& f : out.failures) log.sequence(f.id, "failed", 0.0, f.message);

  const std::string prefix = manifest_key_prefix(options.config);
  Manifest next;
  const Provenance p = provenance();
  next.program = p.version + " " + p.git_commit;
  next.config_hash = content_hash(config_to_json(options.config, -1));
  next.shard = options.shard ? std::to_string(options.shard->index) + "/" + std::to_string(options.shard->count) : "";
  next.warnings = out.discovery_warnings;
  if (options.shard) next.dataset_hash = dataset_hash(found);

  std::int64_t total_frames = 0;
  for (const auto* s : share) total_frames += static_cast<std::int64_t>(s->frames.size());
  Progress progress(total_frames, options.progress);

  out.sequences.resize(share.size());
  std::vector<std::optional<SequenceEntry>> entries(share.size());
  OutputFailure output_failure;  // disk full, I/O error: the run stops
  tbb::parallel_for(std::size_t{0}, share.size(), [&](std::size_t i) {
    const SequenceSource& s = *share[i];
    const auto t_seq = Clock::now();
    SequenceResult& r = out.sequences[i];
    if (output_failure.failed()) {
      r.id = s.id;
      r.error = s.id + ": not built: the run stopped at an output error";
      return;
    }
    try {
      const fs::path dir = sequence_output_dir(options.out, s);
      recover_output_dir(dir);
      const auto old = previous.sequences.find(s.id);
      const SequenceEntry* old_entry = old == previous.sequences.end() ? nullptr : &old->second;
      SequenceEntry entry = describe_sequence(s, options.dataset, prefix, old_entry, options.rehash);
      bool skip = !options.force && old_entry && old_entry->key == entry.key;
      if (skip)
        for (const std::string& f : old_entry->outputs)
          if (!fs::exists(dir / f, ec)) skip = false;
      std::string unreadable_stats;  // a corrupt stats.json of an up-to-date output: built again
      if (skip) {
        try {
          r = read_sequence_result(dir);
          const std::string foreign = foreign_output(r, s, dir, options.config);
          if (!foreign.empty()) {
            unreadable_stats = foreign + ": the sequence is built again";
            skip = false;
          }
        } catch (const InputError& e) {
          unreadable_stats = std::string(e.what()) + ": the sequence is built again";
          skip = false;
        }
      }
      if (skip) {
        r.skipped = true;
        entry.outputs = old_entry->outputs;
        for (std::size_t k = 0; k < s.frames.size(); ++k) progress.frame_done();
      } else {
        const SequenceResult built = build_sequence(s, options.config, dir, [&] { progress.frame_done(); });
        if (built.ok) {
          r = read_sequence_result(dir);  // aggregate what was written: same path as a skipped one
          r.times = built.times;
          entry.outputs = list_outputs(dir);
        } else {
          r = built;
        }
        if (!unreadable_stats.empty()) r.warnings.insert(r.warnings.begin(), unreadable_stats);
      }
      if (r.ok) entries[i] = std::move(entry);
    } catch (const OutputError& e) {
      output_failure.record(s.id, std::current_exception());
      r = SequenceResult{};
      r.id = s.id;
      r.error = e.what();
    } catch (const std::exception& e) {
      r = SequenceResult{};
      r.id = s.id;
      r.ok = false;
      r.error = e.what();
    }
    log.sequence(s.id, !r.ok ? "failed" : r.skipped ? "skipped" : "built", seconds_since(t_seq), r.error, r.warnings);
  });
  progress.finish();

  for (std::size_t i = 0; i < share.size(); ++i) {
    const SequenceResult& s = out.sequences[i];
    out.times += s.times;
    if (!s.ok) {
      out.failures.push_back({s.id, s.error});
      ++out.failed;
      // Its previous output (if any) is still in place: keep describing it.
      const auto old = previous.sequences.find(s.id);
      if (old != previous.sequences.end()) next.sequences.emplace(old->first, old->second);
    } else {
      ++(s.skipped ? out.skipped : out.built);
      next.sequences.emplace(s.id, std::move(*entries[i]));
    }
    // The statistics' warnings are those of the complete sequences (a failed one's are in the
    // run log with its failure): what a merge of shards can rebuild from their stats.json.
    if (s.ok)
      for (const auto& w : s.warnings) out.warnings.push_back(s.id + ": " + w);
  }
  if (output_failure.failed()) {
    // Keep what this run completed (the manifest describes each sequence's
    // output as it is on disk: new where built, the previous one elsewhere),
    // replace nothing else: the corpus files stay as complete as they were.
    next.found = share.size() + discovery_failures;
    next.failures = out.failures;
    std::sort(next.failures.begin(), next.failures.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
    try {
      write_file_atomic(state_dir / "manifest.json", manifest_json(next));
    } catch (const OutputError&) {
      // The previous manifest stays: the sequences built now are built again.
    }
    out.output_error = output_failure.message();
    out.wall_seconds = seconds_since(t_start);
    log.end(out);
    output_failure.rethrow();
  }
  // Outputs of sequences that no longer exist (a shard leaves that to merge).
  if (!options.shard) {
    std::set<std::string> present;
    for (const auto& s : found.sequences) present.insert(s.id);
    for (const auto& f : found.failures) present.insert(f.id);
    for (const auto& [id, entry] : previous.sequences) {
      if (present.count(id)) continue;
      if (!remove_stale_output(options.out, id, entry, present)) continue;
      ++out.removed;
      log.sequence(id, "removed", 0.0, "no longer in the dataset");
    }
  }
  if (found.sequences.empty() && found.failures.empty())
    out.failures.push_back({".", options.dataset.string() + ": no sequences found (a sequence is a directory with "
                                                            "depth/ or organized .pcd files)"});
  next.found = share.size() + discovery_failures;
  next.failures = out.failures;
  std::sort(next.failures.begin(), next.failures.end(), [](const auto& a, const auto& b) { return a.id < b.id; });

  if (options.reference && !options.shard) {
    // gtbuild eval of what was just written, with this build's d_max.
    EvalOptions eval;
    eval.reference = *options.reference;
    eval.labels = options.out;
    eval.max_dist = options.config.label.max_dist;
    try {
      out.quality = run_eval(eval);
    } catch (const std::exception& e) {
      out.quality_error = e.what();
      out.warnings.push_back(std::string("--reference: not evaluated: ") + e.what());
    }
  }
  out.wall_seconds = seconds_since(t_start);
  // The manifest first: it describes the sequences' outputs, which are
  // complete now; the corpus files are made again by every run from them.
  write_file_atomic(state_dir / "manifest.json", manifest_json(next));
  write_corpus_outputs(out, options, state_dir);
  log.end(out);
  lock->release_cleanly();
  return out;
}

}  // namespace gtbuild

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

#include "build_steps.hpp"
#include "failures.hpp"
#include "gtbuild/config/config_io.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/core/changes.hpp"
#include "gtbuild/core/clustering.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/frame_loader.hpp"
#include "gtbuild/io/image_io.hpp"
#include "gtbuild/io/lock.hpp"
#include "gtbuild/io/pcd_io.hpp"
#include "gtbuild/io/ply_io.hpp"
#include "gtbuild/io/safe_paths.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "gtbuild/pipeline/coco.hpp"
#include "gtbuild/pipeline/manifest.hpp"
#include "gtbuild/pipeline/report.hpp"
#include "run.hpp"
#include "runlog.hpp"
#include "sequence_writer.hpp"
#include "stats_json.hpp"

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
                    auto t0 = RunClock::now();
                    auto frame = std::make_shared<Frame>(load_frame(sequence, w->index, config.filter, config.input));
                    const double t_load = seconds_since(t0);
                    t0 = RunClock::now();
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
  check_input_paths(options.out, options.dataset, options.edits_root);
  if (options.reference && options.shard)
    throw ConfigError("--reference: a shard holds part of the corpus; evaluate after gtbuild merge (gtbuild eval)");
  check_reference_path(options.out, options.reference);
  if (options.shard &&
      (options.shard->count < 1 || options.shard->index < 0 || options.shard->index >= options.shard->count))
    throw ConfigError("--shard " + std::to_string(options.shard->index) + "/" + std::to_string(options.shard->count) +
                      ": need 0 <= I < N");
  // The directories gtbuild writes into must be its own, not links out of OUT.
  check_own_dirs(options.out, {"logs/x", "shards/x/x"}, "--out " + options.out.string());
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

namespace {

/// A build's state in OUT: the directory of its manifest (OUT, or a shard's
/// OUT/shards/I-of-N), the writer lock, the previous run's manifest, the run log.
struct BuildRun {
  fs::path state_dir;
  std::unique_ptr<WriterLock> lock;
  Manifest previous;
  std::unique_ptr<RunLog> log;
};

/// OUT and the state directory created, the writer lock taken, the previous
/// manifest read, what killed runs left recovered, the run log started.
BuildRun start_build(const BuildOptions& options, BuildResult& out) {
  create_out_dir(options.out);
  BuildRun run;
  run.state_dir = options.shard ? options.out / "shards" / shard_dir_name(*options.shard) : options.out;
  // The one writer lock of OUT: exclusive for a build, shared by the shards of one.
  run.lock = options.shard ? std::make_unique<WriterLock>(options.out, shard_dir_name(*options.shard))
                           : std::make_unique<WriterLock>(options.out);
  std::error_code ec;
  fs::create_directories(run.state_dir, ec);
  if (ec) throw OutputError(run.state_dir.string(), "cannot create: " + ec.message());
  // A corrupt manifest stops the run before it logs or builds anything (exit 2),
  // and is no interrupted run for the next one.
  try {
    run.previous = load_manifest(run.state_dir / "manifest.json");
  } catch (...) {
    run.lock->release_cleanly();
    throw;
  }
  // What killed runs left: all of OUT when no other run can be writing into
  // it; a shard only its own state (its sequences' leftovers go below).
  const LeftoverReport leftovers = recover_leftovers({run.state_dir}, run.lock->exclusive());
  run.log = std::make_unique<RunLog>(options.out / "logs",
                                     options.shard ? "shard-" + shard_dir_name(*options.shard) : "build");
  run.log->start(options, run.lock->interrupted() ? run.lock->previous_holder() : "");
  if (run.lock->interrupted())
    out.run_notes.push_back("the previous run (" + run.lock->previous_holder() +
                            ") did not finish: its work is resumed");
  note_leftovers(out.run_notes, leftovers);
  return run;
}

/// This run's share of the sequences found: all of them, or a shard's. Its
/// discovery (time, warnings, failures: logged) goes into `out`.
std::vector<const SequenceSource*> take_share(const RunDiscovery& d, const BuildOptions& options, BuildResult& out,
                                              RunLog& log) {
  out.times.discover = d.seconds;
  out.warnings = d.warnings;
  out.discovery_warnings = out.warnings;
  const Discovery& found = d.found;
  std::vector<const SequenceSource*> share;
  const std::vector<bool> mine =
      options.shard ? shard_share(found.sequences, *options.shard) : std::vector<bool>(found.sequences.size(), true);
  for (std::size_t i = 0; i < found.sequences.size(); ++i)
    if (mine[i]) share.push_back(&found.sequences[i]);
  for (const auto& f : found.failures)
    if (!options.shard || failure_is_mine(f.id, *options.shard)) out.failures.push_back(f);
  out.sequences_found = share.size() + out.failures.size();
  for (const auto& f : out.failures) log.sequence(f.id, "failed", 0.0, f.message);
  return share;
}

/// The output of `s` in `dir` read back when it is up to date (its manifest
/// entry's key matches, its files are there, they are this build's), else
/// nullopt; `rebuilt_why` says why an up-to-date output is built again.
std::optional<SequenceResult> reusable_output(const SequenceSource& s, const fs::path& dir,
                                              const SequenceEntry* old_entry, const SequenceEntry& entry,
                                              const BuildOptions& options, std::string& rebuilt_why) {
  if (options.force || !old_entry || old_entry->key != entry.key) return std::nullopt;
  std::error_code ec;
  for (const std::string& f : old_entry->outputs)
    if (!fs::exists(dir / f, ec)) return std::nullopt;
  try {
    SequenceResult r = read_sequence_result(dir);
    const std::string foreign = foreign_output(r, s, dir, options.config);
    if (foreign.empty()) return r;
    rebuilt_why = foreign + ": the sequence is built again";
  } catch (const InputError& e) {  // a corrupt stats.json of an up-to-date output: built again
    rebuilt_why = std::string(e.what()) + ": the sequence is built again";
  }
  return std::nullopt;
}

/// One sequence of a build into OUT/<id>: skipped when its output is up to
/// date, else built. `entry_out`: its manifest entry, when complete.
SequenceResult build_or_skip(const SequenceSource& s, const BuildOptions& options, const Manifest& previous,
                             const std::string& prefix, SequenceLoop& loop, std::optional<SequenceEntry>& entry_out) {
  const fs::path dir = sequence_output_dir(options.out, s);
  recover_output_dir(dir);
  const auto old = previous.sequences.find(s.id);
  const SequenceEntry* old_entry = old == previous.sequences.end() ? nullptr : &old->second;
  SequenceEntry entry = describe_sequence(s, options.dataset, prefix, old_entry, options.rehash);
  std::string rebuilt_why;
  std::optional<SequenceResult> r = reusable_output(s, dir, old_entry, entry, options, rebuilt_why);
  if (r) {
    r->skipped = true;
    entry.outputs = old_entry->outputs;
    for (std::size_t k = 0; k < s.frames.size(); ++k) loop.frame_done();
  } else {
    const SequenceResult built = build_sequence(s, options.config, dir, [&] { loop.frame_done(); });
    if (built.ok) {
      r = read_sequence_result(dir);  // aggregate what was written: same path as a skipped one
      r->times = built.times;
      entry.outputs = list_outputs(dir);
    } else {
      r = built;
    }
    if (!rebuilt_why.empty()) r->warnings.insert(r->warnings.begin(), rebuilt_why);
  }
  if (r->ok) entry_out = std::move(entry);
  return std::move(*r);
}

/// The share's sequences, in parallel, into out.sequences (in share order),
/// each logged; returns the manifest entries of the complete ones.
std::vector<std::optional<SequenceEntry>> build_share(SequenceLoop& loop, const BuildOptions& options,
                                                      const Manifest& previous, BuildResult& out, RunLog& log) {
  const std::string prefix = manifest_key_prefix(options.config);
  const std::vector<const SequenceSource*>& share = loop.sequences();
  out.sequences.resize(share.size());
  std::vector<std::optional<SequenceEntry>> entries(share.size());
  const auto failed = [&](std::size_t i, const std::string& why) {
    SequenceResult& r = out.sequences[i];
    r = SequenceResult{};
    r.id = share[i]->id;
    r.error = why;
  };
  loop.run(
      [&](std::size_t i) {
        const SequenceSource& s = *share[i];
        const auto t_seq = RunClock::now();
        SequenceResult& r = out.sequences[i];
        try {
          r = build_or_skip(s, options, previous, prefix, loop, entries[i]);
        } catch (const OutputError& e) {
          loop.output_failure().record(s.id, std::current_exception());
          failed(i, e.what());
        } catch (const std::exception& e) {
          failed(i, e.what());
        }
        log.sequence(s.id,
                     !r.ok       ? "failed"
                     : r.skipped ? "skipped"
                                 : "built",
                     seconds_since(t_seq), r.error, r.warnings);
      },
      failed);
  return entries;
}

/// The share's results counted into `out`; the manifest `next` describes each
/// complete sequence's new output, and a failed one's previous output (if
/// any: it is still in place).
void collect_share(BuildResult& out, std::vector<std::optional<SequenceEntry>>& entries, const Manifest& previous,
                   Manifest& next) {
  for (std::size_t i = 0; i < out.sequences.size(); ++i) {
    const SequenceResult& s = out.sequences[i];
    count_sequence(out, s);
    if (s.ok) {
      next.sequences.emplace(s.id, std::move(*entries[i]));
      continue;
    }
    const auto old = previous.sequences.find(s.id);
    if (old != previous.sequences.end()) next.sequences.emplace(old->first, old->second);
  }
}

/// An output error stopped the run: keep what it completed (the manifest
/// describes each sequence's output as it is on disk: new where built, the
/// previous one elsewhere), replace nothing else (the corpus files stay as
/// complete as they were), and throw the error.
void stop_at_output_error(BuildResult& out, Manifest& next, const BuildRun& run, const OutputFailure& failure,
                          RunClock::time_point t_start) {
  close_manifest(next, out.sequences_found, out.failures);
  try {
    write_file_atomic(run.state_dir / "manifest.json", manifest_json(next));
  } catch (const OutputError&) {
    // The previous manifest stays: the sequences built now are built again.
  }
  out.output_error = failure.message();
  out.wall_seconds = seconds_since(t_start);
  run.log->end(out);
  failure.rethrow();
}

}  // namespace

BuildResult run_build(const BuildOptions& options) {
  validate_config(options.config);
  check_paths(options);
  BuildResult out;
  out.started_utc = utc_now();
  out.threads = worker_threads();
  const auto t_start = RunClock::now();
  BuildRun run = start_build(options, out);
  const RunDiscovery found = discover_run(options.dataset, options.out, options.edits_root, options.config.bag);
  SequenceLoop loop(take_share(found, options, out, *run.log), options.progress);

  Manifest next = start_manifest(options.config, out.discovery_warnings);
  if (options.shard) {
    next.shard = std::to_string(options.shard->index) + "/" + std::to_string(options.shard->count);
    next.dataset_hash = dataset_hash(found.found);
  }
  std::vector<std::optional<SequenceEntry>> entries = build_share(loop, options, run.previous, out, *run.log);
  collect_share(out, entries, run.previous, next);
  if (loop.output_failure().failed()) stop_at_output_error(out, next, run, loop.output_failure(), t_start);

  // Outputs of sequences that no longer exist (a shard leaves that to merge).
  if (!options.shard)
    remove_stale_outputs(options.out, run.previous, found.present(), out, *run.log, "no longer in the dataset");
  note_no_sequences(out, found.found, options.dataset);
  close_manifest(next, out.sequences_found, out.failures);
  // gtbuild eval of what was just written, with this build's d_max.
  if (options.reference && !options.shard)
    evaluate_run(out, *options.reference, options.out, options.config.label.max_dist);
  finish_run(out, t_start, options, run.state_dir, &next, run.log.get());
  run.lock->release_cleanly();
  return out;
}

}  // namespace gtbuild

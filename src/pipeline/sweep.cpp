// gtbuild sweep, the run: the points staged, the sequences swept (sweep_work.cpp), one build result per point.
// The grid is sweep_grid.cpp.
#include "gtbuild/pipeline/sweep.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "build_steps.hpp"
#include "gtbuild/config/config_io.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/config/json_checks.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/lock.hpp"
#include "gtbuild/io/safe_paths.hpp"
#include "gtbuild/pipeline/manifest.hpp"
#include "run.hpp"
#include "sequence_writer.hpp"
#include "staging.hpp"
#include "stats_json.hpp"
#include "sweep_work.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

namespace {

using json = nlohmann::ordered_json;

void check_sweep_paths(const SweepOptions& o) {
  check_input_paths(o.out, o.dataset, o.edits_root);
  check_reference_path(o.out, o.reference);
  check_own_dirs(o.out, {"configs/x"}, "--out " + o.out.string());
}

/// The figures of the summary, from what the point's dataset_stats.json in `dir` says.
void read_figures(SweepPointResult& p, const fs::path& dir) {
  const BuildResult& b = p.build;
  p.sequences_failed = static_cast<std::int64_t>(b.failures.size());
  p.seconds = 0.0;
  for (const SequenceResult& s : b.sequences) {
    if (s.ok) ++p.sequences_complete;
    p.seconds += s.times.label + s.times.write;
  }
  const fs::path file = dir / "dataset_stats.json";
  const json j = parse_checked_json<json>(read_text_file(file));
  p.objects_placed = j.at("objects_placed").get<std::int64_t>();
  p.objects_found = j.at("objects_found").get<std::int64_t>();
  p.labelled_share = j.at("labelled_share").get<double>();
  p.disturbed_pixels = j.at("disturbed_pixels").get<std::int64_t>();
  p.cc_removed_pixels = j.at("cc_removed_pixels").get<std::int64_t>();
}

/// The grid's points; with --write labels or stats, each with every output but the labels off.
std::vector<SweepPoint> sweep_points(const SweepOptions& options) {
  std::vector<SweepPoint> points = expand_grid(options.base, options.axes, options.share_cluster_depth);
  if (options.write != SweepWrite::all)
    for (SweepPoint& p : points) {
      for (const char* item : {"Output.Overlay", "Output.Clusters", "Output.Clouds", "Output.Meshes", "Output.Coco",
                               "Output.OcidLayout", "Output.AmodalMasks", "Output.Report"}) {
        set_config_item(p.config, item, "false");
        p.sets.push_back(std::string(item) + "=false");
      }
    }
  return points;
}

/// Where the points are built: fresh point directories (a sweep is not
/// incremental), each built in its staging directory: the previous sweep's
/// points and summary stay as they were until every point is complete (a
/// killed sweep leaves them intact). Every point directory, old and new, is
/// locked for the whole sweep: a build into one is refused (exit 4), and none
/// is being built into now.
struct PointDirs {
  std::vector<std::unique_ptr<WriterLock>> locks;
  std::vector<std::unique_ptr<StagingDir>> staging;
  std::vector<fs::path> dirs;  ///< where each point is built: its staging directory
};

PointDirs stage_points(const fs::path& out, const std::vector<SweepPoint>& points) {
  PointDirs d;
  std::error_code ec;
  for (const SweepPoint& p : points) {
    const fs::path final_dir = out / p.name;
    // The point's name exists (an empty directory for a new point) so that its
    // lock can be held from now on; the swap replaces it.
    if (fs::is_symlink(final_dir, ec)) fs::remove(final_dir, ec);
    fs::create_directories(final_dir, ec);
    if (ec) throw OutputError(final_dir.string(), "cannot create: " + ec.message());
    d.locks.push_back(std::make_unique<WriterLock>(final_dir));
    d.staging.push_back(std::make_unique<StagingDir>(final_dir));
    d.locks.push_back(std::make_unique<WriterLock>(d.staging.back()->dir));
    d.dirs.push_back(d.staging.back()->dir);
  }
  return d;
}

/// What every step of a sweep reads.
struct SweepPlan {
  const SweepOptions& options;
  const std::vector<SweepPoint>& points;
  const WorkGroups& groups;
  const std::vector<fs::path>& dirs;  ///< where each point is built
  bool manifests = true;              ///< each point has its manifest (not with --write stats)
  bool write_labels = true;
  std::vector<std::string> prefixes;  ///< of each point's manifest keys
};

/// The sequences at every point: [sequence][point].
struct SweepBuilt {
  std::vector<std::vector<SequenceResult>> results;
  std::vector<std::vector<std::optional<SequenceEntry>>> entries;
  std::vector<StageTimes> shared;  ///< load + cluster per sequence
};

/// The manifest entry of `s` at every point (empty without manifests); "" or why it cannot be built.
std::string describe_at_points(const SequenceSource& s, const SweepPlan& plan, std::vector<SequenceEntry>& described) {
  try {
    for (const fs::path& d : plan.dirs) sequence_output_dir(d, s);  // its id names a directory of each point
  } catch (const InputError& e) {
    return e.what();
  }
  if (!plan.manifests) return "";
  try {
    described.push_back(describe_sequence(s, plan.options.dataset, plan.prefixes[0], nullptr, false));
    for (std::size_t p = 1; p < plan.points.size(); ++p)  // the hashes of the first: only stat() again
      described.push_back(describe_sequence(s, plan.options.dataset, plan.prefixes[p], &described[0], false));
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

/// One sequence at every point, each complete one aggregated from what was written, as run_build does.
void sweep_one(const SequenceSource& s, const SweepPlan& plan, SequenceLoop& loop, SweepBuilt& built, std::size_t i) {
  const std::size_t n_points = plan.points.size();
  built.entries[i].resize(n_points);
  std::vector<SequenceEntry> described;
  const std::string describe_error = describe_at_points(s, plan, described);
  if (!describe_error.empty()) {
    built.results[i].assign(n_points, start_sequence_result(s));
    for (SequenceResult& r : built.results[i]) r.error = describe_error;
    return;
  }
  built.results[i] = sweep_sequence(s, plan.groups, plan.points, plan.dirs, plan.write_labels, built.shared[i],
                                    loop.output_failure(), [&] { loop.frame_done(); });
  for (std::size_t p = 0; p < n_points; ++p) {
    SequenceResult& r = built.results[i][p];
    if (!r.ok) continue;
    try {
      const fs::path f = plan.dirs[p] / s.id / "stats.json";
      const StageTimes times = r.times;
      r = parse_sequence_stats(read_text_file(f), f.string());
      r.times = times;
      if (plan.manifests) {
        described[p].outputs = list_outputs(plan.dirs[p] / s.id);
        built.entries[i][p] = std::move(described[p]);
      }
    } catch (const std::exception& e) {
      r = start_sequence_result(s);
      r.error = e.what();
    }
  }
}

/// Every sequence at every point, the sequences in parallel. Throws the
/// output error that stopped it (the previous points and summary stay).
SweepBuilt sweep_sequences(const Discovery& found, const SweepPlan& plan) {
  const std::size_t n_seq = found.sequences.size();
  SweepBuilt built;
  built.results.resize(n_seq);
  built.entries.resize(n_seq);
  built.shared.resize(n_seq);
  SequenceLoop loop(all_of(found.sequences), plan.options.progress);
  loop.run([&](std::size_t i) { sweep_one(found.sequences[i], plan, loop, built, i); },
           [&](std::size_t i, const std::string& why) {
             built.results[i].assign(plan.points.size(), start_sequence_result(found.sequences[i]));
             for (SequenceResult& r : built.results[i]) r.error = why;
           });
  loop.output_failure().rethrow();  // the staging directories go
  return built;
}

/// The ranking's figures of point `p`: its labels evaluated within the
/// largest d_max (a point with a smaller one misses the objects beyond it
/// instead of not being asked about them), so that every point is compared on the same objects.
void rank_figures(SweepPointResult& pr, const SweepPlan& plan, std::size_t p, double eval_max_dist) {
  std::optional<EvalResult> common;
  if (plan.points[p].config.label.max_dist == eval_max_dist)
    common = pr.build.quality;
  else  // no evaluation: pr.build.quality_error says why (same reference, same labels)
    common = evaluate_labels(*plan.options.reference, plan.dirs[p], eval_max_dist);
  if (common) {
    pr.mean_iou = common->quality.all.mean_iou();
    pr.missed = common->quality.all.missed;
    pr.reference_objects = common->quality.all.instances;
  }
}

/// Point `p`'s build result and manifest, as run_build assembles them, its
/// corpus files written into its directory, its figures read back.
SweepPointResult point_result(const SweepPlan& plan, std::size_t p, SweepBuilt& built, const RunDiscovery& found,
                              const SweepResult& result, RunClock::time_point t_start) {
  const SweepOptions& options = plan.options;
  const SweepPoint& point = plan.points[p];
  SweepPointResult pr;
  pr.point = point;
  pr.dir = options.out / point.name;
  BuildResult& out = pr.build;
  out.started_utc = result.started_utc;
  out.threads = result.threads;
  out.times.discover = found.seconds;
  out.warnings = found.warnings;
  out.discovery_warnings = found.warnings;
  out.sequences_found = result.sequences_found;
  out.failures = found.found.failures;
  Manifest manifest = start_manifest(point.config, found.warnings);
  for (std::size_t i = 0; i < built.results.size(); ++i) {
    SequenceResult& s = built.results[i][p];
    count_sequence(out, s, true);
    if (s.ok && built.entries[i][p]) manifest.sequences.emplace(s.id, std::move(*built.entries[i][p]));
    out.sequences.push_back(std::move(s));
  }
  note_no_sequences(out, found.found, options.dataset);
  close_manifest(manifest, result.sequences_found, out.failures);

  BuildOptions bo;
  bo.dataset = options.dataset;
  bo.out = plan.dirs[p];
  bo.out_name = pr.dir;
  bo.config = point.config;
  bo.edits_root = options.edits_root;
  bo.reference = options.reference;
  bo.progress = false;
  if (options.reference) evaluate_run(out, *options.reference, plan.dirs[p], point.config.label.max_dist);
  finish_run(out, t_start, bo, plan.dirs[p], plan.manifests ? &manifest : nullptr, nullptr);
  read_figures(pr, plan.dirs[p]);
  if (options.reference) rank_figures(pr, plan, p, result.eval_max_dist);
  std::error_code ec;
  if (options.write == SweepWrite::stats)
    for (const SequenceResult& s : out.sequences) fs::remove_all(plan.dirs[p] / s.id / "labels", ec);
  return pr;
}

/// The ranking of the points and the sentence that says how it was made.
void rank_points(SweepResult& result, const SweepOptions& options) {
  result.ranking = rank_sweep(result.points, options.reference.has_value());
  char eval_depth[32];
  std::snprintf(eval_depth, sizeof eval_depth, "%g", result.eval_max_dist);
  const std::string by_iou =
      "fewer failed sequences, then mean IoU against the reference within d_max = " + std::string(eval_depth) +
      " m for every point (higher first), then fewer missed objects";
  result.ranked_by = options.reference ? by_iou
                                       : "no reference: fewer failed sequences, more complete sequences, then more "
                                         "objects found (a proxy; give --reference to rank by quality)";
}

/// Every point is complete: put them in place. No summary describes the
/// points while they are swapped (a kill now leaves points and no summary,
/// never a summary of other points), then the new one is written.
void commit_sweep(const SweepResult& result, const SweepOptions& options, const std::vector<SweepPoint>& points,
                  PointDirs& dirs) {
  std::error_code ec;
  StagedFiles summary;
  summary.add(options.out / "summary.csv", sweep_summary_csv(result, options));
  summary.add(options.out / "summary.json", sweep_summary_json(result, options));
  summary.add(options.out / "summary.md", sweep_summary_md(result, options));
  summary.add(options.out / "summary.html", sweep_summary_html(result, options));
  for (const char* f : {"summary.csv", "summary.json", "summary.md", "summary.html"}) fs::remove(options.out / f, ec);
  sync_dir(options.out);
  fault_point("sweep-summary-removed", options.out);
  for (std::size_t p = 0; p < points.size(); ++p) {
    write_file_atomic(options.out / "configs" / (points[p].name + ".json"), config_to_json(points[p].config) + "\n");
    dirs.staging[p]->commit(false);  // its sequences, corpus files and report were synced as they were committed
  }
  fault_point("sweep-points-committed", options.out);
  summary.commit();
}

}  // namespace

SweepResult run_sweep(const SweepOptions& options) {
  validate_config(options.base);
  const std::vector<SweepPoint> points = sweep_points(options);
  check_sweep_paths(options);
  SweepResult result;
  result.started_utc = utc_now();
  result.threads = worker_threads();
  const auto t_start = RunClock::now();
  create_out_dir(options.out);
  // The writer lock of OUT, exclusive; then each point directory's (stage_points).
  WriterLock lock(options.out);
  for (const SweepPoint& p : points)
    if (const std::string why = relative_name_problem(p.name); !why.empty())
      throw ConfigError("--grid point " + p.name + ": not a directory name: " + why);
  // What a killed sweep left: temporaries, half-built point directories.
  recover_leftovers({options.out, options.out / "configs"}, false);
  const RunDiscovery found = discover_run(options.dataset, options.out, options.edits_root, options.base.bag);
  result.sequences_found = found.found.sequences.size() + found.found.failures.size();

  PointDirs dirs = stage_points(options.out, points);
  const WorkGroups groups = make_groups(points);
  for (const SweepPoint& p : points) result.eval_max_dist = std::max(result.eval_max_dist, p.config.label.max_dist);
  result.loads = groups.loads.size();
  result.clusterings = groups.clusterings.size();
  std::vector<std::string> prefixes;
  for (const SweepPoint& p : points) prefixes.push_back(manifest_key_prefix(p.config));
  const SweepPlan plan{options,
                       points,
                       groups,
                       dirs.dirs,
                       options.write != SweepWrite::stats,
                       options.write != SweepWrite::stats || options.reference.has_value(),
                       std::move(prefixes)};

  SweepBuilt built = sweep_sequences(found.found, plan);
  for (const StageTimes& t : built.shared) result.shared += t;
  // One build result per point, as run_build assembles it.
  for (std::size_t p = 0; p < points.size(); ++p)
    result.points.push_back(point_result(plan, p, built, found, result, t_start));
  rank_points(result, options);
  result.shared.discover = found.seconds;
  result.wall_seconds = seconds_since(t_start);
  result.finished_utc = utc_now();
  commit_sweep(result, options, points, dirs);
  lock.release_cleanly();
  for (auto& l : dirs.locks) l->release_cleanly();
  return result;
}

}  // namespace gtbuild

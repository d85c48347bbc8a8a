// gtbuild merge OUT: the corpus statistics of a sharded build.
#include <tbb/parallel_for.h>

#include <charconv>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>

#include "gtbuild/config/config_io.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/config/json_checks.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/lock.hpp"
#include "gtbuild/io/safe_paths.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "gtbuild/pipeline/manifest.hpp"
#include "merge.hpp"
#include "run.hpp"
#include "runlog.hpp"
#include "stats_json.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

BuildOptions shard_build_options(const fs::path& stats, const fs::path& out) {
  BuildOptions options;
  options.out = out;
  std::string config;
  try {
    const auto j = parse_checked_json(read_text_file(stats));
    config = j.at("config").dump();
    options.dataset = j.at("run").at("dataset").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(stats.string(), std::string("unreadable shard statistics: ") + e.what());
  }
  apply_config_json(options.config, config, stats.string());
  return options;
}

namespace {

std::string shard_name(int i, int count) { return std::to_string(i) + "-of-" + std::to_string(count); }

/// The writer lock of OUT, exclusive: no shard runs while the merge does.
/// Taken while shards still run, it fails: the shard still running is named (exit 2).
std::unique_ptr<WriterLock> merge_lock(const fs::path& out) {
  std::error_code ec;
  try {
    return std::make_unique<WriterLock>(out);
  } catch (const LockedError&) {
    for (const auto& e : fs::directory_iterator(out / "shards", ec)) {
      const std::string dir = e.path().filename().string();
      const LockState st = probe_lock(out, shard_lock_name(dir));
      std::string what = dir;  // "I-of-N" -> "I of N"
      if (const std::size_t p = what.find("-of-"); p != std::string::npos) what.replace(p, 4, " of ");
      if (st.held)
        throw InputError(e.path().string(),
                         "shard " + what + " is still running (" + st.record + "): merge when every shard has ended");
    }
    throw;
  }
}

/// The shards of OUT: their manifests by index, and their count N.
struct Shards {
  std::map<int, Manifest> manifests;
  int count = -1;
};

/// The I-of-N directories of OUT/shards, all N present, each with its manifest.
Shards find_shards(const fs::path& out) {
  std::error_code ec;
  const std::regex name("([0-9]+)-of-([0-9]+)");
  Shards shards;
  int& count = shards.count;
  for (const auto& e : fs::directory_iterator(out / "shards", ec)) {
    std::smatch m;
    const std::string n = e.path().filename().string();
    if (!e.is_directory() || !std::regex_match(n, m, name)) continue;
    int i = -1, c = -1;
    const std::string si = m[1], sc = m[2];
    if (std::from_chars(si.data(), si.data() + si.size(), i).ec != std::errc() ||
        std::from_chars(sc.data(), sc.data() + sc.size(), c).ec != std::errc() || c < 1 || i >= c)
      throw InputError(e.path().string(), "not a shard I-of-N with 0 <= I < N (remove it)");
    if (count >= 0 && c != count)
      throw InputError(e.path().string(), "shards of different counts (" + std::to_string(c) + " and " +
                                              std::to_string(count) + "): remove the stale ones");
    count = c;
    const fs::path mf = e.path() / "manifest.json";
    if (!fs::exists(mf, ec)) throw InputError(mf.string(), "shard has not finished (no manifest)");
    shards.manifests.emplace(i, load_manifest(mf));
  }
  if (count < 1) throw ConfigError(out.string() + ": no shards to merge");
  for (int i = 0; i < count; ++i)
    if (!shards.manifests.count(i))
      throw InputError((out / "shards" / shard_name(i, count)).string(),
                       "shard " + std::to_string(i) + " of " + std::to_string(count) + " is missing");
  return shards;
}

/// Each shard's last run finished (not running now, not killed on the way),
/// and every shard was built alike, from the same state of the dataset.
void check_shards(const fs::path& out, const Shards& shards) {
  const int count = shards.count;
  for (int i = 0; i < count; ++i) {
    const std::string dir = shard_name(i, count);
    const LockState lock_state = probe_lock(out, ".gtbuild.shard-" + dir + ".lock");
    const std::string what = "shard " + std::to_string(i) + " of " + std::to_string(count);
    if (lock_state.held)
      throw InputError((out / "shards" / dir).string(),
                       what + " is still running (" + lock_state.record + "): merge when every shard has ended");
    if (!lock_state.record.empty())
      throw InputError((out / "shards" / dir).string(), what + " did not finish (" + lock_state.record +
                                                            " was killed or crashed): run that shard again");
  }
  const Manifest& first = shards.manifests.begin()->second;
  for (const auto& [i, m] : shards.manifests) {
    const std::string dir = (out / "shards" / shard_name(i, count)).string();
    if (m.program != first.program || m.config_hash != first.config_hash)
      throw InputError(dir, "shard built by another program or configuration than shard 0");
    // Each sequence in exactly one shard only if all divided the same dataset.
    if (m.dataset_hash != first.dataset_hash)
      throw InputError(dir, "shard " + std::to_string(i) + " of " + std::to_string(count) +
                                " divided another state of the dataset than shard 0 (sequences added, removed or "
                                "changed in length between the shards' runs, or a shard that did not run this "
                                "time): run every shard again");
  }
}

/// The manifest of the whole build: every shard's sequences and failures.
Manifest merged_manifest(const Shards& shards) {
  const Manifest& first = shards.manifests.begin()->second;
  Manifest merged;
  merged.program = first.program;
  merged.config_hash = first.config_hash;
  merged.warnings = first.warnings;
  for (const auto& [i, m] : shards.manifests) {
    merged.found += m.found;
    for (const auto& [id, e] : m.sequences) merged.sequences.emplace(id, e);
    for (const auto& f : m.failures) merged.failures.push_back(f);
  }
  sort_by_id(merged.failures);
  return merged;
}

/// This night's work is the shards' work: their counts and stage times, summed into `r`.
void add_shard_work(BuildResult& r, const fs::path& out, int count) {
  for (int i = 0; i < count; ++i) {
    const fs::path stats = out / "shards" / shard_name(i, count) / "dataset_stats.json";
    try {
      const auto run = parse_checked_json(read_text_file(stats)).at("run");
      r.built += run.at("sequences").at("built").get<std::size_t>();
      r.skipped += run.at("sequences").at("skipped").get<std::size_t>();
      const auto& t = run.at("time_per_stage_seconds");
      r.times += StageTimes{t.at("discover").get<double>(), t.at("load").get<double>(), t.at("cluster").get<double>(),
                            t.at("label").get<double>(), t.at("write").get<double>()};
    } catch (const nlohmann::json::exception& e) {
      throw InputError(stats.string(), std::string("unreadable shard statistics: ") + e.what());
    }
  }
}

/// The complete sequences of the merged build in id order, read back from their stats.json.
std::vector<SequenceResult> read_sequences(const fs::path& out, const Manifest& merged) {
  std::set<std::string> failed;
  for (const auto& f : merged.failures) failed.insert(f.id);
  std::vector<std::string> ids;
  for (const auto& [id, e] : merged.sequences)
    if (!failed.count(id)) ids.push_back(id);
  std::vector<SequenceResult> sequences(ids.size());
  tbb::parallel_for(std::size_t{0}, ids.size(), [&](std::size_t i) {
    const fs::path f = out / ids[i] / "stats.json";
    sequences[i] = parse_sequence_stats(read_text_file(f), f.string());
  });
  return sequences;
}

/// What one build would say of its sequences: those found, the failures,
/// discovery warnings then each sequence's warnings; each sequence logged.
void count_merged(BuildResult& r, const Manifest& merged, RunLog& log) {
  r.sequences_found = merged.found;
  r.failures = merged.failures;
  r.warnings = merged.warnings;
  r.discovery_warnings = merged.warnings;
  for (const auto& s : r.sequences)
    for (const auto& w : s.warnings) r.warnings.push_back(s.id + ": " + w);
  for (const auto& s : r.sequences) log.sequence(s.id, "merged", 0.0, "");
  for (const auto& f : r.failures) log.sequence(f.id, "failed", 0.0, f.message);
  r.failed = r.failures.size();
}

}  // namespace

BuildResult run_merge(const fs::path& out, bool progress) {
  (void)progress;
  const auto t_start = RunClock::now();
  std::error_code ec;
  if (!fs::is_directory(out / "shards", ec))
    throw ConfigError(out.string() + ": no shards to merge (expected " + (out / "shards").string() + "/I-of-N)");
  const std::unique_ptr<WriterLock> lock = merge_lock(out);
  check_own_dirs(out, {"logs/x", "shards/x/x"}, out.string());
  RunLog log(out / "logs", "merge");
  const Shards shards = find_shards(out);
  check_shards(out, shards);
  // The options of the shards' build (configuration, dataset) from shard 0's statistics.
  const BuildOptions options =
      shard_build_options(out / "shards" / shard_name(0, shards.count) / "dataset_stats.json", out);
  // Validated like any input before anything is removed (ids, output names).
  const Manifest previous = load_manifest(out / "manifest.json");
  const LeftoverReport leftovers = recover_leftovers({out}, true);

  BuildResult r;
  r.started_utc = utc_now();
  const Manifest merged = merged_manifest(shards);
  // Aggregate exactly what one build would: complete sequences in id order,
  // failures, discovery warnings then each sequence's warnings.
  r.sequences = read_sequences(out, merged);
  add_shard_work(r, out, shards.count);
  count_merged(r, merged, log);
  // Outputs of sequences that no shard has any more.
  std::set<std::string> present;
  for (const auto& [id, e] : merged.sequences) present.insert(id);
  for (const auto& f : merged.failures) present.insert(f.id);
  remove_stale_outputs(out, previous, present, r, log, "no shard has it");
  r.run_notes.push_back("merged " + std::to_string(shards.count) + " shards");
  note_leftovers(r.run_notes, leftovers);
  finish_run(r, t_start, options, out, &merged, &log);
  lock->release_cleanly();
  return r;
}

}  // namespace gtbuild

// gtbuild merge OUT: the corpus statistics of a sharded build.
#include <tbb/parallel_for.h>

#include <charconv>
#include <chrono>
#include <ctime>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>

#include "gtbuild/build.hpp"
#include "gtbuild/config_io.hpp"
#include "gtbuild/errors.hpp"
#include "gtbuild/files.hpp"
#include "gtbuild/json_checks.hpp"
#include "gtbuild/lock.hpp"
#include "gtbuild/manifest.hpp"
#include "gtbuild/safe_paths.hpp"
#include "pipeline_internal.hpp"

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

BuildResult run_merge(const fs::path& out, bool progress) {
  (void)progress;
  const auto t_start = std::chrono::steady_clock::now();
  std::error_code ec;
  if (!fs::is_directory(out / "shards", ec))
    throw ConfigError(out.string() + ": no shards to merge (expected " + (out / "shards").string() + "/I-of-N)");
  // The writer lock, exclusive: no shard runs while the merge does. Taken
  // while shards still run, it fails: the shard still running is named (exit 2).
  std::unique_ptr<WriterLock> lock;
  try {
    lock = std::make_unique<WriterLock>(out);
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
  for (const std::string sub : {"logs/x", "shards/x/x"}) {
    try {
      path_below(out, sub);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(out.string() + ": " + e.what());
    }
  }
  RunLog log(out / "logs", "merge");

  // The shards: I-of-N directories, all N present, built alike.
  const std::regex name("([0-9]+)-of-([0-9]+)");
  std::map<int, Manifest> shards;
  int count = -1;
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
    shards.emplace(i, load_manifest(mf));
  }
  if (count < 1) throw ConfigError(out.string() + ": no shards to merge");
  for (int i = 0; i < count; ++i)
    if (!shards.count(i))
      throw InputError((out / "shards" / (std::to_string(i) + "-of-" + std::to_string(count))).string(),
                       "shard " + std::to_string(i) + " of " + std::to_string(count) + " is missing");
  // Each shard's last run must have finished: not running now, not killed on the way.
  for (int i = 0; i < count; ++i) {
    const std::string dir = (std::to_string(i) + "-of-" + std::to_string(count));
    const LockState lock_state = probe_lock(out, ".gtbuild.shard-" + dir + ".lock");
    const std::string what = "shard " + std::to_string(i) + " of " + std::to_string(count);
    if (lock_state.held)
      throw InputError((out / "shards" / dir).string(),
                       what + " is still running (" + lock_state.record + "): merge when every shard has ended");
    if (!lock_state.record.empty())
      throw InputError((out / "shards" / dir).string(), what + " did not finish (" + lock_state.record +
                                                            " was killed or crashed): run that shard again");
  }
  const Manifest& first = shards.begin()->second;
  for (const auto& [i, m] : shards) {
    const std::string dir = (out / "shards" / (std::to_string(i) + "-of-" + std::to_string(count))).string();
    if (m.program != first.program || m.config_hash != first.config_hash)
      throw InputError(dir, "shard built by another program or configuration than shard 0");
    // Each sequence in exactly one shard only if all divided the same dataset.
    if (m.dataset_hash != first.dataset_hash)
      throw InputError(dir, "shard " + std::to_string(i) + " of " + std::to_string(count) +
                                " divided another state of the dataset than shard 0 (sequences added, removed or "
                                "changed in length between the shards' runs, or a shard that did not run this "
                                "time): run every shard again");
  }

  // The options of the shards' build (configuration, dataset) from shard 0's statistics.
  BuildOptions options =
      shard_build_options(out / "shards" / ("0-of-" + std::to_string(count)) / "dataset_stats.json", out);

  // Validated like any input before anything is removed (ids, output names).
  const Manifest previous = load_manifest(out / "manifest.json");
  const LeftoverReport leftovers = recover_leftovers({out}, true);

  BuildResult r;
  {
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    r.started_utc = buf;
  }
  Manifest merged;
  merged.program = first.program;
  merged.config_hash = first.config_hash;
  merged.warnings = first.warnings;
  for (const auto& [i, m] : shards) {
    merged.found += m.found;
    for (const auto& [id, e] : m.sequences) merged.sequences.emplace(id, e);
    for (const auto& f : m.failures) merged.failures.push_back(f);
  }
  std::sort(merged.failures.begin(), merged.failures.end(), [](const auto& a, const auto& b) { return a.id < b.id; });

  // Aggregate exactly what one build would: complete sequences in id order,
  // failures, discovery warnings then each sequence's warnings.
  std::set<std::string> failed;
  for (const auto& f : merged.failures) failed.insert(f.id);
  std::vector<std::string> ids;
  for (const auto& [id, e] : merged.sequences)
    if (!failed.count(id)) ids.push_back(id);
  r.sequences.resize(ids.size());
  tbb::parallel_for(std::size_t{0}, ids.size(), [&](std::size_t i) {
    const fs::path f = out / ids[i] / "stats.json";
    r.sequences[i] = parse_sequence_stats(read_text_file(f), f.string());
  });
  // This night's work is the shards' work: their counts and stage times, summed.
  for (int i = 0; i < count; ++i) {
    const fs::path stats = out / "shards" / (std::to_string(i) + "-of-" + std::to_string(count)) / "dataset_stats.json";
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
  r.sequences_found = merged.found;
  r.failures = merged.failures;
  r.warnings = merged.warnings;
  r.discovery_warnings = merged.warnings;
  for (const auto& s : r.sequences)
    for (const auto& w : s.warnings) r.warnings.push_back(s.id + ": " + w);
  for (const auto& s : r.sequences) log.sequence(s.id, "merged", 0.0, "");
  for (const auto& f : r.failures) log.sequence(f.id, "failed", 0.0, f.message);
  r.failed = r.failures.size();

  // Outputs of sequences that no shard has any more.
  std::set<std::string> present;
  for (const auto& [id, e] : merged.sequences) present.insert(id);
  for (const auto& f : merged.failures) present.insert(f.id);
  for (const auto& [id, e] : previous.sequences) {
    if (present.count(id)) continue;
    if (!remove_stale_output(out, id, e, present)) continue;
    ++r.removed;
    log.sequence(id, "removed", 0.0, "no shard has it");
  }
  r.run_notes.push_back("merged " + std::to_string(count) + " shards");
  if (!leftovers.removed.empty() || !leftovers.restored.empty())
    r.run_notes.push_back("leftovers of a killed run: " + std::to_string(leftovers.removed.size()) + " removed, " +
                          std::to_string(leftovers.restored.size()) + " previous outputs put back");
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  write_file_atomic(out / "manifest.json", manifest_json(merged));
  write_corpus_outputs(r, options, out);
  log.end(r);
  lock->release_cleanly();
  return r;
}

}  // namespace gtbuild

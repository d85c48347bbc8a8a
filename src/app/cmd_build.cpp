// gtbuild build DATASET --out OUT [--config FILE] [--set ITEM=VALUE]... [--edits DIR]
//               [--force] [--rehash] [--shard I/N|auto] [--reference REFDIR] [--layout gtbuild|ocid]
// gtbuild merge OUT
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "cli_common.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/pipeline/build.hpp"

namespace gtbuild::cli {

namespace {
struct BuildArgs {
  std::string dataset, out, edits, shard, reference, layout = "gtbuild";
  bool force = false, rehash = false;
  ConfigArgs config;
};

void report(const BuildResult& r, const GlobalArgs& global, const std::string& out, const char* what) {
  std::size_t complete = 0, images = 0;
  for (const auto& s : r.sequences)
    if (s.ok) {
      ++complete;
      images += s.frames.empty() ? 0 : s.frames.size() - 1;
    }
  if (!global.quiet)
    for (const auto& w : r.warnings) std::fprintf(stderr, "gtbuild: warning: %s\n", w.c_str());
  for (const auto& f : r.failures) std::fprintf(stderr, "gtbuild: error: %s: %s\n", f.id.c_str(), f.message.c_str());
  if (!global.quiet || !r.failures.empty())
    std::fprintf(stderr,
                 "gtbuild: %s: %zu of %zu sequences complete (%zu images with objects): %zu built, %zu skipped "
                 "(up to date), %zu removed, %zu failed, %.1f s; output in %s\n",
                 what, complete, r.sequences_found, images, r.built, r.skipped, r.removed, r.failures.size(),
                 r.wall_seconds, out.c_str());
}
}  // namespace

std::optional<Shard> parse_shard(const std::string& text) {
  if (text.empty()) return std::nullopt;
  // Every number fits an int before it is used: a wrapping cast would silently
  // pick another shard (4294967297/4294967298 is not 1/2).
  auto number = [&](const char* s, const char* what) -> long {
    char* end = nullptr;
    errno = 0;
    const long v = s ? std::strtol(s, &end, 10) : -1;
    if (!s || *s == '\0' || *end != '\0' || (errno != 0 && errno != ERANGE))
      throw ConfigError(std::string("--shard ") + text + ": " + what + " is not a number (" + (s ? s : "unset") + ")");
    if (errno == ERANGE || v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
      throw ConfigError(std::string("--shard ") + text + ": " + what + " is out of range (" + s + ")");
    return v;
  };
  long index = 0, count = 1;
  if (text == "auto") {
    // Kubernetes Indexed Job: JOB_COMPLETION_INDEX (0-based) + the count in GTBUILD_SHARDS.
    // Slurm job array: SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN of SLURM_ARRAY_TASK_COUNT.
    if (const char* k8s = std::getenv("JOB_COMPLETION_INDEX")) {
      index = number(k8s, "JOB_COMPLETION_INDEX");
      count = number(std::getenv("GTBUILD_SHARDS"), "GTBUILD_SHARDS");
    } else if (const char* id = std::getenv("SLURM_ARRAY_TASK_ID")) {
      const char* min = std::getenv("SLURM_ARRAY_TASK_MIN");
      index = number(id, "SLURM_ARRAY_TASK_ID") - (min ? number(min, "SLURM_ARRAY_TASK_MIN") : 0);  // ints: no overflow
      count = number(std::getenv("SLURM_ARRAY_TASK_COUNT"), "SLURM_ARRAY_TASK_COUNT");
    } else {
      throw ConfigError("--shard auto: neither JOB_COMPLETION_INDEX (Kubernetes) nor SLURM_ARRAY_TASK_ID (Slurm) is set");
    }
  } else {
    const auto slash = text.find('/');
    if (slash == std::string::npos) throw ConfigError("--shard " + text + ": expected I/N (0 <= I < N) or auto");
    index = number(text.substr(0, slash).c_str(), "I");
    count = number(text.substr(slash + 1).c_str(), "N");
  }
  if (count < 1 || index < 0 || index >= count)
    throw ConfigError("--shard " + text + ": shard " + std::to_string(index) + " of " + std::to_string(count) +
                      " (need 0 <= I < N)");
  Shard s;
  s.index = static_cast<int>(index);
  s.count = static_cast<int>(count);
  return s;
}

Command add_build_command(CLI::App& app, GlobalArgs& global) {
  auto args = std::make_shared<BuildArgs>();
  CLI::App* cmd = app.add_subcommand("build", "label every sequence of a dataset (incremental: skips what is up to date)");
  cmd->add_option("DATASET", args->dataset, "dataset directory (sequences are directories with depth/)")->required();
  cmd->add_option("--out", args->out, "output directory")->required();
  args->config.add_to(cmd);
  cmd->add_option("--edits", args->edits, "directory tree of edit files (instead of <sequence>/edits.json)");
  cmd->add_flag("--force", args->force, "rebuild every sequence, also those whose output is up to date");
  cmd->add_flag("--rehash", args->rehash, "hash every input file again (do not trust unchanged size and mtime)");
  cmd->add_option("--shard", args->shard,
                  "build shard I of N (I/N, 0-based), or 'auto' from JOB_COMPLETION_INDEX + GTBUILD_SHARDS "
                  "(Kubernetes) or SLURM_ARRAY_TASK_ID/COUNT (Slurm); then run 'gtbuild merge OUT'");
  cmd->add_option("--reference", args->reference,
                  "reference labels (as for gtbuild eval): evaluate the build, figures in dataset_stats.json and "
                  "the report");
  cmd->add_option("--layout", args->layout,
                  "ocid: also write each sequence as the OCID dataset does (rgb/ depth/ label/ pcd/), the same as "
                  "--set Output.OcidLayout=true")
      ->check(CLI::IsMember({"gtbuild", "ocid"}));
  return {cmd, [args, &global]() -> int {
            BuildOptions o;
            o.dataset = args->dataset;
            o.out = args->out;
            o.config = args->config.load();
            if (args->layout == "ocid") o.config.output.ocid_layout = true;
            if (!args->edits.empty()) o.edits_root = args->edits;
            if (!args->reference.empty()) o.reference = args->reference;
            o.progress = !global.quiet;
            o.force = args->force;
            o.rehash = args->rehash;
            o.shard = parse_shard(args->shard);
            const BuildResult r = run_build(o);
            const std::string what =
                o.shard ? "shard " + std::to_string(o.shard->index) + "/" + std::to_string(o.shard->count) : "build";
            report(r, global, args->out, what.c_str());
            if (r.quality && (!global.quiet || !r.failures.empty())) {
              const auto miou = r.quality->quality.all.mean_iou();
              std::fprintf(stderr, "gtbuild: against %s: mean IoU %s over %lld objects, %lld missed\n",
                           args->reference.c_str(), miou ? std::to_string(*miou).c_str() : "n/a",
                           static_cast<long long>(r.quality->quality.all.instances),
                           static_cast<long long>(r.quality->quality.all.missed));
            }
            return r.exit_code();
          }};
}

Command add_merge_command(CLI::App& app, GlobalArgs& global) {
  auto out = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("merge", "combine the shards of OUT into the corpus statistics");
  cmd->add_option("OUT", *out, "output directory the shards were built into")->required();
  return {cmd, [out, &global]() -> int {
            const BuildResult r = run_merge(*out, !global.quiet);
            report(r, global, *out, "merge");
            return r.exit_code();
          }};
}

}  // namespace gtbuild::cli

// gtbuild sweep DATASET --out OUT --grid ITEM=V1,V2,... [--grid ...] [--reference REF]
//               [--write all|labels|stats] [--config FILE] [--set ITEM=VALUE]... [--edits DIR]
//               [--separate-dmax-clustering]
#include <cstdio>

#include "cli_common.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/pipeline/sweep.hpp"

namespace gtbuild::cli {

namespace {
struct SweepArgs {
  std::string dataset, out, edits, reference, write = "all";
  std::vector<std::string> grid;
  bool separate_dmax = false;
  ConfigArgs config;
};
}  // namespace

Command add_sweep_command(CLI::App& app, GlobalArgs& global) {
  auto args = std::make_shared<SweepArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "build the dataset at every point of a parameter grid (shared decoding and clustering), ranked");
  cmd->add_option("DATASET", args->dataset, "dataset directory (sequences are directories with depth/)")->required();
  cmd->add_option("--out", args->out, "output directory: one directory per point, summary.{csv,json,md,html}")
      ->required();
  cmd->add_option("--grid", args->grid,
                  "an axis: ITEM=V1,V2,... (any configuration item; repeatable: the cartesian product is built)")
      ->required()
      ->allow_extra_args(false);
  args->config.add_to(cmd);
  cmd->add_option("--reference", args->reference,
                  "reference labels (as for gtbuild eval): evaluate every point, rank by mean IoU");
  cmd->add_option("--write", args->write,
                  "what each point writes: all (the full output of a build, default), labels (labels and "
                  "statistics), stats (statistics only)");
  cmd->add_option("--edits", args->edits, "directory tree of edit files (instead of <sequence>/edits.json)");
  cmd->add_flag("--separate-dmax-clustering", args->separate_dmax,
                "with a GT.MaxDist axis: cluster each point only up to its own d_max (Cluster.MaxDepth stays 0, as "
                "in a plain build) instead of once up to the largest d_max");
  return {
      cmd, [args, &global]() -> int {
        SweepOptions o;
        o.dataset = args->dataset;
        o.out = args->out;
        o.base = args->config.load();
        for (const std::string& g : args->grid) o.axes.push_back(parse_grid_axis(g));
        if (!args->edits.empty()) o.edits_root = args->edits;
        if (!args->reference.empty()) o.reference = args->reference;
        o.write = parse_sweep_write(args->write);
        o.share_cluster_depth = !args->separate_dmax;
        o.progress = !global.quiet;
        const SweepResult r = run_sweep(o);
        for (const SweepPointResult& p : r.points) {
          if (!global.quiet)
            for (const auto& w : p.build.warnings)
              std::fprintf(stderr, "gtbuild: warning: %s: %s\n", p.point.name.c_str(), w.c_str());
          for (const auto& f : p.build.failures)
            std::fprintf(stderr, "gtbuild: error: %s: %s: %s\n", p.point.name.c_str(), f.id.c_str(), f.message.c_str());
        }
        if (!global.quiet || r.exit_code() != 0) {
          std::fprintf(stderr,
                       "gtbuild: sweep: %zu points, %zu sequences, %zu decode(s) and %zu clustering(s) per "
                       "frame, %.1f s; summary in %s/summary.md\n",
                       r.points.size(), r.sequences_found, r.loads, r.clusterings, r.wall_seconds, args->out.c_str());
          if (!r.ranking.empty()) {
            const SweepPointResult& b = r.points[r.ranking.front()];
            if (o.reference)
              std::fprintf(stderr, "gtbuild: best point: %s (mean IoU %s, %lld missed)\n", b.point.name.c_str(),
                           b.mean_iou ? std::to_string(*b.mean_iou).c_str() : "n/a",
                           static_cast<long long>(b.missed.value_or(0)));
            else
              std::fprintf(stderr, "gtbuild: best point: %s (%lld of %lld objects found; no reference)\n",
                           b.point.name.c_str(), static_cast<long long>(b.objects_found),
                           static_cast<long long>(b.objects_placed));
          }
        }
        return r.exit_code();
      }};
}

}  // namespace gtbuild::cli

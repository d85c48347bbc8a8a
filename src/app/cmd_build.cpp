// gtbuild build DATASET --out OUT [--config FILE] [--set ITEM=VALUE]... [--edits DIR] [--reference REFDIR]
#include <cstdio>

#include "cli_common.hpp"
#include "gtbuild/build.hpp"

namespace gtbuild::cli {

namespace {
struct BuildArgs {
  std::string dataset, out, edits, reference;
  ConfigArgs config;
};
}  // namespace

Command add_build_command(CLI::App& app, GlobalArgs& global) {
  auto args = std::make_shared<BuildArgs>();
  CLI::App* cmd = app.add_subcommand("build", "label every sequence of a dataset");
  cmd->add_option("DATASET", args->dataset, "dataset directory (sequences are directories with depth/)")->required();
  cmd->add_option("--out", args->out, "output directory")->required();
  args->config.add_to(cmd);
  cmd->add_option("--edits", args->edits, "directory tree of edit files (instead of <sequence>/edits.json)");
  cmd->add_option("--reference", args->reference,
                  "reference labels (as for gtbuild eval): evaluate the build, figures in dataset_stats.json and "
                  "the report");
  return {cmd, [args, &global]() -> int {
            BuildOptions o;
            o.dataset = args->dataset;
            o.out = args->out;
            o.config = args->config.load();
            if (!args->edits.empty()) o.edits_root = args->edits;
            if (!args->reference.empty()) o.reference = args->reference;
            o.progress = !global.quiet;
            const BuildResult r = run_build(o);
            std::size_t built = 0, images = 0;
            for (const auto& s : r.sequences)
              if (s.ok) {
                ++built;
                images += s.frames.empty() ? 0 : s.frames.size() - 1;
              }
            for (const auto& w : r.warnings) std::fprintf(stderr, "gtbuild: warning: %s\n", w.c_str());
            for (const auto& f : r.failures)
              std::fprintf(stderr, "gtbuild: error: %s: %s\n", f.id.c_str(), f.message.c_str());
            if (!global.quiet || !r.failures.empty())
              std::fprintf(stderr,
                           "gtbuild: %zu of %zu sequences built (%zu images with objects), %zu failed, %.1f s; "
                           "output in %s\n",
                           built, r.sequences_found, images, r.failures.size(), r.wall_seconds, args->out.c_str());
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

}  // namespace gtbuild::cli

// gtbuild build DATASET --out OUT [--config FILE] [--set ITEM=VALUE]... [--edits DIR]
#include <cstdio>

#include "cli_common.hpp"
#include "gtbuild/build.hpp"

namespace gtbuild::cli {

namespace {
struct BuildArgs {
  std::string dataset, out, edits;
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
  return {cmd, [args, &global]() -> int {
            BuildOptions o;
            o.dataset = args->dataset;
            o.out = args->out;
            o.config = args->config.load();
            if (!args->edits.empty()) o.edits_root = args->edits;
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
            return r.exit_code();
          }};
}

}  // namespace gtbuild::cli

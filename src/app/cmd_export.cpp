// gtbuild export DATASET --out OUT --to DIR [--all] [--sequence ID]... [--frame ID/STEM]...
// A task for an annotation tool (CVAT, "COCO 1.0"): by default the frames of
// the review queue (OUT/review.json). docs/review.md, "Correcting".
#include <cstdio>

#include "cli_common.hpp"
#include "gtbuild/pipeline/corrections.hpp"

namespace gtbuild::cli {

namespace {
struct ExportArgs {
  std::string dataset, out, to;
  bool all = false;
  std::vector<std::string> sequences, frames;
};
}  // namespace

Command add_export_command(CLI::App& app, GlobalArgs& global) {
  auto args = std::make_shared<ExportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "export",
      "write the frames to check (the review queue, or those chosen) as a task for CVAT (COCO 1.0, RLE masks)");
  cmd->add_option("DATASET", args->dataset, "the dataset the build was made from")->required();
  cmd->add_option("--out", args->out, "the build's output directory")->required();
  cmd->add_option("--to", args->to, "the task directory to write (must not exist)")->required();
  cmd->add_flag("--all", args->all, "every frame of every built sequence (default: the review queue)");
  cmd->add_option("--sequence", args->sequences, "every frame of this sequence (repeatable)")->allow_extra_args(false);
  cmd->add_option("--frame", args->frames, "this frame, <sequence id>/<stem> (repeatable)")->allow_extra_args(false);
  return {cmd, [args, &global]() -> int {
            ExportOptions o;
            o.dataset = args->dataset;
            o.out = args->out;
            o.to = args->to;
            o.all = args->all;
            o.sequences = args->sequences;
            o.frames = args->frames;
            const ExportResult r = export_task(o);
            if (!global.quiet) {
              for (const std::string& w : r.warnings) std::fprintf(stderr, "gtbuild: warning: %s\n", w.c_str());
              std::fprintf(stderr,
                           "gtbuild: export: %zu frames of %zu sequences, %zu object masks, in %s (CVAT: create a task "
                           "with %s/cvat_labels.json and the images of %s/images, then upload %s/annotations/"
                           "instances_default.json as COCO 1.0)\n",
                           r.images, r.sequences, r.annotations, args->to.c_str(), args->to.c_str(), args->to.c_str(),
                           args->to.c_str());
            }
            return kExitOk;
          }};
}

}  // namespace gtbuild::cli

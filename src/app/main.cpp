// gtbuild command line: subcommands parse arguments into config structs and
// call the pipeline. No labelling logic lives here.
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <opencv2/core.hpp>

#include <cstdio>

#include "cli_common.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/lock.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "gtbuild/pipeline/process.hpp"

using namespace gtbuild;
using namespace gtbuild::cli;

namespace {
void print_version() {
  const Provenance p = provenance();
  std::printf("gtbuild %s\ncommit %s\nbuilt with PCL %s, OpenCV %s, TBB %s\n", p.version.c_str(), p.git_commit.c_str(),
              p.pcl.c_str(), p.opencv.c_str(), p.tbb.c_str());
}
}  // namespace

int main(int argc, char** argv) {
  tune_allocator_for_images();
  CLI::App app{"gtbuild: ground-truth labels for RGB-D segmentation from recorded acquisition sequences"};
  app.require_subcommand(0, 1);
  GlobalArgs global;
  bool version = false;
  app.add_flag("--version", version, "print version, git commit and library versions");
  app.add_option("--threads", global.threads, "worker threads (default: all cores)")
      ->check(CLI::Range(0, 4096, "0 (all cores) to 4096"));
  app.add_flag("--quiet,-q", global.quiet, "no progress line or summary on stderr");
  app.fallthrough();  // global options may also follow the subcommand

  std::vector<Command> commands;
  commands.push_back(add_build_command(app, global));
  commands.push_back(add_merge_command(app, global));
  commands.push_back(add_config_command(app, global));
  commands.push_back(add_eval_command(app, global));
  commands.push_back(add_edits_command(app, global));
  commands.push_back(add_export_command(app, global));
  commands.push_back(add_synth_command(app, global));
  commands.push_back(add_sweep_command(app, global));

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }
  if (version) {
    print_version();
    return kExitOk;
  }

  // The one place that decides the parallelism of the process. OpenCV's own
  // threads are off so that TBB alone schedules the work.
  const int threads = global.threads > 0 ? global.threads : tbb::info::default_concurrency();
  tbb::global_control parallelism(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  cv::setNumThreads(0);

  try {
    for (const Command& c : commands)
      if (c.app->parsed()) return c.run();
    std::fprintf(stderr, "%s", app.help().c_str());
    return kExitUsage;
  } catch (const LockedError& e) {
    std::fprintf(stderr, "gtbuild: error: %s\n", e.what());
    return kExitLocked;
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "gtbuild: error: %s\n", e.what());
    return kExitUsage;
  } catch (const InputError& e) {
    std::fprintf(stderr, "gtbuild: error: %s\n", e.what());
    return kExitUsage;
  } catch (const OutputError& e) {
    // The machine, not the input (disk full, I/O error): nothing complete was replaced.
    std::fprintf(stderr,
                 "gtbuild: error: %s (the run stopped; what was complete before is kept: fix the cause and run "
                 "again)\n",
                 e.what());
    return kExitIo;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gtbuild: internal error: %s\n", e.what());
    return kExitInternal;
  }
}

// Shared pieces of the subcommands: each subcommand lives in its own
// cmd_<name>.cpp and registers itself in main.cpp.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

#include "gtbuild/core/config.hpp"
#include "gtbuild/pipeline/build.hpp"

namespace gtbuild::cli {

constexpr int kExitOk = 0;        ///< everything done
constexpr int kExitFailures = 1;  ///< some sequences (or items) failed; the rest was done
constexpr int kExitUsage = 2;     ///< bad command line, configuration or input path: nothing done
constexpr int kExitInternal = 3;  ///< a bug: please report
constexpr int kExitIo = 3;        ///< the machine: an output could not be written (disk full, I/O error)
constexpr int kExitLocked = 4;    ///< another gtbuild is building into the same output directory

/// A registered subcommand: its CLI11 app and what runs when it was chosen.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

/// --config FILE and --set ITEM=VALUE, shared by every subcommand that builds.
struct ConfigArgs {
  std::string file;
  std::vector<std::string> sets;
  void add_to(CLI::App* app);
  /// Defaults <- file <- --set, validated. Throws ConfigError.
  Config load() const;
};

/// Global options (before the subcommand).
struct GlobalArgs {
  int threads = 0;     ///< 0 = all cores
  bool quiet = false;
};

Command add_build_command(CLI::App& app, GlobalArgs& global);
Command add_merge_command(CLI::App& app, GlobalArgs& global);
/// --shard I/N or auto (environment of a Kubernetes Indexed Job or a Slurm array).
std::optional<Shard> parse_shard(const std::string& text);
Command add_config_command(CLI::App& app, GlobalArgs& global);
Command add_eval_command(CLI::App& app, GlobalArgs& global);
Command add_edits_command(CLI::App& app, GlobalArgs& global);
Command add_export_command(CLI::App& app, GlobalArgs& global);
Command add_synth_command(CLI::App& app, GlobalArgs& global);
Command add_sweep_command(CLI::App& app, GlobalArgs& global);

}  // namespace gtbuild::cli

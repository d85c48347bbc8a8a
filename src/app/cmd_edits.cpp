// gtbuild edits check DATASET [--edits DIR]: validate every edit file against
// the recordings without building (for a pre-commit hook of the data repository).
#include <cstdio>
#include <filesystem>

#include "cli_common.hpp"
#include "gtbuild/dataset.hpp"
#include "gtbuild/edits_io.hpp"
#include "gtbuild/errors.hpp"

namespace gtbuild::cli {

namespace {

struct EditsArgs {
  std::string dataset, edits;
};

int run_check(const EditsArgs& args, const GlobalArgs& global) {
  DiscoveryOptions options;
  if (!args.edits.empty()) {
    std::error_code ec;
    if (!std::filesystem::is_directory(args.edits, ec))
      throw ConfigError("--edits " + args.edits + ": not a directory");
    options.edits_root = args.edits;
  }
  const Discovery found = discover_dataset(args.dataset, options);
  std::size_t files = 0, edits = 0, problems = 0, bad_files = 0;
  auto report = [&](const std::string& message) {
    std::fprintf(stderr, "gtbuild: error: %s\n", message.c_str());
    ++problems;
  };
  for (const SequenceFailure& f : found.failures)
    report(f.id + ": sequence unreadable, its edits cannot be checked: " + f.message);
  for (const SequenceSource& s : found.sequences) {
    if (!s.edits) continue;
    ++files;
    EditFile parsed;
    const std::vector<EditProblem> found_problems = check_sequence_edits(s, &parsed);
    edits += parsed.edits.size();
    if (!found_problems.empty()) ++bad_files;
    for (const EditProblem& p : found_problems) report(p.message());
    if (found_problems.empty() && !global.quiet)
      std::printf("ok      %s: %zu edits (sequence %s)\n", s.edits->string().c_str(), parsed.edits.size(),
                  s.id.c_str());
  }
  if (options.edits_root)
    for (const auto& f : orphan_edit_files(*options.edits_root, found.sequences)) {
      report(f.string() + ": edit file of no sequence in " + args.dataset + " (renamed or removed?)");
      ++bad_files;
    }
  if (!global.quiet || problems > 0) {
    std::printf("checked %zu edit file(s) (%zu well-formed edits) of %zu sequences: %zu problems in %zu file(s)\n",
                files, edits, found.sequences.size() + found.failures.size(), problems, bad_files);
    std::printf(
        "not checked: whether each label exists in its frame (it depends on the labelling: a build reports "
        "it and fails the sequence)\n");
  }
  return problems == 0 ? kExitOk : kExitFailures;
}

}  // namespace

Command add_edits_command(CLI::App& app, GlobalArgs& global) {
  auto args = std::make_shared<EditsArgs>();
  CLI::App* cmd = app.add_subcommand("edits", "manual corrections (edit files, SPEC §4)");
  cmd->require_subcommand(1);
  CLI::App* check = cmd->add_subcommand(
      "check", "validate every edit file against the recordings without building; exit 0 when all are valid");
  check->add_option("DATASET", args->dataset, "dataset directory")->required();
  check->add_option("--edits", args->edits, "directory tree of edit files (instead of <sequence>/edits.json)");
  check->fallthrough();
  return {cmd, [args, check, &global]() -> int {
            if (check->parsed()) return run_check(*args, global);
            return kExitUsage;
          }};
}

}  // namespace gtbuild::cli

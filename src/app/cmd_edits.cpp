// gtbuild edits check DATASET [--edits DIR]: validate every edit file against
// the recordings without building (for a pre-commit hook of the data repository).
// gtbuild edits import DATASET --task DIR --from PATH: an annotator's
// corrections of an exported task back as mask edits (docs/review.md).
#include <cstdio>
#include <filesystem>

#include "cli_common.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/dataset.hpp"
#include "gtbuild/io/edits_io.hpp"
#include "gtbuild/pipeline/corrections.hpp"

namespace gtbuild::cli {

namespace {

struct EditsArgs {
  std::string dataset, edits;
  std::string task, from;
  ConfigArgs config;
};

std::optional<std::filesystem::path> edits_dir(const std::string& edits) {
  if (edits.empty()) return std::nullopt;
  std::error_code ec;
  if (!std::filesystem::is_directory(edits, ec)) throw ConfigError("--edits " + edits + ": not a directory");
  return std::filesystem::path(edits);
}

int run_import(const EditsArgs& args, const GlobalArgs& global) {
  ImportOptions o;
  o.dataset = args.dataset;
  o.task = args.task;
  o.from = args.from;
  o.edits_root = edits_dir(args.edits);
  // The build's configuration, as the export recorded it, unless one is given.
  ConfigArgs config = args.config;
  const std::filesystem::path recorded = o.task / "config.json";
  std::error_code ec;
  if (config.file.empty() && std::filesystem::exists(recorded, ec)) config.file = recorded.string();
  o.config = config.load();
  const ImportResult r = import_corrections(o);
  if (!global.quiet) {
    for (const ImportedSequence& s : r.sequences) {
      std::printf("%s %s: %zu frames corrected, %zu mask edits (%lld pixels) -> %s\n",
                  s.changed ? "imported " : "unchanged", s.id.c_str(), s.frames, s.masks,
                  static_cast<long long>(s.pixels), s.edits_file.c_str());
      if (s.invalid_pixels > 0)
        std::printf(
            "          %lld corrected pixels are not valid in their frame (no depth, or beyond GT.MaxDist): "
            "they stay 0\n",
            static_cast<long long>(s.invalid_pixels));
    }
    std::printf("import: %zu sequences; rebuild to apply (gtbuild build %s --out ...)\n", r.sequences.size(),
                args.dataset.c_str());
  }
  return kExitOk;
}

int run_check(const EditsArgs& args, const GlobalArgs& global) {
  DiscoveryOptions options;
  options.edits_root = edits_dir(args.edits);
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
  CLI::App* import = cmd->add_subcommand(
      "import", "turn an annotator's corrections of an exported task (gtbuild export) into mask edits");
  import->add_option("DATASET", args->dataset, "dataset directory")->required();
  import->add_option("--task", args->task, "the task directory gtbuild export wrote")->required();
  import
      ->add_option("--from", args->from,
                   "the corrections: CVAT's COCO 1.0 export (its .json, or the unpacked directory), or a directory "
                   "of label PNGs named as the task's images (e.g. TASK/labels, painted)")
      ->required();
  import->add_option("--edits", args->edits, "directory tree of edit files (instead of <sequence>/edits.json)");
  args->config.add_to(import);
  import->fallthrough();
  return {cmd, [args, check, import, &global]() -> int {
            if (check->parsed()) return run_check(*args, global);
            if (import->parsed()) return run_import(*args, global);
            return kExitUsage;
          }};
}

}  // namespace gtbuild::cli

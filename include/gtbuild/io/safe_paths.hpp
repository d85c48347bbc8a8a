// The paths gtbuild deletes, renames or writes in an output directory (issue
// 24): every one is derived from a name checked here, never from text taken
// as it is (a manifest entry, a sequence id, a sweep point). Also the overlap
// of an output directory with the inputs, and the leftovers of a killed run.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace gtbuild {

/// Why `name` cannot name something below an output directory, "" when it
/// can: a relative path of '/'-separated components, none of them empty, "."
/// or "..", or hidden (starting with '.': gtbuild's own temporary, staging
/// and lock names), without a NUL or control character, not absolute.
std::string relative_name_problem(const std::string& name);

/// The names a build (and merge) writes in OUT itself: a sequence whose id
/// starts with one of them would be overwritten by them, or overwrite them.
inline constexpr const char* kBuildOwnNames[] = {
    "report", "logs", "shards", "manifest.json", "dataset_stats.json", "frames.csv", "coco.json", "review.json"};
/// The names a sweep writes in its OUT itself (beside the point directories).
inline constexpr const char* kSweepOwnNames[] = {"configs", "summary.csv", "summary.json", "summary.md",
                                                 "summary.html"};

/// The first component of `id` when it is one of kBuildOwnNames, else "".
std::string own_name_of(const std::string& id);

/// `root` / `name` after relative_name_problem(name) is "" and no existing
/// directory on the way from `root` (excluded) to the last component is a
/// symbolic link or not a directory: the path stays inside `root` whatever
/// the links in OUT say. The last component itself may be a link (gtbuild
/// replaces or removes the link, never its target). Throws
/// std::invalid_argument with the reason otherwise.
std::filesystem::path path_below(const std::filesystem::path& root, const std::string& name);

/// `p` made absolute with every symbolic link of its existing part resolved.
std::filesystem::path resolved(const std::filesystem::path& p);

/// Whether `inner` is `outer` or lies below it (both resolved()).
bool lies_within(const std::filesystem::path& inner, const std::filesystem::path& outer);

/// Throws ConfigError unless the output directory `out` (given as option
/// `out_option`) and the input `input` (what: "the dataset", "--edits DIR",
/// "--reference DIR") are apart: neither is the other or inside it, after
/// resolving symbolic links. gtbuild replaces and removes directories in OUT,
/// so an input there could be replaced by its own output.
void require_apart(const std::filesystem::path& out, const std::string& out_option, const std::filesystem::path& input,
                   const std::string& input_what);

/// What recover_leftovers did.
struct LeftoverReport {
  std::vector<std::string> removed;   ///< paths of leftovers removed
  std::vector<std::string> restored;  ///< outputs renamed back from .<name>.old.<pid>
};

/// Clean the leftovers of killed runs in the directories `dirs` (each in an
/// output directory whose writer lock this process holds exclusively, so no
/// other run can own them): temporary files `.tmp.*`; staging directories
/// `.<name>.staging.<pid>` (an unfinished output, or after a directory swap
/// the previous one); `.<name>.old.<pid>` (the previous output of a two-rename
/// commit), renamed back to <name> when <name> is missing, removed otherwise.
/// Other names are not touched. With `recurse`, directories below that are
/// not complete outputs (no stats.json), not another output directory (no
/// .gtbuild.lock) and not report/ or logs/ are cleaned too (the parents of
/// nested sequence ids, OUT/shards/*).
LeftoverReport recover_leftovers(const std::vector<std::filesystem::path>& dirs, bool recurse);

/// The leftovers of one output `dir` (a sequence's output, a report): its
/// staging and old siblings, with the same rules.
void recover_output_dir(const std::filesystem::path& dir, LeftoverReport* report = nullptr);

}  // namespace gtbuild

// What build.cpp shares with the other runs (sweep, merge, run.cpp, corrections):
// a sequence's output directory, the removal of stale outputs, the manifest key.
#pragma once

#include <filesystem>
#include <set>
#include <string>

#include "gtbuild/io/dataset.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "gtbuild/pipeline/corrections.hpp"
#include "gtbuild/pipeline/manifest.hpp"

namespace gtbuild {

/// build_sequence, with `import` (`gtbuild edits import`: SequenceWriter's).
SequenceResult build_sequence_importing(const SequenceSource& sequence, const Config& config,
                                        const std::filesystem::path& out_dir, SequenceImport* import);

/// OUT/<id> for a sequence: the id is a name below OUT, not one of OUT's own
/// names (report, logs, ...), and no link on the way leads out of OUT.
/// Throws InputError (that sequence fails) otherwise.
std::filesystem::path sequence_output_dir(const std::filesystem::path& out, const SequenceSource& sequence);

/// Remove what a previous run wrote for sequence `id`, which no sequence of
/// the dataset has any more (`present`: the ids the dataset has now). Its
/// directory goes as a whole, unless a present sequence lies inside it (a
/// former sequence that became a group of sequences: then only the files its
/// manifest entry lists go) or it lies inside a present sequence's output
/// (replaced as a whole already: nothing to do). `id` is a validated manifest
/// id. Returns whether anything was removed.
bool remove_stale_output(const std::filesystem::path& out, const std::string& id, const SequenceEntry& entry,
                         const std::set<std::string>& present);

/// The first line of a manifest key: output format, program and configuration.
std::string manifest_key_prefix(const Config& config);

}  // namespace gtbuild

// Edit files (SPEC §4, docs/edits.md): parsing and validation against the
// recordings. Every check that needs no labelling happens here, before
// anything is written; each problem names the file, the edit (edits[i]) and
// the field.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "gtbuild/core/edits.hpp"
#include "gtbuild/io/dataset.hpp"

namespace gtbuild {

/// One thing wrong with an edit file.
struct EditProblem {
  std::string file;
  std::optional<std::size_t> index;  ///< the edit, when the problem is in one
  std::string field;                 ///< e.g. "cluster_at", "points[3]"; empty = the edit (or file) as a whole
  std::string reason;
  /// "edits[3].cluster_at: <reason>", "edits[3]: <reason>" or "<reason>".
  std::string describe() const;
  /// "<file>: " + describe().
  std::string message() const;
};

/// The well-formed edits of one file, in file order.
struct EditFile {
  std::string file;
  std::vector<Edit> edits;
};

/// Parse the text of an edit file: JSON syntax (line and column), the
/// document's shape, ops, fields, types and per-edit rules (a polygon of at
/// least 3 points, exactly one of label / label_at, ...). Every problem found
/// is appended to `problems`; edits with a problem are left out of the result.
EditFile parse_edit_file(const std::string& text, const std::string& file, std::vector<EditProblem>& problems);

/// Read and parse `path` (an unreadable file is a problem too), with the
/// runs of its mask edits from its mask file (mask_file_of(path)): a missing
/// or damaged mask file, or a mask not in it, is a problem of each mask edit.
EditFile read_edit_file(const std::filesystem::path& path, std::vector<EditProblem>& problems);

/// Checks against the sequence's frames: every frame stem exists; no label
/// above the frame's index k (label k is the object placed before frame k, so
/// 0..k are the only labels frame k can have); no filter_components in the
/// first frame (it has no new object); set_class of an object label 2..n, once
/// per label.
void validate_edit_frames(const EditFile& edits, const std::vector<std::string>& stems,
                          std::vector<EditProblem>& problems);

/// Every pixel (cluster_at, label_at, points[i]) inside a width x height image.
void validate_edit_pixels(const EditFile& edits, int width, int height, std::vector<EditProblem>& problems);

/// The mask file of an edit file: beside it, its name's ".json" replaced by
/// ".masks" (edits.json -> edits.masks, DIR/site/seq03.json -> DIR/site/seq03.masks).
std::filesystem::path mask_file_of(const std::filesystem::path& edit_file);

/// The "format" of a mask file.
inline constexpr const char* kMaskFileFormat = "gtbuild masks 1";

/// One mask of a mask file.
struct StoredMask {
  int width = 0, height = 0;          ///< [px]
  std::vector<std::uint32_t> counts;  ///< mask_runs() (edits.hpp)
};

/// A mask file: {"format": "gtbuild masks 1", "masks": {"<key>": {"size":
/// [height, width], "counts": "<COCO compressed RLE>"}, ...}}. Each mask is
/// checked: its runs cover the image, and its key is its mask_key() (a
/// damaged or hand-edited mask is a problem, "masks.<key>: ...").
std::map<std::string, StoredMask> parse_mask_file(const std::string& text, const std::string& file,
                                                  std::vector<EditProblem>& problems);

/// The text of a mask file, one mask per line, by key.
std::string mask_file_text(const std::map<std::string, StoredMask>& masks);

/// The problems' describe() joined into one line ("; "), for an InputError of their file.
std::string problems_text(const std::vector<EditProblem>& problems);

/// Width and height of the first frame of `sequence`, cheaply: the PNG header
/// of the depth image used (filtered/, raw/ or depth/), or the cloud of the PCD
/// form. Throws InputError naming the file.
std::pair<int, int> first_frame_size(const SequenceSource& sequence);

/// Every check of `sequence`'s edit file that needs no labelling (what
/// `gtbuild edits check` runs): parse, frames, pixel bounds from the first
/// frame's size. The edits parsed are returned in `edits` when given.
std::vector<EditProblem> check_sequence_edits(const SequenceSource& sequence, EditFile* edits = nullptr);

/// The edit file of `sequence` with every check_sequence_edits() check passed
/// (an empty EditFile when the sequence has none). Throws InputError(file,
/// every problem): what a build does before it writes anything.
EditFile load_sequence_edits(const SequenceSource& sequence);

/// *.json files under `edits_root` (--edits DIR) that are the edit file of no
/// sequence in `sequences`: corrections that would silently not be applied
/// (a renamed or removed sequence). Sorted.
std::vector<std::filesystem::path> orphan_edit_files(const std::filesystem::path& edits_root,
                                                     const std::vector<SequenceSource>& sequences);

}  // namespace gtbuild

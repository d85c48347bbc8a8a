// The correction round trip (issue 19, docs/review.md): `gtbuild export`
// writes the frames to check as a task for an annotation tool (CVAT's
// "COCO 1.0" format: the images, the automatic labels as RLE masks, the label
// list); `gtbuild edits import` reads the annotator's corrections back (that
// format, or label PNGs painted in any image editor) and turns the
// differences into `mask` edits of the sequences' edit files, which every
// later build replays like the other edits.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "gtbuild/core/config.hpp"
#include "gtbuild/core/image.hpp"
#include "gtbuild/io/edits_io.hpp"

namespace gtbuild {

// ---------------------------------------------------------------- export

struct ExportOptions {
  std::filesystem::path dataset;  ///< the dataset the build was made from (colour images)
  std::filesystem::path out;      ///< the build's output directory
  std::filesystem::path to;       ///< the task directory to write (must not exist)
  bool all = false;               ///< every frame of every complete sequence (else: the review queue, or the lists)
  std::vector<std::string> sequences;               ///< every frame of these sequences
  std::vector<std::string> frames;                  ///< these frames, "<sequence id>/<stem>"
  std::optional<std::filesystem::path> edits_root;  ///< --edits DIR of the build (recorded for the import)
};

struct ExportResult {
  std::size_t images = 0;       ///< frames exported
  std::size_t annotations = 0;  ///< object masks written
  std::size_t sequences = 0;    ///< sequences they belong to
  std::vector<std::string> warnings;
};

/// The task's image name of a frame: the sequence id with '/' as '~', '~', the stem.
std::string task_image_name(const std::string& sequence, const std::string& stem);

/// Write the task into options.to, atomically (a staging directory renamed
/// into place): images/<name>.<ext> (the frame's colour as labelled, else
/// its overlay), annotations/instances_default.json (COCO 1.0: one annotation
/// per object and frame, RLE, category "object <label>"), cvat_labels.json
/// (the label list, for CVAT's raw label editor), labels/<name>.png (the
/// automatic labels, to paint on), and for the import: shown/<name>.png (the
/// same, kept as shown), task.json and config.json (the build's configuration).
/// Throws ConfigError for a bad selection or an existing target, InputError
/// naming the file for a missing or unreadable build output.
ExportResult export_task(const ExportOptions& options);

// ---------------------------------------------------------------- import

/// The annotator's labels of one frame against those shown.
struct CorrectedFrame {
  LabelImage shown;      ///< the automatic labels the task showed (shown/<name>.png)
  LabelImage corrected;  ///< the annotator's labels (same size)
  std::string source;    ///< where the correction came from, for messages
};

/// One sequence's corrections (by frame stem), and the mask edits the
/// labelling made of them (EditStage: on the labels as they are when the
/// frame's other edits are applied, the pixels that differ from the corrected
/// labels, where the annotator changed the labels shown or the labels shown
/// were >= 1).
struct SequenceImport {
  std::map<std::string, CorrectedFrame> frames;
  struct Made {
    std::string frame;
    MaskEdit edit;            ///< label, key, base, size and runs
    std::int64_t pixels = 0;  ///< pixels of the mask
  };
  std::vector<Made> made;           ///< in frame order, by label within a frame
  std::int64_t invalid_pixels = 0;  ///< corrected pixels that are not valid in their frame (they stay 0)
};

struct ImportOptions {
  std::filesystem::path dataset;
  std::filesystem::path task;                       ///< the directory export_task wrote
  std::filesystem::path from;                       ///< the annotator's COCO file, or a directory (COCO export or PNGs)
  Config config;                                    ///< the build's configuration (the task's config.json by default)
  std::optional<std::filesystem::path> edits_root;  ///< --edits DIR
};

struct ImportedSequence {
  std::string id;
  std::string edits_file;  ///< written (or left: nothing changed)
  std::size_t frames = 0;  ///< frames corrected
  std::size_t masks = 0;   ///< mask edits it now has from this import
  std::int64_t pixels = 0;
  std::int64_t invalid_pixels = 0;
  bool changed = false;  ///< the edit file was (re)written
};

struct ImportResult {
  std::vector<ImportedSequence> sequences;
};

/// Read the corrections (every problem is an InputError naming the file and
/// the annotation, image or pixel; nothing is written then), label each
/// sequence concerned as its build does with them (into a temporary
/// directory), and write its edit file and mask file: the frame's earlier
/// mask edits replaced by the new ones, every other edit kept. Importing the
/// same corrections twice writes the same files. Throws InputError /
/// ConfigError; a sequence that fails to label fails the whole import, before
/// anything is written.
ImportResult import_corrections(const ImportOptions& options);

/// One image of an exported task (its task.json).
struct TaskImage {
  std::string name;             ///< task_image_name()
  std::string sequence;         ///< its sequence id
  std::string frame;            ///< its stem
  std::uint16_t index = 0;      ///< k
  int width = 0, height = 0;    ///< [px]
  std::filesystem::path shown;  ///< the labels the task showed (shown/<name>.png)
};

/// The corrected labels (corrected_from_masks) of every image of the COCO
/// document `text`: an annotator's export (CVAT "COCO 1.0") of the task whose
/// images are `task` (by name), which showed the labels `shown` (by name).
/// Images are matched by file name (without directories and extension),
/// labels by category name ("object <label>"); masks are RLE (compressed or
/// not) or polygons. Throws InputError(file, ...) naming the image or the
/// annotation for anything else.
std::map<std::string, LabelImage> parse_annotator_coco(const std::string& text, const std::string& file,
                                                       const std::map<std::string, const TaskImage*>& task,
                                                       const std::map<std::string, LabelImage>& shown);

/// The corrected label image of a frame from COCO annotations: `shown` with
/// its objects (>= 2) made background (1), then each annotation's mask
/// painted with its label, in ascending label order (a later object occludes
/// an earlier one, as in the labels).
LabelImage corrected_from_masks(const LabelImage& shown, const std::vector<std::pair<std::uint16_t, Mask>>& masks);

}  // namespace gtbuild

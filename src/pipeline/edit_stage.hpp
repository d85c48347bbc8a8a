// Step 6 of one sequence's build: its edit file (edit_stage.cpp).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "gtbuild/core/edits.hpp"
#include "gtbuild/core/image.hpp"
#include "gtbuild/io/dataset.hpp"
#include "gtbuild/io/edits_io.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "gtbuild/pipeline/corrections.hpp"

namespace gtbuild {

/// Step 6 of one sequence's build (edit_stage.cpp): its edit file, validated
/// before any output, replayed frame by frame in the serial labelling stage.
/// Every problem is an InputError naming the edit file, the edit and the field.
class EditStage {
 public:
  /// Read and validate the sequence's edit file against its frames and image
  /// size (load_sequence_edits); no edit file: nothing to do. With `import`
  /// (`gtbuild edits import`), the corrected frames' mask edits of the file
  /// are left out, and after a corrected frame's other edits the differences
  /// between its corrected and shown labels become new mask edits, applied
  /// and recorded in import->made.
  explicit EditStage(const SequenceSource& sequence, SequenceImport* import = nullptr);
  bool frame_has_edits(std::size_t frame) const;
  bool frame_needs_clusters(std::size_t frame) const;
  /// Apply frame `frame`'s edits to `labels` (S_k after the automatic steps) and count them in `record`.
  void apply(std::size_t frame, LabelImage& labels, const EditFrame& context, FrameRecord& record);
  /// The sequence-wide edits (set_class) and the result of all edits, once every frame is labelled.
  SequenceEdits finish(const std::vector<FrameRecord>& records);

 private:
  /// The corrected frame `frame`'s mask edits, made and applied.
  void import_frame(std::size_t frame, LabelImage& labels, const EditFrame& context, FrameRecord& record);

  EditFile file_;
  EditPlan plan_;
  SequenceEdits done_;
  SequenceImport* import_ = nullptr;
  std::vector<std::string> stems_;
};

}  // namespace gtbuild

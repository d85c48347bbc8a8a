#include <algorithm>

#include "gtbuild/errors.hpp"
#include "pipeline_internal.hpp"

namespace gtbuild {

EditStage::EditStage(const SequenceSource& sequence) : file_(load_sequence_edits(sequence)) {
  if (!sequence.edits) return;
  std::vector<std::string> stems;
  stems.reserve(sequence.frames.size());
  for (const FrameFiles& f : sequence.frames) stems.push_back(f.stem);
  plan_ = plan_edits(file_.edits, stems);
  done_.file = file_.file;
}

bool EditStage::frame_has_edits(std::size_t frame) const {
  return frame < plan_.per_frame.size() && !plan_.per_frame[frame].empty();
}

bool EditStage::frame_needs_clusters(std::size_t frame) const { return plan_.frame_needs_clusters(frame); }

void EditStage::apply(std::size_t frame, LabelImage& labels, const EditFrame& context, FrameRecord& record) {
  if (!frame_has_edits(frame)) return;
  FrameEditResult r;
  try {
    r = apply_edits(labels, context, plan_.per_frame[frame]);
  } catch (const EditError& e) {
    throw InputError(file_.file, e.what());
  }
  record.edits_applied = r.applied;
  record.edits_stale = r.stale;
  record.edit_pixels_changed = r.pixels_changed;
  for (const Merge& m : r.merges) done_.merged_into[m.from] = m.into;
  done_.outcomes.insert(done_.outcomes.end(), r.outcomes.begin(), r.outcomes.end());
}

SequenceEdits EditStage::finish(const std::vector<FrameRecord>& records) {
  if (!plan_.sequence_wide.empty()) {
    std::vector<std::int64_t> pixels_ever(records.size() + 1, 0);
    for (const FrameRecord& f : records)
      for (std::size_t l = 0; l < f.label_pixels.size() && l < pixels_ever.size(); ++l)
        pixels_ever[l] += f.label_pixels[l];
    try {
      ObjectEdits o = apply_object_edits(plan_.sequence_wide, pixels_ever);
      done_.classes = std::move(o.classes);
      done_.outcomes.insert(done_.outcomes.end(), o.outcomes.begin(), o.outcomes.end());
    } catch (const EditError& e) {
      throw InputError(file_.file, e.what());
    }
  }
  std::sort(done_.outcomes.begin(), done_.outcomes.end(),
            [](const EditOutcome& a, const EditOutcome& b) { return a.index < b.index; });
  return std::move(done_);
}

}  // namespace gtbuild

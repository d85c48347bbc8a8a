#include <algorithm>
#include <map>

#include "edit_stage.hpp"
#include "gtbuild/config/errors.hpp"

namespace gtbuild {

EditStage::EditStage(const SequenceSource& sequence, SequenceImport* import)
    : file_(load_sequence_edits(sequence)), import_(import) {
  stems_.reserve(sequence.frames.size());
  for (const FrameFiles& f : sequence.frames) stems_.push_back(f.stem);
  if (import_) {
    // The import replaces the mask edits of the frames it corrects.
    std::vector<Edit> kept;
    for (Edit& e : file_.edits)
      if (!std::holds_alternative<MaskEdit>(e.op) || !import_->frames.count(e.frame)) kept.push_back(std::move(e));
    file_.edits = std::move(kept);
  }
  if (!sequence.edits) return;
  plan_ = plan_edits(file_.edits, stems_);
  done_.file = file_.file;
}

bool EditStage::frame_has_edits(std::size_t frame) const {
  if (import_ && frame < stems_.size() && import_->frames.count(stems_[frame])) return true;
  return frame < plan_.per_frame.size() && !plan_.per_frame[frame].empty();
}

bool EditStage::frame_needs_clusters(std::size_t frame) const { return plan_.frame_needs_clusters(frame); }

void EditStage::apply(std::size_t frame, LabelImage& labels, const EditFrame& context, FrameRecord& record) {
  if (!frame_has_edits(frame)) return;
  if (frame < plan_.per_frame.size() && !plan_.per_frame[frame].empty()) {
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
  if (import_) import_frame(frame, labels, context, record);
}

void EditStage::import_frame(std::size_t frame, LabelImage& labels, const EditFrame& context, FrameRecord& record) {
  const auto it = import_->frames.find(stems_[frame]);
  if (it == import_->frames.end()) return;
  const CorrectedFrame& c = it->second;
  if (!labels.same_size(c.corrected.width(), c.corrected.height()) ||
      !labels.same_size(c.shown.width(), c.shown.height()))
    throw InputError(c.source, "the correction of frame " + stems_[frame] + " is " +
                                   std::to_string(c.corrected.width()) + "x" + std::to_string(c.corrected.height()) +
                                   ", the frame " + std::to_string(labels.width()) + "x" +
                                   std::to_string(labels.height()));
  // The labels the frame must have: the annotator's wherever they changed
  // what was shown, and what was shown wherever it was labelled (>= 1) and
  // left alone - also where a correction of an earlier frame carried into this
  // one since. Pixels shown and left 0 stay the labelling's own (the label
  // memory emits 0 off an owner's surface); pixels not valid in frame k stay 0
  // (SPEC §4). A mask covers the pixels whose labels differ from these now.
  const std::uint8_t* valid = context.valid->data();
  std::map<std::uint16_t, Mask> by_label;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const std::uint16_t to = c.corrected[i], shown = c.shown[i];
    if (!valid[i]) {
      if (to != shown) ++import_->invalid_pixels;
      continue;
    }
    if ((to == shown && shown == kLabelNone) || labels[i] == to) continue;
    auto m = by_label.find(to);
    if (m == by_label.end()) m = by_label.emplace(to, Mask(labels.width(), labels.height(), 0)).first;
    m->second[i] = 1;
  }
  // One mask edit per label, each with the labels under it now (the frame's
  // other edits applied): the masks are disjoint, so all bases are taken first.
  std::vector<Edit> edits;
  for (const auto& [label, mask] : by_label) {
    SequenceImport::Made made;
    made.frame = stems_[frame];
    made.edit.label = label;
    made.edit.width = labels.width();
    made.edit.height = labels.height();
    made.edit.counts = mask_runs(mask);
    made.edit.key = mask_key(made.edit.width, made.edit.height, made.edit.counts);
    made.edit.base = labels_under(labels, made.edit.counts);
    for (std::size_t i = 0; i < mask.size(); ++i) made.pixels += mask[i];
    Edit e;
    e.index = file_.edits.size() + import_->made.size();
    e.frame = made.frame;
    e.op = made.edit;
    edits.push_back(std::move(e));
    import_->made.push_back(std::move(made));
  }
  std::vector<const Edit*> order;
  for (const Edit& e : edits) order.push_back(&e);
  FrameEditResult r;
  try {
    r = apply_edits(labels, context, order);
  } catch (const EditError& e) {
    throw InputError(c.source, e.what());
  }
  record.edits_applied += r.applied;
  record.edits_stale += r.stale;
  record.edit_pixels_changed += r.pixels_changed;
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

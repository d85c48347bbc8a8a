#include "gtbuild/core/sequence_labeler.hpp"

#include <stdexcept>
#include <string>
#include <utility>

#include "gtbuild/core/bump.hpp"
#include "gtbuild/core/noise.hpp"

namespace gtbuild {

SequenceLabeler::SequenceLabeler(const LabelConfig& label, const MotionConfig& motion)
    : label_(label), motion_(motion) {
  validate(label_.noise);
  validate(label_.refine);
  if (choice_name(motion_.action).empty()) throw std::invalid_argument("Motion.Action must be fail, warn or ignore");
}

void SequenceLabeler::keep_colour(const SequenceFrame& frame) {
  // The colour of frame k for the refinement of frame k+1: shared with the
  // caller when it says so (a sweep's points keep one image), else a copy
  // (the caller's image is not ours to keep).
  if (label_.refine.trim || label_.refine.extend) {
    if (!frame.rgb || frame.rgb->empty())
      previous_rgb_.reset();
    else if (frame.rgb_owner && frame.rgb_owner.get() == frame.rgb)
      previous_rgb_ = frame.rgb_owner;
    else
      previous_rgb_ = std::make_shared<const RgbImage>(*frame.rgb);
  }
}

SequenceStep SequenceLabeler::push(const SequenceFrame& frame, const EditHook& edits) {
  const DepthImage& depth = frame.depth;
  // The noise of this frame: a burst mean is quieter than a single frame.
  LabelConfig cfg = label_;
  if (frame.burst) cfg.noise = burst_noise(cfg.noise);
  if (k_ == 0xFFFF) throw std::invalid_argument("SequenceLabeler: more than 65535 frames");
  const std::uint16_t k = static_cast<std::uint16_t>(k_ + 1);
  SequenceStep out;
  const bool memory_on = label_.label_memory;
  LabelImage previous;  // M_{k-1} (S_{k-1} with the memory off), for the edits
  if (k == 1) {
    const Changes first = classify_first(depth, cfg);
    out.counters.changes = first.counts;
    memory_ = first_labels(first);
  } else {
    require_same_size(memory_, depth, "SequenceLabeler::push");
    if (!frame.clusters) throw std::invalid_argument("SequenceLabeler::push: frame k >= 2 needs its clustering");
    const bool fill = label_.fill_dropouts;
    // The comparison of SPEC §3: frame k against frame k-1, or against each
    // pixel's last observation (GT.FillDropouts). With the memory off the
    // labels compared are those of the last observation too (the pixel keeps
    // its last label); with the memory on they are the owners M_{k-1}.
    const LabelImage& base_labels = (fill && !memory_on) ? last_.labels : memory_;
    const DepthImage& base_depth = fill ? last_.depth : previous_depth_;
    const FrameColour colour{previous_rgb_.get(), frame.rgb};
    LabelStep step = label_step(base_labels, base_depth, depth, *frame.clusters, cfg, motion_, k, frame.camera,
                                background_, surface_, colour, frame.bump_memo);
    out.counters = std::move(step.counters);
    if (out.counters.motion.moved) {
      if (motion_.action == MotionAction::fail) {
        out.refused = true;
        return out;
      }
      out.warning = out.counters.motion.reason;
    }
    previous = std::move(memory_);
    memory_ = std::move(step.labels);
  }
  // Step 6: the frame's edits act on the memory.
  if (edits) edits(memory_, k == 1 ? nullptr : &previous);

  if (memory_on) {
    adopt_new_owners(surface_, memory_, k == 1 ? nullptr : &previous, depth);
    // An object found at a new place (Bump.Recover) is seen there now: its
    // pixels take D_k as their owner surface, also where the new place
    // overlaps the old one (the owner did not change there). Without this they
    // would be "off their owner's surface" for the rest of the sequence.
    for (const BumpedObject& b : out.counters.bumps) {
      if (!b.accepted) continue;
      for (std::size_t i = 0; i < memory_.size(); ++i)
        if (memory_[i] == b.label) surface_[i] = depth[i];
    }
    Emission e = emit_labels(memory_, depth, surface_, cfg, frame.camera);
    out.counters.off_surface_pixels = e.off_surface_pixels;
    out.labels = std::move(e.labels);
    if (label_.bump.recover && label_.fill_dropouts && !background_.empty() && !last_.labels.empty()) {
      // The defaults: follow_surface, update_background_depth and
      // LastObservation::update in one pass over D_k (each pixel's rules are
      // theirs, and none reads what another writes).
      require_same_size(surface_, depth, "SequenceLabeler::push");
      require_same_size(background_, depth, "SequenceLabeler::push");
      require_same_size(last_.labels, depth, "SequenceLabeler::push");
      const std::uint8_t* off = e.off_surface.data();
      const std::uint16_t* emitted = out.labels.data();
      const std::uint16_t* owner = memory_.data();
      float* surface = surface_.data();
      float* background = background_.data();
      float* last_depth = last_.depth.data();
      std::uint16_t* last_labels = last_.labels.data();
      const float* d = depth.data();
      for (std::size_t i = 0, n = depth.size(); i < n; ++i) {
        const float z = d[i];
        if (!(z > 0.0f)) continue;
        if (!off[i]) surface[i] = z;
        if (emitted[i] == kLabelBackground) background[i] = z;
        last_depth[i] = z;
        last_labels[i] = owner[i];
      }
      k_ = k;
      keep_colour(frame);
      return out;
    }
    follow_surface(surface_, depth, e.off_surface);
  } else {
    out.labels = memory_;
  }
  if (label_.bump.recover) update_background_depth(background_, out.labels, depth);
  if (label_.fill_dropouts) {
    last_.update(memory_on ? memory_ : out.labels, depth);
  } else {
    previous_depth_ = depth;
  }
  keep_colour(frame);
  k_ = k;
  return out;
}

}  // namespace gtbuild

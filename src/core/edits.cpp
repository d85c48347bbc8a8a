#include "gtbuild/core/edits.hpp"

#include <xxhash.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>

#include "gtbuild/core/components.hpp"

namespace gtbuild {
namespace {

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

std::string pixel_text(const PixelPos& p) { return "[" + std::to_string(p.u) + ", " + std::to_string(p.v) + "]"; }

std::string xxh3_text(std::uint64_t h) {
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return std::string("xxh3:") + hex;
}

/// Calls f(position) for every set pixel of the runs, in column-major order.
template <class F>
void for_each_set(const std::vector<std::uint32_t>& counts, F&& f) {
  std::uint64_t p = 0;
  for (std::size_t i = 0; i < counts.size(); ++i) {
    const std::uint64_t end = p + counts[i];
    if (i % 2 == 1)
      for (std::uint64_t q = p; q < end; ++q) f(q);
    p = end;
  }
}

std::uint64_t runs_total(const std::vector<std::uint32_t>& counts) {
  std::uint64_t n = 0;
  for (std::uint32_t c : counts) n += c;
  return n;
}

/// Applies the edits of one frame; one method per op, each returning its outcome.
class FrameEditor {
 public:
  FrameEditor(LabelImage& labels, const EditFrame& frame) : labels_(labels), f_(frame) {
    if (!f_.valid) throw std::invalid_argument("apply_edits: the valid mask is required");
    require_same_size(labels_, *f_.valid, "apply_edits");
    if (f_.clusters) require_same_size(labels_, f_.clusters->ids, "apply_edits");
    if (f_.previous) require_same_size(labels_, *f_.previous, "apply_edits");
  }

  EditOutcome apply(const Edit& e, std::vector<Merge>& merges) {
    EditOutcome out;
    out.index = e.index;
    out.frame = e.frame;
    out.op = op_name(e.op);
    std::visit(
        Overloaded{[&](const Reassign& op) { reassign(e, op, out); },
                   [&](const FilterComponents& op) { filter_components(op, out); },
                   [&](const FillPolygon& op) { fill_polygon(e, op, out); }, [&](const Erase& op) { erase(op, out); },
                   [&](const Merge& op) {
                     merge(e, op, out);
                     if (out.pixels_changed > 0) merges.push_back(op);
                   },
                   [&](const SetClass&) {
                     throw std::invalid_argument("apply_edits: set_class is sequence-wide (apply_object_edits)");
                   },
                   [&](const MaskEdit& op) { mask(op, out); }},
        e.op);
    if (out.pixels_changed == 0 && out.stale_reason.empty())
      out.stale_reason = "changes no pixel";  // every op sets its own reason; this is a safety net
    // A mask edit is also stale when it changed pixels, on labels other than those it was made on.
    out.stale = out.stale || out.pixels_changed == 0;
    if (!out.stale) out.stale_reason.clear();
    return out;
  }

 private:
  std::string in_frame() const { return "frame " + f_.stem; }

  void require_exists(std::uint16_t label, std::size_t index, const char* field) const {
    if (label == kLabelNone || label == kLabelBackground || label == f_.k) return;
    if (label > f_.k)
      throw EditError(index, field,
                      "label " + std::to_string(label) + " does not exist in " + in_frame() +
                          " (k = " + std::to_string(f_.k) + ": labels 0.." + std::to_string(f_.k) + ")");
    const std::uint16_t* s = labels_.data();
    if (std::find(s, s + labels_.size(), label) == s + labels_.size())
      throw EditError(index, field,
                      "label " + std::to_string(label) + " does not exist in " + in_frame() + " (no pixel has it)");
  }

  void require_inside(const PixelPos& p) const {
    if (!labels_.contains(p.u, p.v))
      throw std::invalid_argument("apply_edits: pixel " + pixel_text(p) + " is outside the image (validate first)");
  }

  const ClusterMap& clusters() const {
    if (!f_.clusters) throw std::invalid_argument("apply_edits: " + in_frame() + " needs its clustering");
    return *f_.clusters;
  }

  /// Set every pixel of cluster `c` to `label`; returns the pixels changed.
  std::int64_t set_cluster(std::int32_t c, std::uint16_t label) {
    const std::int32_t* id = clusters().ids.data();
    std::uint16_t* s = labels_.data();
    std::int64_t n = 0;
    for (std::size_t i = 0; i < labels_.size(); ++i)
      if (id[i] == c && s[i] != label) {
        s[i] = label;
        ++n;
      }
    return n;
  }

  /// The cluster at `p`, or kNoCluster with the stale reason set.
  std::int32_t cluster_at(const PixelPos& p, EditOutcome& out) const {
    require_inside(p);
    const std::int32_t c = clusters().at(p.u, p.v);
    if (c == ClusterMap::kNoCluster)
      out.stale_reason = "cluster_at " + pixel_text(p) + " is not a valid pixel of " + in_frame() +
                         " (undefined or beyond GT.MaxDist): no cluster there";
    return c;
  }

  void reassign(const Edit& e, const Reassign& op, EditOutcome& out) {
    std::uint16_t label = 0;
    if (op.label) {
      label = *op.label;
      require_exists(label, e.index, "label");
    } else {
      require_inside(*op.label_at);
      label = labels_(op.label_at->u, op.label_at->v);
      if (label == kLabelNone) {
        out.stale_reason = "label_at " + pixel_text(*op.label_at) + " is not labelled (0) in " + in_frame();
        return;
      }
    }
    const std::int32_t c = cluster_at(op.cluster_at, out);
    if (c == ClusterMap::kNoCluster) return;
    out.pixels_changed = set_cluster(c, label);
    if (out.pixels_changed == 0)
      out.stale_reason = "the cluster at " + pixel_text(op.cluster_at) + " already has label " + std::to_string(label);
  }

  void filter_components(const FilterComponents& op, EditOutcome& out) {
    if (!f_.previous || f_.k < 2) throw std::invalid_argument("apply_edits: filter_components needs S_{k-1}");
    Mask object(labels_.width(), labels_.height(), 0);
    std::int64_t object_pixels = 0;
    for (std::size_t i = 0; i < labels_.size(); ++i)
      if (labels_[i] == f_.k) {
        object[i] = 1;
        ++object_pixels;
      }
    if (object_pixels == 0) {
      out.stale_reason = "object " + std::to_string(f_.k) + " has no pixel in " + in_frame();
      return;
    }
    const Components cc = connected_components(object, f_.connectivity);
    const Image<std::int32_t> ids = cc.ids();
    const std::int32_t* id = ids.data();
    const std::uint16_t* before = f_.previous->data();
    std::uint16_t* s = labels_.data();
    for (std::size_t i = 0; i < labels_.size(); ++i) {
      if (id[i] < 0 || cc.sizes[static_cast<std::size_t>(id[i])] >= op.min_size) continue;
      // Back to S_{k-1} (labels < k); a pixel not valid in frame k is never labelled k, so the invariant holds.
      s[i] = before[i];
      ++out.pixels_changed;
    }
    if (out.pixels_changed == 0)
      out.stale_reason =
          "no component of object " + std::to_string(f_.k) + " is smaller than " + std::to_string(op.min_size) + " px";
  }

  /// Valid pixels inside the polygon take `label`.
  std::int64_t set_polygon(const std::vector<PixelPos>& points, std::uint16_t label, bool& any_valid) {
    const Mask inside = polygon_mask(points, labels_.width(), labels_.height());
    const std::uint8_t* valid = f_.valid->data();
    std::uint16_t* s = labels_.data();
    std::int64_t n = 0;
    any_valid = false;
    for (std::size_t i = 0; i < labels_.size(); ++i) {
      if (!inside[i] || !valid[i]) continue;
      any_valid = true;
      if (s[i] != label) {
        s[i] = label;
        ++n;
      }
    }
    return n;
  }

  void polygon_stale_reason(bool any_valid, std::uint16_t label, EditOutcome& out) const {
    out.stale_reason = any_valid ? "every valid pixel inside the polygon already has label " + std::to_string(label)
                                 : "no valid pixel of " + in_frame() + " inside the polygon";
  }

  void fill_polygon(const Edit& e, const FillPolygon& op, EditOutcome& out) {
    require_exists(op.label, e.index, "label");
    bool any_valid = false;
    out.pixels_changed = set_polygon(op.points, op.label, any_valid);
    if (out.pixels_changed == 0) polygon_stale_reason(any_valid, op.label, out);
  }

  void erase(const Erase& op, EditOutcome& out) {
    const std::uint16_t label = op.to == EraseTo::kBackground ? kLabelBackground : kLabelNone;
    if (op.cluster_at) {
      const std::int32_t c = cluster_at(*op.cluster_at, out);
      if (c == ClusterMap::kNoCluster) return;
      out.pixels_changed = set_cluster(c, label);
      if (out.pixels_changed == 0)
        out.stale_reason =
            "the cluster at " + pixel_text(*op.cluster_at) + " already has label " + std::to_string(label);
      return;
    }
    bool any_valid = false;
    out.pixels_changed = set_polygon(op.points, label, any_valid);
    if (out.pixels_changed == 0) polygon_stale_reason(any_valid, label, out);
  }

  void merge(const Edit& e, const Merge& op, EditOutcome& out) {
    require_exists(op.into, e.index, "into");
    std::uint16_t* s = labels_.data();
    for (std::size_t i = 0; i < labels_.size(); ++i)
      if (s[i] == op.from) {
        s[i] = op.into;
        ++out.pixels_changed;
      }
    if (out.pixels_changed == 0)
      out.stale_reason = "label " + std::to_string(op.from) + " has no pixel in " + in_frame();
  }

  /// The valid pixels of the mask take its label (no "exists" check: the
  /// annotator may give back pixels to an object the labels had lost).
  void mask(const MaskEdit& op, EditOutcome& out) {
    if (op.width != labels_.width() || op.height != labels_.height() ||
        runs_total(op.counts) != static_cast<std::uint64_t>(labels_.size()))
      throw std::invalid_argument("apply_edits: the mask of " + in_frame() +
                                  " does not fit the image (validate first)");
    const std::string under = labels_under(labels_, op.counts);
    const int h = labels_.height(), w = labels_.width();
    const std::uint8_t* valid = f_.valid->data();
    std::uint16_t* s = labels_.data();
    bool any_valid = false;
    for_each_set(op.counts, [&](std::uint64_t p) {
      const std::size_t i = static_cast<std::size_t>(p % static_cast<std::uint64_t>(h)) * static_cast<std::size_t>(w) +
                            static_cast<std::size_t>(p / static_cast<std::uint64_t>(h));
      if (!valid[i]) return;
      any_valid = true;
      if (s[i] != op.label) {
        s[i] = op.label;
        ++out.pixels_changed;
      }
    });
    if (under != op.base) {
      out.stale = true;
      out.stale_reason = "the labels under the mask are no longer those it was imported on (" + op.base + ", now " +
                         under + "): the automatic labels of " + in_frame() + " changed; check the frame";
    } else if (out.pixels_changed == 0) {
      out.stale_reason = any_valid ? "every valid pixel of the mask already has label " + std::to_string(op.label)
                                   : "no valid pixel of " + in_frame() + " in the mask";
    }
  }

  LabelImage& labels_;
  const EditFrame& f_;
};

}  // namespace

const char* op_name(const EditOp& op) {
  return std::visit(Overloaded{[](const Reassign&) { return "reassign"; },
                               [](const FilterComponents&) { return "filter_components"; },
                               [](const FillPolygon&) { return "fill_polygon"; }, [](const Erase&) { return "erase"; },
                               [](const Merge&) { return "merge"; }, [](const SetClass&) { return "set_class"; },
                               [](const MaskEdit&) { return "mask"; }},
                    op);
}

bool needs_clusters(const Edit& edit) {
  if (std::holds_alternative<Reassign>(edit.op)) return true;
  if (const Erase* e = std::get_if<Erase>(&edit.op)) return e->cluster_at.has_value();
  return false;
}

bool EditPlan::frame_needs_clusters(std::size_t frame) const {
  if (frame >= per_frame.size()) return false;
  return std::any_of(per_frame[frame].begin(), per_frame[frame].end(),
                     [](const Edit* e) { return needs_clusters(*e); });
}

EditPlan plan_edits(const std::vector<Edit>& edits, const std::vector<std::string>& stems) {
  EditPlan plan;
  plan.per_frame.resize(stems.size());
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < stems.size(); ++i) index.emplace(stems[i], i);
  for (const Edit& e : edits) {
    if (std::holds_alternative<SetClass>(e.op)) {
      plan.sequence_wide.push_back(&e);
      continue;
    }
    const auto it = index.find(e.frame);
    if (it == index.end())
      throw std::invalid_argument("plan_edits: edits[" + std::to_string(e.index) + "]: unknown frame '" + e.frame +
                                  "'");
    plan.per_frame[it->second].push_back(&e);
  }
  return plan;
}

FrameEditResult apply_edits(LabelImage& labels, const EditFrame& frame, const std::vector<const Edit*>& edits) {
  FrameEditResult r;
  if (edits.empty()) return r;
  FrameEditor editor(labels, frame);
  for (const Edit* e : edits) {
    r.outcomes.push_back(editor.apply(*e, r.merges));
    const EditOutcome& o = r.outcomes.back();
    r.pixels_changed += o.pixels_changed;
    if (o.stale)
      ++r.stale;
    else
      ++r.applied;
  }
  return r;
}

Mask polygon_mask(const std::vector<PixelPos>& points, int width, int height) {
  Mask mask(width, height, 0);
  if (mask.empty() || points.empty()) return mask;
  std::vector<std::vector<cv::Point>> poly(1);
  poly[0].reserve(points.size());
  for (const PixelPos& p : points) poly[0].emplace_back(p.u, p.v);
  cv::Mat view(height, width, CV_8U, mask.data());  // a view: fillPoly writes into our buffer
  cv::fillPoly(view, poly, cv::Scalar(1), cv::LINE_8, 0);
  return mask;
}

std::vector<std::uint32_t> mask_runs(const Mask& mask) {
  std::vector<std::uint32_t> counts;
  const int w = mask.width(), h = mask.height();
  std::uint8_t current = 0;
  std::uint32_t run = 0;
  for (int u = 0; u < w; ++u)
    for (int v = 0; v < h; ++v) {
      const std::uint8_t x = mask(u, v) ? 1 : 0;
      if (x != current) {
        counts.push_back(run);
        run = 0;
        current = x;
      }
      ++run;
    }
  counts.push_back(run);
  return counts;
}

Mask mask_from_runs(const std::vector<std::uint32_t>& counts, int width, int height) {
  if (width < 0 || height < 0 ||
      runs_total(counts) != static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height))
    throw std::invalid_argument("mask_from_runs: the runs sum to " + std::to_string(runs_total(counts)) +
                                " pixels, the image has " + std::to_string(static_cast<std::int64_t>(width) * height));
  Mask m(width, height, 0);
  for_each_set(counts, [&](std::uint64_t p) {
    m(static_cast<int>(p / static_cast<std::uint64_t>(height)),
      static_cast<int>(p % static_cast<std::uint64_t>(height))) = 1;
  });
  return m;
}

std::string mask_key(int width, int height, const std::vector<std::uint32_t>& counts) {
  XXH3_state_t* state = XXH3_createState();
  if (!state) throw std::bad_alloc();
  XXH3_64bits_reset(state);
  const std::uint32_t size[2] = {static_cast<std::uint32_t>(width), static_cast<std::uint32_t>(height)};
  XXH3_64bits_update(state, size, sizeof size);
  if (!counts.empty()) XXH3_64bits_update(state, counts.data(), counts.size() * sizeof(std::uint32_t));
  const std::uint64_t h = XXH3_64bits_digest(state);
  XXH3_freeState(state);
  return xxh3_text(h);
}

std::string labels_under(const LabelImage& labels, const std::vector<std::uint32_t>& counts) {
  const int h = labels.height(), w = labels.width();
  std::vector<std::uint16_t> values;
  for_each_set(counts, [&](std::uint64_t p) {
    const int u = static_cast<int>(p / static_cast<std::uint64_t>(h)),
              v = static_cast<int>(p % static_cast<std::uint64_t>(h));
    if (u < w) values.push_back(labels(u, v));
  });
  return xxh3_text(XXH3_64bits(values.data(), values.size() * sizeof(std::uint16_t)));
}

ObjectEdits apply_object_edits(const std::vector<const Edit*>& edits, const std::vector<std::int64_t>& pixels_ever) {
  ObjectEdits r;
  for (const Edit* e : edits) {
    const SetClass* op = std::get_if<SetClass>(&e->op);
    if (!op) throw std::invalid_argument("apply_object_edits: only set_class edits are sequence-wide");
    if (!r.classes.emplace(op->label, op->class_name).second)
      throw EditError(e->index, "label", "object " + std::to_string(op->label) + " already has a class");
    EditOutcome o;
    o.index = e->index;
    o.op = op_name(e->op);
    const bool seen = op->label < pixels_ever.size() && pixels_ever[op->label] > 0;
    o.stale = !seen;
    if (!seen) o.stale_reason = "label " + std::to_string(op->label) + " has no pixel in any frame";
    r.outcomes.push_back(std::move(o));
  }
  return r;
}

}  // namespace gtbuild

// Manual corrections (SPEC §3 step 6, §4): the edit model and its application
// to one frame's label image. Plain structs, no file format (edits_io.hpp
// parses and validates edit files), no I/O.
//
// Edits address pixels, never cluster ids, so one edit file stays meaningful
// after a re-clustering with other parameters. An edit that no longer changes
// anything is *stale*: reported, not an error (see EditOutcome).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "gtbuild/core/clustering.hpp"
#include "gtbuild/core/image.hpp"

namespace gtbuild {

/// A pixel [u, v] = [column, row].
struct PixelPos {
  int u = 0;
  int v = 0;
  bool operator==(const PixelPos& o) const { return u == o.u && v == o.v; }
};

/// The cluster of the frame's clustering that contains `cluster_at` takes
/// `label`, or the label that pixel `label_at` has (exactly one of the two).
struct Reassign {
  PixelPos cluster_at;
  std::optional<std::uint16_t> label;
  std::optional<PixelPos> label_at;
};

/// The C key: connected components (GT.Connectivity) of the frame's new object
/// (label k) smaller than `min_size` pixels are dropped: their pixels get back
/// the label they had in S_{k-1}, as if their clusters had not voted.
struct FilterComponents {
  std::int64_t min_size = 0;
};

/// The valid pixels inside the polygon take `label`. Inside = covered by
/// polygon_mask(): pixel centres inside the outline by the even-odd rule, or
/// on the outline.
struct FillPolygon {
  std::vector<PixelPos> points;  ///< at least 3 vertices (pixel centres)
  std::uint16_t label = 0;
};

/// What `erase` turns pixels into.
enum class EraseTo { kNone, kBackground };

/// A cluster (at `cluster_at`) or a polygon (`points`) back to 0 or to
/// background (field `to`). Exactly one of cluster_at / points.
struct Erase {
  std::optional<PixelPos> cluster_at;
  std::vector<PixelPos> points;
  EraseTo to = EraseTo::kNone;
};

/// Two labels that are one object: every pixel of `from` takes `into` in this
/// frame; through S_{k+1} = edited S_k the merge holds for every later frame.
struct Merge {
  std::uint16_t from = 0;
  std::uint16_t into = 0;
};

/// Per-object metadata: the class name of object `label` (statistics, exports).
/// Sequence-wide: it has no frame and changes no pixel.
struct SetClass {
  std::uint16_t label = 0;
  std::string class_name;
};

/// The corrected pixels of one label in one frame, as `gtbuild edits import`
/// made them from an annotator's correction (docs/review.md): the valid pixels
/// of the mask take `label`. The mask itself is kept in the edit file's mask
/// file (`<edit file without .json>.masks`, edits_io.hpp) under `key`.
struct MaskEdit {
  std::uint16_t label = 0;
  std::string key;                    ///< the mask's name in the mask file: mask_key() of its size and runs
  std::string base;                   ///< labels_under() of the labels it was imported on; another value = stale
  int width = 0, height = 0;          ///< the mask's image size [px]
  std::vector<std::uint32_t> counts;  ///< mask_runs(): run lengths, column-major, starting with a run of 0s
};

using EditOp = std::variant<Reassign, FilterComponents, FillPolygon, Erase, Merge, SetClass, MaskEdit>;

struct Edit {
  std::size_t index = 0;  ///< position in the file's "edits" array (0-based): edits[index]
  std::string frame;      ///< the frame's stem; empty for set_class
  EditOp op;
};

/// "reassign", "filter_components", "fill_polygon", "erase", "merge", "set_class", "mask".
const char* op_name(const EditOp& op);

/// Whether the edit reads the frame's clustering (reassign, erase of a cluster).
bool needs_clusters(const Edit& edit);

/// The edits of a sequence grouped for application: per frame in file order,
/// and the sequence-wide ones.
struct EditPlan {
  std::vector<std::vector<const Edit*>> per_frame;  ///< [frame index 0..n-1]
  std::vector<const Edit*> sequence_wide;           ///< set_class
  bool frame_needs_clusters(std::size_t frame) const;
};

/// Group `edits` by frame. Throws std::invalid_argument for a frame stem not
/// in `stems` (validate first: edits_io.hpp). `edits` must outlive the plan.
EditPlan plan_edits(const std::vector<Edit>& edits, const std::vector<std::string>& stems);

/// An edit that cannot be applied (a label that does not exist in its frame).
/// The build turns it into an error of the edit file; the sequence fails.
class EditError : public std::runtime_error {
 public:
  EditError(std::size_t index, std::string field, const std::string& reason)
      : std::runtime_error("edits[" + std::to_string(index) + "]." + field + ": " + reason),
        index_(index),
        field_(std::move(field)),
        reason_(reason) {}
  std::size_t index() const { return index_; }
  const std::string& field() const { return field_; }
  const std::string& reason() const { return reason_; }

 private:
  std::size_t index_;
  std::string field_;
  std::string reason_;
};

/// What one edit did.
struct EditOutcome {
  std::size_t index = 0;
  std::string frame;                ///< stem (empty for set_class)
  std::string op;                   ///< op_name
  std::int64_t pixels_changed = 0;  ///< label-image pixels whose value this edit changed
  bool stale = false;  ///< it changed nothing (set_class: its object has no pixel in any frame; mask: or the labels
                       ///< under it are no longer those it was imported on)
  std::string stale_reason;  ///< why, when stale
};

/// Everything apply_edits reads of frame k besides its label image.
struct EditFrame {
  std::uint16_t k = 1;                   ///< frame index (1 = the empty scene)
  std::string stem;                      ///< for messages
  const Mask* valid = nullptr;           ///< valid pixels of frame k (required)
  const ClusterMap* clusters = nullptr;  ///< frame k's clustering (required when an edit needs_clusters)
  const LabelImage* previous = nullptr;  ///< S_{k-1} as edited (required by filter_components; null for k = 1)
  int connectivity = 8;                  ///< GT.Connectivity, for filter_components
};

struct FrameEditResult {
  std::vector<EditOutcome> outcomes;  ///< one per edit, in application order
  std::vector<Merge> merges;          ///< the merges that changed pixels
  std::int64_t pixels_changed = 0;    ///< sum over the edits (a pixel changed twice counts twice)
  std::int32_t applied = 0;           ///< edits that were not stale
  std::int32_t stale = 0;
};

/// A label exists in frame k when it is 0, 1 or k (the frame's own object,
/// also when the vote missed it), or an earlier object 2..k-1 that has at least
/// one pixel in the label image at the moment the edit is applied. Labels > k
/// are rejected by validation (edits_io.hpp).
///
/// Apply the edits of frame k (`edits`, all of that frame, in file order) to
/// `labels` = S_k after the automatic steps, in place. Pixels that are not
/// valid stay 0. Throws EditError for a label that does not exist, and
/// std::invalid_argument for inputs that break the contract (sizes, a missing
/// clustering, a set_class edit).
FrameEditResult apply_edits(LabelImage& labels, const EditFrame& frame, const std::vector<const Edit*>& edits);

/// Pixels inside a polygon: cv::fillPoly (8-connected outline, no sub-pixel
/// shift) on a width x height mask. A pixel is inside when its centre is
/// inside the outline by the even-odd rule or on the outline as rasterised;
/// vertices outside the image are clipped.
Mask polygon_mask(const std::vector<PixelPos>& points, int width, int height);

/// The run lengths of a binary mask in column-major order (pixel (u, v) at
/// position u·height + v), alternating 0s and 1s and starting with a run of 0s
/// (of length 0 when the first pixel is set): COCO's RLE. The runs sum to the
/// mask's size.
std::vector<std::uint32_t> mask_runs(const Mask& mask);

/// The mask of mask_runs() back. Throws std::invalid_argument when the runs do
/// not sum to width × height.
Mask mask_from_runs(const std::vector<std::uint32_t>& counts, int width, int height);

/// The name of a mask in a mask file: "xxh3:" and 16 hex digits of the XXH3
/// hash of its size and runs (a damaged mask no longer matches its name).
std::string mask_key(int width, int height, const std::vector<std::uint32_t>& counts);

/// "xxh3:" and 16 hex digits of the XXH3 hash of the label values under the
/// mask, in column-major order: what a mask edit was imported on (MaskEdit::base).
std::string labels_under(const LabelImage& labels, const std::vector<std::uint32_t>& counts);

/// The sequence-wide edits (set_class) once every frame is labelled.
struct ObjectEdits {
  std::map<std::uint16_t, std::string> classes;  ///< object label -> class name
  std::vector<EditOutcome> outcomes;             ///< one per set_class edit
};

/// `pixels_ever[l]` > 0 when label l has a pixel in some frame's final labels.
/// A set_class for a label never seen is stale (it is still recorded). Throws
/// EditError for two set_class edits of one label.
ObjectEdits apply_object_edits(const std::vector<const Edit*>& edits, const std::vector<std::int64_t>& pixels_ever);

}  // namespace gtbuild

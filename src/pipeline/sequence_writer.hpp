// One sequence labelled with one configuration into one output directory
// (sequence_writer.cpp): the serial labelling stage and the parallel writing stage.
#pragma once

#include <cstddef>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "edit_stage.hpp"
#include "gtbuild/core/amodal.hpp"
#include "gtbuild/core/bump.hpp"
#include "gtbuild/core/clustering.hpp"
#include "gtbuild/core/image.hpp"
#include "gtbuild/core/normals.hpp"
#include "gtbuild/core/sequence_labeler.hpp"
#include "gtbuild/io/dataset.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/frame_loader.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "gtbuild/pipeline/coco.hpp"
#include "staging.hpp"

namespace gtbuild {

/// What Algorithm 1 needs of frame `index` of a sequence: shared (read-only)
/// by every configuration that labels the same loaded frame (a sweep's points).
struct FrameInput {
  std::size_t index = 0;
  std::shared_ptr<const Frame> frame;
  std::shared_ptr<const Mask> valid;              ///< valid pixels (for the edits); null when the frame needs none
  std::shared_ptr<const ClusterMap> clusters;     ///< clustering within d_max; null when the frame needs none
  std::shared_ptr<BumpMemo> bump_memo = nullptr;  ///< shared with the other points of a sweep (same D_k); null: none
};

/// A frame of one configuration after the serial stage.
struct LabelledFrame {
  FrameInput input;
  LabelImage labels;  ///< S_k after the frame's edits
};

/// The images write() encodes from a labelled frame (empty where the output
/// is off). A function of the labels, the frame's colour and depth and the
/// output settings only: the points of a sweep whose labels of a frame are
/// the same share one encoding (SequenceWriter::encodes_like).
struct EncodedFrame {
  Bytes labels_png;      ///< labels/<stem>.png
  Bytes overlay_png;     ///< overlay/<stem>.png
  Bytes thumbnail_jpg;   ///< thumbs/<stem>.jpg (the report's gallery)
  double seconds = 0.0;  ///< encoding time, counted as writing by the labelers that write it (shared: split)
};

/// The surface (normals by local plane fits, radius 3 px) of a box of one
/// frame's depth around object k of one or more labellings of that frame: the
/// input of object k's descriptor (stats.json). A normal depends only on the
/// depth within its window, the box keeps a margin wider than the window
/// around every labelling's object, and when the sums the fit forms are exact
/// (`box_independent`) they do not depend on where the box begins: then each
/// labelling's descriptor from it is the one from its own box, bit for bit,
/// and a sweep's points compute it once.
struct ObjectSurface {
  const DepthImage* depth = nullptr;  ///< the frame's depth (the whole image) the box is cut from
  CameraIntrinsics camera;            ///< the camera the points are unprojected with (the frame's)
  std::uint16_t k = 0;                ///< the object
  int u0 = 0, v0 = 0;                 ///< the box's corner in the frame [px]
  SurfaceMaps maps;                   ///< over the box: normals at every labelling's pixels of object k
  /// A surface of several labellings whose sums of point coordinates in the
  /// normals' fit are all exact in double (the coordinates' magnitudes and
  /// least bits allow it; not so for a principal point a hair off an integer,
  /// say): a box within this one gives the same normals. Else (and for a
  /// surface of one labelling, which is not shared) false: each labelling
  /// computes its own box, as a build does.
  bool box_independent = false;
};

/// The surface around object k's pixels with a depth in every one of `labels`
/// (each the size of `depth`; `depth` must outlive the result); none when no
/// labelling has such a pixel.
std::optional<ObjectSurface> object_surface(const std::vector<const LabelImage*>& labels, const DepthImage& depth,
                                            const CameraIntrinsics& camera, std::uint16_t k);

/// Object k's descriptor in `labels` (the size of the surface's frame), from a
/// surface that covers it (object_surface of labellings that include
/// `labels`); none when the object has no pixel with a normal.
std::optional<ObjectShape> object_shape(const LabelImage& labels, const ObjectSurface& surface);

/// A new SequenceResult of `sequence` before any frame: id and camera.
SequenceResult start_sequence_result(const SequenceSource& sequence);

/// InputError: its message; anything else: "<sequence>: <what>" (a sequence's failure reason).
std::string sequence_failure_message(const SequenceSource& sequence, const std::exception& e);

/// One sequence labelled with one configuration into one output directory:
/// the Algorithm 1 stage (serial, in frame order: it feeds the core's
/// SequenceLabeler, sequence_labeler.hpp, which holds the recurrence) and the
/// writing stage (parallel over frames) of build_sequence - and of each point
/// of a sweep, which is what makes a point byte-identical to a build. The
/// output is staged and replaced as a whole by finish(); a writer destroyed
/// before finish() leaves the previous output untouched.
class SequenceWriter {
 public:
  /// Validates the edit file (throws InputError). `result` (from
  /// start_sequence_result) receives the frames, warnings and sizes.
  /// `write_labels` false: nothing per frame is written (a sweep's --write stats).
  /// `import`: EditStage's (`gtbuild edits import`).
  SequenceWriter(const SequenceSource& sequence, const Config& config, const std::filesystem::path& out_dir,
                 SequenceResult& result, bool write_labels = true, SequenceImport* import = nullptr);
  ~SequenceWriter();
  SequenceWriter(const SequenceWriter&) = delete;
  SequenceWriter& operator=(const SequenceWriter&) = delete;
  /// Frame 1 needs valid pixels / clusters only for its edits.
  bool frame_needs_valid(std::size_t index) const;
  bool frame_needs_clusters(std::size_t index) const;
  /// Algorithm 1 for one frame (steps 1-6, by the core's SequenceLabeler).
  /// Serial, in frame order. Throws InputError for a size mismatch or a
  /// camera motion that fails the sequence.
  std::shared_ptr<LabelledFrame> label(const FrameInput& input);
  /// The frame's images, encoded. Thread-safe.
  EncodedFrame encode(const LabelledFrame& frame) const;
  /// Whether encode() of `other` gives the same bytes for the same labelled frame.
  bool encodes_like(const SequenceWriter& other) const;
  /// Encode (unless `encoded` is given: encode() of this frame's labels, maybe
  /// by another labeler that encodes_like this one; its `seconds` are counted
  /// as this labeler's writing) and write the frame's files. `surface`: object
  /// k's surface shared with other labellings of the frame (object_surface;
  /// used when it was cut from this frame's depth for its object with this
  /// camera and is box_independent, else this labeler computes its own).
  /// Thread-safe between frames.
  void write(LabelledFrame& frame, const EncodedFrame* encoded = nullptr, const ObjectSurface* surface = nullptr);
  /// The camera of the sequence (final once frame 1 is labelled).
  const CameraIntrinsics& camera() const { return result_.camera; }
  /// After the last frame: stats.json, coco.json, output committed; result.ok.
  void finish();
  /// Seconds of the label / write stages so far (the caller adds load and cluster).
  StageTimes times() const;
  void add_times(const StageTimes& t);

 private:
  const SequenceSource& sequence_;
  const Config& config_;
  SequenceResult& result_;
  bool write_labels_;
  EditStage edits_;
  SequenceLabeler core_;  ///< Algorithm 1's recurrence (the labelling core)
  std::unique_ptr<StagingDir> staging_;
  const Mask no_valid_;  ///< the valid mask of a frame that needs none
  std::vector<FrameRecord> records_;
  std::vector<std::vector<ObjectMask>> masks_;   ///< by frame index (coco.json), filled by write()
  bool amodal_needed_ = false;                   ///< coco.json or amodal/ is written
  AmodalTracker amodal_;                         ///< object extents, updated by label()
  std::vector<AmodalTracker::Extents> extents_;  ///< by frame index: the extents as of that frame (label() -> write())
  std::vector<std::vector<AmodalAnnotation>> amodal_coco_;  ///< by frame index (coco.json), filled by write()
  std::vector<std::uint8_t> rgb_in_output_;                 ///< by frame index: write() wrote rgb/<stem>.png
  std::vector<std::uint8_t> depth_in_output_;               ///< by frame index: write() wrote depth/<stem>.png
  bool ocid_table_ = false;                                 ///< the OCID layout writes table-scene label values
  std::vector<std::optional<ObjectShape>> shapes_;  ///< by frame index (stats.json descriptors), filled by write()
  std::shared_ptr<const LabelledFrame> previous_;   ///< frame k-1 as labelled (the review's lost pixels)
  mutable std::mutex times_mutex_;
  StageTimes times_;
};

}  // namespace gtbuild

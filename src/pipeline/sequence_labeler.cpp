// Algorithm 1 and the writing of one sequence with one configuration (the
// serial and the writing stage of build_sequence; a sweep runs one per point).
#include <unistd.h>

#include <algorithm>
#include <chrono>

#include "gtbuild/bump.hpp"
#include "gtbuild/changes.hpp"
#include "gtbuild/coco.hpp"
#include "gtbuild/config_io.hpp"
#include "gtbuild/descriptor.hpp"
#include "gtbuild/errors.hpp"
#include "gtbuild/files.hpp"
#include "gtbuild/image_io.hpp"
#include "gtbuild/manifest.hpp"
#include "gtbuild/normals.hpp"
#include "gtbuild/pcd_io.hpp"
#include "gtbuild/ply_io.hpp"
#include "gtbuild/report.hpp"
#include "pipeline_internal.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// Whether frame `index`'s colour, as labelled, is in no input file (registered
/// to the depth, or decoded from a bag): the build writes it, rgb/<stem>.png.
bool colour_in_output(const SequenceSource& s, std::size_t index) {
  if (s.form == SequenceForm::kBag) return s.bag && !s.bag->colour_topic.empty();
  return s.colour_camera && s.frames[index].rgb;
}

std::string frame_file(const SequenceSource& s, std::size_t index) {
  const FrameFiles& f = s.frames[index];
  if (f.filtered) return f.filtered->string();
  if (!f.raw.empty()) return (f.raw.front().parent_path()).string();
  return f.depth.string();
}

}  // namespace

/// The staging directory of a sequence's output: built there, renamed into
/// place when complete, so a failed or interrupted build leaves the previous
/// output as it was.
struct StagingDir {
  fs::path final_dir, dir;
  explicit StagingDir(const fs::path& out_dir) : final_dir(out_dir) {
    dir = out_dir.parent_path() / ("." + out_dir.filename().string() + ".staging." + std::to_string(::getpid()));
    std::error_code ec;
    fs::remove_all(dir, ec);
    fs::create_directories(dir / "labels");
  }
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;
  void commit() {
    std::error_code ec;
    const fs::path old =
        final_dir.parent_path() / ("." + final_dir.filename().string() + ".old." + std::to_string(::getpid()));
    fs::remove_all(old, ec);
    if (fs::exists(final_dir, ec)) fs::rename(final_dir, old);
    fs::rename(dir, final_dir);
    fs::remove_all(old, ec);
    dir.clear();
  }
  ~StagingDir() {
    if (!dir.empty()) {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  }
};

SequenceResult start_sequence_result(const SequenceSource& sequence) {
  SequenceResult result;
  result.id = sequence.id;
  result.camera = sequence.camera;
  result.camera_source = !sequence.camera_source.empty() ? sequence.camera_source
                         : sequence.camera_file.empty()  ? "default (Kinect v1)"
                                                         : sequence.camera_file;
  return result;
}

std::string sequence_failure_message(const SequenceSource& sequence, const std::exception& e) {
  if (dynamic_cast<const InputError*>(&e)) return e.what();
  return sequence.id + ": " + e.what();
}

SequenceLabeler::SequenceLabeler(const SequenceSource& sequence, const Config& config, const fs::path& out_dir,
                                 SequenceResult& result, bool write_labels)
    : sequence_(sequence),
      config_(config),
      result_(result),
      write_labels_(write_labels),
      edits_(sequence),  // step 6: the edit file, validated before anything is written
      staging_(std::make_unique<StagingDir>(out_dir)),
      masks_(sequence.frames.size()),
      shapes_(sequence.frames.size()) {
  records_.reserve(sequence.frames.size());
}

SequenceLabeler::~SequenceLabeler() = default;

bool SequenceLabeler::frame_needs_valid(std::size_t index) const { return index > 0 || edits_.frame_has_edits(0); }

bool SequenceLabeler::frame_needs_clusters(std::size_t index) const {
  return index > 0 || edits_.frame_needs_clusters(0);
}

namespace {

/// The descriptor of object k over its pixels in S_k: normals by local plane
/// fits (radius 3 px). Computed on the object's bounding box plus a margin
/// wider than the plane-fit window, with the principal point moved with it: a
/// normal depends only on the pixels within its window, and the points are
/// the same 3D points, so the result is the whole frame's.
std::optional<ObjectShape> object_shape(const LabelImage& labels, const DepthImage& depth,
                                        const CameraIntrinsics& camera, std::uint16_t k) {
  int u0 = labels.width(), v0 = labels.height(), u1 = -1, v1 = -1;
  for (int v = 0; v < labels.height(); ++v)
    for (int u = 0; u < labels.width(); ++u)
      if (labels(u, v) == k && depth(u, v) > 0.0f)
        u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
  if (u1 < 0) return std::nullopt;
  const NormalParams params;
  const int margin = params.radius + 2;
  u0 = std::max(0, u0 - margin), v0 = std::max(0, v0 - margin);
  u1 = std::min(labels.width() - 1, u1 + margin), v1 = std::min(labels.height() - 1, v1 + margin);
  const int w = u1 - u0 + 1, h = v1 - v0 + 1;
  DepthImage box(w, h, 0.0f);
  Mask object(w, h, 0), defined(w, h, 0);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      box(u, v) = depth(u0 + u, v0 + v);
      defined(u, v) = box(u, v) > 0.0f;
      object(u, v) = defined(u, v) && labels(u0 + u, v0 + v) == k;
    }
  CameraIntrinsics shifted = camera;
  shifted.cx -= u0;
  shifted.cy -= v0;
  const SurfaceMaps maps = estimate_surface(box, shifted, defined, params, &object);
  RegionDescriptor d;
  try {
    d = describe_region(maps, object);
  } catch (const std::invalid_argument&) {  // no pixel with a normal (e.g. a few isolated pixels)
    return std::nullopt;
  }
  return ObjectShape{d.mean_deg, d.std_deg, to_string(d.surface), d.points};
}

}  // namespace

std::shared_ptr<LabelledFrame> SequenceLabeler::label(const FrameInput& input) {
  const auto t0 = Clock::now();
  auto w = std::make_shared<LabelledFrame>();
  w->input = input;
  const Frame& frame = *input.frame;
  const std::uint16_t k = static_cast<std::uint16_t>(input.index + 1);
  FrameRecord rec;
  rec.stem = frame.stem;
  rec.index = k;
  rec.depth_source = frame.depth_source;
  rec.filter_outliers = frame.filter.outliers_rejected;
  if (k == 1) {
    result_.width = frame.depth.width();
    result_.height = frame.depth.height();
    if (sequence_.camera_file.empty() && frame.fitted_camera) {
      result_.camera = *frame.fitted_camera;
      result_.camera_source = "fitted to the points of " + sequence_.frames[0].depth.filename().string();
    } else if (sequence_.camera_origin == CameraOrigin::kDefault) {
      result_.warnings.push_back(default_camera_warning(sequence_));  // no silent defaults (issue 21)
    }
    const Changes first = classify_first(frame.depth, config_.label);
    w->labels = first_labels(first);
    rec.counters.changes = first.counts;
  } else {
    const Frame& prev = *previous_->input.frame;
    if (!frame.depth.same_size(prev.depth))
      throw InputError(frame_file(sequence_, input.index),
                       "size " + std::to_string(frame.depth.width()) + "x" + std::to_string(frame.depth.height()) +
                           " differs from frame " + prev.stem + "'s " + std::to_string(result_.width) + "x" +
                           std::to_string(result_.height));
    const bool fill = config_.label.fill_dropouts;
    LabelStep step = label_step(fill ? last_.labels : previous_->labels, fill ? last_.depth : prev.depth, frame.depth,
                                *input.clusters, config_.label, config_.motion, k, result_.camera, background_);
    w->labels = std::move(step.labels);
    rec.counters = step.counters;
    if (rec.counters.motion.moved) {
      const std::string msg = "frame " + frame.stem + ": " + rec.counters.motion.reason;
      if (config_.motion.action == "fail")
        throw InputError(frame_file(sequence_, input.index), rec.counters.motion.reason);
      result_.warnings.push_back(msg);
    }
  }
  // Step 6: the frame's edits; S_{k+1} starts from the edited S_k.
  const ClusterMap* clusters = input.clusters && !input.clusters->ids.empty() ? input.clusters.get() : nullptr;
  const EditFrame edit_frame{k,
                             frame.stem,
                             input.valid ? input.valid.get() : &no_valid_,
                             clusters,
                             previous_ ? &previous_->labels : nullptr,
                             config_.label.connectivity};
  edits_.apply(input.index, w->labels, edit_frame, rec);
  if (config_.label.bump.recover) update_background_depth(background_, w->labels, frame.depth);
  if (config_.label.fill_dropouts) last_.update(w->labels, frame.depth);
  rec.label_pixels = label_histogram(w->labels, k);
  // Labels above the largest one present have no pixel: dropped, so that a long
  // sequence keeps no histogram of k entries per frame (memory ~ frames^2).
  while (rec.label_pixels.size() > 2 && rec.label_pixels.back() == 0) rec.label_pixels.pop_back();
  rec.label_pixels.shrink_to_fit();
  rec.total_pixels = static_cast<std::int64_t>(w->labels.size());
  records_.push_back(std::move(rec));
  // Frame k-1 is no longer needed once k is labelled.
  previous_ = w;
  std::lock_guard<std::mutex> lock(times_mutex_);
  times_.label += seconds_since(t0);
  return w;
}

EncodedFrame SequenceLabeler::encode(const LabelledFrame& w) const {
  const auto t0 = Clock::now();
  const OutputConfig& out = config_.output;
  EncodedFrame e;
  if (!write_labels_) return e;
  e.labels_png = encode_label_png(w.labels, out.png_compression);
  if (out.overlay || out.report) {
    const Frame& frame = *w.input.frame;
    const RgbImage overlay = make_overlay(w.labels, frame.rgb, frame.depth);
    if (out.overlay) e.overlay_png = encode_picture_png(overlay, out.png_compression);
    if (out.report) e.thumbnail_jpg = make_thumbnail(overlay);
  }
  e.seconds = seconds_since(t0);
  return e;
}

bool SequenceLabeler::encodes_like(const SequenceLabeler& other) const {
  const OutputConfig &a = config_.output, &b = other.config_.output;
  return write_labels_ == other.write_labels_ && a.png_compression == b.png_compression && a.overlay == b.overlay &&
         a.report == b.report;
}

void SequenceLabeler::write(LabelledFrame& w, const EncodedFrame* encoded) {
  auto t0 = Clock::now();
  double encoding_seconds = 0.0;
  const OutputConfig& out = config_.output;
  const Frame& frame = *w.input.frame;
  const std::string& stem = frame.stem;
  const fs::path& dir = staging_->dir;
  if (write_labels_) {
    EncodedFrame own;
    if (!encoded) {
      own = encode(w);
      encoded = &own;
      t0 = Clock::now();
    }
    encoding_seconds = encoded->seconds;
    write_file_atomic(dir / "labels" / (stem + ".png"), encoded->labels_png);
    if (out.overlay) write_file_atomic(dir / "overlay" / (stem + ".png"), encoded->overlay_png);
    if (out.report) write_file_atomic(dir / "thumbs" / (stem + ".jpg"), encoded->thumbnail_jpg);
    if (out.clusters && w.input.clusters && !w.input.clusters->ids.empty())
      write_file_atomic(dir / "clusters" / (stem + ".png"),
                        encode_cluster_png(w.input.clusters->ids, out.png_compression));
    // result_.camera is final once frame 1 is labelled (the serial stage ran before this frame's writing).
    if (out.clouds)
      write_labelled_pcd(dir / "clouds" / (stem + ".pcd"), frame.depth, frame.rgb, w.labels, result_.camera);
    if (out.meshes)
      write_labelled_ply(dir / "meshes" / (stem + ".ply"), frame.depth, frame.rgb, w.labels, result_.camera,
                         out.mesh_max_depth_jump);
    if (out.coco) masks_[w.input.index] = object_masks(w.labels);
    if (frame.rgb_registered && !frame.rgb.empty())
      write_file_atomic(dir / "rgb" / (stem + ".png"), encode_rgb_png(frame.rgb, out.png_compression));
  }
  // The descriptor of the object this frame placed (stats.json), here in the
  // parallel stage rather than in the serial one.
  if (w.input.index >= 1)
    shapes_[w.input.index] =
        object_shape(w.labels, frame.depth, result_.camera, static_cast<std::uint16_t>(w.input.index + 1));
  // Free the big buffers now; frame k-1 stays with the labeler until k is labelled.
  w.input.clusters.reset();
  w.input.valid.reset();
  std::lock_guard<std::mutex> lock(times_mutex_);
  times_.write += encoding_seconds + seconds_since(t0);
}

void SequenceLabeler::finish() {
  previous_.reset();
  result_.edits = edits_.finish(records_);
  result_.frames = std::move(records_);
  for (std::size_t i = 0; i < result_.frames.size(); ++i) result_.frames[i].shape = std::move(shapes_[i]);
  result_.ok = true;
  write_file_atomic(staging_->dir / "stats.json", sequence_stats_json(result_, config_));
  if (config_.output.coco && write_labels_) {
    const std::size_t n = sequence_.frames.size();
    std::vector<CocoFrame> coco(n);
    for (std::size_t i = 0; i < n; ++i) {
      coco[i].stem = result_.frames[i].stem;
      coco[i].index = result_.frames[i].index;
      if (colour_in_output(sequence_, i))
        coco[i].output_rgb_file = "rgb/" + coco[i].stem + ".png";
      else if (sequence_.frames[i].rgb)
        coco[i].rgb_file = relative_id(*sequence_.frames[i].rgb, sequence_.dir);
      coco[i].masks = std::move(masks_[i]);
    }
    write_file_atomic(staging_->dir / "coco.json", sequence_coco_json(result_, coco, config_.output));
  }
  staging_->commit();
}

StageTimes SequenceLabeler::times() const {
  std::lock_guard<std::mutex> lock(times_mutex_);
  return times_;
}

void SequenceLabeler::add_times(const StageTimes& t) {
  std::lock_guard<std::mutex> lock(times_mutex_);
  times_ += t;
}

}  // namespace gtbuild

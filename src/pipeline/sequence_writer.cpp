// The writing of one sequence with one configuration (SequenceWriter): it feeds
// the frames to the labelling core's SequenceLabeler (src/core) in order and
// writes what comes out (the serial and the writing stage of build_sequence; a
// sweep runs one per point).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "gtbuild/config/config_io.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/core/bump.hpp"
#include "gtbuild/core/changes.hpp"
#include "gtbuild/core/descriptor.hpp"
#include "gtbuild/core/normals.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"
#include "gtbuild/io/ocid.hpp"
#include "gtbuild/io/pcd_io.hpp"
#include "gtbuild/io/ply_io.hpp"
#include "gtbuild/pipeline/coco.hpp"
#include "gtbuild/pipeline/manifest.hpp"
#include "gtbuild/pipeline/report.hpp"
#include "overlay.hpp"
#include "sequence_writer.hpp"
#include "staging.hpp"
#include "stats_json.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string frame_file(const SequenceSource& s, std::size_t index) {
  const FrameFiles& f = s.frames[index];
  if (f.filtered) return f.filtered->string();
  if (!f.raw.empty()) return (f.raw.front().parent_path()).string();
  return f.depth.string();
}

}  // namespace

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

SequenceWriter::SequenceWriter(const SequenceSource& sequence, const Config& config, const fs::path& out_dir,
                               SequenceResult& result, bool write_labels, SequenceImport* import)
    : sequence_(sequence),
      config_(config),
      result_(result),
      write_labels_(write_labels),
      edits_(sequence, import),  // step 6: the edit file, validated before anything is written
      core_(config.label, config.motion),
      staging_(std::make_unique<StagingDir>(out_dir, std::vector<std::string>{"labels"})),
      masks_(sequence.frames.size()),
      shapes_(sequence.frames.size()) {
  records_.reserve(sequence.frames.size());
  amodal_needed_ = write_labels && (config.output.coco || config.output.amodal_masks);
  if (amodal_needed_) {
    extents_.resize(sequence.frames.size());
    amodal_coco_.resize(sequence.frames.size());
  }
  rgb_in_output_.assign(sequence.frames.size(), 0);
  depth_in_output_.assign(sequence.frames.size(), 0);
  ocid_table_ = ocid_table_scene(sequence.id);
}

SequenceWriter::~SequenceWriter() = default;

bool SequenceWriter::frame_needs_valid(std::size_t index) const { return index > 0 || edits_.frame_has_edits(0); }

bool SequenceWriter::frame_needs_clusters(std::size_t index) const {
  return index > 0 || edits_.frame_needs_clusters(0);
}

namespace {

bool same_camera(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  const Distortion &p = a.distortion, &q = b.distortion;
  return a.fx == b.fx && a.fy == b.fy && a.cx == b.cx && a.cy == b.cy && p.k1 == q.k1 && p.k2 == q.k2 && p.p1 == q.p1 &&
         p.p2 == q.p2 && p.k3 == q.k3;
}

/// The bounding box of the pixels of object k with a depth in `labels`, grown
/// by `box`'s current extent (u1 < 0: empty so far).
void grow_object_box(const LabelImage& labels, const DepthImage& depth, std::uint16_t k, int& u0, int& v0, int& u1,
                     int& v1) {
  for (int v = 0; v < labels.height(); ++v) {
    const std::uint16_t* l = labels.row(v);
    const float* d = depth.row(v);
    int first = -1, last = -1;
    for (int u = 0; u < labels.width(); ++u)
      if (l[u] == k && d[u] > 0.0f) {
        if (first < 0) first = u;
        last = u;
      }
    if (first < 0) continue;
    u0 = std::min(u0, first), u1 = std::max(u1, last), v0 = std::min(v0, v), v1 = std::max(v1, v);
  }
}

/// Whether every sum estimate_surface forms of the valid points' coordinates
/// (integral images over bands and columns, and their differences) is exact in
/// double: then its normals do not depend on where the box begins. Each
/// coordinate is a float, a multiple of 2^E with E the exponent of the least
/// non-zero |value| less 23; every such sum (at most 4 x the sum S of the
/// |values|) is a multiple of 2^E, exact while below 2^(E+53): S <= 2^(E+49).
bool window_sums_exact(const Vec3Image& points, const Mask& valid) {
  for (int c = 0; c < 3; ++c) {
    double least = 0.0, total = 0.0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (!valid[i]) continue;
      const double a = std::abs(static_cast<double>(points[i][c]));
      total += a;
      if (a > 0.0 && (least == 0.0 || a < least)) least = a;
    }
    if (least == 0.0) continue;
    int e = 0;
    std::frexp(least, &e);  // least = f * 2^e, f in [0.5, 1): its float ulp is at least 2^(e - 24)
    if (!(total <= std::ldexp(1.0, e - 24 + 49))) return false;
  }
  return true;
}

}  // namespace

std::optional<ObjectSurface> object_surface(const std::vector<const LabelImage*>& labels, const DepthImage& depth,
                                            const CameraIntrinsics& camera, std::uint16_t k) {
  int u0 = depth.width(), v0 = depth.height(), u1 = -1, v1 = -1;
  for (const LabelImage* l : labels) {
    require_same_size(*l, depth, "object_surface");
    grow_object_box(*l, depth, k, u0, v0, u1, v1);
  }
  if (u1 < 0) return std::nullopt;
  const NormalParams params;
  const int margin = params.radius + 2;
  u0 = std::max(0, u0 - margin), v0 = std::max(0, v0 - margin);
  u1 = std::min(depth.width() - 1, u1 + margin), v1 = std::min(depth.height() - 1, v1 + margin);
  const int w = u1 - u0 + 1, h = v1 - v0 + 1;
  DepthImage box(w, h, 0.0f);
  Mask objects(w, h, 0), defined(w, h, 0);
  for (int v = 0; v < h; ++v) {
    const float* d = depth.row(v0 + v) + u0;
    for (int u = 0; u < w; ++u) {
      box(u, v) = d[u];
      defined(u, v) = d[u] > 0.0f;
    }
    for (const LabelImage* l : labels) {
      const std::uint16_t* s = l->row(v0 + v) + u0;
      for (int u = 0; u < w; ++u) objects(u, v) |= static_cast<std::uint8_t>(defined(u, v) && s[u] == k);
    }
  }
  CameraIntrinsics shifted = camera;
  shifted.cx -= u0;
  shifted.cy -= v0;
  ObjectSurface out{&depth, camera, k, u0, v0, estimate_surface(box, shifted, defined, params, &objects), false};
  out.box_independent = labels.size() > 1 && window_sums_exact(out.maps.points, defined);  // only shared ones
  return out;
}

std::optional<ObjectShape> object_shape(const LabelImage& labels, const ObjectSurface& surface) {
  require_same_size(labels, *surface.depth, "object_shape");
  const SurfaceMaps& maps = surface.maps;
  const int w = maps.points.width(), h = maps.points.height();
  Mask object(w, h, 0);
  bool any = false;
  for (int v = 0; v < h; ++v) {
    const std::uint16_t* s = labels.row(surface.v0 + v) + surface.u0;
    const float* d = surface.depth->row(surface.v0 + v) + surface.u0;
    for (int u = 0; u < w; ++u) {
      const bool in = s[u] == surface.k && d[u] > 0.0f;
      object(u, v) = in;
      any |= in;
    }
  }
  if (!any) return std::nullopt;
  RegionDescriptor d;
  try {
    d = describe_region(maps, object);
  } catch (const std::invalid_argument&) {  // no pixel with a normal (e.g. a few isolated pixels)
    return std::nullopt;
  }
  return ObjectShape{d.mean_deg, d.std_deg, to_string(d.surface), d.points};
}

namespace {

/// The review queue's figures of frame k >= 2 (FrameRecord::review): object
/// k in S_k and its components, the earlier objects' pixels of S_{k-1} that
/// S_k gives neither to them nor to object k, the bumped objects where they are now.
FrameReview review_figures(const LabelImage& labels, const LabelImage* previous,
                           const std::vector<std::int64_t>* previous_histogram, const DepthImage& depth,
                           const CameraIntrinsics& camera, std::uint16_t k, const std::vector<BumpedObject>& bumps,
                           int connectivity) {
  FrameReview r;
  const int w = labels.width(), h = labels.height();
  const std::size_t n = static_cast<std::size_t>(k) + 1;
  std::vector<RegionSums> now(n), lost(previous ? n : 0);
  std::vector<char> wanted(n, 0);  // where a label is now: the bumped objects (object k always)
  bool any_bumped = false;
  for (const BumpedObject& b : bumps)
    if (b.accepted && b.label < n) wanted[b.label] = 1, any_bumped = true;
  constexpr int kBlock = 64;
  for (int v = 0; v < h; ++v) {
    const std::uint16_t* s = labels.row(v);
    const std::uint16_t* p = previous ? previous->row(v) : nullptr;
    const float* z = depth.row(v);
    for (int u = 0; u < w; ++u) {
      if (u % kBlock == 0 && !any_bumped) {
        // Most blocks hold neither object k nor a pixel whose label changed: found without a branch, skipped.
        const int end = std::min(w, u + kBlock);
        unsigned any = 0;
        if (p)
          for (int x = u; x < end; ++x) any |= static_cast<unsigned>(s[x] == k) | static_cast<unsigned>(s[x] != p[x]);
        else
          for (int x = u; x < end; ++x) any |= static_cast<unsigned>(s[x] == k);
        if (!any) {
          u = end - 1;
          continue;
        }
      }
      const std::uint16_t l = s[u];
      if (l == k) {
        now[k].add(u, v, z[u]);
        if (u == 0 || v == 0 || u == w - 1 || v == h - 1) ++r.object_border_pixels;
        continue;  // given to object k: not lost
      }
      if (any_bumped && l < n && wanted[l]) now[l].add(u, v, z[u]);
      if (p && p[u] != l && p[u] >= 2 && p[u] < n) lost[p[u]].add(u, v, z[u]);
    }
  }
  r.object = now[k].region(camera.fx, camera.fy);
  if (r.object.pixels > 0) {
    // Its components, labelled in its bounding box only (the same raster order: the same sums).
    const PixelRegion& b = r.object;
    Mask object(b.width, b.height, 0);
    DepthImage box(b.width, b.height, 0.0f);
    for (int v = 0; v < b.height; ++v)
      for (int u = 0; u < b.width; ++u) {
        object(u, v) = labels(b.x + u, b.y + v) == k;
        box(u, v) = depth(b.x + u, b.y + v);
      }
    const Components cc = connected_components(object, connectivity);
    r.object_components = static_cast<std::int32_t>(cc.sizes.size());
    r.object_parts = component_regions(cc, std::vector<char>(cc.sizes.size(), 1), box, camera.fx, camera.fy);
    for (PixelRegion& part : r.object_parts) part.x += b.x, part.y += b.y;
  }
  for (std::size_t q = 2; q < lost.size(); ++q)
    if (lost[q].pixels() > 0) {
      const std::int64_t before =
          previous_histogram && q < previous_histogram->size() ? (*previous_histogram)[q] : lost[q].pixels();
      r.lost.push_back({static_cast<std::uint16_t>(q), before, lost[q].region(camera.fx, camera.fy)});
    }
  std::stable_sort(r.lost.begin(), r.lost.end(),
                   [](const LabelledRegion& a, const LabelledRegion& b) { return a.region.pixels > b.region.pixels; });
  if (r.lost.size() > kMaxRegions) r.lost.resize(kMaxRegions);
  for (const BumpedObject& b : bumps)
    if (b.accepted && b.label < n) r.bumped.push_back({b.label, 0, now[b.label].region(camera.fx, camera.fy)});
  return r;
}

}  // namespace

std::shared_ptr<LabelledFrame> SequenceWriter::label(const FrameInput& input) {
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
  } else if (!frame.depth.same_size(result_.width, result_.height)) {
    throw InputError(frame_file(sequence_, input.index),
                     "size " + std::to_string(frame.depth.width()) + "x" + std::to_string(frame.depth.height()) +
                         " differs from frame " + sequence_.frames[input.index - 1].stem + "'s " +
                         std::to_string(result_.width) + "x" + std::to_string(result_.height));
  }
  // Step 6: the frame's edits act on the core's label memory M_k.
  const ClusterMap* clusters = input.clusters && !input.clusters->ids.empty() ? input.clusters.get() : nullptr;
  auto edits = [&](LabelImage& memory, const LabelImage* previous) {
    const EditFrame edit_frame{k,        frame.stem, input.valid ? input.valid.get() : &no_valid_,
                               clusters, previous,   config_.label.connectivity};
    edits_.apply(input.index, memory, edit_frame, rec);
  };
  const bool burst = frame.depth_source == "filtered" || frame.depth_source == "raw";
  SequenceFrame in{frame.depth, clusters, result_.camera, burst, &frame.rgb, input.bump_memo.get()};
  in.rgb_owner = std::shared_ptr<const RgbImage>(input.frame, &frame.rgb);  // kept, not copied, for frame k+1
  SequenceStep step = core_.push(in, edits);
  rec.counters = std::move(step.counters);
  if (step.refused) throw InputError(frame_file(sequence_, input.index), rec.counters.motion.reason);
  if (!step.warning.empty()) result_.warnings.push_back("frame " + frame.stem + ": " + step.warning);
  w->labels = std::move(step.labels);
  if (amodal_needed_) {
    // The extents as of this frame, for its writing stage (which may run after later frames are labelled).
    std::vector<std::uint16_t> bumped;
    for (const BumpedObject& b : rec.counters.bumps)
      if (b.accepted) bumped.push_back(b.label);
    amodal_.frame_labelled(w->labels, k, bumped);
    extents_[input.index] = amodal_.extents();
  }
  if (k >= 2)
    rec.review = review_figures(w->labels, previous_ ? &previous_->labels : nullptr,
                                records_.empty() ? nullptr : &records_.back().label_pixels, frame.depth, result_.camera,
                                k, rec.counters.bumps, config_.label.connectivity);
  previous_ = w;
  rec.label_pixels = label_histogram(w->labels, k);
  // Labels above the largest one present have no pixel: dropped, so that a long
  // sequence keeps no histogram of k entries per frame (memory ~ frames^2).
  while (rec.label_pixels.size() > 2 && rec.label_pixels.back() == 0) rec.label_pixels.pop_back();
  rec.label_pixels.shrink_to_fit();
  rec.total_pixels = static_cast<std::int64_t>(w->labels.size());
  records_.push_back(std::move(rec));
  std::lock_guard<std::mutex> lock(times_mutex_);
  times_.label += seconds_since(t0);
  return w;
}

EncodedFrame SequenceWriter::encode(const LabelledFrame& w) const {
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

bool SequenceWriter::encodes_like(const SequenceWriter& other) const {
  const OutputConfig &a = config_.output, &b = other.config_.output;
  return write_labels_ == other.write_labels_ && a.png_compression == b.png_compression && a.overlay == b.overlay &&
         a.report == b.report;
}

void SequenceWriter::write(LabelledFrame& w, const EncodedFrame* encoded, const ObjectSurface* surface) {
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
    write_file_atomic(dir / "labels" / (stem + ".png"), encoded->labels_png, Sync::writeback);
    if (out.overlay) write_file_atomic(dir / "overlay" / (stem + ".png"), encoded->overlay_png, Sync::writeback);
    if (out.report) write_file_atomic(dir / "thumbs" / (stem + ".jpg"), encoded->thumbnail_jpg, Sync::writeback);
    if (out.clusters && w.input.clusters && !w.input.clusters->ids.empty())
      write_file_atomic(dir / "clusters" / (stem + ".png"),
                        encode_cluster_png(w.input.clusters->ids, out.png_compression), Sync::writeback);
    // result_.camera is final once frame 1 is labelled (the serial stage ran before this frame's writing).
    if (out.clouds)
      write_labelled_pcd(dir / "clouds" / (stem + ".pcd"), frame.depth, frame.rgb, w.labels, result_.camera);
    if (out.meshes)
      write_labelled_ply(dir / "meshes" / (stem + ".ply"), frame.depth, frame.rgb, w.labels, result_.camera,
                         out.mesh_max_depth_jump);
    // The frame's colour as labelled, when no input file holds it (registered to the
    // depth, or a bag's) or the OCID layout asks for it; likewise its depth in mm.
    if (!frame.rgb.empty() && (out.ocid_layout || frame.rgb_registered)) {
      write_file_atomic(dir / "rgb" / (stem + ".png"), encode_rgb_png(frame.rgb, out.png_compression), Sync::writeback);
      rgb_in_output_[w.input.index] = 1;
    }
    if (out.ocid_layout || (out.coco && sequence_.form == SequenceForm::kBag)) {
      write_file_atomic(dir / "depth" / (stem + ".png"), encode_depth_png(frame.depth, 0.001, out.png_compression),
                        Sync::writeback);
      depth_in_output_[w.input.index] = 1;
    }
    if (out.ocid_layout) {
      // OCID's layout (ocid.hpp): besides rgb/ and depth/, labels in OCID's values and an XYZRGBA cloud.
      write_file_atomic(dir / "label" / (stem + ".png"),
                        encode_label_png(to_ocid_labels(w.labels, ocid_table_), out.png_compression), Sync::writeback);
      write_file_atomic(dir / "pcd" / (stem + ".pcd"), encode_xyzrgba_pcd(frame.depth, frame.rgb, result_.camera),
                        Sync::writeback);
    }
    if (amodal_needed_) {
      const std::vector<AmodalObject> objects = amodal_objects(w.labels, extents_[w.input.index]);
      extents_[w.input.index] = {};
      const int width = w.labels.width(), height = w.labels.height();
      if (out.amodal_masks)
        for (const AmodalObject& o : objects) {
          Mask m = o.amodal.to_mask(width, height);
          for (std::size_t i = 0; i < m.size(); ++i) m[i] = m[i] ? 255 : 0;
          write_file_atomic(dir / "amodal" / stem / (std::to_string(o.label) + ".png"),
                            encode_grey8_png(m, out.png_compression), Sync::writeback);
        }
      if (out.coco) {
        std::vector<AmodalAnnotation>& coco = amodal_coco_[w.input.index];
        for (const AmodalObject& o : objects)
          coco.push_back({o.label, region_rle(o.label, o.amodal, width, height), o.occlusion_rate()});
      }
    }
    if (out.coco) masks_[w.input.index] = object_masks(w.labels);
  }
  // The descriptor of the object this frame placed (stats.json), here in the
  // parallel stage rather than in the serial one.
  if (w.input.index >= 1) {
    const auto k = static_cast<std::uint16_t>(w.input.index + 1);
    if (surface && surface->box_independent && surface->depth == &frame.depth && surface->k == k &&
        same_camera(surface->camera, result_.camera)) {
      shapes_[w.input.index] = object_shape(w.labels, *surface);
    } else {
      const std::optional<ObjectSurface> own = object_surface({&w.labels}, frame.depth, result_.camera, k);
      if (own) shapes_[w.input.index] = object_shape(w.labels, *own);
    }
  }
  // Free the big buffers now; frame k-1 stays with the labeler until k is labelled.
  w.input.clusters.reset();
  w.input.valid.reset();
  w.input.bump_memo.reset();
  std::lock_guard<std::mutex> lock(times_mutex_);
  times_.write += encoding_seconds + seconds_since(t0);
}

void SequenceWriter::finish() {
  result_.edits = edits_.finish(records_);
  result_.frames = std::move(records_);
  for (std::size_t i = 0; i < result_.frames.size(); ++i) result_.frames[i].shape = std::move(shapes_[i]);
  result_.ok = true;
  write_file_atomic(staging_->dir / "stats.json", sequence_stats_json(result_, config_), Sync::writeback);
  if (config_.output.coco && write_labels_) {
    const std::size_t n = sequence_.frames.size();
    std::vector<CocoFrame> coco(n);
    for (std::size_t i = 0; i < n; ++i) {
      const FrameFiles& files = sequence_.frames[i];
      CocoFrame& c = coco[i];
      c.stem = result_.frames[i].stem;
      c.index = result_.frames[i].index;
      if (rgb_in_output_[i])
        c.rgb_file = "rgb/" + c.stem + ".png", c.rgb_root = "output";
      else if (files.rgb)
        c.rgb_file = relative_id(*files.rgb, sequence_.dir);
      if (depth_in_output_[i]) {
        // The output holds the depth: the OCID layout, or a bag (no input file holds its frames).
        c.depth_file = "depth/" + c.stem + ".png";
        c.depth_root = "output";
        c.depth_scale = 0.001;
      } else {
        // The depth the labels were computed from: filtered/, else depth/ (for raw/ bursts: their
        // first frame; the labels used the burst's average), or the .pcd (metres).
        c.depth_file = relative_id(files.filtered ? *files.filtered : files.depth, sequence_.dir);
        c.depth_scale = sequence_.form == SequenceForm::kPcd ? 1.0 : sequence_.camera.depth_scale;
      }
      c.masks = std::move(masks_[i]);
      if (amodal_needed_) c.amodal = std::move(amodal_coco_[i]);
    }
    write_file_atomic(staging_->dir / "coco.json", sequence_coco_json(result_, coco, config_.output), Sync::writeback);
  }
  staging_->commit();
}

StageTimes SequenceWriter::times() const {
  std::lock_guard<std::mutex> lock(times_mutex_);
  return times_;
}

void SequenceWriter::add_times(const StageTimes& t) {
  std::lock_guard<std::mutex> lock(times_mutex_);
  times_ += t;
}

}  // namespace gtbuild

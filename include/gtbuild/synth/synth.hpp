// Synthetic RGB-D acquisition sequences with exact reference labels (issue 3).
//
// A SceneSpec describes one acquisition sequence analytically: the camera, the
// background surfaces (label 1) and the objects in the order they are placed
// (object i, 0-based, has label i + 2 and is first seen in frame k = i + 2).
// render_frame() ray-casts frame k without noise; the Sensor turns that into
// the noisy frames of a Kinect v1-class structured-light camera; the reference
// labels are the noise-free labels, masked where the filtered depth is
// undefined. write_corpus() does all of it for a whole corpus, in parallel,
// with output that does not depend on the thread count.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "gtbuild/core/camera.hpp"
#include "gtbuild/core/image.hpp"

namespace gtbuild::synth {

namespace detail {
class SmoothField;  // src/synth/random.hpp
class SmoothRow;
}  // namespace detail

// ------------------------------------------------------------------ scene

/// Rigid transform from a local frame to its parent: x_parent = rotation * x_local + translation.
struct Pose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return rotation * p + translation; }
  Pose operator*(const Pose& o) const { return {rotation * o.rotation, rotation * o.translation + translation}; }
};

/// Procedural colour patterns, evaluated in the primitive's local frame.
enum class Pattern { kPlain, kMottled, kWood, kStripes, kChecker, kGrass, kCarpet };

struct Material {
  Rgb colour{150, 150, 150};          ///< base colour
  Rgb colour2{110, 110, 110};         ///< second colour of the pattern
  Pattern pattern = Pattern::kPlain;  ///< how colour and colour2 mix over the surface
  double scale = 0.05;                ///< [m] feature size of the pattern
  std::uint32_t texture_seed = 0;     ///< varies the pattern between surfaces of the same kind
  double ir_dropout = 0.0;            ///< [probability per frame] no depth from this surface (dark or shiny: 0.5..1)
  double specular = 0.0;              ///< [0..1] strength of the highlight in rgb
};

/// A region of a primitive with another material: the points of the local frame within
/// the ellipsoid (round) or box of `half_size` around `centre`.
struct Patch {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();     ///< [m] local frame of the primitive
  Eigen::Vector3d half_size = Eigen::Vector3d::Ones();  ///< [m] semi-axes / half extents
  bool round = true;                                    ///< ellipsoid (true) or box (false)
  Material material;
};

enum class Shape {
  kPlane,     ///< z = 0 of the local frame, two-sided; size = half extents in x, y (0 = unbounded)
  kBox,       ///< size = half extents
  kCylinder,  ///< axis = local z; size = (radius, -, half height); capped
  kSphere,    ///< size = (radius, -, -)
  kBlob,      ///< displaced ellipsoid; size = semi-axes; `waves` displace the radius
};

/// Radius factor of a blob in unit direction n: 1 + sum of amplitude * sin(frequency . n + phase).
struct BlobWave {
  Eigen::Vector3d frequency = Eigen::Vector3d::Zero();  ///< [rad per unit of direction]
  double amplitude = 0.0;                               ///< [fraction of the semi-axis]
  double phase = 0.0;                                   ///< [rad]
};

struct Primitive {
  Shape shape = Shape::kBox;
  Pose pose;                                               ///< local frame -> object frame (world for the background)
  Eigen::Vector3d size = Eigen::Vector3d::Constant(0.05);  ///< [m] meaning depends on `shape`
  std::vector<BlobWave> waves;                             ///< kBlob only
  Material material;
  std::vector<Patch> patches;  ///< regions with other materials (dark, shiny, printed)
};

/// One placed object: rigid, made of one or more primitives.
struct SceneObject {
  std::string kind;              ///< box, cylinder, sphere, stone, fruit, vegetable, board, handle, tool, small
  std::string shape;             ///< the primitive(s): box, cylinder, sphere, blob, handle+box
  std::string orientation;       ///< upright, lying, leaning, flat, resting
  Pose pose;                     ///< object frame -> world when placed (before any bump)
  std::vector<Primitive> parts;  ///< in the object frame
  int support = 0;               ///< 0: rests on the scene's support; i >= 1: on objects[i - 1]
  Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();  ///< [m] extents along the object's own axes
  bool same_colour_as_background = false;                ///< coloured like the surface behind / under it
  bool dark_patch = false;                               ///< has a dark or shiny patch that gives no depth
};

/// An earlier object shifted while a new one was placed (SPEC §3 disturbed pixels).
struct Bump {
  int frame = 0;                                    ///< k: visible from frame k on (with the placement of object k - 2)
  int object = 0;                                   ///< 0-based index of the shifted object (placed before frame k)
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();  ///< [m] world translation
  double yaw = 0.0;                                 ///< [rad] rotation about the vertical through the object's origin
};

struct CameraSpec {
  CameraIntrinsics intrinsics;                 ///< depth camera (rgb is registered to it)
  int width = 640;                             ///< [px]
  int height = 480;                            ///< [px]
  Pose pose;                                   ///< camera -> world; camera axes x right, y down, z forward
  Eigen::Vector3d projector{0.075, 0.0, 0.0};  ///< [m] IR projector position in camera coordinates
};

/// Directional light of the rgb image.
struct Light {
  Eigen::Vector3d direction{0.3, -0.4, 0.87};  ///< towards the light, world frame (normalised when used)
  double ambient = 0.45;                       ///< [0..1]
  double diffuse = 0.65;                       ///< [0..1]
};

enum class SceneType { kTable, kFloor, kOutdoor };

/// The group directory of a scene type: indoor-table, floor, outdoor.
const char* scene_group(SceneType type);

struct SceneSpec {
  SceneType type = SceneType::kTable;
  CameraSpec camera;
  std::vector<Primitive> background;  ///< label 1
  std::vector<SceneObject> objects;   ///< in placement order; objects[i] has label i + 2
  std::vector<Bump> bumps;            ///< sorted by frame
  Light light;
  Rgb sky{200, 215, 230};       ///< rgb where no surface is hit
  double extra_dropout = 0.0;   ///< [probability per frame] added random dropouts (ambient IR outdoors)
  double support_height = 0.0;  ///< [m] height of the surface the objects rest on (table top, floor)

  /// Frames of the sequence: the empty scene plus one per object.
  int frames() const { return static_cast<int>(objects.size()) + 1; }
};

/// World pose of objects[index] in frame k (its placement pose with the bumps of frames <= k).
Pose object_pose(const SceneSpec& scene, int index, int k);

// ------------------------------------------------------------------ rendering

/// The noise-free frame: what a perfect sensor at the camera sees.
struct RenderedFrame {
  DepthImage depth;         ///< [m] camera z of the nearest surface; 0 = no surface
  LabelImage labels;        ///< 1 background, k = object label, 0 = no surface (not masked by the sensor)
  RgbImage rgb;             ///< shaded colour without sensor noise
  Image<float> incidence;   ///< cos of the angle between viewing ray and surface normal (0 = no surface)
  Image<float> ir_dropout;  ///< [probability per frame] of the surface's material
  Mask shadow;              ///< 1 where the projector does not illuminate the surface point
};

/// Ray-cast frame k (1 = the empty scene; k >= 2 after objects[0..k-2] were placed).
/// Throws std::invalid_argument for k outside 1..frames().
RenderedFrame render_frame(const SceneSpec& scene, int k);

/// The amodal mask of object `label` in frame k (issue 20): the pixels where it
/// is the nearest surface when the objects placed after it are removed (the
/// background and the earlier objects stay, at their poses of frame k). Not
/// masked by the sensor. Contains the pixels where it is visible in
/// render_frame(scene, k). Throws std::invalid_argument for k outside
/// 1..frames() or a label that is no object of frame k.
Mask amodal_mask(const SceneSpec& scene, int k, std::uint16_t label);

/// Renders the frames of a sequence in order, each from the one before: only the pixels
/// whose camera or shadow rays may meet what was added or moved are cast again. The
/// result equals render_frame(scene, k); asking out of order falls back to it.
class SequenceRenderer {
 public:
  explicit SequenceRenderer(const SceneSpec& scene);
  /// Frame k (valid until the next call).
  const RenderedFrame& render(int k);

 private:
  const SceneSpec& scene_;
  RenderedFrame frame_;
  int k_ = 0;
};

// ------------------------------------------------------------------ sensor

/// How the per-frame depth noise is drawn.
enum class NoiseProfile {
  /// Calibrated on real Kinect v1 frames (shared/data/kinect-static-pairs,
  /// docs/noise.md): noise in disparity, a fixed sub-step offset per pixel, a
  /// small Gaussian per frame, heavy-tailed jumps of whole steps in blobs,
  /// flying pixels at depth edges; rounded to disparity steps. The default.
  kKinect,
  /// Gaussian axial noise σ_z(z) of Nguyen, Izadi & Lovell (2012) added in
  /// depth, then rounded to disparity steps (the generator before issue 18).
  kGaussian,
};

/// "kinect" | "gaussian".
const char* noise_profile_name(NoiseProfile profile);
/// The profile of a name; throws ConfigError for an unknown one.
NoiseProfile parse_noise_profile(const std::string& name);

/// Kinect v1-class structured-light sensor.
struct SensorModel {
  NoiseProfile profile = NoiseProfile::kKinect;  ///< how the depth noise of a frame is drawn
  // kKinect: in disparity steps (1/disparity_subpixel px) at the pixel's true disparity.
  double static_steps = 0.5;  ///< [steps] σ of the fixed per-pixel offset (smooth over static_cell); decides
                              ///< where between two steps a pixel sits
  double dynamic_steps =
      0.2;  ///< [steps] σ of the per-frame Gaussian part (correlated_share smooth over correlated_cell)
  double tail_probability = 0.025;  ///< [per pixel and frame] a jump of whole steps (the heavy tail)
  int tail_cell = 5;                ///< [px] jumps come in blobs of about this size (a smooth field over a threshold)
  double tail_offset = 0.7;         ///< [steps] smallest jump
  double tail_gain = 1.6;           ///< [steps per σ of the field beyond the threshold] how fast jumps grow
  double flying_probability =
      0.1;  ///< [per frame] at a depth edge: a depth between the two sides (mixed pixel; not calibrated)
  // kGaussian:
  double sigma_a = 0.0012;  ///< [m] σ_z = a + b (z - z0)^2 + c θ²/(√z (π/2 - θ)²) (Nguyen, Izadi & Lovell 2012)
  double sigma_b = 0.0019;  ///< [1/m]
  double sigma_z0 = 0.4;    ///< [m]
  double sigma_angle = 0.0001;  ///< [m^1.5] c, the incidence-angle term (kKinect: scales the dynamic part too)
  double static_share = 0.5;  ///< [fraction of σ_z²] kGaussian: fixed per pixel within a sequence (spatially smooth)
  double correlated_share = 0.4;  ///< [fraction of the rest] smooth per frame; the remainder is white per pixel
  int static_cell = 16;           ///< [px] correlation length of the static part
  int correlated_cell = 6;        ///< [px] correlation length of the per-frame smooth part
  double baseline = 0.075;        ///< [m] IR camera to projector
  int disparity_subpixel = 8;     ///< disparity steps per px (0 = no quantization)
  double min_range = 0.5;         ///< [m] nearer: no depth
  double max_range = 4.5;         ///< [m] farther: no depth
  double random_dropout = 0.004;  ///< [probability per frame and pixel]
  double edge_dropout = 0.10;     ///< [probability per frame] at a depth edge (kGaussian: 0.35)
  double edge_bleed = 0.2;        ///< [probability per frame] the far side of an edge reads the near side's depth
  double edge_jump = 0.02;        ///< [m] a neighbour this much nearer/farther (+1% of z) makes an edge
  double grazing_cos = 0.2;       ///< below this cos of incidence, dropouts rise linearly to 1 at 0
  double rgb_noise = 2.5;         ///< [8-bit levels] amplitude of the rgb pixel noise
  double rgb_gain = 0.03;         ///< [fraction] largest per-frame exposure change
};

/// The sensor of a noise profile: SensorModel{} is kKinect; kGaussian is the
/// generator before issue 18 (also 35% dropouts per frame at depth edges).
SensorModel sensor_model(NoiseProfile profile);

/// Where a frame's noise comes from: per-pixel values are hashed from these and the
/// pixel, so they do not depend on how the work is split.
struct NoiseKey {
  std::uint64_t seed = 0;
  std::uint32_t sequence = 0;
  std::uint32_t frame = 0;  ///< k
};

/// σ_z [m] at depth z [m] and incidence angle theta [rad].
double axial_sigma(const SensorModel& model, double z, double theta);

/// The depth [m] a sensor with focal length fx [px] reports for z after disparity quantization.
double quantize_disparity(const SensorModel& model, double fx, double z);

/// The noisy sensor looking at one rendered frame (which must outlive it). Holds the
/// per-pixel quantities that stay fixed within a burst; frame(b) is burst frame b (b = 0
/// is also the single frame). Thread-safe: every method is const and self-contained.
class Sensor {
 public:
  Sensor(const RenderedFrame& frame, const SceneSpec& scene, const SensorModel& model, NoiseKey key);

  /// One noisy depth frame in metres, quantized to whole millimetres like the device; 0 = undefined.
  DepthImage frame(int burst_index) const;
  /// The same into `out` (resized when needed), to reuse one buffer over a burst.
  void frame(int burst_index, DepthImage& out) const;
  /// Burst frame 0 (the single frame) and the mean of frames 0..n-1 in one pass: the same
  /// samples as frame(b), the same mean as a BurstAverager over them.
  struct Burst {
    DepthImage single;    ///< frame(0)
    DepthImage filtered;  ///< [m] mean of the defined samples rounded to mm; 0 below min_defined
  };
  Burst burst(int n, int min_defined) const;
  /// The rgb image with pixel noise and the frame's exposure.
  RgbImage rgb() const;

  int width() const { return width_; }
  int height() const { return height_; }

 private:
  int width_ = 0, height_ = 0;
  const RenderedFrame* rendered_;
  SensorModel model_;
  NoiseKey key_;
  double fx_ = 525.0;
  double a_corr_ = 0.0, a_white_ = 0.0;  ///< weights of the smooth and white per-frame noise
  struct Pixel {
    float base = 0.0f;   ///< [m] noise-free depth plus the pixel's static noise (kKinect: disparity [steps])
    float sigma = 0.0f;  ///< [m] σ_z (kKinect: σ of the dynamic part [steps]); 0 = never defined
    float drop = 1.0f;   ///< [probability per frame] of no depth
    float bleed =
        0.0f;  ///< [m] at an edge's far side: the near side's depth (+ static noise); 0 = none (kKinect: [steps])
    float other = 0.0f;  ///< [m] kKinect: at a depth edge, the depth across it (flying pixels); 0 = none
  };
  std::vector<Pixel> pixels_;
  std::vector<double> step_depth_;  ///< [m] depth of disparity step s (index s); empty = no quantization
  struct FrameKeys {                ///< the randomness of one burst frame
    std::uint64_t pixel = 0, bleed = 0, tail = 0;
    std::unique_ptr<detail::SmoothField> corr;
    std::unique_ptr<detail::SmoothField> tail_field;  ///< kKinect: where and how far the jumps go
  };
  FrameKeys keys(int burst_index) const;
  /// Row v of the burst frame with keys k (the one code path of frame() and burst()).
  void sample_row(int v, const FrameKeys& k, detail::SmoothRow& corr, detail::SmoothRow& tail, float* dst) const;
  double tail_threshold_ = 0.0;  ///< kKinect: |field| beyond this is a jump (two-sided, tail_probability)
};

/// Sum and count of the defined samples of a burst, pixel by pixel (in burst order).
class BurstAverager {
 public:
  BurstAverager(int width, int height);
  void add(const DepthImage& frame);
  /// Mean of the defined samples [m], rounded to whole mm; 0 where fewer than `min_defined`.
  DepthImage mean(int min_defined) const;
  int frames() const { return frames_; }

 private:
  int width_, height_, frames_ = 0;
  std::vector<double> sum_;
  std::vector<std::uint8_t> count_;
};

/// The reference of a frame: the noise-free labels, 0 where `filtered` is undefined.
LabelImage reference_labels(const RenderedFrame& frame, const DepthImage& filtered);

// ------------------------------------------------------------------ corpus

struct SynthConfig {
  std::uint64_t seed = 1;          ///< everything follows from it
  int sequences = 0;               ///< number of sequences; 0 = as many as `images` needs
  int images = 424;                ///< images that contain objects (frames k >= 2 summed), when sequences == 0
  int objects_min = 1;             ///< objects per sequence, at least
  int objects_max = 10;            ///< objects per sequence, at most
  double raw_share = 0.15;         ///< [fraction of sequences] written as raw/ bursts instead of filtered/
  int width = 640;                 ///< [px]
  int height = 480;                ///< [px]
  int burst = 15;                  ///< frames per burst
  int min_defined = 8;             ///< defined samples a filtered pixel needs
  double table_share = 0.45;       ///< [fraction of sequences] indoor-table scenes
  double floor_share = 0.30;       ///< [fraction] floor scenes; the rest is outdoor
  double bump_probability = 0.07;  ///< per placement from the second object on: an earlier object is shifted
  int png_compression = 1;         ///< zlib level 0..9 of the written PNGs
  SensorModel sensor;

  /// Throws ConfigError naming the field when a value is out of range.
  void validate() const;
};

/// One sequence of a corpus before it is generated.
struct SequencePlan {
  int index = 0;  ///< 0-based; names the sequence (seq<index>)
  SceneType type = SceneType::kTable;
  int objects = 0;
  bool raw = false;  ///< raw/ bursts instead of filtered/
  std::string id;    ///< relative path: <group>/seq<index, 3 digits>
};

/// The sequences of a corpus: deterministic in the config.
std::vector<SequencePlan> plan_corpus(const SynthConfig& config);

/// Random scene of a plan: camera, support, objects resting on it or on each other, bumps.
SceneSpec make_scene(const SynthConfig& config, const SequencePlan& plan);

/// Two acquisitions of one static scene, for noise statistics (docs/noise.md):
/// the last frame of a plan's scene seen twice with independent per-frame
/// noise (the fixed per-pixel part is the same, as for one camera), and its
/// background pixels more than `margin` px from anything else (an object, no
/// surface, a depth edge of the background such as a table's rim) that are
/// defined in both. `filtered`: the burst means instead of single frames.
struct StaticPair {
  DepthImage first, second;
  Mask background;
};
StaticPair static_pair(const SynthConfig& config, const SequencePlan& plan, bool filtered, int margin = 2);

/// Per-object statistics of a generated sequence.
struct ObjectStats {
  int label = 0;
  std::int64_t pixels = 0;           ///< reference pixels in the object's own frame
  std::int64_t pixels_unmasked = 0;  ///< noise-free visible pixels in its own frame
  std::int64_t pixels_last = 0;      ///< reference pixels in the last frame
  double depth = 0.0;                ///< [m] median noise-free depth of its pixels in its own frame
};

struct CorpusSummary {
  int sequences = 0;
  int images_with_objects = 0;
  int objects = 0;
  int objects_under_1000px = 0;
  int bumps = 0;
  std::vector<std::string> sequence_ids;
  double seconds = 0.0;
};

/// Generate the whole corpus: the dataset under `out` (SPEC §1 layout) and the reference
/// under `reference` (docs/synthetic.md). Directories are created; they must not hold
/// anything but an earlier synth output (marker file .gtbuild-synth), which is replaced.
/// Throws ConfigError on a bad config or unusable directories.
CorpusSummary write_corpus(const SynthConfig& config, const std::filesystem::path& out,
                           const std::filesystem::path& reference);

}  // namespace gtbuild::synth

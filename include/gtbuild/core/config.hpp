// Configuration of every stage: plain structs with defaults and units.
// configs/*.json mirror them 1:1 (item names in config_io.cpp); the core never
// parses anything.
#pragma once

#include <cstddef>
#include <iterator>
#include <string>
#include <vector>

#include "gtbuild/core/noise.hpp"

namespace gtbuild {

/// Closed choices. Each is parsed once, by config_io.cpp, from the name that
/// configs/*.json, --set and every written configuration use; choice_name()
/// gives that name back (outputs, hashes, messages).
enum class BagGrouping { pause, marker };                      ///< Bag.Grouping
enum class ClusterMethod { pixel, vccs, planar, multimodal };  ///< Cluster.Method
enum class MultimodalCombine { max, sum };                     ///< Multimodal.Combine
enum class MultimodalCompare { mean, border };                 ///< Multimodal.Compare
enum class MotionAction { fail, warn, ignore };                ///< Motion.Action

/// ChoiceNames<E>::names[i]: the written name of the value i of E, in documentation order.
template <class E>
struct ChoiceNames;
template <>
struct ChoiceNames<BagGrouping> {
  static constexpr const char* names[] = {"pause", "marker"};
};
template <>
struct ChoiceNames<ClusterMethod> {
  static constexpr const char* names[] = {"pixel", "vccs", "planar", "multimodal"};
};
template <>
struct ChoiceNames<MultimodalCombine> {
  static constexpr const char* names[] = {"max", "sum"};
};
template <>
struct ChoiceNames<MultimodalCompare> {
  static constexpr const char* names[] = {"mean", "border"};
};
template <>
struct ChoiceNames<MotionAction> {
  static constexpr const char* names[] = {"fail", "warn", "ignore"};
};

/// Every written name of E, in documentation order.
template <class E>
std::vector<std::string> choice_names() {
  return {std::begin(ChoiceNames<E>::names), std::end(ChoiceNames<E>::names)};
}

/// The written name of `value`; "" for a value outside the enum (a cast).
template <class E>
std::string choice_name(E value) {
  const auto i = static_cast<std::size_t>(value);
  return i < std::size(ChoiceNames<E>::names) ? ChoiceNames<E>::names[i] : "";
}

/// Bumped objects (bump.hpp): Bump.* items. Off = the report's rule (vacated pixels 0,
/// the pixels an earlier object moved into go to the new object).
struct BumpConfig {
  bool recover = true;                 ///< Bump.Recover: find the motion of earlier objects that left disturbed pixels and keep their label
  int min_disturbed_pixels = 20;       ///< Bump.MinDisturbedPixels [px]: an earlier object with fewer disturbed pixels is not examined
  double min_disturbed_share = 0.05;   ///< Bump.MinDisturbedShare [fraction of the object's pixels]: idem, relative
  double max_shift = 0.08;             ///< Bump.MaxShift [m]: largest translation searched
  double max_rotation_deg = 15.0;      ///< Bump.MaxRotation [deg]: largest rotation about the support's normal searched
  double min_fit = 0.8;                ///< Bump.MinFit [fraction]: share of the moved object's visible points that must lie on the new surface
};

/// Refine.* items: the colour refinement of the new object's outline.
struct RefineConfig {
  bool trim = true;                ///< Refine.Trim: remove outline pixels of the new object whose colour did not change
  bool extend = true;              ///< Refine.Extend: add neighbouring pixels whose chromaticity changed
  int radius = 2;                  ///< Refine.Radius [px]: width of the band around the depth outline that is refined
  double colour_threshold = 10.0;  ///< Refine.ColourThreshold [8-bit levels]: a colour changed when one channel
                                   ///< differs by more than this between frames k-1 and k
  double chroma_threshold = 0.03;  ///< Refine.ChromaThreshold [-]: extension needs this change of chromaticity
                                   ///< (r, g, b)/(r + g + b) in one component (a shadow keeps it)
  double max_changed_share = 0.2;  ///< Refine.MaxChangedShare [fraction]: above this share of unchanged comparable
                                   ///< background pixels with changed colour (exposure, light) the frame is not refined
  double min_object_changed_share = 0.5;  ///< Refine.MinObjectChangedShare [fraction]: below this share of the new
                                          ///< object's pixels with changed colour (a frozen or unregistered rgb, an
                                          ///< object the colour of its background) the frame is not refined
};

/// Algorithm 1 (SPEC §3): GT.* items of the technical report's Table 1 and ours.
struct LabelConfig {
  double difference_threshold = 0.010;  ///< GT.DifferenceThreshold, τ_GT [m]: a depth decrease larger than this is a change
  double perc_threshold = 0.80;         ///< GT.PercThreshold, α_GT [fraction]: share of a cluster's comparable pixels that must change
  double max_dist = 2.0;                ///< GT.MaxDist, d_max [m]: only points with depth <= d_max are considered
  int min_component_size = 30;          ///< GT.minConnectedComponentSize, n_cc [px]: smaller components of a new object are dropped
  double depth_quadratic = 0.0;         ///< GT.DepthQuadraticThreshold, c [1/m]: τ(z) = τ_GT + c·z² (0 = off)
  bool newly_defined_changed = true;    ///< GT.NewlyDefinedAsChanged: pixels undefined in k-1 and valid in k count as changed
  int connectivity = 8;                 ///< GT.Connectivity: 4 or 8, neighbourhood of the connected components
  bool fill_dropouts = true;            ///< GT.FillDropouts: a pixel undefined in k-1 is compared with its last defined depth and keeps its last label (LastObservation)
  double grow_threshold = 0.0;          ///< GT.GrowThreshold [m]: after the CC filter the new object grows into neighbouring pixels nearer by more than this (+ c·z²); 0 = off (docs/quality.md: on real frames a rim is the sensor's edge fattening)
  double min_significance = 2.0;        ///< GT.MinSignificance [σ(z)]: components whose median depth decrease is below this many σ(z) (Noise.*) are dropped, and the object grows only into pixels nearer by this many σ(z) (0 = off)
  double min_component_area = 3.0;      ///< GT.MinComponentArea [cm²]: components whose surface (Σ z²/(fx·fy) over their pixels) is smaller are dropped too (0 = off)
  bool label_memory = true;             ///< GT.LabelMemory: keep each pixel's owner (M_k) apart from what frame k emits (S_k); false = the report's S_k = S_{k-1} with every disturbed or invalid pixel set to 0 for good
  double min_disturbed_area = 10.0;     ///< GT.MinDisturbedArea [cm²]: with GT.LabelMemory, a region of significant depth change (disturbed, or off its owner's surface) must cover this much surface (and n_cc px) to release or blank its pixels
  NoiseConfig noise;                    ///< Noise.*: the sensor noise model σ(z) (noise.hpp)
  BumpConfig bump;                      ///< Bump.*
  RefineConfig refine;                  ///< Refine.*: the colour refinement of the new object's outline (refine.hpp)
};

/// Burst averaging: raw/<stem>/<n>.png -> filtered depth (SPEC §1).
struct FilterConfig {
  double outlier_distance = 0.03;  ///< Filter.OutlierDistance [m]: samples farther than this from the per-pixel median are rejected
  double min_valid_fraction = 0.5; ///< Filter.MinValidFraction [fraction]: fewer defined, non-outlier samples -> undefined pixel
};

/// Decoding the input images and clouds (the load stage): each file's header
/// is read first, and one beyond these limits is refused before any memory is
/// allocated for it (a 124 KB PNG can claim 8000 x 8000 pixels).
struct InputConfig {
  int max_pixels = 16777216;  ///< Input.MaxPixels [px]: largest width x height of a depth, colour or raw image (or points of a PCD cloud): 4096 x 4096
  int max_image_mib = 64;     ///< Input.MaxImageMiB [MiB]: largest decoded image, width x height x channels x bytes per channel
};

/// VCCS supervoxels (Papon et al. 2013, pcl::SupervoxelClustering).
struct VccsConfig {
  double voxel_resolution = 0.008;  ///< VCCS.VoxelResolution [m]: octree leaf size
  double seed_resolution = 0.05;    ///< VCCS.SeedResolution [m]: spacing of the supervoxel seeds
  double color_importance = 0.2;    ///< VCCS.ColorImportance [-]
  double spatial_importance = 0.4;  ///< VCCS.SpatialImportance [-]
  double normal_importance = 1.0;   ///< VCCS.NormalImportance [-]
  bool single_camera_transform = false;  ///< VCCS.UseSingleCameraTransform: PCL's depth-dependent voxel transform
};

/// Planar surface segments (in the spirit of Cupec & Vidović 2016): region growing
/// on the plane of the segment. σ(z) is the sensor's depth noise (Noise.*, noise.hpp).
struct PlanarConfig {
  int normal_radius = 3;                ///< Planar.NormalRadius [px]: half-size of the normal's plane-fit window
  double depth_jump_sigmas = 5.0;       ///< Planar.DepthJumpSigmas [σ(z)]: neighbours differing more in depth are not connected
  double max_angle_deg = 15.0;          ///< Planar.MaxAngle [deg]: max angle between a pixel's normal and its segment's plane normal
  double plane_distance_sigmas = 3.0;   ///< Planar.PlaneDistanceSigmas [σ(z)]: max distance of a pixel from its segment's plane
  int min_segment_size = 30;            ///< Planar.MinSegmentSize [px]: smaller segments are leftovers (attached to a neighbour or kept)
};

/// Multimodal region growing (Stefańczyk & Kasprzak): a pixel joins when
/// S = FUN(d_R/T_R, d_D/T_D, d_N/T_N, d_C/T_C) <= 1.
struct MultimodalConfig {
  int normal_radius = 3;               ///< Multimodal.NormalRadius [px]: half-size of the normal window (also the curvature baseline)
  double depth_jump_sigmas = 5.0;      ///< Multimodal.DepthJumpSigmas [σ(z)]: neighbours differing more in depth are not connected
  double color_threshold = 0.05;       ///< Multimodal.ColorThreshold, T_R [-]: distance of normalized rgb (R, G, B)/(R+G+B)
  double distance_threshold = 0.01;    ///< Multimodal.DistanceThreshold, T_D [m]: 3D distance to the neighbour grown from
  double angle_threshold_deg = 10.0;   ///< Multimodal.AngleThreshold, T_N [deg]: angle between normals
  double curvature_threshold = 0.025;  ///< Multimodal.CurvatureThreshold, T_C [m]: difference of curvature radii
  double max_curvature_radius = 0.05;  ///< Multimodal.MaxCurvatureRadius [m]: radii are clamped to this (flat surfaces)
  MultimodalCombine combine = MultimodalCombine::max;  ///< Multimodal.Combine: sum | max (FUN)
  MultimodalCompare compare =
      MultimodalCompare::mean;  ///< Multimodal.Compare: mean (segment's mean) | border (pixel grown from)
};

/// Which over-segmentation the cluster vote uses.
struct ClusterConfig {
  ClusterMethod method = ClusterMethod::multimodal;  ///< Cluster.Method: pixel | vccs | planar | multimodal
  double max_depth = 0.0;        ///< Cluster.MaxDepth [m]: cluster pixels up to this depth, then keep the parts within d_max (0 = d_max). A sweep over d_max sets it to the largest d_max so one clustering serves every point.
  VccsConfig vccs;
  PlanarConfig planar;
  MultimodalConfig multimodal;
};

/// Camera or scene motion between acquisitions (SPEC §3, camera motion).
struct MotionConfig {
  double max_disturbed_share = 0.03;    ///< Motion.MaxDisturbedShare [fraction of comparable px]
  double max_unexplained_share = 0.03;  ///< Motion.MaxUnexplainedShare [fraction of comparable px]: changed pixels outside the new object
  MotionAction action = MotionAction::fail;  ///< Motion.Action: fail | warn | ignore
};

/// What a build writes besides labels/ and stats.
struct OutputConfig {
  bool overlay = true;       ///< Output.Overlay: write overlay/<stem>.png
  bool clusters = false;     ///< Output.Clusters: write clusters/<stem>.png (cluster id + 1 in 24-bit RGB; 0 = none)
  int png_compression = 1;   ///< Output.PngCompression: zlib level 0..9 of the written PNGs (1: the speed setting, see image_io.hpp; else adaptive filters)
  bool clouds = false;       ///< Output.Clouds: write clouds/<stem>.pcd (organized PointXYZRGBL, binary compressed)
  bool meshes = false;       ///< Output.Meshes: write meshes/<stem>.ply (binary PLY, vertex colour and label)
  double mesh_max_depth_jump = 0.03;  ///< Output.MeshMaxDepthJump [m]: no triangle whose vertex depths differ by more
  bool coco = true;          ///< Output.Coco: write coco.json (COCO instance annotations, RLE masks) for the corpus
  bool ocid_layout =
      false;  ///< Output.OcidLayout: also write rgb/, depth/ (mm), label/ (OCID values), pcd/ (XYZRGBA) as OCID does
  bool amodal_masks =
      false;  ///< Output.AmodalMasks: write amodal/<stem>/<label>.png: every object's amodal mask (8-bit, 255 = object)
  bool report = true;        ///< Output.Report: write report/index.html (statistics, plots, gallery of thumbnails)
};

/// ROS 1 bag input (bag.hpp, docs/input.md): which topics hold the depth and
/// colour images and their cameras, and how the depth images group into
/// acquisitions. An empty topic is found in the bag: the one image topic of a
/// depth (or colour) encoding, the camera_info beside an image topic.
struct BagConfig {
  std::string depth_topic;        ///< Bag.DepthTopic: sensor_msgs/Image, 16UC1 | mono16 (× Bag.DepthScale) or 32FC1 [m]; "" = the bag's one depth image topic
  std::string colour_topic;       ///< Bag.ColourTopic: sensor_msgs/Image, rgb8 | bgr8 | rgba8 | bgra8 | mono8; "" = the bag's one colour image topic (or none), "none" = no colour
  std::string depth_info_topic;   ///< Bag.DepthInfoTopic: sensor_msgs/CameraInfo of the depth camera; "" = beside Bag.DepthTopic
  std::string colour_info_topic;  ///< Bag.ColourInfoTopic: sensor_msgs/CameraInfo of the colour camera; "" = beside Bag.ColourTopic
  BagGrouping grouping = BagGrouping::pause;  ///< Bag.Grouping: pause (a gap of Bag.Pause between depth images starts
                                              ///< an acquisition) | marker (each message on Bag.MarkerTopic starts one)
  double pause = 1.0;             ///< Bag.Pause [s]: a gap at least this long between two depth images separates acquisitions
  std::string marker_topic;       ///< Bag.MarkerTopic: any message type; required with Bag.Grouping = marker
  int burst_frames = 0;           ///< Bag.BurstFrames [frames]: an acquisition's burst is its first this many depth images; 0 = all of them
  double depth_scale = 0.0;       ///< Bag.DepthScale [m per unit] of 16-bit depth; 0 = the recording's (RealSense "Depth Units"), else 0.001 (ROS REP 118: millimetres)
};

/// The whole configuration of a build.
struct Config {
  LabelConfig label;
  FilterConfig filter;
  InputConfig input;
  BagConfig bag;
  ClusterConfig cluster;
  MotionConfig motion;
  OutputConfig output;
};

}  // namespace gtbuild

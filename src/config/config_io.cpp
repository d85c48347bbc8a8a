#include "gtbuild/config/config_io.hpp"
#include "gtbuild/config/json_checks.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>

namespace gtbuild {
namespace {

using json = nlohmann::ordered_json;

struct Item {
  ConfigItemInfo info;
  std::function<void(Config&, const json&)> set;  // validates; throws ConfigError
  std::function<json(const Config&)> get;
};

[[noreturn]] void fail(const std::string& item, const std::string& why) {
  throw ConfigError("config item '" + item + "': " + why);
}

std::string show(const json& v) { return v.dump(); }

std::string range_text(double lo, double hi, bool lo_open) {
  std::ostringstream s;
  s << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
  return s.str();
}

template <class Ref>
Item number(const std::string& name, const std::string& unit, double lo, double hi, bool lo_open,
            const std::string& description, Ref ref) {
  Item it;
  it.info = {name, "number", unit, range_text(lo, hi, lo_open), description};
  it.set = [=](Config& c, const json& v) {
    if (!v.is_number()) fail(name, "expected a number, got " + show(v));
    const double x = v.get<double>();
    if (!std::isfinite(x) || x < lo || x > hi || (lo_open && x <= lo))
      fail(name, show(v) + " is out of range " + range_text(lo, hi, lo_open));
    ref(c) = x;
  };
  it.get = [=](const Config& c) { return json(ref(const_cast<Config&>(c))); };
  return it;
}

template <class Ref>
Item integer(const std::string& name, const std::string& unit, long long lo, long long hi,
             const std::string& description, Ref ref, std::vector<long long> choices = {}) {
  Item it;
  std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (!choices.empty()) {
    range.clear();
    for (long long ch : choices) range += (range.empty() ? "" : " | ") + std::to_string(ch);
  }
  it.info = {name, "integer", unit, range, description};
  it.set = [=](Config& c, const json& v) {
    if (!v.is_number()) fail(name, "expected an integer, got " + show(v));
    const double x = v.get<double>();
    if (!std::isfinite(x) || std::floor(x) != x) fail(name, "expected an integer, got " + show(v));
    if (x < static_cast<double>(lo) || x > static_cast<double>(hi)) fail(name, show(v) + " is out of range " + range);
    const long long n = static_cast<long long>(x);
    if (!choices.empty() && std::find(choices.begin(), choices.end(), n) == choices.end())
      fail(name, show(v) + " is not one of " + range);
    ref(c) = static_cast<int>(n);
  };
  it.get = [=](const Config& c) { return json(ref(const_cast<Config&>(c))); };
  return it;
}

template <class Ref>
Item boolean(const std::string& name, const std::string& description, Ref ref) {
  Item it;
  it.info = {name, "boolean", "", "true | false", description};
  it.set = [=](Config& c, const json& v) {
    if (!v.is_boolean()) fail(name, "expected true or false, got " + show(v));
    ref(c) = v.get<bool>();
  };
  it.get = [=](const Config& c) { return json(ref(const_cast<Config&>(c))); };
  return it;
}

/// One of the closed choices of config.hpp: written as its name, parsed here and nowhere else.
template <class E, class Ref>
Item choice(const std::string& name, const std::string& description, Ref ref) {
  Item it;
  std::string range;
  for (const auto& ch : choice_names<E>()) range += (range.empty() ? "" : " | ") + ch;
  it.info = {name, "string", "", range, description};
  it.set = [=](Config& c, const json& v) {
    if (!v.is_string()) fail(name, "expected one of " + range + ", got " + show(v));
    const std::string s = v.get<std::string>();
    E e{};
    if (!choice_from_name(s, e)) fail(name, "'" + s + "' is not one of " + range);
    ref(c) = e;
  };
  it.get = [=](const Config& c) { return json(choice_name(ref(const_cast<Config&>(c)))); };
  return it;
}

/// A free string; `check` returns "" when it is acceptable, else why not.
template <class Ref>
Item text(const std::string& name, const std::string& range, const std::string& description, Ref ref,
          std::function<std::string(const std::string&)> check = {}) {
  Item it;
  it.info = {name, "string", "", range, description};
  it.set = [=](Config& c, const json& v) {
    if (!v.is_string()) fail(name, "expected a string, got " + show(v));
    const std::string s = v.get<std::string>();
    if (check) {
      const std::string why = check(s);
      if (!why.empty()) fail(name, "'" + s + "': " + why);
    }
    ref(c) = s;
  };
  it.get = [=](const Config& c) { return json(ref(const_cast<Config&>(c))); };
  return it;
}

/// A ROS topic name: "" (found in the bag) or an absolute name without spaces.
std::string topic_problem(const std::string& s, bool none_allowed) {
  if (s.empty() || (none_allowed && s == "none")) return "";
  if (s[0] != '/') return "a topic name starts with '/' (as rosbag info shows it)";
  for (const char ch : s)
    if (static_cast<unsigned char>(ch) < 0x20) return "a topic name has no control characters";
  return "";
}

// The table. Order = documentation order = order in written configurations.
// Built on each call (a few microseconds): no static state in the library.
std::vector<Item> items() {
  {
    std::vector<Item> t;
    t.push_back(number("GT.DifferenceThreshold", "m", 0.0, 1.0, false,
                       "τ_GT: a depth decrease larger than this is a change",
                       [](Config& c) -> double& { return c.label.difference_threshold; }));
    t.push_back(
        number("GT.PercThreshold", "fraction", 0.0, 1.0, false,
               "α_GT: a cluster goes to the new object when at least this share of its comparable pixels changed",
               [](Config& c) -> double& { return c.label.perc_threshold; }));
    t.push_back(number("GT.MaxDist", "m", 0.0, 100.0, true, "d_max: only points with depth <= d_max are considered",
                       [](Config& c) -> double& { return c.label.max_dist; }));
    t.push_back(integer("GT.minConnectedComponentSize", "px", 0, 100000000,
                        "n_cc: connected components of the new object smaller than this are dropped",
                        [](Config& c) -> int& { return c.label.min_component_size; }));
    t.push_back(number("GT.DepthQuadraticThreshold", "1/m", 0.0, 1.0, false,
                       "c of the depth-dependent threshold τ(z) = τ_GT + c·z²; 0 = constant τ_GT",
                       [](Config& c) -> double& { return c.label.depth_quadratic; }));
    t.push_back(boolean("GT.NewlyDefinedAsChanged",
                        "pixels undefined in frame k-1 and valid in k count as changed (vote and per-pixel)",
                        [](Config& c) -> bool& { return c.label.newly_defined_changed; }));
    t.push_back(integer("GT.Connectivity", "", 4, 8, "neighbourhood of connected components",
                        [](Config& c) -> int& { return c.label.connectivity; }, {4, 8}));
    t.push_back(boolean("GT.FillDropouts",
                        "a pixel without depth in frame k-1 is compared with its last defined depth and keeps its "
                        "last label: a dropout that comes back is not a newly defined pixel",
                        [](Config& c) -> bool& { return c.label.fill_dropouts; }));
    t.push_back(number("GT.GrowThreshold", "m", 0.0, 1.0, false,
                       "after the CC filter the new object grows into 8-connected pixels that got nearer by more "
                       "than this (+ c·z² of GT.DepthQuadraticThreshold): hysteresis below τ_GT; 0 = off",
                       [](Config& c) -> double& { return c.label.grow_threshold; }));
    t.push_back(number("GT.MinSignificance", "σ(z)", 0.0, 100.0, false,
                       "components of the new object whose median depth decrease is below this many σ(z) "
                       "(the sensor's noise at their median depth, Noise.*) are dropped: noise specks far away; the "
                       "object grows (GT.GrowThreshold) only into pixels nearer by this many σ(z); 0 = off",
                       [](Config& c) -> double& { return c.label.min_significance; }));
    t.push_back(number("GT.MinComponentArea", "cm²", 0.0, 100000.0, false,
                       "components of the new object whose surface (Σ z²/(fx·fy) over their pixels) is smaller are "
                       "dropped too; 0 = off (n_cc in pixels only)",
                       [](Config& c) -> double& { return c.label.min_component_area; }));
    t.push_back(boolean("GT.LabelMemory",
                        "keep each pixel's owner (the label memory M_k) apart from what frame k emits (S_k): a "
                        "pixel undefined or noisy in one frame gets its owner back, only a newer object or a real "
                        "disturbance takes it away (SPEC §3, docs/labelling.md); false = the report's rule, where "
                        "every disturbed or invalid pixel is 0 for the rest of the sequence",
                        [](Config& c) -> bool& { return c.label.label_memory; }));
    t.push_back(number("GT.MinDisturbedArea", "cm²", 0.0, 100000.0, false,
                       "with GT.LabelMemory: a region whose depth changed significantly (got farther: disturbed; "
                       "off its owner's surface: not emitted) must cover this much surface (Σ z²/(fx·fy)) and "
                       "n_cc pixels to count; a smaller one is sensor noise and keeps its labels",
                       [](Config& c) -> double& { return c.label.min_disturbed_area; }));
    t.push_back(number("Noise.DisparityStep", "1/m", 0.0, 1.0, false,
                       "c_q of the sensor's depth quantization: one disparity step is c_q·z² m at depth z "
                       "(Kinect v1 2.85e-3: 2.85 mm at 1 m)",
                       [](Config& c) -> double& { return c.label.noise.disparity_step; }));
    t.push_back(number("Noise.SigmaFloor", "m", 0.0, 1.0, false,
                       "σ_0 of the noise model σ(z) = σ_0 + s·c_q·z²: the standard deviation of the difference of "
                       "two acquisitions of a static surface at depth z (docs/noise.md; calibrated on real Kinect v1 "
                       "frames by tools/noise_stats)",
                       [](Config& c) -> double& { return c.label.noise.sigma_floor; }));
    t.push_back(number("Noise.SigmaSteps", "steps", 0.0, 100.0, false,
                       "s of the noise model σ(z) = σ_0 + s·c_q·z², in disparity steps",
                       [](Config& c) -> double& { return c.label.noise.sigma_steps; }));
    t.push_back(number("Noise.SignificantSigmas", "σ(z)", 0.0, 100.0, false,
                       "a depth difference is significant (beyond the noise) when it exceeds max(τ(z), this·σ(z)): "
                       "the disturbance, the label memory and the camera-motion check judge pixels by it",
                       [](Config& c) -> double& { return c.label.noise.significant_sigmas; }));
    t.push_back(number("Noise.BurstScale", "fraction", 0.0, 1.0, true,
                       "σ(z) of a burst mean (filtered/, or raw/ filtered by gtbuild) relative to a single frame's "
                       "(depth/, PCD): the labelling of such frames uses σ(z) times this",
                       [](Config& c) -> double& { return c.label.noise.burst_scale; }));
    t.push_back(boolean("Bump.Recover",
                        "an earlier object that left disturbed pixels is searched for at a new place (rigid motion); "
                        "if found, it keeps its label there and its vacated pixels that show the background again "
                        "become background (false = the report's rule: vacated 0, moved-into pixels to the new object)",
                        [](Config& c) -> bool& { return c.label.bump.recover; }));
    t.push_back(integer("Bump.MinDisturbedPixels", "px", 1, 100000000,
                        "an earlier object with fewer disturbed pixels is not examined",
                        [](Config& c) -> int& { return c.label.bump.min_disturbed_pixels; }));
    t.push_back(number("Bump.MinDisturbedShare", "fraction", 0.0, 1.0, false,
                       "an earlier object with a smaller share of its pixels disturbed is not examined",
                       [](Config& c) -> double& { return c.label.bump.min_disturbed_share; }));
    t.push_back(number("Bump.MaxShift", "m", 0.0, 1.0, true, "largest translation of a bumped object searched",
                       [](Config& c) -> double& { return c.label.bump.max_shift; }));
    t.push_back(number("Bump.MaxRotation", "deg", 0.0, 90.0, false,
                       "largest rotation of a bumped object about the support's normal searched",
                       [](Config& c) -> double& { return c.label.bump.max_rotation_deg; }));
    t.push_back(number(
        "Bump.MinFit", "fraction", 0.0, 1.0, true,
        "share of the moved object's visible points (not hidden by a nearer surface) that must lie on the new surface",
        [](Config& c) -> double& { return c.label.bump.min_fit; }));
    t.push_back(boolean("Refine.Trim",
                        "pixels of the new object within Refine.Radius of its outline whose colour did not change "
                        "between frames k-1 and k leave it: background seen through the sensor's fattened depth edge "
                        "(needs rgb; docs/labelling.md)",
                        [](Config& c) -> bool& { return c.label.refine.trim; }));
    t.push_back(boolean("Refine.Extend",
                        "pixels within Refine.Radius of the new object whose colour changed in chromaticity (a cast "
                        "shadow keeps it) and that did not get farther join it (needs rgb)",
                        [](Config& c) -> bool& { return c.label.refine.extend; }));
    t.push_back(integer("Refine.Radius", "px", 1, 16, "width of the band around the depth outline that is refined",
                        [](Config& c) -> int& { return c.label.refine.radius; }));
    t.push_back(number("Refine.ColourThreshold", "levels", 0.0, 255.0, false,
                       "a pixel's colour changed when one of r, g, b differs by more than this between frames k-1 "
                       "and k (above the rgb noise)",
                       [](Config& c) -> double& { return c.label.refine.colour_threshold; }));
    t.push_back(number("Refine.ChromaThreshold", "-", 0.0, 1.0, false,
                       "Refine.Extend needs a change of chromaticity (r, g, b)/(r+g+b) larger than this in one "
                       "component",
                       [](Config& c) -> double& { return c.label.refine.chroma_threshold; }));
    t.push_back(number("Refine.MaxChangedShare", "fraction", 0.0, 1.0, false,
                       "a frame whose unchanged comparable pixels changed colour in more than this share "
                       "(exposure, lighting) is not refined",
                       [](Config& c) -> double& { return c.label.refine.max_changed_share; }));
    t.push_back(number("Refine.MinObjectChangedShare", "fraction", 0.0, 1.0, false,
                       "a frame whose new object changed colour in less than this share of its pixels (a frozen "
                       "or unregistered rgb stream, an object the colour of its background) is not refined",
                       [](Config& c) -> double& { return c.label.refine.min_object_changed_share; }));
    t.push_back(number("Filter.OutlierDistance", "m", 0.0, 10.0, true,
                       "burst filter: samples farther than this from the pixel's median are rejected",
                       [](Config& c) -> double& { return c.filter.outlier_distance; }));
    t.push_back(number("Filter.MinValidFraction", "fraction", 0.0, 1.0, true,
                       "burst filter: a pixel needs at least this share of the burst defined (after outliers)",
                       [](Config& c) -> double& { return c.filter.min_valid_fraction; }));
    t.push_back(integer("Input.MaxPixels", "px", 1, 67108864,
                        "largest width x height of an input image (or points of a PCD cloud), checked on its header "
                        "before it is decoded",
                        [](Config& c) -> int& { return c.input.max_pixels; }));
    t.push_back(integer("Input.MaxImageMiB", "MiB", 1, 1024,
                        "largest decoded input image: width x height x channels x bytes per channel, checked on its "
                        "header before it is decoded (a PNG's decoding holds about as much again while it runs)",
                        [](Config& c) -> int& { return c.input.max_image_mib; }));
    t.push_back(text(
        "Bag.DepthTopic", "topic | \"\"",
        "ROS bag input: topic of the depth images (sensor_msgs/Image 16UC1, mono16 or 32FC1); \"\" = the bag's one "
        "topic of such images",
        [](Config& c) -> std::string& { return c.bag.depth_topic; },
        [](const std::string& v) { return topic_problem(v, false); }));
    t.push_back(text(
        "Bag.ColourTopic", "topic | \"\" | none",
        "ROS bag input: topic of the colour images (rgb8, bgr8, rgba8, bgra8, mono8); \"\" = the bag's one topic of "
        "such images, if any; none = no colour",
        [](Config& c) -> std::string& { return c.bag.colour_topic; },
        [](const std::string& v) { return topic_problem(v, true); }));
    t.push_back(text(
        "Bag.DepthInfoTopic", "topic | \"\"",
        "ROS bag input: sensor_msgs/CameraInfo of the depth camera; \"\" = camera_info beside the depth "
        "topic (ROS or RealSense layout)",
        [](Config& c) -> std::string& { return c.bag.depth_info_topic; },
        [](const std::string& v) { return topic_problem(v, false); }));
    t.push_back(text(
        "Bag.ColourInfoTopic", "topic | \"\"",
        "ROS bag input: sensor_msgs/CameraInfo of the colour camera; \"\" = camera_info beside the colour "
        "topic",
        [](Config& c) -> std::string& { return c.bag.colour_info_topic; },
        [](const std::string& v) { return topic_problem(v, false); }));
    t.push_back(choice<BagGrouping>(
        "Bag.Grouping",
        "ROS bag input: how depth images group into acquisitions: pause = a gap of Bag.Pause between "
        "two of them starts the next; marker = each message on Bag.MarkerTopic starts the next",
        [](Config& c) -> BagGrouping& { return c.bag.grouping; }));
    t.push_back(number("Bag.Pause", "s", 0.0, 86400.0, true,
                       "ROS bag input: a gap at least this long between two depth images separates acquisitions "
                       "(Bag.Grouping = pause)",
                       [](Config& c) -> double& { return c.bag.pause; }));
    t.push_back(text(
        "Bag.MarkerTopic", "topic | \"\"",
        "ROS bag input: each message on this topic (any type) starts an acquisition (Bag.Grouping = "
        "marker); the depth images before the first marker are not used",
        [](Config& c) -> std::string& { return c.bag.marker_topic; },
        [](const std::string& v) { return topic_problem(v, false); }));
    t.push_back(integer("Bag.BurstFrames", "frames", 0, 10000,
                        "ROS bag input: an acquisition's burst is its first this many depth images (averaged like "
                        "raw/); 0 = all of them",
                        [](Config& c) -> int& { return c.bag.burst_frames; }));
    t.push_back(number("Bag.DepthScale", "m", 0.0, 1.0, false,
                       "ROS bag input: metres per unit of 16-bit depth images; 0 = the recording's (RealSense "
                       "\"Depth Units\"), else 0.001 (ROS REP 118: millimetres)",
                       [](Config& c) -> double& { return c.bag.depth_scale; }));
    t.push_back(choice<ClusterMethod>("Cluster.Method", "over-segmentation used by the cluster vote",
                                      [](Config& c) -> ClusterMethod& { return c.cluster.method; }));
    t.push_back(number("Cluster.MaxDepth", "m", 0.0, 100.0, false,
                       "cluster defined pixels up to this depth, then keep the parts within d_max; 0 = d_max",
                       [](Config& c) -> double& { return c.cluster.max_depth; }));
    t.push_back(number("VCCS.VoxelResolution", "m", 0.0, 1.0, true, "VCCS: octree voxel size",
                       [](Config& c) -> double& { return c.cluster.vccs.voxel_resolution; }));
    t.push_back(number("VCCS.SeedResolution", "m", 0.0, 10.0, true, "VCCS: spacing of supervoxel seeds",
                       [](Config& c) -> double& { return c.cluster.vccs.seed_resolution; }));
    t.push_back(number("VCCS.ColorImportance", "", 0.0, 1e6, false, "VCCS: weight of colour distance",
                       [](Config& c) -> double& { return c.cluster.vccs.color_importance; }));
    t.push_back(number("VCCS.SpatialImportance", "", 0.0, 1e6, false, "VCCS: weight of spatial distance",
                       [](Config& c) -> double& { return c.cluster.vccs.spatial_importance; }));
    t.push_back(number("VCCS.NormalImportance", "", 0.0, 1e6, false, "VCCS: weight of normal difference",
                       [](Config& c) -> double& { return c.cluster.vccs.normal_importance; }));
    t.push_back(boolean("VCCS.UseSingleCameraTransform",
                        "VCCS: PCL's depth-dependent voxel transform for camera clouds",
                        [](Config& c) -> bool& { return c.cluster.vccs.single_camera_transform; }));
    t.push_back(integer("Planar.NormalRadius", "px", 1, 15, "planar: half-size of the plane-fit window of the normals",
                        [](Config& c) -> int& { return c.cluster.planar.normal_radius; }));
    t.push_back(number("Planar.DepthJumpSigmas", "σ(z)", 0.0, 100.0, true,
                       "planar: neighbours whose depths differ by more than this many σ(z) are not connected",
                       [](Config& c) -> double& { return c.cluster.planar.depth_jump_sigmas; }));
    t.push_back(number("Planar.MaxAngle", "deg", 0.0, 90.0, true,
                       "planar: max angle between a pixel's normal and the normal of its segment's plane",
                       [](Config& c) -> double& { return c.cluster.planar.max_angle_deg; }));
    t.push_back(number("Planar.PlaneDistanceSigmas", "σ(z)", 0.0, 100.0, true,
                       "planar: max distance of a pixel from its segment's plane, in σ(z)",
                       [](Config& c) -> double& { return c.cluster.planar.plane_distance_sigmas; }));
    t.push_back(integer("Planar.MinSegmentSize", "px", 1, 1000000,
                        "planar: smaller segments are leftovers, attached to a neighbouring plane or kept as they are",
                        [](Config& c) -> int& { return c.cluster.planar.min_segment_size; }));
    t.push_back(integer("Multimodal.NormalRadius", "px", 1, 15,
                        "multimodal: half-size of the normal window, also the baseline of the curvature radius",
                        [](Config& c) -> int& { return c.cluster.multimodal.normal_radius; }));
    t.push_back(number("Multimodal.DepthJumpSigmas", "σ(z)", 0.0, 100.0, true,
                       "multimodal: neighbours whose depths differ by more than this many σ(z) are not connected",
                       [](Config& c) -> double& { return c.cluster.multimodal.depth_jump_sigmas; }));
    t.push_back(number("Multimodal.ColorThreshold", "", 0.0, 2.0, true,
                       "multimodal T_R: distance of normalized rgb (R, G, B)/(R+G+B); ignored without rgb",
                       [](Config& c) -> double& { return c.cluster.multimodal.color_threshold; }));
    t.push_back(number("Multimodal.DistanceThreshold", "m", 0.0, 1.0, true,
                       "multimodal T_D: 3D distance to the neighbour the pixel is grown from",
                       [](Config& c) -> double& { return c.cluster.multimodal.distance_threshold; }));
    t.push_back(number("Multimodal.AngleThreshold", "deg", 0.0, 180.0, true,
                       "multimodal T_N: angle between the normals",
                       [](Config& c) -> double& { return c.cluster.multimodal.angle_threshold_deg; }));
    t.push_back(number("Multimodal.CurvatureThreshold", "m", 0.0, 10.0, true,
                       "multimodal T_C: difference of the curvature radii",
                       [](Config& c) -> double& { return c.cluster.multimodal.curvature_threshold; }));
    t.push_back(number("Multimodal.MaxCurvatureRadius", "m", 0.0, 10.0, true,
                       "multimodal: curvature radii are clamped to this (flat surfaces get it)",
                       [](Config& c) -> double& { return c.cluster.multimodal.max_curvature_radius; }));
    t.push_back(
        choice<MultimodalCombine>("Multimodal.Combine", "multimodal FUN: how the four normalized distances combine",
                                  [](Config& c) -> MultimodalCombine& { return c.cluster.multimodal.combine; }));
    t.push_back(choice<MultimodalCompare>(
        "Multimodal.Compare",
        "multimodal: compare colour, normal and curvature with the segment's mean or with the pixel "
        "grown from (follows slowly changing surfaces)",
        [](Config& c) -> MultimodalCompare& { return c.cluster.multimodal.compare; }));
    t.push_back(number("Motion.MaxDisturbedShare", "fraction", 0.0, 1.0, false,
                       "camera motion: limit of disturbed pixels per frame, share of comparable pixels",
                       [](Config& c) -> double& { return c.motion.max_disturbed_share; }));
    t.push_back(number("Motion.MaxUnexplainedShare", "fraction", 0.0, 1.0, false,
                       "camera motion: limit of changed pixels left outside the new object, share of comparable pixels",
                       [](Config& c) -> double& { return c.motion.max_unexplained_share; }));
    t.push_back(choice<MotionAction>("Motion.Action", "what a detected camera motion does to the sequence",
                                     [](Config& c) -> MotionAction& { return c.motion.action; }));
    t.push_back(
        boolean("Output.Overlay", "write overlay/<stem>.png", [](Config& c) -> bool& { return c.output.overlay; }));
    t.push_back(boolean("Output.Clusters", "write clusters/<stem>.png: the frame's clustering (id + 1 as 24-bit RGB)",
                        [](Config& c) -> bool& { return c.output.clusters; }));
    t.push_back(integer(
        "Output.PngCompression", "", 0, 9,
        "zlib level of written PNGs (0 none, 1 fastest with the SUB row filter, 2-9 smaller with adaptive filters)",
        [](Config& c) -> int& { return c.output.png_compression; }));
    t.push_back(boolean("Output.Clouds",
                        "write clouds/<stem>.pcd: organized PointXYZRGBL cloud with the labels (binary compressed PCD)",
                        [](Config& c) -> bool& { return c.output.clouds; }));
    t.push_back(boolean("Output.Meshes",
                        "write meshes/<stem>.ply: triangle mesh of the depth with vertex colour and label",
                        [](Config& c) -> bool& { return c.output.meshes; }));
    t.push_back(number("Output.MeshMaxDepthJump", "m", 0.0, 100.0, true,
                       "meshes: no triangle whose three vertex depths differ by more than this",
                       [](Config& c) -> double& { return c.output.mesh_max_depth_jump; }));
    t.push_back(boolean("Output.Coco", "write coco.json: COCO instance annotations (RLE masks) of the corpus",
                        [](Config& c) -> bool& { return c.output.coco; }));
    t.push_back(boolean("Output.OcidLayout",
                        "also write the OCID layout: rgb/<stem>.png, depth/<stem>.png (mm), label/<stem>.png "
                        "(OCID label values), pcd/<stem>.pcd (organized XYZRGBA)",
                        [](Config& c) -> bool& { return c.output.ocid_layout; }));
    t.push_back(boolean("Output.AmodalMasks",
                        "write amodal/<stem>/<label>.png: each object's amodal mask (its extent with later objects "
                        "removed; 8-bit, 255 = object)",
                        [](Config& c) -> bool& { return c.output.amodal_masks; }));
    t.push_back(boolean("Output.Report", "write report/index.html: statistics, plots and a gallery (static, offline)",
                        [](Config& c) -> bool& { return c.output.report; }));
    return t;
  }
}

Item find_item(const std::string& name) {
  const std::vector<Item> all = items();
  for (const Item& it : all)
    if (it.info.name == name) return it;
  // Suggest a close name: same item ignoring case.
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(), ::tolower);
  for (const Item& it : all) {
    std::string l = it.info.name;
    std::transform(l.begin(), l.end(), l.begin(), ::tolower);
    if (l == lower) fail(name, "unknown item (did you mean '" + it.info.name + "'?)");
  }
  fail(name, "unknown item (gtbuild config --list shows all items)");
}

void flatten(const json& j, const std::string& prefix, std::vector<std::pair<std::string, json>>& out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it->is_object())
      flatten(*it, key, out);
    else
      out.emplace_back(key, *it);
  }
}

}  // namespace

std::string text_location(const std::string& text, std::size_t byte_offset) {
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i < text.size() && i < byte_offset; ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(col);
}

std::vector<ConfigItemInfo> config_items() {
  std::vector<ConfigItemInfo> out;
  for (const Item& it : items()) out.push_back(it.info);
  return out;
}

void apply_config_json(Config& config, const std::string& text, const std::string& source) {
  json doc;
  try {
    doc = parse_json<json>(text);
  } catch (const json::parse_error& e) {
    // e.byte is 1-based position of the offending character.
    throw ConfigError(source + ": invalid JSON at " + text_location(text, e.byte > 0 ? e.byte - 1 : 0) + ": " +
                      e.what());
  } catch (const json::exception& e) {  // a number too large for a double (1e999): out_of_range.406
    throw ConfigError(source + ": invalid JSON: " + e.what());
  }
  if (!doc.is_object()) throw ConfigError(source + ": a configuration must be a JSON object");
  std::vector<std::pair<std::string, json>> flat;
  flatten(doc, "", flat);
  Config next = config;  // all or nothing
  for (const auto& [name, value] : flat) {
    if (!name.empty() && name[0] == '_') continue;  // "_comment" keys
    try {
      find_item(name).set(next, value);
    } catch (const ConfigError& e) {
      throw ConfigError(source + ": " + e.what());
    }
  }
  config = next;
}

void apply_config_file(Config& config, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot read configuration file");
  std::ostringstream s;
  s << in.rdbuf();
  apply_config_json(config, s.str(), path);
}

void set_config_item(Config& config, const std::string& item, const std::string& value) {
  const Item it = find_item(item);
  json v;
  if (it.info.type == "string") {
    v = value;  // bare words: --set Cluster.Method=vccs
  } else {
    try {
      v = parse_json<json>(value);
    } catch (const json::exception&) {  // parse_error, or out_of_range for 1e999
      fail(item, "cannot read '" + value + "' as " + it.info.type);
    }
  }
  it.set(config, v);
}

void apply_config_assignment(Config& config, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) throw ConfigError("--set '" + assignment + "': expected ITEM=VALUE");
  set_config_item(config, assignment.substr(0, eq), assignment.substr(eq + 1));
}

std::string get_config_item(const Config& config, const std::string& item) {
  return find_item(item).get(config).dump();
}

void validate_config(const Config& config) {
  const NoiseConfig& n = config.label.noise;
  if (!(n.sigma_floor > 0.0 || (n.sigma_steps > 0.0 && n.disparity_step > 0.0)))
    fail("Noise.SigmaFloor", "σ(z) = Noise.SigmaFloor + Noise.SigmaSteps·Noise.DisparityStep·z² must be > 0");
  if (config.cluster.vccs.seed_resolution < config.cluster.vccs.voxel_resolution)
    fail("VCCS.SeedResolution",
         "must be >= VCCS.VoxelResolution (" + std::to_string(config.cluster.vccs.voxel_resolution) + ")");
  // Re-check every item through its setter: a struct filled by code (not by
  // JSON) gets the same validation.
  Config scratch = config;
  for (const Item& it : items()) it.set(scratch, it.get(config));
  if (config.bag.grouping == BagGrouping::marker && config.bag.marker_topic.empty())
    fail("Bag.MarkerTopic", "required with Bag.Grouping = marker (the topic whose messages start the acquisitions)");
}

std::string config_to_json(const Config& config, int indent) {
  json out = json::object();
  for (const Item& it : items()) out[it.info.name] = it.get(config);
  return out.dump(indent);
}

}  // namespace gtbuild

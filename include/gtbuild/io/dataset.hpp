// Dataset discovery (SPEC §1): find the sequences of a recorded tree, their
// frames and camera, without decoding any image.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "gtbuild/core/camera.hpp"
#include "gtbuild/core/config.hpp"

namespace gtbuild {

/// The messages of one acquisition in a ROS bag (bag.hpp): record times.
struct BagBurst {
  std::vector<std::int64_t> depth_ns;     ///< of its depth images [ns], in order
  std::optional<std::int64_t> colour_ns;  ///< of its colour image [ns] (the one nearest the burst's middle)
};

/// The files of one acquisition.
struct FrameFiles {
  std::string stem;
  std::filesystem::path depth;                 ///< depth/<stem>.png|.tif, the .pcd of the PCD form, the .bag of the bag form
  std::optional<std::filesystem::path> filtered;  ///< filtered/<stem>.png|.tif (used instead of depth)
  std::vector<std::filesystem::path> raw;      ///< raw/<stem>/<n>.png|.tif, sorted (used when there is no filtered/)
  std::optional<std::filesystem::path> rgb;    ///< rgb/<stem>.png|.jpg
  std::optional<BagBurst> bag;                 ///< the bag form: the acquisition's messages
};

enum class SequenceForm { kPng, kPcd, kBag };

/// Where a sequence's depth camera came from (SequenceSource::camera).
enum class CameraOrigin {
  kDefault,    ///< nothing given: the Kinect v1 default (a warning: no silent defaults)
  kFile,       ///< camera.json (camera_file)
  kRecording,  ///< the recording itself: a bag's camera_info (or RealSense metadata) topic
};

/// The topics a bag sequence is read from (bag.hpp).
struct BagStreams {
  std::string depth_topic;
  std::string depth_encoding;   ///< 16UC1 | mono16 | 32FC1
  std::string colour_topic;     ///< empty: no colour
  std::string colour_encoding;  ///< rgb8 | bgr8 | rgba8 | bgra8 | mono8
};

struct SequenceSource {
  std::filesystem::path dir;   ///< the sequence directory (the bag form: the .bag file)
  std::string id;              ///< its path relative to the dataset root ('/'-separated); the output path
  SequenceForm form = SequenceForm::kPng;
  std::vector<FrameFiles> frames;   ///< byte-wise sorted by stem
  CameraIntrinsics camera;          ///< from camera.json or the recording, or the Kinect v1 default
  std::string camera_file;          ///< the camera.json used; empty = none
  CameraOrigin camera_origin = CameraOrigin::kDefault;
  std::string camera_source;        ///< where the camera came from, for people: the file, the topic, "default (Kinect v1)"
  /// The colour camera and the depth-to-colour extrinsics (camera.json "colour"
  /// and "depth_to_colour", or the recording's): colour of any size is then
  /// registered to the depth image (registration.hpp). Without it a colour
  /// image must have the depth's size (it is taken as registered already).
  std::optional<ColourCamera> colour_camera;
  std::optional<BagStreams> bag;    ///< the bag form's topics
  std::optional<std::filesystem::path> edits;  ///< the edit file of this sequence, if any
};

/// A sequence that cannot be built, found while discovering (SPEC §1 errors).
struct SequenceFailure {
  std::string id;       ///< sequence path relative to the root
  std::string message;  ///< names the file and the reason
};

struct DiscoveryOptions {
  std::vector<std::filesystem::path> exclude;  ///< directories not to walk (the output tree)
  std::optional<std::filesystem::path> edits_root;  ///< --edits DIR: edit files live there, not in the sequences
  BagConfig bag;                               ///< how the acquisitions of a ROS bag are found (Bag.* items)
};

struct Discovery {
  std::vector<SequenceSource> sequences;   ///< sorted by id
  std::vector<SequenceFailure> failures;   ///< sorted by id
  std::vector<std::string> warnings;       ///< e.g. symlink loops skipped
};

/// The warning of a sequence labelled with the default intrinsics (no silent
/// defaults: the log, stats.json and the report carry it).
std::string default_camera_warning(const SequenceSource& sequence);

/// Whether `path` is a ROS bag (a regular file named *.bag): a dataset of one sequence.
bool is_bag_file(const std::filesystem::path& path);

/// Walk `root` (a directory, or a .bag file: a dataset of that one sequence).
/// Throws InputError when the root itself is missing or unreadable.
/// Symlinked directories are followed once (loops are detected and skipped).
/// When `root` is itself a sequence, its id is the root's directory name.
/// A bag is a sequence whose id is its path without ".bag"; camera.json is
/// looked up beside it, its edit file is beside it too (rec.edits.json).
Discovery discover_dataset(const std::filesystem::path& root, const DiscoveryOptions& options = {});

/// A camera.json: the depth camera, and the colour camera with the
/// depth-to-colour extrinsics when given (docs/input.md).
struct CameraFile {
  CameraIntrinsics depth;
  std::optional<ColourCamera> colour;
};

/// Parse a camera.json document. Throws InputError(file) naming the field.
CameraFile parse_camera_file(const std::string& text, const std::string& file);
/// The depth camera of a camera.json document (parse_camera_file(...).depth).
CameraIntrinsics parse_camera_json(const std::string& text, const std::string& file);

}  // namespace gtbuild

// Dataset discovery (SPEC §1): find the sequences of a recorded tree, their
// frames and camera, without decoding any image.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "gtbuild/camera.hpp"

namespace gtbuild {

/// The files of one acquisition.
struct FrameFiles {
  std::string stem;
  std::filesystem::path depth;                 ///< depth/<stem>.png, or the .pcd of the PCD form
  std::optional<std::filesystem::path> filtered;  ///< filtered/<stem>.png (used instead of depth)
  std::vector<std::filesystem::path> raw;      ///< raw/<stem>/<n>.png, sorted (used when there is no filtered/)
  std::optional<std::filesystem::path> rgb;    ///< rgb/<stem>.png|.jpg
};

enum class SequenceForm { kPng, kPcd };

struct SequenceSource {
  std::filesystem::path dir;   ///< the sequence directory
  std::string id;              ///< its path relative to the dataset root ('/'-separated); the output path
  SequenceForm form = SequenceForm::kPng;
  std::vector<FrameFiles> frames;   ///< byte-wise sorted by stem
  CameraIntrinsics camera;          ///< from camera.json, or the Kinect v1 default
  std::string camera_file;          ///< the camera.json used; empty = default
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
};

struct Discovery {
  std::vector<SequenceSource> sequences;   ///< sorted by id
  std::vector<SequenceFailure> failures;   ///< sorted by id
  std::vector<std::string> warnings;       ///< e.g. symlink loops skipped
};

/// Walk `root`. Throws InputError when the root itself is missing or unreadable.
/// Symlinked directories are followed once (loops are detected and skipped).
/// When `root` is itself a sequence, its id is the root's directory name.
Discovery discover_dataset(const std::filesystem::path& root, const DiscoveryOptions& options = {});

/// Parse a camera.json document. Throws InputError(file).
CameraIntrinsics parse_camera_json(const std::string& text, const std::string& file);

}  // namespace gtbuild

// ROS 1 bag input (issue 21, docs/input.md): a .bag file - recorded by
// `rosbag record` or by the RealSense viewer / rs-record - is a sequence. Its
// depth images group into acquisitions (Bag.Grouping: bursts separated by a
// pause, or a marker topic); each acquisition's burst is averaged like raw/;
// the cameras come from the bag's sensor_msgs/CameraInfo topics (and, in a
// RealSense recording, its extrinsics and "Depth Units" topics).
//
// Read through Debian's rosbag_storage library in the bag module
// (gtbuild-bag.so, built with GTBUILD_ROSBAG=ON; src/io/bag_module.hpp);
// without the module every bag is a failed sequence that says so.
// No ROS type crosses this header: the pipeline sees the SequenceSource and
// the images of the PNG form.
#pragma once

#include <cstddef>
#include <filesystem>
#include <vector>

#include "gtbuild/core/config.hpp"
#include "gtbuild/core/image.hpp"
#include "gtbuild/io/dataset.hpp"

namespace gtbuild {

/// Whether this gtbuild reads ROS bags (its bag module is installed).
bool bag_support();

/// Read the index and the camera topics of `file` into `sequence` (id, dir and
/// any camera.json already set by discovery): form kBag, the topics, one
/// FrameFiles per acquisition (stems 0000, 0001, ...), the cameras. A camera
/// the bag holds replaces a camera.json's; `sequence.camera_origin` and
/// `camera_source` say which was used. No image is decoded. Throws
/// InputError(file) naming the topic and the reason.
void scan_bag(const std::filesystem::path& file, const BagConfig& config, SequenceSource& sequence);

/// The images of one acquisition of a scanned bag sequence.
struct BagFrame {
  std::vector<DepthImage> depth;  ///< the burst, in record order [m]
  RgbImage colour;                ///< as recorded (any size); empty without colour
};

/// Decode acquisition `index` of `sequence` (scan_bag), each image within the
/// limits of `input` (checked on the message's size before it is converted).
/// Thread-safe (each call opens the bag; rosbag_storage is used by one
/// thread at a time, src/io/bag.cpp). Throws InputError naming the bag,
/// the topic and the time.
BagFrame read_bag_frame(const SequenceSource& sequence, std::size_t index, const InputConfig& input);

}  // namespace gtbuild

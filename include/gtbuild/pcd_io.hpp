// The organized-PCD input form (SPEC §1) and the labelled cloud output.
#pragma once

#include <filesystem>
#include <optional>

#include "gtbuild/camera.hpp"
#include "gtbuild/image.hpp"

namespace gtbuild {

struct PcdFrame {
  DepthImage depth;  ///< z of each point [m]; NaN / non-positive -> 0 (undefined)
  RgbImage rgb;      ///< empty when the cloud has no rgb/rgba field
  std::optional<CameraIntrinsics> fitted;  ///< least-squares pinhole fit of x/z, y/z to (u, v)
};

/// Read an organized PointXYZ / PointXYZRGB(A) cloud. Throws InputError(file).
PcdFrame read_organized_pcd(const std::filesystem::path& file);

/// Silence PCL's console messages below errors (our errors name the file).
void quiet_pcl_console();

}  // namespace gtbuild

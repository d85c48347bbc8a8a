// The organized-PCD input form (SPEC §1) and the labelled cloud output.
#pragma once

#include <filesystem>
#include <optional>

#include "gtbuild/core/camera.hpp"
#include "gtbuild/core/image.hpp"

namespace gtbuild {

struct PcdFrame {
  DepthImage depth;  ///< z of each point [m]; NaN / non-positive -> 0 (undefined)
  RgbImage rgb;      ///< empty when the cloud has no rgb/rgba field
  std::optional<CameraIntrinsics> fitted;  ///< least-squares pinhole fit of x/z, y/z to (u, v)
};

/// Read an organized PointXYZ / PointXYZRGB(A) cloud of at most `max_points`
/// points (Input.MaxPixels; checked on the header). Throws InputError(file).
PcdFrame read_organized_pcd(const std::filesystem::path& file, long long max_points = 64LL * 1024 * 1024);

/// Write an organized PointXYZRGBL cloud (binary compressed PCD as PCL writes it):
/// `depth` back-projected with `camera`, colour from `rgb` (grey 128 when
/// empty), label from `labels` (0 when empty); undefined points are NaN.
/// Atomic (write_file_atomic). Throws OutputError naming the file.
void write_labelled_pcd(const std::filesystem::path& file, const DepthImage& depth, const RgbImage& rgb,
                        const LabelImage& labels, const CameraIntrinsics& camera);

}  // namespace gtbuild

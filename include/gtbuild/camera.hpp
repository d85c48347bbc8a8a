// Pinhole intrinsics of the depth camera.
#pragma once

#include <Eigen/Core>

namespace gtbuild {

struct CameraIntrinsics {
  double fx = 525.0;           ///< focal length along u [px]
  double fy = 525.0;           ///< focal length along v [px]
  double cx = 319.5;           ///< principal point, column [px]
  double cy = 239.5;           ///< principal point, row [px]
  double depth_scale = 0.001;  ///< metres per unit of a 16-bit depth PNG

  /// Kinect v1 defaults (SPEC §1).
  static CameraIntrinsics kinect_v1() { return {}; }

  /// Back-project pixel (u, v) with depth z [m] to camera coordinates [m].
  Eigen::Vector3f unproject(int u, int v, float z) const {
    return {static_cast<float>((u - cx) * z / fx), static_cast<float>((v - cy) * z / fy), z};
  }

  /// The accepted ranges (validate): fx, fy in [1, 10^6] px, cx, cy in
  /// [-10^6, 10^6] px, depth_scale in (0, 1] m per unit.
  static constexpr double kMinFocal = 1.0;
  static constexpr double kMaxFocal = 1e6;
  static constexpr double kMaxPrincipal = 1e6;
  static constexpr double kMaxDepthScale = 1.0;

  /// Throws std::invalid_argument with the field's name if a value is not
  /// finite or outside its range.
  void validate() const;
};

}  // namespace gtbuild

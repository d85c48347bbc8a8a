// The cameras of a sequence: the depth camera's pinhole intrinsics with its
// lens distortion, and optionally a colour camera with its own intrinsics and
// the depth-to-colour extrinsics (registration.hpp).
#pragma once

#include <string>

#include <Eigen/Core>

namespace gtbuild {

/// Brown–Conrady lens distortion, in the order and convention of OpenCV and of
/// ROS's "plumb_bob" model. For the normalized coordinates (x, y) = (X/Z, Y/Z)
/// of an ideal pinhole and r² = x² + y², the lens shows them at
///   x_d = x·(1 + k1·r² + k2·r⁴ + k3·r⁶) + 2·p1·x·y + p2·(r² + 2·x²)
///   y_d = y·(1 + k1·r² + k2·r⁴ + k3·r⁶) + p1·(r² + 2·y²) + 2·p2·x·y
/// and the pixel is (fx·x_d + cx, fy·y_d + cy). All zero: no distortion.
struct Distortion {
  double k1 = 0.0;  ///< radial, coefficient of r² [-]
  double k2 = 0.0;  ///< radial, coefficient of r⁴ [-]
  double p1 = 0.0;  ///< tangential [-]
  double p2 = 0.0;  ///< tangential [-]
  double k3 = 0.0;  ///< radial, coefficient of r⁶ [-]

  bool none() const { return k1 == 0.0 && k2 == 0.0 && p1 == 0.0 && p2 == 0.0 && k3 == 0.0; }
  /// Ideal normalized coordinates -> distorted ones (the formula above).
  Eigen::Vector2d distort(const Eigen::Vector2d& ideal) const;
  /// Inverse of distort (Newton's method; exact to 1e-12 where the model is
  /// one-to-one, which check_one_to_one establishes for an image).
  Eigen::Vector2d undistort(const Eigen::Vector2d& distorted) const;
  /// Throws std::invalid_argument naming `prefix`.<coefficient> if one is not finite.
  void validate(const std::string& prefix) const;
  /// Throws std::invalid_argument naming `prefix` unless the radial part grows
  /// monotonically out to the distorted radius `max_radius` (the image's
  /// farthest corner in normalized coordinates): a model that folds back
  /// inside the image has no inverse there.
  void check_one_to_one(double max_radius, const std::string& prefix) const;
};

struct CameraIntrinsics {
  double fx = 525.0;           ///< focal length along u [px]
  double fy = 525.0;           ///< focal length along v [px]
  double cx = 319.5;           ///< principal point, column [px]
  double cy = 239.5;           ///< principal point, row [px]
  double depth_scale = 0.001;  ///< metres per unit of a 16-bit depth PNG
  Distortion distortion;       ///< lens distortion (none by default)
  int width = 0;               ///< image width the calibration is for [px]; 0 = not given
  int height = 0;              ///< image height the calibration is for [px]; 0 = not given

  /// Kinect v1 defaults (SPEC §1).
  static CameraIntrinsics kinect_v1() { return {}; }

  /// Back-project pixel (u, v) with depth z [m] to camera coordinates [m]
  /// (undistorted: the point the lens showed at that pixel).
  Eigen::Vector3f unproject(int u, int v, float z) const {
    if (distortion.none()) return {static_cast<float>((u - cx) * z / fx), static_cast<float>((v - cy) * z / fy), z};
    return unproject_distorted(u, v, z);
  }
  /// The ray of pixel (u, v): the point at depth 1 [m], (x, y) undistorted.
  Eigen::Vector2d ray(double u, double v) const;
  /// The pixel (u, v) [px] at which the camera sees point `p` (z > 0) [m].
  Eigen::Vector2d project(const Eigen::Vector3d& p) const {
    if (distortion.none()) return {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy};
    return project_distorted(p);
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

 private:
  Eigen::Vector3f unproject_distorted(int u, int v, float z) const;
  Eigen::Vector2d project_distorted(const Eigen::Vector3d& p) const;
};

/// A colour camera registered to the depth camera (camera.json "colour" and
/// "depth_to_colour"): its intrinsics, and the rigid motion that takes a point
/// from depth-camera to colour-camera coordinates, X_c = R·X_d + t.
struct ColourCamera {
  CameraIntrinsics intrinsics;  ///< fx, fy, cx, cy, distortion, width, height (depth_scale unused)
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< R [-], orthonormal with det +1
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();   ///< t [m]

  /// Throws std::invalid_argument naming the field (colour.*, depth_to_colour.*).
  void validate() const;
};

}  // namespace gtbuild

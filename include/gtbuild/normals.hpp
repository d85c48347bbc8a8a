// Surface maps of an organized depth image: 3D points, normals, planarity and
// curvature radius per pixel, shared by the `planar` and `multimodal` clustering
// methods and by the segment descriptor.
//
// Normals are local plane fits over a square window whose covariance comes from
// integral images (O(1) per pixel). The window never crosses a depth
// discontinuity: its half-size shrinks with the distance to the nearest pixel
// that is invalid or has a depth jump to a 4-neighbour; pixels on such an edge
// get a direct fit over the pixels of their 5x5 window that they reach through
// 4-neighbour steps without a jump (their side of it).
#pragma once

#include <Eigen/Core>

#include "gtbuild/camera.hpp"
#include "gtbuild/image.hpp"

namespace gtbuild {

/// Axial noise of a Kinect-like sensor at depth z [m]: σ_z(z) = 0.0012 + 0.0019 (z − 0.4)² [m].
inline double depth_noise_sigma(double z) { return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4); }

/// Two pixels at depths a, b [m] are separated by a depth discontinuity when
/// |a − b| > sigmas · σ_z(min(a, b)) per pixel of image distance `steps`.
inline bool depth_jump(float a, float b, double sigmas, int steps = 1) {
  const double lo = a < b ? a : b;
  const double d = a < b ? b - a : a - b;
  return d > sigmas * depth_noise_sigma(lo) * steps;
}

struct NormalParams {
  int radius = 3;                     ///< half-size of the plane-fit window [px] (window (2r+1)²)
  double jump_sigmas = 4.0;           ///< depth discontinuity threshold, in σ_z(z) (see depth_jump)
  bool curvature = false;             ///< also compute curvature_radius
  double max_curvature_radius = 0.1;  ///< curvature radii are clamped to this [m] (flat = this value)
};

/// Throws std::invalid_argument naming the field when a value is not usable.
void validate(const NormalParams& params);

using Vec3Image = Image<Eigen::Vector3f>;

struct SurfaceMaps {
  Vec3Image points;        ///< camera coordinates [m]; zero where not valid
  Vec3Image normals;       ///< unit normal facing the camera (n·p < 0); zero = no normal
  Image<float> variation;  ///< surface variation λ0/(λ0+λ1+λ2) of the fit window [-], 0..1/3; 1 where no normal
  Image<float> curvature_radius;  ///< radius of the sphere through p and its neighbours at ± radius px along
                                  ///< the row and column (reached without a depth jump), from their points and
                                  ///< normals: Σ|p − q| / Σ|n_p − n_q| [m], clamped to max_curvature_radius;
                                  ///< < 0 where unknown (no normal, no usable neighbour, or not computed)
  Mask edge;               ///< valid pixels with a depth jump to a valid 4-neighbour or an invalid 4-neighbour

  bool has_normal(std::size_t i) const { return normals[i].squaredNorm() > 0.0f; }
};

/// Surface maps of the valid pixels of `depth`. When `where` is given, normals
/// and curvature are only guaranteed at valid pixels inside it (normals are also
/// computed within `radius` px around it when curvature is on); the value at a
/// pixel depends on the valid pixels around it only, never on `where`, so a
/// sub-region gives bit-identical values to the whole frame. Points and `edge`
/// cover the whole frame. Throws std::invalid_argument on size mismatches.
SurfaceMaps estimate_surface(const DepthImage& depth, const CameraIntrinsics& camera, const Mask& valid,
                             const NormalParams& params, const Mask* where = nullptr);

}  // namespace gtbuild

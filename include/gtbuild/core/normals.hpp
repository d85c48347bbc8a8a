// Surface maps of an organized depth image: 3D points, normals, planarity and
// curvature radius per pixel, shared by the `planar` and `multimodal` clustering
// methods and by the segment descriptor.
//
// Normals come from integral images of the points (O(1) per pixel): the cross
// product of the average 3D gradients over a square window (lower half minus
// upper half, right half minus left half), i.e. the plane through the window
// in the least-squares sense of PCL's AVERAGE_3D_GRADIENT. The window never
// crosses a depth discontinuity: its half-size shrinks with the distance to
// the nearest pixel that is invalid or has a depth jump to a 4-neighbour;
// pixels on such an edge get a least-squares plane fit (smallest eigenvector
// of the covariance) over the pixels of their 5x5 window that they reach
// through 4-neighbour steps without a jump (their side of it).
#pragma once

#include <Eigen/Core>

#include <cstdint>

#include "gtbuild/core/camera.hpp"
#include "gtbuild/core/image.hpp"
#include "gtbuild/core/noise.hpp"

namespace gtbuild {

/// Bits of SurfaceMaps::links: the pixel and its right / lower neighbour are
/// both valid and not separated by a depth jump.
constexpr std::uint8_t kLinkRight = 1;
constexpr std::uint8_t kLinkDown = 2;

/// Links of every pixel to its right and lower 4-neighbours (bits kLinkRight,
/// kLinkDown): not linked across a depth jump, NoiseModel::jump(a, b, jump_sigmas).
Mask depth_links(const DepthImage& depth, const Mask& valid, double jump_sigmas, const NoiseModel& noise);

/// SurfaceMaps::variation where it is unknown (above any real value, which is at most 2).
constexpr float kUnknownVariation = 4.0f;

struct NormalParams {
  int radius = 3;                     ///< half-size of the plane-fit window [px] (window (2r+1)²)
  double jump_sigmas = 5.0;           ///< depth discontinuity threshold, in σ(z) (NoiseModel::jump)
  NoiseModel noise;                   ///< the sensor noise σ(z) (Noise.*)
  bool curvature = false;             ///< also compute curvature_radius
  double max_curvature_radius = 0.1;  ///< curvature radii are clamped to this [m] (flat = this value)
};

/// Throws std::invalid_argument naming the field when a value is not usable.
void validate(const NormalParams& params);

using Vec3Image = Image<Eigen::Vector3f>;

struct SurfaceMaps {
  Vec3Image points;        ///< camera coordinates [m]; zero where not valid
  Vec3Image normals;       ///< unit normal facing the camera (n·p < 0); zero = no normal
  Image<float> variation;  ///< normal variation: mean |n_p − n_q| over the neighbours q at ± radius px along the
                           ///< row and column (reached without a depth jump) [-], 0 on a plane, ≈ the angle [rad]
                           ///< the normal turns over `radius` px; kUnknownVariation where unknown
  Image<float> curvature_radius;  ///< radius of the sphere through p and its neighbours at ± radius px along
                                  ///< the row and column (reached without a depth jump), from their points and
                                  ///< normals: Σ|p − q| / Σ|n_p − n_q| [m], clamped to max_curvature_radius;
                                  ///< < 0 where unknown (no normal, no usable neighbour); empty unless
                                  ///< NormalParams::curvature
  Mask edge;                      ///< valid pixels with a 4-neighbour they are not linked to (jump, invalid)
  Mask links;                     ///< depth_links(depth, valid, jump_sigmas, noise): connectivity of the surface

  /// Pixel indices i and j = i + 1 (same row) or i + width are linked.
  bool linked_right(std::size_t i) const { return links[i] & kLinkRight; }
  bool linked_down(std::size_t i) const { return links[i] & kLinkDown; }

  bool has_normal(std::size_t i) const { return normals[i].squaredNorm() > 0.0f; }
};

/// Surface maps of the valid pixels of `depth`. When `where` is given, normals
/// and curvature are only guaranteed at valid pixels inside it (normals are also
/// computed within `radius` px around it when curvature is on); the value at a
/// pixel depends on the valid pixels around it only, never on `where`, so a
/// sub-region gives bit-identical values to the whole frame. Points, `edge` and
/// `links` cover the whole frame. Throws std::invalid_argument on size mismatches.
SurfaceMaps estimate_surface(const DepthImage& depth, const CameraIntrinsics& camera, const Mask& valid,
                             const NormalParams& params, const Mask* where = nullptr);

}  // namespace gtbuild

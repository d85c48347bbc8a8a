// Colour registered to depth (issue 21): the colour image of another camera,
// of any size, resampled onto the depth image's pixels through the depth
// camera's intrinsics, the depth-to-colour extrinsics and the colour camera's
// intrinsics, lens distortion included - what librealsense's align does for
// "colour to depth", with occlusion handling by a z-buffer.
#pragma once

#include <cstdint>

#include "gtbuild/core/camera.hpp"
#include "gtbuild/core/image.hpp"

namespace gtbuild {

/// Parameters of the occlusion test (not configuration items: the geometry of
/// the sensor decides, not the user).
struct RegistrationParams {
  /// A depth pixel is hidden from the colour camera when a surface nearer to
  /// the colour camera by more than max(occlusion_min, occlusion_fraction · z)
  /// projects onto the same colour pixel.
  double occlusion_fraction = 0.02;  ///< [fraction of the depth in the colour camera]
  double occlusion_min = 0.005;      ///< [m]
};

struct RegistrationCounts {
  std::int64_t registered = 0;  ///< depth pixels that got a colour
  std::int64_t occluded = 0;    ///< depth pixels the colour camera does not see (a nearer surface hides them)
  std::int64_t outside = 0;     ///< depth pixels outside the colour camera's image (or behind it)
};

/// The colour of every defined depth pixel (depth > 0), as seen by the colour
/// camera: the pixel's point X_d (depth camera, undistorted), X_c = R·X_d + t,
/// projected with the colour camera's intrinsics and distortion, the nearest
/// colour pixel taken. Each depth pixel also covers the colour pixels of its
/// footprint (its size scaled by the ratio of focal lengths and depths) in a
/// z-buffer of the nearest colour-camera depth; a pixel farther than that
/// nearest surface (RegistrationParams) is occluded. Undefined, occluded and
/// outside pixels are black (0, 0, 0). Deterministic, parallel over rows.
/// Throws std::invalid_argument when `colour` does not have the size of
/// `camera.intrinsics`.
RgbImage register_colour(const DepthImage& depth, const CameraIntrinsics& depth_camera, const RgbImage& colour,
                         const ColourCamera& camera, RegistrationCounts* counts = nullptr,
                         const RegistrationParams& params = {});

}  // namespace gtbuild

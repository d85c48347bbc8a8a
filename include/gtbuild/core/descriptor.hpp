// The segment descriptor of Stefańczyk & Kasprzak (multimodal segmentation,
// section 5): for every point of a region, the angle between its normal and the
// vector from the point to the region's centre of mass; their mean and standard
// deviation classify the region as planar (mean ≈ 90°), convex (mean > 90° + ε)
// or concave (mean < 90° − ε). Normals must face the camera (as in SurfaceMaps).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "gtbuild/core/image.hpp"
#include "gtbuild/core/normals.hpp"

namespace gtbuild {

enum class SurfaceClass { kPlanar, kConvex, kConcave };

/// "planar" | "convex" | "concave".
const char* to_string(SurfaceClass c);

struct RegionDescriptor {
  double mean_deg = 0.0;  ///< mean angle between normal and vector to the centroid [deg]
  double std_deg = 0.0;   ///< its (population) standard deviation [deg]; high = region not decomposed enough
  SurfaceClass surface = SurfaceClass::kPlanar;
  std::int64_t points = 0;  ///< points that entered the angles
};

/// Default ε of the planar class [deg].
constexpr double kPlanarToleranceDeg = 5.0;

/// Descriptor of the points with a non-zero normal. Points closer to the
/// centroid than 1e-6 m have no direction to it and are skipped. Throws
/// std::invalid_argument when the sizes differ, when no point is usable or when
/// the tolerance is not in [0, 90).
RegionDescriptor describe_region(const std::vector<Eigen::Vector3f>& points,
                                 const std::vector<Eigen::Vector3f>& normals,
                                 double planar_tolerance_deg = kPlanarToleranceDeg);

/// The same over the pixels of `region` in surface maps (e.g. one object of a label image).
RegionDescriptor describe_region(const SurfaceMaps& maps, const Mask& region,
                                 double planar_tolerance_deg = kPlanarToleranceDeg);

}  // namespace gtbuild

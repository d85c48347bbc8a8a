#include "gtbuild/core/descriptor.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace gtbuild {
namespace {

constexpr double kMinCentroidDistance = 1e-6;  // [m]
constexpr double kRadToDeg = 57.29577951308232;

template <class ForEach>
RegionDescriptor describe(ForEach&& for_each, double tolerance) {
  if (!(tolerance >= 0.0 && tolerance < 90.0))
    throw std::invalid_argument("describe_region: planar tolerance must be in [0, 90) degrees, got " +
                                std::to_string(tolerance));
  // Centroid of the points with a normal (double sums in a fixed order).
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::int64_t n = 0;
  for_each([&](const Eigen::Vector3f& p, const Eigen::Vector3f&) {
    sum += p.cast<double>();
    ++n;
  });
  if (n == 0) throw std::invalid_argument("describe_region: the region has no point with a normal");
  const Eigen::Vector3d centroid = sum / static_cast<double>(n);
  double s1 = 0.0, s2 = 0.0;
  std::int64_t m = 0;
  for_each([&](const Eigen::Vector3f& p, const Eigen::Vector3f& normal) {
    const Eigen::Vector3d to_centroid = centroid - p.cast<double>();
    const double len = to_centroid.norm();
    if (len < kMinCentroidDistance) return;
    const Eigen::Vector3d nn = normal.cast<double>().normalized();
    const double c = std::max(-1.0, std::min(1.0, nn.dot(to_centroid) / len));
    const double a = std::acos(c) * kRadToDeg;
    s1 += a;
    s2 += a * a;
    ++m;
  });
  if (m == 0) throw std::invalid_argument("describe_region: every point lies at the centroid");
  RegionDescriptor d;
  d.points = m;
  d.mean_deg = s1 / static_cast<double>(m);
  d.std_deg = std::sqrt(std::max(0.0, s2 / static_cast<double>(m) - d.mean_deg * d.mean_deg));
  if (d.mean_deg > 90.0 + tolerance)
    d.surface = SurfaceClass::kConvex;
  else if (d.mean_deg < 90.0 - tolerance)
    d.surface = SurfaceClass::kConcave;
  else
    d.surface = SurfaceClass::kPlanar;
  return d;
}

}  // namespace

const char* to_string(SurfaceClass c) {
  switch (c) {
    case SurfaceClass::kPlanar:
      return "planar";
    case SurfaceClass::kConvex:
      return "convex";
    case SurfaceClass::kConcave:
      return "concave";
  }
  return "planar";
}

RegionDescriptor describe_region(const std::vector<Eigen::Vector3f>& points,
                                 const std::vector<Eigen::Vector3f>& normals, double planar_tolerance_deg) {
  if (points.size() != normals.size())
    throw std::invalid_argument("describe_region: " + std::to_string(points.size()) + " points but " +
                                std::to_string(normals.size()) + " normals");
  return describe(
      [&](auto&& f) {
        for (std::size_t i = 0; i < points.size(); ++i)
          if (normals[i].squaredNorm() > 0.0f) f(points[i], normals[i]);
      },
      planar_tolerance_deg);
}

RegionDescriptor describe_region(const SurfaceMaps& maps, const Mask& region, double planar_tolerance_deg) {
  require_same_size(maps.points, region, "describe_region");
  require_same_size(maps.normals, region, "describe_region");
  return describe(
      [&](auto&& f) {
        for (std::size_t i = 0; i < region.size(); ++i)
          if (region[i] && maps.has_normal(i)) f(maps.points[i], maps.normals[i]);
      },
      planar_tolerance_deg);
}

}  // namespace gtbuild

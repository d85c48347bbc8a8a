// Ray casting of the analytic primitives of a SceneSpec (internal to gtbuild_synth).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "gtbuild/synth/synth.hpp"

namespace gtbuild::synth::detail {

/// A primitive placed in the world for one frame, with its bounding sphere.
struct Placed {
  const Primitive* prim = nullptr;
  Eigen::Matrix3d rotation;     ///< local -> world
  Eigen::Vector3d translation;  ///< local origin in the world
  std::uint16_t label = 0;      ///< 1 background, k object
  bool bounded = true;          ///< false: unbounded plane (never an occluder of shadow rays)
  Eigen::Vector3d centre;       ///< bounding sphere [m]
  double radius = 0.0;
  double blob_bound = 0.0;             ///< blob: bounding radius in units of the semi-axes
  double blob_lipschitz = 1.0;         ///< blob: bound of |grad f| outside the core, for sphere tracing
  int u0 = 0, u1 = 0, v0 = 0, v1 = 0;  ///< screen rectangle [u0, u1) x [v0, v1) that can see it
};

struct Hit {
  double t = 0.0;
  Eigen::Vector3d local;   ///< hit point in the primitive's local frame
  Eigen::Vector3d normal;  ///< world, unit, not yet oriented towards the ray
};

/// Place `prim` whose pose is relative to `parent`.
Placed place(const Primitive& prim, const Pose& parent, std::uint16_t label);

/// Nearest intersection of the ray o + t d (d need not be unit) with t in (tmin, tmax).
/// With hit == nullptr: whether there is any (for shadow rays).
bool intersect(const Placed& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tmin, double tmax, Hit* hit);

/// Whether the ray can meet the bounding sphere within (tmin, tmax).
bool may_hit(const Placed& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tmin, double tmax);

/// max over the primitive of x . n (world), with the primitive posed by parent * prim.pose.
double support(const Primitive& prim, const Pose& parent, const Eigen::Vector3d& n);

/// The material at a local point (the first patch that contains it, else the primitive's).
const Material& material_at(const Primitive& prim, const Eigen::Vector3d& local);

/// Radius factor of a blob in unit direction n (local frame).
double blob_factor(const Primitive& prim, const Eigen::Vector3d& n);

/// A point on the surface of a blob (local frame) in unit direction n.
inline Eigen::Vector3d blob_point(const Primitive& prim, const Eigen::Vector3d& n) {
  return prim.size.cwiseProduct(n) * blob_factor(prim, n);
}

/// Colour of a material at a local point before shading, in [0, 255] per channel.
Eigen::Vector3d surface_colour(const Material& m, const Eigen::Vector3d& local);

/// Every primitive of frame k in the world: the background (label 1), then the objects
/// placed before frame k at their poses in frame k.
std::vector<Placed> place_frame(const SceneSpec& scene, int k);

/// Fill the screen rectangles of `prims` for the camera (conservative, from the bounding spheres).
void set_screen_rectangles(std::vector<Placed>& prims, const CameraSpec& camera);

/// Pixels of frame k where `label` is the nearest surface (visible) and where its primitives
/// are hit at all (projected), sampled every `step` px in both directions within its rectangle.
struct Visibility {
  std::int64_t visible = 0;
  std::int64_t projected = 0;
};
Visibility visibility(const SceneSpec& scene, int k, std::uint16_t label, int step);

/// Camera ray direction of pixel (u, v) in world coordinates, scaled so that t = camera z.
inline Eigen::Vector3d pixel_ray(const CameraSpec& c, double u, double v) {
  const Eigen::Vector3d dc((u - c.intrinsics.cx) / c.intrinsics.fx, (v - c.intrinsics.cy) / c.intrinsics.fy, 1.0);
  return c.pose.rotation * dc;
}

}  // namespace gtbuild::synth::detail

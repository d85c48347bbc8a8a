// Ray-cast RGB-D scenes of known geometry for the clustering tests and
// benchmarks: a table plane, an optional wall, boxes, spheres and bowls, seen by
// a pinhole camera above the table looking down at it; depth noise of the
// sensor model σ_z(z) = 0.0012 + 0.0019 (z − 0.4)², optionally quantized to mm.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "gtbuild/core/camera.hpp"
#include "gtbuild/core/image.hpp"

namespace gtbuild::test {

/// World frame: table top is y = 0 (y up), x to the side, z away from the camera.
struct SceneBox {
  Eigen::Vector3d centre;  ///< of the box [m]; a box on the table has centre.y = size.y / 2
  Eigen::Vector3d size;    ///< full extents along its own axes [m]
  double yaw_deg = 0.0;    ///< rotation about the vertical axis
  Rgb colour{200, 60, 40};
  std::uint16_t id = 1;  ///< ground-truth object id (0 = background)
};

struct SceneSphere {
  Eigen::Vector3d centre;
  double radius = 0.05;
  Rgb colour{60, 160, 60};
  std::uint16_t id = 1;
};

/// The inside of a sphere below the rim plane y = centre.y: a bowl, seen from above.
struct SceneBowl {
  Eigen::Vector3d centre;
  double radius = 0.08;
  Rgb colour{220, 220, 220};
  std::uint16_t id = 1;
};

struct Scene {
  int width = 640, height = 480;
  CameraIntrinsics camera = CameraIntrinsics::kinect_v1();
  double camera_height = 0.75;  ///< above the table [m]
  double pitch_deg = 50.0;      ///< downward tilt of the optical axis
  bool table = true;
  Rgb table_colour{150, 120, 90};
  bool wall = false;
  double wall_z = 1.3;  ///< the wall is the plane z = wall_z, facing the camera
  Rgb wall_colour{180, 180, 170};
  std::vector<SceneBox> boxes;
  std::vector<SceneSphere> spheres;
  std::vector<SceneBowl> bowls;

  /// A scene at a smaller resolution with the same field of view.
  static Scene scaled(int width, int height) {
    Scene s;
    s.width = width;
    s.height = height;
    const double k = width / 640.0;
    s.camera.fx *= k;
    s.camera.fy *= k;
    s.camera.cx = (width - 1) / 2.0;
    s.camera.cy = (height - 1) / 2.0;
    return s;
  }
};

struct RenderOptions {
  double noise_scale = 0.0;  ///< depth noise = noise_scale · σ_z(z) (1 = raw Kinect, ~0.3 = burst-filtered)
  bool quantize_mm = true;   ///< round depths to 1 mm as 16-bit PNGs store them
  int colour_noise = 0;      ///< ± uniform noise on each colour channel
  std::uint32_t seed = 1;
};

struct Rendered {
  DepthImage depth;
  RgbImage rgb;
  LabelImage object;   ///< ground-truth object id per pixel: 0 = background (table, wall), 0xFFFF = nothing hit
  LabelImage surface;  ///< smooth surface per pixel: 1 table, 2 wall, 10 + 6·box + face (faces: −x +x −y +y −z +z
                       ///< of the box's own axes), 200 + sphere, 300 + bowl inside, 350 + bowl outside;
                       ///< 0xFFFF = nothing hit
};

namespace detail {

struct Hit {
  double t = std::numeric_limits<double>::infinity();
  Rgb colour;
  std::uint16_t id = 0xFFFF;
  std::uint16_t surface = 0xFFFF;
};

inline void plane_hit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& n, double offset,
                      const Rgb& colour, std::uint16_t id, std::uint16_t surface, Hit& hit) {
  const double den = n.dot(d);
  if (std::abs(den) < 1e-12) return;
  const double t = (offset - n.dot(o)) / den;
  if (t > 1e-6 && t < hit.t) hit = {t, colour, id, surface};
}

inline void box_hit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const SceneBox& b, std::uint16_t surface0,
                    Hit& hit) {
  const Eigen::Matrix3d r = Eigen::AngleAxisd(b.yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d lo = r.transpose() * (o - b.centre), ld = r.transpose() * d;
  double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
  int face = 0;
  for (int a = 0; a < 3; ++a) {
    const double half = b.size(a) / 2.0;
    if (std::abs(ld(a)) < 1e-12) {
      if (std::abs(lo(a)) > half) return;
      continue;
    }
    double ta = (-half - lo(a)) / ld(a), tb = (half - lo(a)) / ld(a);
    const int entry_face = 2 * a + (ta > tb ? 1 : 0);  // entering through −a (ta first) or +a
    if (ta > tb) std::swap(ta, tb);
    if (ta > t0) {
      t0 = ta;
      face = entry_face;
    }
    t1 = std::min(t1, tb);
  }
  if (t0 <= t1 && t0 > 1e-6 && t0 < hit.t) hit = {t0, b.colour, b.id, static_cast<std::uint16_t>(surface0 + face)};
}

// Roots of |o + t d − c|² = r², near and far.
inline bool sphere_roots(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& c, double r,
                         double& t0, double& t1) {
  const Eigen::Vector3d oc = o - c;
  const double a = d.dot(d), b = 2.0 * oc.dot(d), cc = oc.dot(oc) - r * r;
  const double disc = b * b - 4 * a * cc;
  if (disc < 0) return false;
  const double s = std::sqrt(disc);
  t0 = (-b - s) / (2 * a);
  t1 = (-b + s) / (2 * a);
  return true;
}

}  // namespace detail

/// Camera axes of the scene in world coordinates (columns: image right, image down, optical axis).
inline Eigen::Matrix3d camera_axes(const Scene& scene) {
  const double pitch = scene.pitch_deg * M_PI / 180.0;
  const Eigen::Vector3d zc(0.0, -std::sin(pitch), std::cos(pitch));
  const Eigen::Vector3d yc(0.0, -std::cos(pitch), -std::sin(pitch));
  Eigen::Matrix3d r;
  r << yc.cross(zc), yc, zc;
  return r;
}

/// A camera-frame point [m] in world coordinates.
inline Eigen::Vector3d to_world(const Scene& scene, const Eigen::Vector3f& p) {
  return Eigen::Vector3d(0.0, scene.camera_height, 0.0) + camera_axes(scene) * p.cast<double>();
}

/// Render the scene: depth = camera z of the nearest surface (0 where nothing is hit).
inline Rendered render(const Scene& scene, const RenderOptions& opt = {}) {
  const double pitch = scene.pitch_deg * M_PI / 180.0;
  const Eigen::Vector3d eye(0.0, scene.camera_height, 0.0);
  const Eigen::Vector3d zc(0.0, -std::sin(pitch), std::cos(pitch));   // optical axis
  const Eigen::Vector3d yc(0.0, -std::cos(pitch), -std::sin(pitch));  // image down
  const Eigen::Vector3d xc = yc.cross(zc);                            // image right
  Rendered out{DepthImage(scene.width, scene.height, 0.0f), RgbImage(scene.width, scene.height),
               LabelImage(scene.width, scene.height, 0xFFFF), LabelImage(scene.width, scene.height, 0xFFFF)};
  std::mt19937 rng(opt.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_int_distribution<int> cnoise(-opt.colour_noise, opt.colour_noise);
  const CameraIntrinsics& cam = scene.camera;
  for (int v = 0; v < scene.height; ++v) {
    for (int u = 0; u < scene.width; ++u) {
      const Eigen::Vector3d d = xc * ((u - cam.cx) / cam.fx) + yc * ((v - cam.cy) / cam.fy) + zc;  // camera z = 1
      detail::Hit hit;
      if (scene.table) detail::plane_hit(eye, d, Eigen::Vector3d::UnitY(), 0.0, scene.table_colour, 0, 1, hit);
      if (scene.wall) detail::plane_hit(eye, d, Eigen::Vector3d::UnitZ(), scene.wall_z, scene.wall_colour, 0, 2, hit);
      for (std::size_t k = 0; k < scene.boxes.size(); ++k)
        detail::box_hit(eye, d, scene.boxes[k], static_cast<std::uint16_t>(10 + 6 * k), hit);
      for (std::size_t k = 0; k < scene.spheres.size(); ++k) {
        const SceneSphere& s = scene.spheres[k];
        double t0, t1;
        if (detail::sphere_roots(eye, d, s.centre, s.radius, t0, t1) && t0 > 1e-6 && t0 < hit.t)
          hit = {t0, s.colour, s.id, static_cast<std::uint16_t>(200 + k)};
      }
      for (std::size_t k = 0; k < scene.bowls.size(); ++k) {
        const SceneBowl& b = scene.bowls[k];
        const std::uint16_t surface = static_cast<std::uint16_t>(300 + k);
        double t0, t1;
        if (!detail::sphere_roots(eye, d, b.centre, b.radius, t0, t1)) continue;
        // The near root is on the removed upper half when above the rim: the ray
        // enters the bowl and hits its inside (far root) if that is below the rim.
        const double y0 = (eye + t0 * d).y(), y1 = (eye + t1 * d).y();
        if (y0 >= b.centre.y() && y1 < b.centre.y() && t1 > 1e-6 && t1 < hit.t)
          hit = {t1, b.colour, b.id, surface};
        else if (y0 < b.centre.y() && t0 > 1e-6 && t0 < hit.t)
          hit = {t0, b.colour, b.id, static_cast<std::uint16_t>(surface + 50)};  // outside wall
      }
      if (!std::isfinite(hit.t)) {
        gauss(rng);  // keep the random stream aligned with the pixel grid
        continue;
      }
      double z = hit.t;
      z += opt.noise_scale * (0.0012 + 0.0019 * (z - 0.4) * (z - 0.4)) * gauss(rng);
      if (opt.quantize_mm) z = std::round(z * 1000.0) / 1000.0;
      if (z <= 0.0) continue;
      out.depth(u, v) = static_cast<float>(z);
      out.object(u, v) = hit.id;
      out.surface(u, v) = hit.surface;
      auto ch = [&](std::uint8_t c) {
        return static_cast<std::uint8_t>(
            std::clamp(static_cast<int>(c) + (opt.colour_noise ? cnoise(rng) : 0), 0, 255));
      };
      out.rgb(u, v) = Rgb{ch(hit.colour.r), ch(hit.colour.g), ch(hit.colour.b)};
    }
  }
  return out;
}

}  // namespace gtbuild::test

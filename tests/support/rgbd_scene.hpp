// A scene with a known answer for the colour registration and the lens
// distortion (issue 21): a textured wall 2 m in front of the depth camera and
// a textured box face 0.8 m in front of it, seen by a depth camera and by a
// colour camera of another resolution and a narrower view, with their own
// lens distortion, 7.5 cm to the side and slightly turned. Both images are ray-cast exactly (through the
// undistorted ray of each pixel), so what each depth pixel must get is known.
#pragma once

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <optional>

#include "gtbuild/core/camera.hpp"
#include "gtbuild/core/image.hpp"

namespace gtbuild::test {

/// Reference lens model, written out apart from gtbuild's camera.cpp: the
/// Brown–Conrady formula, and its inverse by plain fixed-point iteration (as
/// OpenCV's undistortPoints does), run to convergence.
inline Eigen::Vector2d reference_distort(const Distortion& k, double x, double y) {
  const double r2 = x * x + y * y, radial = 1.0 + k.k1 * r2 + k.k2 * r2 * r2 + k.k3 * r2 * r2 * r2;
  return {x * radial + 2.0 * k.p1 * x * y + k.p2 * (r2 + 2.0 * x * x),
          y * radial + k.p1 * (r2 + 2.0 * y * y) + 2.0 * k.p2 * x * y};
}
inline Eigen::Vector2d reference_ray(const CameraIntrinsics& c, double u, double v) {
  const double xd = (u - c.cx) / c.fx, yd = (v - c.cy) / c.fy;
  double x = xd, y = yd;
  for (int i = 0; i < 500; ++i) {  // to convergence (a few dozen steps for these lenses)
    const double x0 = x, y0 = y;
    const double r2 = x * x + y * y;
    const double radial = 1.0 + c.distortion.k1 * r2 + c.distortion.k2 * r2 * r2 + c.distortion.k3 * r2 * r2 * r2;
    const double dx = 2.0 * c.distortion.p1 * x * y + c.distortion.p2 * (r2 + 2.0 * x * x);
    const double dy = c.distortion.p1 * (r2 + 2.0 * y * y) + 2.0 * c.distortion.p2 * x * y;
    x = (xd - dx) / radial;
    y = (yd - dy) / radial;
    if (x == x0 && y == y0) break;
  }
  return {x, y};
}
inline Eigen::Vector2d reference_project(const CameraIntrinsics& c, const Eigen::Vector3d& p) {
  const Eigen::Vector2d d = reference_distort(c.distortion, p.x() / p.z(), p.y() / p.z());
  return {c.fx * d.x() + c.cx, c.fy * d.y() + c.cy};
}

struct RgbdScene {
  static constexpr double kWall = 2.0, kBox = 0.8;        ///< depths of the two planes [m]
  static constexpr double kBoxX0 = -0.25, kBoxX1 = 0.05;  ///< the box face's extent [m]
  static constexpr double kBoxY0 = -0.15, kBoxY1 = 0.15;
  static constexpr double kCell = 0.08;  ///< texture cells [m]

  CameraIntrinsics depth_camera;
  ColourCamera colour_camera;

  RgbdScene() {
    depth_camera.fx = 150.0;
    depth_camera.fy = 152.0;
    depth_camera.cx = 81.3;
    depth_camera.cy = 58.7;
    depth_camera.width = 160;
    depth_camera.height = 120;
    depth_camera.distortion = {0.06, -0.02, 0.0015, -0.001, 0.004};
    CameraIntrinsics& c = colour_camera.intrinsics;
    c.fx = 330.0;  // a narrower view than the depth camera's: its image edges are outside
    c.fy = 329.0;
    c.cx = 149.2;
    c.cy = 121.9;
    c.width = 300;
    c.height = 240;
    c.distortion = {-0.12, 0.03, -0.001, 0.0008, 0.0};
    colour_camera.rotation = Eigen::AngleAxisd(0.03, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                             Eigen::AngleAxisd(-0.01, Eigen::Vector3d::UnitX()).toRotationMatrix();
    colour_camera.translation = Eigen::Vector3d(-0.075, 0.003, 0.002);
  }

  /// Where a ray (origin o, direction d, depth-camera coordinates) first hits the scene.
  struct Hit {
    Eigen::Vector3d point;
    bool box = false;
  };
  static std::optional<Hit> cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
    if (d.z() <= 0.0) return std::nullopt;
    const double tb = (kBox - o.z()) / d.z();
    const Eigen::Vector3d b = o + tb * d;
    if (tb > 0.0 && b.x() >= kBoxX0 && b.x() <= kBoxX1 && b.y() >= kBoxY0 && b.y() <= kBoxY1) return Hit{b, true};
    const double tw = (kWall - o.z()) / d.z();
    if (tw <= 0.0) return std::nullopt;
    return Hit{o + tw * d, false};
  }

  /// The colour of a surface point: 8 cm cells, each its own colour, different on the box.
  static Rgb texture(const Hit& h) {
    const auto cx = static_cast<long>(std::floor(h.point.x() / kCell)) + 100;
    const auto cy = static_cast<long>(std::floor(h.point.y() / kCell)) + 100;
    return {static_cast<std::uint8_t>((cx * 37) % 251), static_cast<std::uint8_t>((cy * 59) % 251),
            static_cast<std::uint8_t>(h.box ? 230 : 20)};
  }
  /// Distance [m] of a surface point to the nearest cell border (and, on the box, to its edges).
  static double margin(const Hit& h) {
    auto to_border = [](double x) {
      const double f = x / kCell - std::floor(x / kCell);
      return std::min(f, 1.0 - f) * kCell;
    };
    double m = std::min(to_border(h.point.x()), to_border(h.point.y()));
    if (h.box)
      m = std::min({m, h.point.x() - kBoxX0, kBoxX1 - h.point.x(), h.point.y() - kBoxY0, kBoxY1 - h.point.y()});
    return m;
  }

  /// The depth camera's ray of pixel (u, v) and the scene point it sees.
  Hit depth_hit(int u, int v) const {
    const Eigen::Vector2d r = reference_ray(depth_camera, u, v);
    return *cast(Eigen::Vector3d::Zero(), Eigen::Vector3d(r.x(), r.y(), 1.0));
  }

  DepthImage depth() const {
    DepthImage d(depth_camera.width, depth_camera.height, 0.0f);
    for (int v = 0; v < d.height(); ++v)
      for (int u = 0; u < d.width(); ++u) d(u, v) = static_cast<float>(depth_hit(u, v).point.z());
    return d;
  }

  /// The colour camera's centre and the direction of its pixel (u, v), in depth-camera coordinates.
  Eigen::Vector3d colour_centre() const { return -colour_camera.rotation.transpose() * colour_camera.translation; }
  RgbImage colour() const {
    const CameraIntrinsics& c = colour_camera.intrinsics;
    RgbImage out(c.width, c.height);
    const Eigen::Vector3d o = colour_centre();
    for (int v = 0; v < c.height; ++v)
      for (int u = 0; u < c.width; ++u) {
        const Eigen::Vector2d r = reference_ray(c, u, v);
        const auto h = cast(o, colour_camera.rotation.transpose() * Eigen::Vector3d(r.x(), r.y(), 1.0));
        if (h) out(u, v) = texture(*h);
      }
    return out;
  }

  /// What the colour camera shows of the depth pixel's point: its colour, or
  /// nothing (hidden behind the box, or outside the colour image); `clear`
  /// false where the answer is within `m` metres (or 1.5 colour pixels) of a
  /// border, where the nearest colour pixel may see the neighbour's colour.
  struct Expected {
    enum Kind { kColour, kOccluded, kOutside } kind = kColour;
    Rgb colour;
    bool clear = true;
  };
  Expected expected(int u, int v, double m = 0.015) const {
    const Hit p = depth_hit(u, v);
    Expected e;
    const Eigen::Vector3d q = colour_camera.rotation * p.point + colour_camera.translation;
    const Eigen::Vector2d px = reference_project(colour_camera.intrinsics, q);
    const CameraIntrinsics& c = colour_camera.intrinsics;
    if (px.x() < -0.5 || px.y() < -0.5 || px.x() >= c.width - 0.5 || px.y() >= c.height - 0.5) {
      e.kind = Expected::kOutside;
      e.clear = px.x() < -2.0 || px.y() < -2.0 || px.x() >= c.width + 1.0 || px.y() >= c.height + 1.0;
      return e;
    }
    e.clear = px.x() > 2.0 && px.y() > 2.0 && px.x() < c.width - 3.0 && px.y() < c.height - 3.0;
    if (!p.box) {
      // The segment from the colour camera's centre to the wall point, through the box plane.
      const Eigen::Vector3d o = colour_centre(), d = p.point - o;
      const Eigen::Vector3d b = o + (kBox - o.z()) / d.z() * d;
      const double inside = std::min({b.x() - kBoxX0, kBoxX1 - b.x(), b.y() - kBoxY0, kBoxY1 - b.y()});
      if (inside > 0.0) {
        e.kind = Expected::kOccluded;
        e.clear = e.clear && inside > m;
        return e;
      }
      e.clear = e.clear && -inside > m;
    }
    e.colour = texture(p);
    e.clear = e.clear && margin(p) > m;
    return e;
  }
};

}  // namespace gtbuild::test

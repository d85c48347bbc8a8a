#include "gtbuild/core/camera.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace gtbuild {

namespace {
std::string shown(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);  // never 309 digits
  return buf;
}

std::string number_text(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// The radial factor 1 + k1·r² + k2·r⁴ + k3·r⁶ at r² and its derivative with respect to r².
void radial(const Distortion& d, double r2, double* f, double* df) {
  *f = 1.0 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  *df = d.k1 + r2 * (2.0 * d.k2 + 3.0 * r2 * d.k3);
}

}  // namespace

Eigen::Vector2d Distortion::distort(const Eigen::Vector2d& p) const {
  const double x = p.x(), y = p.y(), r2 = x * x + y * y;
  double f, df;
  radial(*this, r2, &f, &df);
  return {x * f + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x), y * f + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

Eigen::Vector2d Distortion::undistort(const Eigen::Vector2d& target) const {
  if (none()) return target;
  // Newton's method on distort(p) = target, from p = target; the Jacobian of
  // the formula of camera.hpp is exact, so a few steps reach 1e-12.
  Eigen::Vector2d p = target;
  for (int it = 0; it < 30; ++it) {
    const double x = p.x(), y = p.y(), r2 = x * x + y * y;
    double f, df;
    radial(*this, r2, &f, &df);
    const Eigen::Vector2d e = distort(p) - target;
    if (e.squaredNorm() < 1e-26) break;
    Eigen::Matrix2d j;
    j(0, 0) = f + 2.0 * x * x * df + 2.0 * p1 * y + 6.0 * p2 * x;
    j(0, 1) = 2.0 * x * y * df + 2.0 * p1 * x + 2.0 * p2 * y;
    j(1, 0) = 2.0 * x * y * df + 2.0 * p1 * x + 2.0 * p2 * y;
    j(1, 1) = f + 2.0 * y * y * df + 6.0 * p1 * y + 2.0 * p2 * x;
    const double det = j(0, 0) * j(1, 1) - j(0, 1) * j(1, 0);
    if (!(std::abs(det) > 1e-12)) break;  // outside the one-to-one region: keep the last estimate
    p -= Eigen::Vector2d(j(1, 1) * e.x() - j(0, 1) * e.y(), -j(1, 0) * e.x() + j(0, 0) * e.y()) / det;
  }
  return p;
}

void Distortion::validate(const std::string& prefix) const {
  const double* v[] = {&k1, &k2, &p1, &p2, &k3};
  const char* names[] = {"k1", "k2", "p1", "p2", "k3"};
  for (int i = 0; i < 5; ++i)
    if (!std::isfinite(*v[i]))
      throw std::invalid_argument(prefix + "." + names[i] + " must be a finite number, got " + number_text(*v[i]));
}

void Distortion::check_one_to_one(double max_radius, const std::string& prefix) const {
  // r_d(r) = r·f(r²) must increase until it passes max_radius (with a margin
  // of 5% for the tangential terms): d r_d / d r = f + 2 r² f' > 0.
  const double target = 1.05 * max_radius;
  const int steps = 2000;
  const double r_end = 4.0 * std::max(target, 1e-6);
  for (int i = 1; i <= steps; ++i) {
    const double r = r_end * i / steps, r2 = r * r;
    double f, df;
    radial(*this, r2, &f, &df);
    if (r * f >= target) return;
    if (f + 2.0 * r2 * df <= 0.0)
      throw std::invalid_argument(prefix + ": the radial coefficients k1, k2, k3 fold the image back at " +
                                  number_text(r) + " (normalized radius) inside its corners at " +
                                  number_text(max_radius) + ": not an invertible lens model");
  }
  throw std::invalid_argument(prefix + ": the radial coefficients k1, k2, k3 shrink the image: its corners at " +
                              number_text(max_radius) + " (normalized radius) are never reached");
}

Eigen::Vector3f CameraIntrinsics::unproject_distorted(int u, int v, float z) const {
  const Eigen::Vector2d r = ray(u, v);
  return {static_cast<float>(r.x() * z), static_cast<float>(r.y() * z), z};
}

Eigen::Vector2d CameraIntrinsics::ray(double u, double v) const {
  return distortion.undistort(Eigen::Vector2d((u - cx) / fx, (v - cy) / fy));
}

Eigen::Vector2d CameraIntrinsics::project_distorted(const Eigen::Vector3d& p) const {
  const Eigen::Vector2d d = distortion.distort(Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()));
  return {fx * d.x() + cx, fy * d.y() + cy};
}

void CameraIntrinsics::validate() const {
  auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0)
      throw std::invalid_argument(std::string(name) + " must be a positive finite number, got " + shown(v));
  };
  auto finite = [](double v, const char* name) {
    if (!std::isfinite(v)) throw std::invalid_argument(std::string(name) + " must be finite");
  };
  // Bounds far beyond any real camera, so that every figure derived from them
  // (3D points, areas, the statistics gtbuild writes and reads back) stays finite.
  auto within = [](double v, const char* name, double lo, double hi, const char* unit) {
    if (v < lo || v > hi)
      throw std::invalid_argument(std::string(name) + " must lie in [" + shown(lo) + ", " + shown(hi) + "] " + unit +
                                  ", got " + shown(v));
  };
  positive(fx, "fx");
  within(fx, "fx", kMinFocal, kMaxFocal, "px");
  positive(fy, "fy");
  within(fy, "fy", kMinFocal, kMaxFocal, "px");
  finite(cx, "cx");
  within(cx, "cx", -kMaxPrincipal, kMaxPrincipal, "px");
  finite(cy, "cy");
  within(cy, "cy", -kMaxPrincipal, kMaxPrincipal, "px");
  positive(depth_scale, "depth_scale");
  within(depth_scale, "depth_scale", 0.0, kMaxDepthScale, "m per unit");
  // The calibration's image size and lens distortion (issue 21).
  if (width < 0 || height < 0 || (width == 0) != (height == 0))
    throw std::invalid_argument("width and height must be given together, as positive numbers of pixels");
  distortion.validate("distortion");
  if (!distortion.none()) {
    if (width == 0) throw std::invalid_argument("distortion needs the image size it was calibrated for: width, height");
    // The farthest corner of the image, in normalized (distorted) coordinates.
    double r = 0.0;
    for (double u : {-0.5, width - 0.5})
      for (double v : {-0.5, height - 0.5}) r = std::max(r, std::hypot((u - cx) / fx, (v - cy) / fy));
    distortion.check_one_to_one(r, "distortion");
  }
}

void ColourCamera::validate() const {
  try {
    intrinsics.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("colour.") + e.what());
  }
  if (intrinsics.width == 0)
    throw std::invalid_argument("colour.width, colour.height: required (the colour image's size)");
  if (!rotation.allFinite()) throw std::invalid_argument("depth_to_colour.rotation must be finite");
  const double orthonormal = (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthonormal > 1e-4 || rotation.determinant() < 0.0)
    throw std::invalid_argument("depth_to_colour.rotation is not a rotation (R^T R differs from I by " +
                                number_text(orthonormal) + ", det " + number_text(rotation.determinant()) + ")");
  if (!translation.allFinite()) throw std::invalid_argument("depth_to_colour.translation must be finite");
  if (translation.norm() > 10.0)
    throw std::invalid_argument("depth_to_colour.translation is " + number_text(translation.norm()) +
                                " m long: metres expected (at most 10 m between the two cameras of one sensor)");
}

}  // namespace gtbuild

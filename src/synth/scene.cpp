// Random scenes: a camera over a support (table with a wall behind, floor,
// outdoor ground), objects placed one by one resting on the support or on an
// earlier object, now and then a bump that shifts an earlier object.
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "geometry.hpp"
#include "gtbuild/config/errors.hpp"
#include "random.hpp"

namespace gtbuild::synth {
namespace {

using detail::kPi;
// Every random draw is sequenced (one draw per declaration, or in braces):
// the arguments of a call are evaluated in an unspecified order (g++ right to
// left, clang++ left to right), so two draws in one call would make the
// corpus depend on the compiler. The order kept is the one g++ gave them
// (scripts/compiler-check.sh, a CI step, compares the two corpora).
using detail::Rng;
using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kDeg = kPi / 180.0;

Matrix3d rot_x(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitX()).toRotationMatrix(); }
Matrix3d rot_y(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitY()).toRotationMatrix(); }
Matrix3d rot_z(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitZ()).toRotationMatrix(); }

std::uint8_t byte(double x) { return static_cast<std::uint8_t>(std::clamp(std::round(x), 0.0, 255.0)); }

Rgb hsv(double h, double s, double v) {
  h = std::fmod(std::fmod(h, 360.0) + 360.0, 360.0) / 60.0;
  const int i = static_cast<int>(h) % 6;
  const double f = h - std::floor(h), p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r = v, g = t, b = p;
  switch (i) {
    case 0:
      r = v, g = t, b = p;
      break;
    case 1:
      r = q, g = v, b = p;
      break;
    case 2:
      r = p, g = v, b = t;
      break;
    case 3:
      r = p, g = q, b = v;
      break;
    case 4:
      r = t, g = p, b = v;
      break;
    default:
      r = v, g = p, b = q;
      break;
  }
  return Rgb{byte(255 * r), byte(255 * g), byte(255 * b)};
}

Rgb scale_rgb(Rgb c, double f) { return Rgb{byte(c.r * f), byte(c.g * f), byte(c.b * f)}; }

Rgb jitter(Rng& rng, Rgb c, double amount) {
  auto j = [&](std::uint8_t x) { return byte(x + rng.uniform(-amount, amount)); };
  return Rgb{j(c.r), j(c.g), j(c.b)};
}

Material material(Rng& rng, Rgb c, Rgb c2, Pattern p, double scale) {
  Material m;
  m.colour = c;
  m.colour2 = c2;
  m.pattern = p;
  m.scale = scale;
  m.texture_seed = static_cast<std::uint32_t>(rng.next());
  return m;
}

/// Camera at `eye` looking at `target`, rolled about its optical axis.
Pose look_at(const Vector3d& eye, const Vector3d& target, double roll) {
  const Vector3d f = (target - eye).normalized();
  const Vector3d right = f.cross(Vector3d::UnitZ()).normalized();
  const Vector3d down = f.cross(right);
  Matrix3d r;
  r.col(0) = right;
  r.col(1) = down;
  r.col(2) = f;
  return {r * rot_z(roll), eye};
}

Primitive box(const Vector3d& centre, const Vector3d& half, const Matrix3d& rot, const Material& m) {
  Primitive p;
  p.shape = Shape::kBox;
  p.pose = {rot, centre};
  p.size = half;
  p.material = m;
  return p;
}

/// A plane through `point` whose local z is `normal` and local x is `xaxis`.
Primitive plane(const Vector3d& point, const Vector3d& normal, const Vector3d& xaxis, const Material& m) {
  Primitive p;
  p.shape = Shape::kPlane;
  Matrix3d r;
  r.col(0) = xaxis.normalized();
  r.col(2) = normal.normalized();
  r.col(1) = r.col(2).cross(r.col(0));
  p.pose = {r, point};
  p.size = Vector3d::Zero();
  p.material = m;
  return p;
}

Patch patch(const Vector3d& centre, const Vector3d& half, bool round, const Material& m) {
  Patch p;
  p.centre = centre;
  p.half_size = half;
  p.round = round;
  p.material = m;
  return p;
}

/// A surface that gives no depth (or only now and then): dark or shiny.
Material no_depth_material(Rng& rng, const Material& base, double dropout_lo, double dropout_hi) {
  Material m = base;
  m.texture_seed = static_cast<std::uint32_t>(rng.next());
  m.ir_dropout = rng.uniform(dropout_lo, dropout_hi);
  if (rng.chance(0.6)) {  // dark: black rubber, a mat, a wet stain
    const double v = rng.uniform(12, 45);
    m.colour = Rgb{byte(v), byte(v * rng.uniform(0.9, 1.1)), byte(v * rng.uniform(0.9, 1.2))};
    m.colour2 = scale_rgb(m.colour, 1.3);
    m.pattern = Pattern::kPlain;
    m.specular = 0.1;
  } else {  // shiny: glass, metal, glossy foil
    const double v = rng.uniform(150, 220);
    m.colour = Rgb{byte(v), byte(v), byte(v * 1.03)};
    m.colour2 = scale_rgb(m.colour, 0.8);
    m.pattern = Pattern::kMottled;
    m.scale = 0.03;
    m.specular = 0.8;
  }
  return m;
}

// ------------------------------------------------------------------ objects

struct Candidate {
  SceneObject object;
  Matrix3d tilt = Matrix3d::Identity();  ///< rotation before the yaw
  bool flat_top = false;                 ///< others may rest on it
  bool long_piece = false;               ///< never stacked on another object
};

Primitive solid(Shape shape, const Vector3d& size, const Material& m, const Pose& pose = {}) {
  Primitive p;
  p.shape = shape;
  p.size = size;
  p.material = m;
  p.pose = pose;
  return p;
}

void add_waves(Rng& rng, Primitive& p, int count, double total, double fmin, double fmax) {
  std::vector<double> share(static_cast<std::size_t>(count));
  double sum = 0;
  for (double& s : share) sum += (s = rng.uniform(0.3, 1.0));
  for (double s : share) {
    BlobWave w;
    const double dz = rng.normal(), dy = rng.normal(), dx = rng.normal();
    Vector3d dir(dx, dy, dz);
    if (dir.norm() < 1e-6) dir = Vector3d::UnitX();
    w.frequency = dir.normalized() * rng.uniform(fmin, fmax);
    w.amplitude = total * s / sum;
    w.phase = rng.uniform(0, 2 * kPi);
    p.waves.push_back(w);
  }
}

Rgb object_colour(Rng& rng) {
  if (rng.chance(0.15)) {  // grey-ish
    const double v = rng.uniform(0.15, 0.95), s = rng.uniform(0, 0.15), h = rng.uniform(0, 360);
    return hsv(h, s, v);
  }
  const double v = rng.uniform(0.35, 0.95), s = rng.uniform(0.35, 0.95), h = rng.uniform(0, 360);
  return hsv(h, s, v);
}

Candidate make_object(Rng& rng, const std::string& kind, double max_length) {
  Candidate c;
  SceneObject& o = c.object;
  o.kind = kind;
  const Rgb col = object_colour(rng);
  if (kind == "box") {
    const double hz = rng.uniform(0.025, 0.15), hy = rng.uniform(0.03, 0.15), hx = rng.uniform(0.04, 0.2);
    Vector3d h(hx, hy, hz);
    h.x() = std::min(h.x(), max_length / 2);
    Material m;
    const double r = rng.uniform();
    if (r < 0.35) {  // cardboard
      const Rgb c2 = jitter(rng, Rgb{150, 110, 72}, 12);
      const Rgb c1 = jitter(rng, Rgb{176, 134, 90}, 18);
      m = material(rng, c1, c2, Pattern::kMottled, 0.05);
    } else if (r < 0.7) {  // printed packaging
      const double scale = rng.uniform(0.02, 0.08);
      const Pattern pattern = rng.chance(0.5) ? Pattern::kStripes : Pattern::kChecker;
      const Rgb c2 = hsv(rng.uniform(0, 360), 0.3, 0.95);
      m = material(rng, col, c2, pattern, scale);
    } else {  // painted, plastic, a book
      m = material(rng, col, scale_rgb(col, 0.85), Pattern::kPlain, 0.05);
    }
    o.parts.push_back(solid(Shape::kBox, h, m));
    o.shape = "box";
    o.dimensions = 2 * h;
    if (rng.chance(0.15)) {
      const double angle = rng.uniform(12, 30) * kDeg;
      c.tilt = rot_y(rng.chance(0.5) ? angle : -angle);
      o.orientation = "leaning";
    } else {
      o.orientation = "upright";
      c.flat_top = true;
    }
  } else if (kind == "cylinder") {
    const double r = rng.uniform(0.025, 0.07), hh = rng.uniform(0.04, 0.14);
    const double scale = rng.uniform(0.02, 0.06);
    const Pattern pattern = rng.chance(0.5) ? Pattern::kStripes : Pattern::kPlain;
    const Rgb c2 = hsv(rng.uniform(0, 360), 0.2, 0.9);
    Material m = material(rng, col, c2, pattern, scale);
    m.specular = rng.chance(0.3) ? 0.4 : 0.05;
    o.parts.push_back(solid(Shape::kCylinder, Vector3d(r, r, hh), m));
    o.shape = "cylinder";
    o.dimensions = Vector3d(2 * r, 2 * r, 2 * hh);
    if (rng.chance(0.35)) {
      c.tilt = rot_x(kPi / 2);
      o.orientation = "lying";
    } else {
      o.orientation = "upright";
      c.flat_top = r >= 0.04;
    }
  } else if (kind == "sphere") {
    const double r = rng.uniform(0.03, 0.11);
    const Pattern pattern = rng.chance(0.25) ? Pattern::kChecker : Pattern::kPlain;
    const Rgb c2 = hsv(rng.uniform(0, 360), 0.1, 0.95);
    const Material m = material(rng, col, c2, pattern, r * 0.7);
    o.parts.push_back(solid(Shape::kSphere, Vector3d::Constant(r), m));
    o.shape = "sphere";
    o.dimensions = Vector3d::Constant(2 * r);
    o.orientation = "resting";
  } else if (kind == "stone" || (kind == "small" && rng.chance(0.25))) {
    const bool small = kind == "small";
    const double a = small ? rng.uniform(0.02, 0.03) : rng.uniform(0.04, 0.14);
    const double sz = a * rng.uniform(0.4, 0.75), sy = a * rng.uniform(0.6, 1.0);
    const Vector3d s(a, sy, sz);
    const double g = rng.uniform(70, 170);
    const Rgb base = Rgb{byte(g * rng.uniform(0.95, 1.15)), byte(g), byte(g * rng.uniform(0.8, 1.0))};
    Primitive p = solid(Shape::kBlob, s,
                        material(rng, base, scale_rgb(base, rng.uniform(0.6, 0.85)), Pattern::kMottled, a * 0.3));
    const double total = rng.uniform(0.12, 0.28);
    const int count = rng.integer(3, 5);
    add_waves(rng, p, count, total, 1.5, 4.0);
    o.parts.push_back(p);
    o.shape = "blob";
    o.dimensions = 2 * s;
    c.tilt = rot_x(rng.uniform(-0.3, 0.3));
    o.orientation = "resting";
  } else if (kind == "fruit") {
    static constexpr std::array<double, 6> hues = {0, 12, 30, 48, 70, 100};  // red, red-orange, orange, yellow, ...
    const double r = rng.uniform(0.033, 0.05);
    const double sz = r * rng.uniform(0.85, 1.0), sy = r * rng.uniform(0.9, 1.0);
    const Vector3d s(r, sy, sz);
    const double v = rng.uniform(0.55, 0.9), sat = rng.uniform(0.6, 0.95);
    const double hue0 = hues[static_cast<std::size_t>(rng.integer(0, 5))];
    const double hue = hue0 + rng.uniform(-6, 6);
    const Rgb base = hsv(hue, sat, v);
    Primitive p = solid(Shape::kBlob, s, material(rng, base, scale_rgb(base, 0.8), Pattern::kMottled, 0.015));
    p.material.specular = 0.25;
    add_waves(rng, p, 2, rng.uniform(0.03, 0.07), 2.0, 3.0);
    o.parts.push_back(p);
    o.shape = "blob";
    o.dimensions = 2 * s;
    c.tilt = rot_x(rng.uniform(-0.5, 0.5));
    o.orientation = "resting";
  } else if (kind == "vegetable") {
    Primitive p;
    if (rng.chance(0.5)) {  // potato, onion
      const double sz = rng.uniform(0.025, 0.032), sy = rng.uniform(0.028, 0.038), sx = rng.uniform(0.04, 0.06);
      const Vector3d s(sx, sy, sz);
      const Rgb base = jitter(rng, Rgb{165, 125, 80}, 20);
      p = solid(Shape::kBlob, s, material(rng, base, scale_rgb(base, 0.75), Pattern::kMottled, 0.012));
      add_waves(rng, p, 3, rng.uniform(0.06, 0.12), 2.0, 3.5);
    } else {  // carrot, cucumber, courgette
      const double rad = rng.uniform(0.014, 0.025);
      const double sz = rad * rng.uniform(0.9, 1.0), sx = std::min(rng.uniform(0.07, 0.13), max_length / 2);
      const Vector3d s(sx, rad, sz);
      const Rgb base = rng.chance(0.5) ? jitter(rng, Rgb{230, 120, 30}, 15) : jitter(rng, Rgb{60, 120, 45}, 15);
      p = solid(Shape::kBlob, s, material(rng, base, scale_rgb(base, 0.8), Pattern::kMottled, 0.01));
      add_waves(rng, p, 2, rng.uniform(0.02, 0.05), 2.0, 3.0);
    }
    o.parts.push_back(p);
    o.shape = "blob";
    o.dimensions = 2 * p.size;
    o.orientation = "lying";
  } else if (kind == "board") {
    const double hz = rng.uniform(0.006, 0.0125), hy = rng.uniform(0.035, 0.075);
    const Vector3d h(std::min(rng.uniform(0.18, 0.55), max_length / 2), hy, hz);
    const double v = rng.uniform(0.45, 0.85), sat = rng.uniform(0.35, 0.6), hue = rng.uniform(22, 38);
    const Rgb wood = hsv(hue, sat, v);
    o.parts.push_back(
        solid(Shape::kBox, h, material(rng, wood, scale_rgb(wood, 0.75), Pattern::kWood, rng.uniform(0.008, 0.02))));
    o.shape = "box";
    o.dimensions = 2 * h;
    o.orientation = "flat";
    c.flat_top = h.y() >= 0.05;
    c.long_piece = true;
  } else if (kind == "handle" || kind == "tool") {
    const double r = rng.uniform(0.011, 0.018);
    const double hh = std::min(rng.uniform(kind == "tool" ? 0.2 : 0.25, 0.65), max_length / 2 - 0.03);
    Rgb wood;
    if (rng.chance(0.6)) {
      const double v = rng.uniform(0.5, 0.85), sat = rng.uniform(0.3, 0.55), hue = rng.uniform(25, 40);
      wood = hsv(hue, sat, v);
    } else {
      wood = object_colour(rng);
    }
    Material hm = material(rng, wood, scale_rgb(wood, 0.8), rng.chance(0.6) ? Pattern::kWood : Pattern::kPlain, 0.01);
    o.parts.push_back(solid(Shape::kCylinder, Vector3d(r, r, hh), hm, Pose{rot_y(kPi / 2), Vector3d::Zero()}));
    o.dimensions = Vector3d(2 * hh, 2 * r, 2 * r);
    o.shape = "cylinder";
    if (kind == "tool") {
      // A metal head at one end: a rake's bar, a hoe's blade or a hammer's head.
      Vector3d head;
      const double pick = rng.uniform();
      if (pick < 0.4)
        head = Vector3d(0.015, rng.uniform(0.1, 0.18), 0.02);
      else if (pick < 0.7)
        head = Vector3d(0.05, rng.uniform(0.05, 0.09), 0.006);
      else
        head = Vector3d(0.02, 0.06, 0.02);
      Material metal = material(rng, jitter(rng, Rgb{120, 122, 128}, 25), Rgb{90, 92, 96}, Pattern::kMottled, 0.02);
      metal.specular = 0.6;
      // The head lies on the ground and lifts the handle a little: its centre sits lower.
      const double drop = std::max(0.0, head.z() - r);
      o.parts.push_back(solid(Shape::kBox, head, metal, Pose{Matrix3d::Identity(), Vector3d(hh + head.x(), 0, -drop)}));
      o.dimensions = Vector3d(2 * hh + 2 * head.x(), std::max(2 * r, 2 * head.y()), std::max(2 * r, 2 * head.z()));
      o.shape = "cylinder+box";
    }
    o.orientation = "lying";
    c.long_piece = true;
  } else if (kind == "small") {
    const double pick = rng.uniform();
    const Material m = material(rng, col, scale_rgb(col, 0.8), Pattern::kPlain, 0.02);
    if (pick < 0.4) {
      const Vector3d h = Vector3d::Constant(rng.uniform(0.02, 0.03));
      o.parts.push_back(solid(Shape::kBox, h, m));
      o.shape = "box";
      o.dimensions = 2 * h;
      o.orientation = "upright";
    } else if (pick < 0.75) {
      const double r = rng.uniform(0.015, 0.025), hh = rng.uniform(0.015, 0.03);
      o.parts.push_back(solid(Shape::kCylinder, Vector3d(r, r, hh), m));
      o.shape = "cylinder";
      o.dimensions = Vector3d(2 * r, 2 * r, 2 * hh);
      o.orientation = "upright";
      if (rng.chance(0.4)) {
        c.tilt = rot_x(kPi / 2);
        o.orientation = "lying";
      }
    } else {
      const double r = rng.uniform(0.02, 0.03);
      o.parts.push_back(solid(Shape::kSphere, Vector3d::Constant(r), m));
      o.shape = "sphere";
      o.dimensions = Vector3d::Constant(2 * r);
      o.orientation = "resting";
    }
  } else {
    throw std::invalid_argument("unknown object kind " + kind);
  }
  return c;
}

/// A point on (or next to) the surface of a part, in its local frame, in direction m.
Vector3d surface_point(const Primitive& p, const Vector3d& m) {
  switch (p.shape) {
    case Shape::kBox:
      return m / m.cwiseQuotient(p.size).cwiseAbs().maxCoeff();
    case Shape::kCylinder: {
      const double side = std::hypot(m.x(), m.y()) / p.size.x(), cap = std::fabs(m.z()) / p.size.z();
      return m / std::max(side, cap);
    }
    case Shape::kBlob:
      return detail::blob_point(p, m);
    default:
      return m * p.size.x();
  }
}

/// Now and then a patch of an object gives no depth (a black label, a shiny band).
void maybe_add_dark_patch(Rng& rng, Candidate& c) {
  const std::string& k = c.object.kind;
  const double p = (k == "box" || k == "cylinder" || k == "tool" || k == "sphere") ? 0.14 : 0.05;
  if (!rng.chance(p)) return;
  Primitive& part = c.object.parts.front();
  const double mz = std::fabs(rng.normal()) + 0.3, my = rng.normal(), mx = rng.normal();
  const Vector3d m = Vector3d(mx, my, mz).normalized();
  // Relative to the part's middle half size: a band on a thin handle, a label on a box.
  Vector3d h = part.size;
  if (part.shape == Shape::kCylinder) h.y() = h.x();
  std::sort(h.data(), h.data() + 3);
  const double r = rng.uniform(0.35, 0.6) * std::min(h[2], 2.5 * h[1]);
  part.patches.push_back(
      patch(surface_point(part, m), Vector3d::Constant(r), true, no_depth_material(rng, part.material, 0.75, 1.0)));
  c.object.dark_patch = true;
}

// ------------------------------------------------------------------ placement

/// The region of the support where objects may rest.
struct SupportRegion {
  double xmin = -1e9, xmax = 1e9;  ///< [m] the table top, or the side wall
  double ymin = -1e9, ymax = 1e9;  ///< [m] the table top, or the back wall
};

/// Footprint of an object: extents along its two horizontal axes and in height.
struct Footprint {
  std::array<Vector2d, 2> axis;
  std::array<double, 2> lo{}, hi{};
  double zlo = 0, zhi = 0;

  std::array<Vector2d, 4> corners() const {
    return {lo[0] * axis[0] + lo[1] * axis[1], hi[0] * axis[0] + lo[1] * axis[1], hi[0] * axis[0] + hi[1] * axis[1],
            lo[0] * axis[0] + hi[1] * axis[1]};
  }
};

double object_support(const SceneObject& o, const Pose& pose, const Vector3d& n) {
  double s = -1e18;
  for (const Primitive& p : o.parts) s = std::max(s, detail::support(p, pose, n));
  return s;
}

Footprint footprint(const SceneObject& o, const Pose& pose, double yaw) {
  Footprint f;
  f.axis = {Vector2d(std::cos(yaw), std::sin(yaw)), Vector2d(-std::sin(yaw), std::cos(yaw))};
  for (int i = 0; i < 2; ++i) {
    const Vector3d n(f.axis[i].x(), f.axis[i].y(), 0.0);
    f.hi[i] = object_support(o, pose, n);
    f.lo[i] = -object_support(o, pose, -n);
  }
  f.zhi = object_support(o, pose, Vector3d::UnitZ());
  f.zlo = -object_support(o, pose, -Vector3d::UnitZ());
  return f;
}

bool overlap_2d(const Footprint& a, const Footprint& b, double margin) {
  const auto ca = a.corners(), cb = b.corners();
  for (const Vector2d& n : {a.axis[0], a.axis[1], b.axis[0], b.axis[1]}) {
    double amin = 1e18, amax = -1e18, bmin = 1e18, bmax = -1e18;
    for (const Vector2d& p : ca) amin = std::min(amin, p.dot(n)), amax = std::max(amax, p.dot(n));
    for (const Vector2d& p : cb) bmin = std::min(bmin, p.dot(n)), bmax = std::max(bmax, p.dot(n));
    if (amax + margin < bmin || bmax + margin < amin) return false;  // a separating axis
  }
  return true;
}

bool inside_region(const Footprint& f, const SupportRegion& r) {
  for (const Vector2d& p : f.corners())
    if (p.x() < r.xmin || p.x() > r.xmax || p.y() < r.ymin || p.y() > r.ymax) return false;
  return true;
}

/// What the planner knows of each placed object.
struct Placement {
  double yaw = 0.0;
  bool flat_top = false;
  bool long_piece = false;
  int dependants = 0;
  bool bumped = false;
};

class Planner {
 public:
  Planner(Rng& rng, SceneSpec& scene, const SupportRegion& region, const SynthConfig& config)
      : rng_(rng), scene_(scene), region_(region), config_(config) {}

  void place_all(int count, const std::vector<std::string>& kinds, const std::vector<double>& weights,
                 double max_length) {
    for (int i = 0; i < count; ++i) {
      bool placed = false;
      for (int round = 0; round < 6 && !placed; ++round) {
        // After a few failures, fall back to small objects, which fit almost anywhere.
        const std::string kind = round < 3 ? kinds[rng_.pick(weights)] : "small";
        Candidate c = make_object(rng_, kind, max_length);
        maybe_add_dark_patch(rng_, c);
        maybe_match_background(c);
        placed = try_place(c, round < 3 ? 40 : 120);
      }
      if (!placed)
        throw ConfigError("synth: could not place object " + std::to_string(i + 1) + " of " + std::to_string(count) +
                          " in a " + scene_group(scene_.type) + " scene: the support is full (use fewer --objects)");
      if (i >= 1 && rng_.chance(config_.bump_probability)) try_bump(i);
    }
  }

 private:
  const Footprint& current_footprint(int j) { return footprints_[static_cast<std::size_t>(j)]; }

  void maybe_match_background(Candidate& c) {
    if (!rng_.chance(0.08) || scene_.background.empty()) return;
    // The wall (table scenes, when there is one) or the support itself.
    const Material* m = &scene_.background.front().material;
    if (scene_.type == SceneType::kTable && scene_.background.size() > 2 && rng_.chance(0.6))
      m = &scene_.background[2].material;
    for (Primitive& p : c.object.parts) {
      p.material = *m;
      p.patches.clear();
    }
    c.object.dark_patch = false;
    c.object.same_colour_as_background = true;
  }

  /// Distances objects are seen at: some at 0.8-1.4 m, most at 1.4-3 m.
  double distance_weight(double d) const {
    if (d < 0.8 || d > 3.3) return 0.0;
    if (d < 1.4) return 0.35;
    if (d > 3.0) return 0.2;
    return 1.0;
  }

  bool sample_free(Vector2d* xy) {
    const CameraSpec& cam = scene_.camera;
    const Vector3d o = cam.pose.translation;
    for (int a = 0; a < 200; ++a) {
      const double v = rng_.uniform(0.1, 0.97) * cam.height, u = rng_.uniform(0.05, 0.95) * cam.width;
      const Vector3d d = detail::pixel_ray(cam, u, v);
      if (d.z() >= -1e-6) continue;
      const double t = (scene_.support_height - o.z()) / d.z();
      const Vector3d p = o + t * d;
      if (p.x() < region_.xmin || p.x() > region_.xmax || p.y() < region_.ymin || p.y() > region_.ymax) continue;
      if (!rng_.chance(distance_weight((p - o).norm()))) continue;
      *xy = p.head<2>();
      return true;
    }
    return false;
  }

  bool try_place(Candidate& c, int attempts) {
    const int i = static_cast<int>(scene_.objects.size());
    const int k = i + 2;
    for (int a = 0; a < attempts; ++a) {
      const double yaw = rng_.uniform(0, 2 * kPi);
      const Matrix3d rot = rot_z(yaw) * c.tilt;
      const double below = object_support(c.object, Pose{rot, Vector3d::Zero()}, -Vector3d::UnitZ());
      Vector2d xy;
      double base = scene_.support_height;
      int support = 0;
      const double mode = rng_.uniform();
      if (mode < 0.2 && !c.long_piece && pick_stack(&support)) {
        const Footprint& s = current_footprint(support - 1);
        const double f0 = rng_.uniform(0.3, 0.7), f1 = rng_.uniform(0.3, 0.7);
        const double s0 = s.lo[0] + f0 * (s.hi[0] - s.lo[0]), s1 = s.lo[1] + f1 * (s.hi[1] - s.lo[1]);
        xy = s0 * s.axis[0] + s1 * s.axis[1];
        base = s.zhi;
      } else if (mode < 0.45 && i > 0) {
        // In front of an earlier object, as seen from the camera: it will be partly hidden.
        const int j = rng_.integer(0, i - 1);
        const Vector3d pj = object_pose(scene_, j, k).translation;
        Vector2d dir = scene_.camera.pose.translation.head<2>() - pj.head<2>();
        if (dir.norm() < 1e-6) continue;
        dir.normalize();
        const Vector2d lateral(-dir.y(), dir.x());
        const double side = rng_.uniform(-0.1, 0.1), front = rng_.uniform(0.12, 0.45);
        xy = pj.head<2>() + dir * front + lateral * side;
      } else if (!sample_free(&xy)) {
        continue;
      }
      const Pose pose{rot, Vector3d(xy.x(), xy.y(), base + below)};
      const Footprint f = footprint(c.object, pose, yaw);
      if (!inside_region(f, region_)) continue;
      if (support > 0 && !rests_on(f, current_footprint(support - 1))) continue;
      if (collides(f, support, -1)) continue;
      const double dist = (pose.translation - scene_.camera.pose.translation).norm();
      if (dist < 0.7 || dist > 3.4) continue;

      c.object.pose = pose;
      c.object.support = support;
      scene_.objects.push_back(c.object);
      const detail::Visibility vis = detail::visibility(scene_, k, static_cast<std::uint16_t>(k), 2);
      if (vis.visible < 12 || vis.visible * 10 < vis.projected * 3) {
        scene_.objects.pop_back();
        continue;
      }
      footprints_.push_back(f);
      Placement pl;
      pl.yaw = yaw;
      pl.flat_top = c.flat_top;
      pl.long_piece = c.long_piece;
      placements_.push_back(pl);
      if (support > 0) ++placements_[static_cast<std::size_t>(support - 1)].dependants;
      return true;
    }
    return false;
  }

  bool pick_stack(int* support) {
    std::vector<int> options;
    for (std::size_t j = 0; j < placements_.size(); ++j)
      if (placements_[j].flat_top) options.push_back(static_cast<int>(j) + 1);
    if (options.empty()) return false;
    *support = options[static_cast<std::size_t>(rng_.integer(0, static_cast<int>(options.size()) - 1))];
    return true;
  }

  /// The new footprint's corners lie on the supporter's top (a little overhang allowed).
  static bool rests_on(const Footprint& f, const Footprint& s) {
    for (const Vector2d& p : f.corners()) {
      for (int i = 0; i < 2; ++i) {
        const double x = p.dot(s.axis[i]), slack = 0.15 * (s.hi[i] - s.lo[i]);
        if (x < s.lo[i] - slack || x > s.hi[i] + slack) return false;
      }
    }
    return true;
  }

  /// Whether footprint f (resting on `support`, 0 = the support surface) meets any object but `ignore`.
  bool collides(const Footprint& f, int support, int ignore) const {
    for (std::size_t j = 0; j < footprints_.size(); ++j) {
      if (static_cast<int>(j) == ignore || static_cast<int>(j) + 1 == support) continue;
      const Footprint& g = footprints_[j];
      if (f.zhi < g.zlo + 0.002 || g.zhi < f.zlo + 0.002) continue;
      if (overlap_2d(f, g, 0.004)) return true;
    }
    return false;
  }

  void try_bump(int newest) {
    std::vector<int> options;
    for (int j = 0; j < newest; ++j) {
      const Placement& p = placements_[static_cast<std::size_t>(j)];
      if (scene_.objects[static_cast<std::size_t>(j)].support == 0 && p.dependants == 0 && !p.bumped)
        options.push_back(j);
    }
    if (options.empty()) return;
    const int j = options[static_cast<std::size_t>(rng_.integer(0, static_cast<int>(options.size()) - 1))];
    const int k = newest + 2;
    for (int a = 0; a < 10; ++a) {
      Bump b;
      b.frame = k;
      b.object = j;
      const double ang = rng_.uniform(0, 2 * kPi), len = rng_.uniform(0.02, 0.06);
      b.shift = Vector3d(len * std::cos(ang), len * std::sin(ang), 0.0);
      b.yaw = rng_.uniform(-0.12, 0.12);
      scene_.bumps.push_back(b);
      const Pose pose = object_pose(scene_, j, k);
      const Footprint f = footprint(scene_.objects[static_cast<std::size_t>(j)], pose,
                                    placements_[static_cast<std::size_t>(j)].yaw + b.yaw);
      const bool ok = inside_region(f, region_) && !collides(f, 0, j) &&
                      detail::visibility(scene_, k, static_cast<std::uint16_t>(j + 2), 3).visible >= 4;
      if (ok) {
        footprints_[static_cast<std::size_t>(j)] = f;
        placements_[static_cast<std::size_t>(j)].bumped = true;
        placements_[static_cast<std::size_t>(j)].yaw += b.yaw;
        return;
      }
      scene_.bumps.pop_back();
    }
  }

  Rng& rng_;
  SceneSpec& scene_;
  const SupportRegion& region_;
  const SynthConfig& config_;
  std::vector<Footprint> footprints_;
  std::vector<Placement> placements_;
};

// ------------------------------------------------------------------ backgrounds

CameraIntrinsics intrinsics(Rng& rng, int width, int height) {
  CameraIntrinsics c;
  const double s = width / 640.0;
  c.fx = 580.0 * s * (1.0 + 0.012 * rng.normal());
  c.fy = c.fx * (1.0 + 0.003 * rng.normal());
  c.cx = (width - 1) / 2.0 + rng.uniform(-4.0, 4.0) * s;
  c.cy = (height - 1) / 2.0 + rng.uniform(-4.0, 4.0) * s;
  c.depth_scale = 0.001;
  return c;
}

Material wall_material(Rng& rng) {
  const double v = rng.uniform(0.6, 0.95), s = rng.uniform(0.0, 0.25), h = rng.uniform(0, 360);
  const Rgb c = hsv(h, s, v);
  return material(rng, c, scale_rgb(c, 0.93), Pattern::kPlain, 0.3);
}

Material floor_material(Rng& rng) {
  const double r = rng.uniform();
  if (r < 0.4) {
    const double v = rng.uniform(0.4, 0.8), s = rng.uniform(0.3, 0.6), h = rng.uniform(20, 40);
    const Rgb w = hsv(h, s, v);
    return material(rng, w, scale_rgb(w, 0.75), Pattern::kWood, rng.uniform(0.02, 0.05));
  }
  if (r < 0.7) {
    const Rgb c = object_colour(rng);
    return material(rng, scale_rgb(c, 0.8), scale_rgb(c, 0.6), Pattern::kCarpet, 0.02);
  }
  const double v = rng.uniform(0.55, 0.9), s = rng.uniform(0, 0.2), h = rng.uniform(0, 360);
  const Rgb t = hsv(h, s, v);
  return material(rng, t, scale_rgb(t, 0.85), Pattern::kChecker, rng.uniform(0.25, 0.5));
}

Material ground_material(Rng& rng) {
  const double r = rng.uniform();
  if (r < 0.45) {
    const double v = rng.uniform(0.3, 0.6), s = rng.uniform(0.4, 0.7), h = rng.uniform(75, 120);
    const Rgb g = hsv(h, s, v);
    const double scale = rng.uniform(0.03, 0.08);
    const Rgb g2 = hsv(rng.uniform(50, 80), 0.5, 0.45);
    return material(rng, g, g2, Pattern::kGrass, scale);
  }
  if (r < 0.8) {
    const double v = rng.uniform(0.3, 0.55), sat = rng.uniform(0.3, 0.55), h = rng.uniform(20, 35);
    const Rgb s = hsv(h, sat, v);
    return material(rng, s, scale_rgb(s, 0.7), Pattern::kMottled, rng.uniform(0.05, 0.15));
  }
  const double v = rng.uniform(0.45, 0.7), s = rng.uniform(0.05, 0.2), h = rng.uniform(20, 40);
  const Rgb g = hsv(h, s, v);
  return material(rng, g, scale_rgb(g, 0.6), Pattern::kCarpet, 0.015);  // gravel
}

/// Patches on a plane (local frame x, y) around `centre` with no (or sparse) depth.
void add_plane_patches(Rng& rng, Primitive& p, const Vector2d& centre, const Vector2d& spread, int count, double rmin,
                       double rmax, double dlo, double dhi) {
  for (int i = 0; i < count; ++i) {
    const double cy = centre.y() + rng.uniform(-1, 1) * spread.y(), cx = centre.x() + rng.uniform(-1, 1) * spread.x();
    const Vector3d c(cx, cy, 0);
    const double r = rng.uniform(rmin, rmax);
    const double hy = r * rng.uniform(0.6, 1.4), hx = r * rng.uniform(0.6, 1.4);
    const Vector3d half(hx, hy, 0.05);
    const Material m = no_depth_material(rng, p.material, dlo, dhi);
    p.patches.push_back(patch(c, half, rng.chance(0.6), m));
  }
}

struct Kinds {
  std::vector<std::string> names{"box",       "cylinder", "sphere", "stone", "fruit",
                                 "vegetable", "board",    "handle", "tool",  "small"};
  std::vector<double> weights;
};

Kinds kinds_for(SceneType t) {
  Kinds k;
  switch (t) {
    case SceneType::kTable:
      k.weights = {0.24, 0.17, 0.07, 0.07, 0.07, 0.04, 0.08, 0.04, 0.05, 0.07};
      break;
    case SceneType::kFloor:
      k.weights = {0.23, 0.12, 0.11, 0.09, 0.04, 0.03, 0.13, 0.08, 0.08, 0.06};
      break;
    case SceneType::kOutdoor:
      k.weights = {0.10, 0.06, 0.06, 0.24, 0.06, 0.07, 0.12, 0.08, 0.09, 0.06};
      break;
  }
  return k;
}

Light random_light(Rng& rng, bool outdoor) {
  Light l;
  const double el = rng.uniform(40, 75) * kDeg, az = rng.uniform(0, 2 * kPi);
  l.direction = Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  l.ambient = outdoor ? rng.uniform(0.45, 0.6) : rng.uniform(0.35, 0.5);
  l.diffuse = outdoor ? rng.uniform(0.55, 0.75) : rng.uniform(0.45, 0.65);
  return l;
}

}  // namespace

SceneSpec make_scene(const SynthConfig& config, const SequencePlan& plan) {
  Rng rng(detail::hash_of(config.seed, static_cast<std::uint64_t>(plan.index), detail::kStreamLayout));
  SceneSpec s;
  s.type = plan.type;
  s.camera.width = config.width;
  s.camera.height = config.height;
  s.camera.intrinsics = intrinsics(rng, config.width, config.height);
  s.camera.projector = Vector3d(config.sensor.baseline, 0.0, 0.0);
  s.light = random_light(rng, plan.type == SceneType::kOutdoor);
  SupportRegion region;
  double max_length = 1.4;
  const double roll = rng.normal() * 1.5 * kDeg;

  if (plan.type == SceneType::kTable) {
    const double width = rng.uniform(1.2, 2.2), depth = rng.uniform(0.7, 1.1), height = rng.uniform(0.70, 0.78);
    const double near = rng.uniform(0.3, 1.4), eye_h = height + rng.uniform(0.35, 1.0);
    const double gap = rng.chance(0.3) ? 0.0 : rng.uniform(0.05, 0.7);
    const double wall_y = near + depth + gap;
    // Support first (background[0]), floor, wall (background[2]), then the legs.
    Material top;
    if (rng.chance(0.5)) {
      const double v = rng.uniform(0.35, 0.85), sat = rng.uniform(0.3, 0.65), h = rng.uniform(20, 40);
      const Rgb w = hsv(h, sat, v);
      top = material(rng, w, scale_rgb(w, 0.75), Pattern::kWood, rng.uniform(0.01, 0.03));
    } else {
      const double v = rng.uniform(0.3, 0.95), sat = rng.uniform(0.0, 0.3), h = rng.uniform(0, 360);
      const Rgb c = hsv(h, sat, v);
      top = material(rng, c, scale_rgb(c, 0.9), Pattern::kPlain, 0.1);
    }
    const double thick = 0.025;
    Primitive table = box(Vector3d(0, near + depth / 2, height - thick / 2), Vector3d(width / 2, depth / 2, thick / 2),
                          Matrix3d::Identity(), top);
    if (rng.chance(0.55))  // a dark mat, a glass plate, a glossy magazine
      add_plane_patches(rng, table, Vector2d(0, 0), Vector2d(width * 0.35, depth * 0.35), rng.integer(1, 2), 0.06, 0.22,
                        0.6, 1.0);
    for (Patch& p : table.patches) p.centre.z() = thick / 2;
    s.background.push_back(table);
    s.background.push_back(plane(Vector3d::Zero(), Vector3d::UnitZ(), Vector3d::UnitX(), floor_material(rng)));
    Primitive wall = plane(Vector3d(0, wall_y, 0), -Vector3d::UnitY(), Vector3d::UnitX(), wall_material(rng));
    if (rng.chance(0.5)) {  // a poster: colour only
      const Rgb c = object_colour(rng);
      const Material m = material(rng, c, scale_rgb(c, 0.5), Pattern::kStripes, rng.uniform(0.03, 0.1));
      const double hy = rng.uniform(0.25, 0.45), hx = rng.uniform(0.2, 0.4);
      const double py = rng.uniform(1.0, 1.6), px = rng.uniform(-1, 1);
      wall.patches.push_back(patch(Vector3d(px, py, 0), Vector3d(hx, hy, 0.05), false, m));
    }
    if (rng.chance(0.4))  // a window, a black frame, a dark stain: no depth
      add_plane_patches(rng, wall, Vector2d(0, height + 0.4), Vector2d(width * 0.5, 0.35), rng.integer(1, 2), 0.12,
                        0.35, 0.85, 1.0);
    s.background.push_back(wall);
    const Material leg = material(rng, scale_rgb(top.colour, 0.7), top.colour2, Pattern::kPlain, 0.1);
    for (int sx : {-1, 1})
      for (int sy : {-1, 1})
        s.background.push_back(
            box(Vector3d(sx * (width / 2 - 0.05), near + depth / 2 + sy * (depth / 2 - 0.05), (height - thick) / 2),
                Vector3d(0.025, 0.025, (height - thick) / 2), Matrix3d::Identity(), leg));
    s.support_height = height;
    region.xmin = -width / 2 + 0.01;
    region.xmax = width / 2 - 0.01;
    region.ymin = near + 0.01;
    region.ymax = near + depth - 0.01;
    max_length = width * 0.8;
    const Vector3d eye(rng.uniform(-0.15, 0.15), 0, eye_h);
    const double ty = near + depth * rng.uniform(0.3, 0.7), tx = rng.uniform(-0.2, 0.2) * width / 2;
    const Vector3d target(tx, ty, height);
    s.camera.pose = look_at(eye, target, roll);
  } else if (plan.type == SceneType::kFloor) {
    const double eye_h = rng.uniform(0.9, 1.7), dist = rng.uniform(1.3, 2.4);
    Primitive floor = plane(Vector3d::Zero(), Vector3d::UnitZ(), Vector3d::UnitX(), floor_material(rng));
    const int rugs = rng.integer(0, 2);
    add_plane_patches(rng, floor, Vector2d(0, dist), Vector2d(1.0, 0.8), rugs, 0.15, 0.45, 0.7, 1.0);
    if (rng.chance(0.3))  // glossy tiles: depth only now and then
      add_plane_patches(rng, floor, Vector2d(0, dist), Vector2d(1.0, 0.8), 1, 0.2, 0.5, 0.4, 0.6);
    s.background.push_back(floor);
    if (rng.chance(0.75)) {
      const double wall_y = dist + rng.uniform(0.8, 2.5);
      region.ymax = wall_y - 0.01;
      Primitive wall = plane(Vector3d(0, wall_y, 0), -Vector3d::UnitY(), Vector3d::UnitX(), wall_material(rng));
      if (rng.chance(0.4)) add_plane_patches(rng, wall, Vector2d(0, 0.8), Vector2d(1.2, 0.5), 1, 0.15, 0.4, 0.85, 1.0);
      s.background.push_back(wall);
    }
    if (rng.chance(0.3)) {  // a side wall
      const double side = rng.chance(0.5) ? 1.0 : -1.0, x = rng.uniform(1.1, 2.0);
      s.background.push_back(
          plane(Vector3d(side * x, 0, 0), Vector3d(-side, 0, 0), Vector3d::UnitY(), wall_material(rng)));
      (side > 0 ? region.xmax : region.xmin) = side * (x - 0.01);
    }
    s.support_height = 0.0;
    const Vector3d eye(0, 0, eye_h);
    const Vector3d target(rng.uniform(-0.25, 0.25), dist, 0);
    s.camera.pose = look_at(eye, target, roll);
  } else {
    const double eye_h = rng.uniform(0.8, 1.6), dist = rng.uniform(1.4, 2.6);
    Primitive ground = plane(Vector3d::Zero(), Vector3d::UnitZ(), Vector3d::UnitX(), ground_material(rng));
    add_plane_patches(rng, ground, Vector2d(0, dist), Vector2d(1.2, 1.0), rng.integer(0, 2), 0.1, 0.4, 0.9, 1.0);
    add_plane_patches(rng, ground, Vector2d(0, dist), Vector2d(1.5, 1.2), rng.integer(0, 3), 0.2, 0.6, 0.3, 0.6);
    s.background.push_back(ground);
    s.extra_dropout = rng.uniform(0.005, 0.03);
    const double v = rng.uniform(0.8, 0.97), sat = rng.uniform(0.1, 0.35), h = rng.uniform(195, 215);
    s.sky = hsv(h, sat, v);
    s.support_height = 0.0;
    const Vector3d eye(0, 0, eye_h);
    const Vector3d target(rng.uniform(-0.25, 0.25), dist, 0);
    s.camera.pose = look_at(eye, target, roll);
  }

  const Kinds kinds = kinds_for(plan.type);
  Planner planner(rng, s, region, config);
  planner.place_all(plan.objects, kinds.names, kinds.weights, max_length);
  return s;
}

}  // namespace gtbuild::synth

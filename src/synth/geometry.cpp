#include "geometry.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "random.hpp"

namespace gtbuild::synth {

const char* scene_group(SceneType type) {
  switch (type) {
    case SceneType::kTable:
      return "indoor-table";
    case SceneType::kFloor:
      return "floor";
    case SceneType::kOutdoor:
      return "outdoor";
  }
  return "unknown";
}

Pose object_pose(const SceneSpec& scene, int index, int k) {
  if (index < 0 || index >= static_cast<int>(scene.objects.size()))
    throw std::invalid_argument("object_pose: no object " + std::to_string(index));
  Pose pose = scene.objects[static_cast<std::size_t>(index)].pose;
  for (const Bump& b : scene.bumps) {
    if (b.object != index || b.frame > k) continue;
    const Eigen::Matrix3d yaw = Eigen::AngleAxisd(b.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    pose.rotation = yaw * pose.rotation;
    pose.translation += b.shift;
  }
  return pose;
}

namespace detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double wave_amplitude_sum(const Primitive& p) {
  double s = 0.0;
  for (const BlobWave& w : p.waves) s += std::fabs(w.amplitude);
  return s;
}

// Interval of t where the ray meets a sphere (centre c, radius r); false if never.
bool sphere_interval(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& c, double r, double* t0,
                     double* t1) {
  const Eigen::Vector3d oc = o - c;
  const double a = d.squaredNorm();
  const double b = oc.dot(d);
  const double cc = oc.squaredNorm() - r * r;
  const double disc = b * b - a * cc;
  if (disc < 0.0) return false;
  const double s = std::sqrt(disc);
  *t0 = (-b - s) / a;
  *t1 = (-b + s) / a;
  return true;
}

bool hit_plane(const Primitive& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tmin, double tmax,
               double* t, Eigen::Vector3d* n) {
  if (std::fabs(d.z()) < 1e-12) return false;
  const double tt = -o.z() / d.z();
  if (!(tt > tmin && tt < tmax)) return false;
  if (p.size.x() > 0.0 || p.size.y() > 0.0) {
    const Eigen::Vector3d q = o + tt * d;
    if ((p.size.x() > 0.0 && std::fabs(q.x()) > p.size.x()) || (p.size.y() > 0.0 && std::fabs(q.y()) > p.size.y()))
      return false;
  }
  *t = tt;
  *n = Eigen::Vector3d::UnitZ();
  return true;
}

bool hit_box(const Eigen::Vector3d& h, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tmin, double tmax,
             double* t, Eigen::Vector3d* n) {
  double tnear = -kInf, tfar = kInf;
  int axis_near = 0, axis_far = 0;
  for (int i = 0; i < 3; ++i) {
    if (std::fabs(d[i]) < 1e-15) {
      if (std::fabs(o[i]) > h[i]) return false;
      continue;
    }
    double a = (-h[i] - o[i]) / d[i], b = (h[i] - o[i]) / d[i];
    if (a > b) std::swap(a, b);
    if (a > tnear) {
      tnear = a;
      axis_near = i;
    }
    if (b < tfar) {
      tfar = b;
      axis_far = i;
    }
    if (tnear > tfar) return false;
  }
  int axis;
  if (tnear > tmin) {
    *t = tnear;
    axis = axis_near;
  } else if (tfar > tmin) {
    *t = tfar;
    axis = axis_far;
  } else {
    return false;
  }
  if (!(*t < tmax)) return false;
  *n = Eigen::Vector3d::Zero();
  const Eigen::Vector3d q = o + *t * d;
  (*n)[axis] = q[axis] > 0.0 ? 1.0 : -1.0;
  return true;
}

bool hit_cylinder(const Primitive& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tmin, double tmax,
                  double* t, Eigen::Vector3d* n) {
  const double r = p.size.x(), hh = p.size.z();
  double best = tmax;
  bool found = false;
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a > 1e-18) {
    const double b = o.x() * d.x() + o.y() * d.y();
    const double c = o.x() * o.x() + o.y() * o.y() - r * r;
    const double disc = b * b - a * c;
    if (disc >= 0.0) {
      const double s = std::sqrt(disc);
      for (double tt : {(-b - s) / a, (-b + s) / a}) {
        if (tt > tmin && tt < best) {
          const double z = o.z() + tt * d.z();
          if (std::fabs(z) <= hh) {
            best = tt;
            found = true;
            const Eigen::Vector3d q = o + tt * d;
            *n = Eigen::Vector3d(q.x(), q.y(), 0.0) / r;
            break;
          }
        }
      }
    }
  }
  if (std::fabs(d.z()) > 1e-15) {
    for (double zc : {-hh, hh}) {
      const double tt = (zc - o.z()) / d.z();
      if (tt > tmin && tt < best) {
        const double x = o.x() + tt * d.x(), y = o.y() + tt * d.y();
        if (x * x + y * y <= r * r) {
          best = tt;
          found = true;
          *n = Eigen::Vector3d(0.0, 0.0, zc > 0.0 ? 1.0 : -1.0);
        }
      }
    }
  }
  if (found) *t = best;
  return found;
}

bool hit_sphere(double r, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tmin, double tmax, double* t,
                Eigen::Vector3d* n) {
  double t0, t1;
  if (!sphere_interval(o, d, Eigen::Vector3d::Zero(), r, &t0, &t1)) return false;
  double tt = t0 > tmin ? t0 : t1;
  if (!(tt > tmin && tt < tmax)) return false;
  *t = tt;
  *n = (o + tt * d) / r;
  return true;
}

// Implicit blob in units of the semi-axes: f(q) = |q| - (1 + delta(q / |q|)).
double blob_f(const Primitive& p, const Eigen::Vector3d& q) {
  const double r = q.norm();
  if (r < 1e-12) return -1.0;
  return r - blob_factor(p, q / r);
}

bool hit_blob(const Placed& pl, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tmin, double tmax, double* t,
              Eigen::Vector3d* n_local) {
  const Primitive& p = *pl.prim;
  const Eigen::Vector3d oq = o.cwiseQuotient(p.size), dq = d.cwiseQuotient(p.size);
  double t0, t1;
  if (!sphere_interval(oq, dq, Eigen::Vector3d::Zero(), pl.blob_bound, &t0, &t1)) return false;
  const double tend = std::min(t1, tmax);
  double tt = std::max(t0, tmin);
  const double speed = pl.blob_lipschitz * dq.norm();
  for (int it = 0; it < 200 && tt < tend; ++it) {
    const double f = blob_f(p, oq + tt * dq);
    if (f < 2e-6) {
      if (!(tt > tmin)) return false;  // the ray starts inside (a shadow ray leaving the surface)
      *t = tt;
      // Analytic gradient: grad_q f = n - (I - n n^T) g / |q|, g = sum a cos(w.n + phase) w.
      const Eigen::Vector3d q = oq + tt * dq;
      const double r = q.norm();
      const Eigen::Vector3d nn = q / r;
      Eigen::Vector3d g = Eigen::Vector3d::Zero();
      for (const BlobWave& w : p.waves) g += w.amplitude * std::cos(w.frequency.dot(nn) + w.phase) * w.frequency;
      const Eigen::Vector3d grad_q = nn - (g - nn * nn.dot(g)) / r;
      *n_local = grad_q.cwiseQuotient(p.size).normalized();
      return true;
    }
    tt += std::max(f / speed, 1e-7);
  }
  return false;
}

}  // namespace

double blob_factor(const Primitive& p, const Eigen::Vector3d& n) {
  double f = 1.0;
  for (const BlobWave& w : p.waves) f += w.amplitude * std::sin(w.frequency.dot(n) + w.phase);
  return f;
}

Placed place(const Primitive& prim, const Pose& parent, std::uint16_t label) {
  Placed pl;
  pl.prim = &prim;
  const Pose world = parent * prim.pose;
  pl.rotation = world.rotation;
  pl.translation = world.translation;
  pl.label = label;
  pl.centre = world.translation;
  const Eigen::Vector3d& s = prim.size;
  switch (prim.shape) {
    case Shape::kPlane:
      pl.bounded = s.x() > 0.0 && s.y() > 0.0;
      pl.radius = pl.bounded ? std::hypot(s.x(), s.y()) : kInf;
      break;
    case Shape::kBox:
      pl.radius = s.norm();
      break;
    case Shape::kCylinder:
      pl.radius = std::hypot(s.x(), s.z());
      break;
    case Shape::kSphere:
      pl.radius = s.x();
      break;
    case Shape::kBlob: {
      const double amp = wave_amplitude_sum(prim);
      if (amp >= 0.6) throw std::invalid_argument("blob waves too strong (sum of amplitudes must be < 0.6)");
      double wa = 0.0;
      for (const BlobWave& w : prim.waves) wa += std::fabs(w.amplitude) * w.frequency.norm();
      pl.blob_bound = 1.0 + amp;
      pl.blob_lipschitz = 1.0 + wa / (1.0 - amp);
      pl.radius = s.maxCoeff() * pl.blob_bound;
      break;
    }
  }
  return pl;
}

bool may_hit(const Placed& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tmin, double tmax) {
  if (!p.bounded) return true;
  double t0, t1;
  if (!sphere_interval(o, d, p.centre, p.radius, &t0, &t1)) return false;
  return t1 > tmin && t0 < tmax;
}

bool intersect(const Placed& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tmin, double tmax,
               Hit* hit) {
  if (!may_hit(p, o, d, tmin, tmax)) return false;
  const Eigen::Vector3d ol = p.rotation.transpose() * (o - p.translation);
  const Eigen::Vector3d dl = p.rotation.transpose() * d;
  double t = 0.0;
  Eigen::Vector3d nl;
  bool ok = false;
  switch (p.prim->shape) {
    case Shape::kPlane:
      ok = hit_plane(*p.prim, ol, dl, tmin, tmax, &t, &nl);
      break;
    case Shape::kBox:
      ok = hit_box(p.prim->size, ol, dl, tmin, tmax, &t, &nl);
      break;
    case Shape::kCylinder:
      ok = hit_cylinder(*p.prim, ol, dl, tmin, tmax, &t, &nl);
      break;
    case Shape::kSphere:
      ok = hit_sphere(p.prim->size.x(), ol, dl, tmin, tmax, &t, &nl);
      break;
    case Shape::kBlob:
      ok = hit_blob(p, ol, dl, tmin, tmax, &t, &nl);
      break;
  }
  if (!ok) return false;
  if (hit) {
    hit->t = t;
    hit->local = ol + t * dl;
    hit->normal = p.rotation * nl;
  }
  return true;
}

double support(const Primitive& prim, const Pose& parent, const Eigen::Vector3d& n) {
  const Pose world = parent * prim.pose;
  const Eigen::Vector3d nl = world.rotation.transpose() * n;
  const Eigen::Vector3d& s = prim.size;
  double e = 0.0;
  switch (prim.shape) {
    case Shape::kPlane:
      if (!(s.x() > 0.0 && s.y() > 0.0)) return kInf;
      e = std::fabs(nl.x()) * s.x() + std::fabs(nl.y()) * s.y();
      break;
    case Shape::kBox:
      e = s.cwiseProduct(nl.cwiseAbs()).sum();
      break;
    case Shape::kCylinder:
      e = s.z() * std::fabs(nl.z()) + s.x() * std::hypot(nl.x(), nl.y());
      break;
    case Shape::kSphere:
      e = s.x();
      break;
    case Shape::kBlob: {
      // Sampled over directions: the blob is smooth, so a fine grid is within a fraction of a mm.
      constexpr int kLat = 24, kLon = 48;
      e = -kInf;
      for (int i = 0; i <= kLat; ++i) {
        const double th = detail::kPi * i / kLat;
        for (int j = 0; j < kLon; ++j) {
          const double ph = 2.0 * detail::kPi * j / kLon;
          const Eigen::Vector3d m(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
          e = std::max(e, blob_point(prim, m).dot(nl));
        }
      }
      break;
    }
  }
  return world.translation.dot(n) + e;
}

const Material& material_at(const Primitive& prim, const Eigen::Vector3d& local) {
  for (const Patch& p : prim.patches) {
    const Eigen::Vector3d q = (local - p.centre).cwiseQuotient(p.half_size);
    if (p.round ? q.squaredNorm() <= 1.0 : q.cwiseAbs().maxCoeff() <= 1.0) return p.material;
  }
  return prim.material;
}

std::vector<Placed> place_frame(const SceneSpec& scene, int k) {
  if (k < 1 || k > scene.frames())
    throw std::invalid_argument("frame " + std::to_string(k) + " outside 1.." + std::to_string(scene.frames()));
  std::vector<Placed> prims;
  const Pose identity;
  for (const Primitive& p : scene.background) prims.push_back(place(p, identity, kLabelBackground));
  for (int i = 0; i + 2 <= k; ++i) {
    const Pose pose = object_pose(scene, i, k);
    for (const Primitive& p : scene.objects[static_cast<std::size_t>(i)].parts)
      prims.push_back(place(p, pose, static_cast<std::uint16_t>(i + 2)));
  }
  set_screen_rectangles(prims, scene.camera);
  return prims;
}

void set_screen_rectangles(std::vector<Placed>& prims, const CameraSpec& c) {
  const Eigen::Matrix3d rt = c.pose.rotation.transpose();
  const CameraIntrinsics& in = c.intrinsics;
  for (Placed& p : prims) {
    p.u0 = 0;
    p.v0 = 0;
    p.u1 = c.width;
    p.v1 = c.height;
    if (!p.bounded) continue;
    const Eigen::Vector3d q = rt * (p.centre - c.pose.translation);
    const double r = p.radius;
    if (q.z() - r < 0.02) continue;  // reaches the camera plane: every pixel may see it
    // Tangent lines of the sphere seen from the origin, per image axis.
    const double den = q.z() * q.z() - r * r;
    auto range = [&](double x, double f, double centre_px, int size, int* lo, int* hi) {
      const double s = r * std::sqrt(std::max(0.0, x * x + q.z() * q.z() - r * r));
      const double a = (x * q.z() - s) / den, b = (x * q.z() + s) / den;
      *lo = std::max(0, static_cast<int>(std::floor(centre_px + f * a)) - 1);
      *hi = std::min(size, static_cast<int>(std::ceil(centre_px + f * b)) + 2);
      if (*hi < *lo) *hi = *lo;
    };
    range(q.x(), in.fx, in.cx, c.width, &p.u0, &p.u1);
    range(q.y(), in.fy, in.cy, c.height, &p.v0, &p.v1);
  }
}

}  // namespace detail
}  // namespace gtbuild::synth

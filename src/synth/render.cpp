// Noise-free rendering of a frame by ray casting: nearest surface per pixel,
// its label, normal and material, the projector's shadow and the shaded colour.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "geometry.hpp"
#include "random.hpp"

namespace gtbuild::synth {

using detail::Hit;
using detail::Placed;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kSurfaceOffset = 2e-5;  // [m] shadow rays leave the surface along its normal

/// The nearest hit of the camera ray through pixel (u, v); -1 when nothing is hit.
int nearest(const std::vector<Placed>& prims, const Eigen::Vector3d& o, const Eigen::Vector3d& d, int u, int v,
            Hit* best) {
  int idx = -1;
  double tmax = kInf;
  Hit h;
  for (std::size_t i = 0; i < prims.size(); ++i) {
    const Placed& p = prims[i];
    if (u < p.u0 || u >= p.u1 || v < p.v0 || v >= p.v1) continue;
    if (detail::intersect(p, o, d, 1e-6, tmax, &h)) {
      tmax = h.t;
      *best = h;
      idx = static_cast<int>(i);
    }
  }
  return idx;
}

/// Culling of shadow rays, like a shadow map: the bounded primitives' bounding spheres
/// are binned by where they lie in a 2D view of the light source (the projector's image
/// plane, or the plane across a directional light); a shadow ray from a point can only
/// meet the primitives of the point's cell.
class ShadowGrid {
 public:
  static constexpr int kCells = 48;

  /// rects[i] = {x0, x1, y0, y1} of primitive i in the 2D view; `always` = straddles the view.
  void build(const std::vector<std::array<double, 4>>& rects, const std::vector<bool>& always) {
    x0_ = y0_ = 1e300;
    double x1 = -1e300, y1 = -1e300;
    for (std::size_t i = 0; i < rects.size(); ++i) {
      if (always[i]) continue;
      x0_ = std::min(x0_, rects[i][0]);
      x1 = std::max(x1, rects[i][1]);
      y0_ = std::min(y0_, rects[i][2]);
      y1 = std::max(y1, rects[i][3]);
    }
    const bool any = x1 >= x0_ && y1 >= y0_;
    sx_ = any ? kCells / std::max(x1 - x0_, 1e-9) : 0.0;
    sy_ = any ? kCells / std::max(y1 - y0_, 1e-9) : 0.0;
    std::vector<std::vector<int>> cells(kCells * kCells);
    for (std::size_t i = 0; i < rects.size(); ++i) {
      if (always[i]) {
        always_.push_back(static_cast<int>(i));
        continue;
      }
      const int a = cell(rects[i][0], x0_, sx_), b = cell(rects[i][1], x0_, sx_);
      const int c = cell(rects[i][2], y0_, sy_), d = cell(rects[i][3], y0_, sy_);
      for (int y = c; y <= d; ++y)
        for (int x = a; x <= b; ++x) cells[static_cast<std::size_t>(y) * kCells + x].push_back(static_cast<int>(i));
    }
    offsets_.assign(1, 0);
    for (const auto& c : cells) {
      items_.insert(items_.end(), c.begin(), c.end());
      offsets_.push_back(static_cast<int>(items_.size()));
    }
    any_ = any;
  }

  /// Call f(i) for every primitive whose rectangle may contain (x, y); stop when f returns true.
  template <class F>
  bool any_of(double x, double y, F&& f) const {
    for (int i : always_)
      if (f(i)) return true;
    if (!any_) return false;
    const double fx = (x - x0_) * sx_, fy = (y - y0_) * sy_;
    if (!(fx >= 0.0 && fy >= 0.0 && fx < kCells && fy < kCells)) return false;
    const std::size_t c = static_cast<std::size_t>(static_cast<int>(fy)) * kCells + static_cast<int>(fx);
    for (int k = offsets_[c]; k < offsets_[c + 1]; ++k)
      if (f(items_[static_cast<std::size_t>(k)])) return true;
    return false;
  }

 private:
  static int cell(double v, double v0, double s) {
    return std::clamp(static_cast<int>(std::floor((v - v0) * s)), 0, kCells - 1);
  }
  double x0_ = 0, y0_ = 0, sx_ = 0, sy_ = 0;
  bool any_ = false;
  std::vector<int> always_, offsets_, items_;
};

/// Tangent interval of a sphere (centre coordinate x, depth z, radius r) seen from the origin, in x/z.
std::array<double, 2> tangent_range(double x, double z, double r) {
  const double den = z * z - r * r;
  const double s = r * std::sqrt(std::max(0.0, x * x + z * z - r * r));
  return {(x * z - s) / den - 1e-9, (x * z + s) / den + 1e-9};
}

/// The projector's view: pinhole at `origin` with the camera's orientation.
ShadowGrid projector_grid(const std::vector<const Placed*>& occ, const Eigen::Matrix3d& rt,
                          const Eigen::Vector3d& origin) {
  std::vector<std::array<double, 4>> rects(occ.size());
  std::vector<bool> always(occ.size(), false);
  for (std::size_t i = 0; i < occ.size(); ++i) {
    const Eigen::Vector3d q = rt * (occ[i]->centre - origin);
    const double r = occ[i]->radius;
    if (q.z() - r < 0.02) {
      always[i] = true;
      continue;
    }
    const auto rx = tangent_range(q.x(), q.z(), r), ry = tangent_range(q.y(), q.z(), r);
    rects[i] = {rx[0], rx[1], ry[0], ry[1]};
  }
  ShadowGrid g;
  g.build(rects, always);
  return g;
}

/// Across a directional light: coordinates along e1, e2 (both perpendicular to it).
ShadowGrid light_grid(const std::vector<const Placed*>& occ, const Eigen::Vector3d& e1, const Eigen::Vector3d& e2) {
  std::vector<std::array<double, 4>> rects(occ.size());
  std::vector<bool> always(occ.size(), false);
  for (std::size_t i = 0; i < occ.size(); ++i) {
    const double a = occ[i]->centre.dot(e1), b = occ[i]->centre.dot(e2), r = occ[i]->radius * (1 + 1e-9);
    rects[i] = {a - r, a + r, b - r, b + r};
  }
  ShadowGrid g;
  g.build(rects, always);
  return g;
}

std::uint8_t to_byte(double x) { return static_cast<std::uint8_t>(detail::round_positive(std::clamp(x, 0.0, 255.0))); }

/// Everything needed to shade the pixels of one frame.
class FrameContext {
 public:
  FrameContext(const SceneSpec& scene, int k) : scene_(scene), prims_(detail::place_frame(scene, k)) {
    for (const Placed& p : prims_)
      if (p.bounded) occluders_.push_back(&p);
    const CameraSpec& cam = scene.camera;
    origin_ = cam.pose.translation;
    projector_ = cam.pose.apply(cam.projector);
    light_ = scene.light.direction.normalized();
    rt_ = cam.pose.rotation.transpose();
    pgrid_ = projector_grid(occluders_, rt_, projector_);
    e1_ = light_.unitOrthogonal();
    e2_ = light_.cross(e1_);
    lgrid_ = light_grid(occluders_, e1_, e2_);
  }

  const Eigen::Vector3d& origin() const { return origin_; }
  const Eigen::Vector3d& projector() const { return projector_; }
  const Eigen::Vector3d& light() const { return light_; }

  /// Shade pixel (u, v) into f (f must have been cleared to the empty state there).
  void shade(int u, int v, RenderedFrame& f) const {
    const CameraSpec& cam = scene_.camera;
    const Eigen::Vector3d d = detail::pixel_ray(cam, u, v);
    Hit hit;
    const int idx = nearest(prims_, origin_, d, u, v, &hit);
    if (idx < 0) return;
    const Placed& p = prims_[static_cast<std::size_t>(idx)];
    const Eigen::Vector3d x = origin_ + hit.t * d;
    Eigen::Vector3d n = hit.normal;
    if (n.dot(d) > 0.0) n = -n;
    const Material& m = detail::material_at(*p.prim, hit.local);
    const Eigen::Vector3d start = x + kSurfaceOffset * n;

    // Structured light needs the projector's pattern on the point.
    const Eigen::Vector3d to_projector = projector_ - start;
    bool shadow = n.dot(to_projector) <= 0.0;
    if (!shadow) {
      const Eigen::Vector3d q = rt_ * (start - projector_);
      if (q.z() > 0.0) {
        shadow = pgrid_.any_of(q.x() / q.z(), q.y() / q.z(), [&](int i) {
          return detail::intersect(*occluders_[static_cast<std::size_t>(i)], start, to_projector, 1e-9, 1.0, nullptr);
        });
      } else {  // behind the projector's image plane: test everything
        for (const Placed* o : occluders_)
          shadow = shadow || detail::intersect(*o, start, to_projector, 1e-9, 1.0, nullptr);
      }
    }
    const bool lit = n.dot(light_) > 0.0 && !lgrid_.any_of(start.dot(e1_), start.dot(e2_), [&](int i) {
      return detail::intersect(*occluders_[static_cast<std::size_t>(i)], start, light_, 1e-9, kInf, nullptr);
    });

    f.depth(u, v) = static_cast<float>(hit.t);  // d has camera z = 1: t is the depth
    f.labels(u, v) = p.label;
    f.incidence(u, v) = static_cast<float>(-n.dot(d) / d.norm());
    f.ir_dropout(u, v) = static_cast<float>(m.ir_dropout);
    f.shadow(u, v) = shadow ? 1 : 0;

    const Eigen::Vector3d base = detail::surface_colour(m, hit.local);
    const double diffuse = lit ? scene_.light.diffuse * n.dot(light_) : 0.0;
    double spec = 0.0;
    if (lit && m.specular > 0.0) {
      const Eigen::Vector3d half = (light_ - d.normalized()).normalized();
      spec = 255.0 * m.specular * std::pow(std::max(0.0, n.dot(half)), 40.0);
    }
    const Eigen::Vector3d c = base * (scene_.light.ambient + diffuse) + Eigen::Vector3d::Constant(spec);
    f.rgb(u, v) = Rgb{to_byte(c.x()), to_byte(c.y()), to_byte(c.z())};
  }

 private:
  const SceneSpec& scene_;
  std::vector<Placed> prims_;
  std::vector<const Placed*> occluders_;
  Eigen::Vector3d origin_, projector_, light_, e1_, e2_;
  Eigen::Matrix3d rt_;
  ShadowGrid pgrid_, lgrid_;
};

RenderedFrame empty_frame(const SceneSpec& scene) {
  const int w = scene.camera.width, h = scene.camera.height;
  RenderedFrame f;
  f.depth = DepthImage(w, h, 0.0f);
  f.labels = LabelImage(w, h, 0);
  f.rgb = RgbImage(w, h, scene.sky);
  f.incidence = Image<float>(w, h, 0.0f);
  f.ir_dropout = Image<float>(w, h, 0.0f);
  f.shadow = Mask(w, h, 0);
  return f;
}

void clear_pixel(RenderedFrame& f, int u, int v, Rgb sky) {
  f.depth(u, v) = 0.0f;
  f.labels(u, v) = 0;
  f.rgb(u, v) = sky;
  f.incidence(u, v) = 0.0f;
  f.ir_dropout(u, v) = 0.0f;
  f.shadow(u, v) = 0;
}

/// The primitives that differ between frame k - 1 and frame k: the new object and, for
/// each bump of frame k, the bumped object at its old and at its new pose.
std::vector<Placed> changed_primitives(const SceneSpec& scene, int k) {
  std::vector<Placed> out;
  auto add = [&](int object, int frame) {
    const Pose pose = object_pose(scene, object, frame);
    for (const Primitive& p : scene.objects[static_cast<std::size_t>(object)].parts)
      out.push_back(detail::place(p, pose, static_cast<std::uint16_t>(object + 2)));
  };
  add(k - 2, k);
  for (const Bump& b : scene.bumps) {
    if (b.frame != k) continue;
    add(b.object, k - 1);
    add(b.object, k);
  }
  detail::set_screen_rectangles(out, scene.camera);
  return out;
}

}  // namespace

RenderedFrame render_frame(const SceneSpec& scene, int k) {
  const FrameContext ctx(scene, k);
  RenderedFrame f = empty_frame(scene);
  const int w = scene.camera.width;
  tbb::parallel_for(tbb::blocked_range<int>(0, scene.camera.height, 8), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v)
      for (int u = 0; u < w; ++u) ctx.shade(u, v, f);
  });
  return f;
}

SequenceRenderer::SequenceRenderer(const SceneSpec& scene) : scene_(scene) {}

const RenderedFrame& SequenceRenderer::render(int k) {
  if (k < 1 || k > scene_.frames())
    throw std::invalid_argument("frame " + std::to_string(k) + " outside 1.." + std::to_string(scene_.frames()));
  if (k != k_ + 1 || k == 1) {
    frame_ = render_frame(scene_, k);
    k_ = k;
    return frame_;
  }
  // Frame k from frame k - 1: a pixel can only change if its camera ray or one of the
  // shadow rays from its old surface point may meet a changed primitive's bounding sphere.
  const FrameContext ctx(scene_, k);
  std::vector<Placed> changed = changed_primitives(scene_, k);
  constexpr double kMargin = 1e-3;  // [m] covers the shadow rays' offset from the surface
  for (Placed& p : changed) p.radius += kMargin;
  const CameraSpec& cam = scene_.camera;
  const int w = cam.width;
  tbb::parallel_for(tbb::blocked_range<int>(0, cam.height, 8), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      for (int u = 0; u < w; ++u) {
        const Eigen::Vector3d d = detail::pixel_ray(cam, u, v);
        const float z = frame_.depth(u, v);
        bool redo = false;
        for (const Placed& p : changed) {
          if (u >= p.u0 && u < p.u1 && v >= p.v0 && v < p.v1 && detail::may_hit(p, ctx.origin(), d, 1e-6, kInf)) {
            redo = true;
            break;
          }
          if (z > 0.0f) {
            const Eigen::Vector3d x = ctx.origin() + static_cast<double>(z) * d;
            if (detail::may_hit(p, x, ctx.projector() - x, 0.0, 1.0) || detail::may_hit(p, x, ctx.light(), 0.0, kInf)) {
              redo = true;
              break;
            }
          }
        }
        if (!redo) continue;
        clear_pixel(frame_, u, v, scene_.sky);
        ctx.shade(u, v, frame_);
      }
    }
  });
  k_ = k;
  return frame_;
}

Mask amodal_mask(const SceneSpec& scene, int k, std::uint16_t label) {
  if (label < 2 || label > k)
    throw std::invalid_argument("amodal_mask: label " + std::to_string(label) + " is no object of frame " +
                                std::to_string(k));
  std::vector<Placed> prims = detail::place_frame(scene, k);
  prims.erase(std::remove_if(prims.begin(), prims.end(), [&](const Placed& p) { return p.label > label; }),
              prims.end());
  int u0 = scene.camera.width, u1 = 0, v0 = scene.camera.height, v1 = 0;
  for (const Placed& p : prims) {
    if (p.label != label) continue;
    u0 = std::min(u0, p.u0), u1 = std::max(u1, p.u1);
    v0 = std::min(v0, p.v0), v1 = std::max(v1, p.v1);
  }
  Mask out(scene.camera.width, scene.camera.height, 0);
  if (u1 <= u0 || v1 <= v0) return out;
  const Eigen::Vector3d o = scene.camera.pose.translation;
  tbb::parallel_for(tbb::blocked_range<int>(v0, v1, 8), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v)
      for (int u = u0; u < u1; ++u) {
        Hit hit;
        const int idx = nearest(prims, o, detail::pixel_ray(scene.camera, u, v), u, v, &hit);
        if (idx >= 0 && prims[static_cast<std::size_t>(idx)].label == label) out(u, v) = 1;
      }
  });
  return out;
}

namespace detail {

Visibility visibility(const SceneSpec& scene, int k, std::uint16_t label, int step) {
  const std::vector<Placed> prims = place_frame(scene, k);
  int u0 = scene.camera.width, u1 = 0, v0 = scene.camera.height, v1 = 0;
  std::vector<const Placed*> own;
  for (const Placed& p : prims) {
    if (p.label != label) continue;
    own.push_back(&p);
    u0 = std::min(u0, p.u0);
    u1 = std::max(u1, p.u1);
    v0 = std::min(v0, p.v0);
    v1 = std::max(v1, p.v1);
  }
  Visibility vis;
  const Eigen::Vector3d o = scene.camera.pose.translation;
  for (int v = v0; v < v1; v += step) {
    for (int u = u0; u < u1; u += step) {
      const Eigen::Vector3d d = pixel_ray(scene.camera, u, v);
      bool projected = false;
      for (const Placed* p : own)
        if (intersect(*p, o, d, 1e-6, kInf, nullptr)) {
          projected = true;
          break;
        }
      if (!projected) continue;
      ++vis.projected;
      Hit hit;
      const int idx = nearest(prims, o, d, u, v, &hit);
      if (idx >= 0 && prims[static_cast<std::size_t>(idx)].label == label) ++vis.visible;
    }
  }
  return vis;
}

}  // namespace detail
}  // namespace gtbuild::synth

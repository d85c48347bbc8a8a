#include "gtbuild/core/normals.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace gtbuild {
namespace {

// Half-size of the direct fit of pixels on an edge (at most the window radius).
constexpr int kEdgeRadius = 2;
// Rows per band of the interior normals (each band has its own integral image).
constexpr int kBand = 32;
// A fit needs this many points, and points that are not (nearly) collinear:
// 4·λ1·λ2/(λ1+λ2)² ≥ kMinSpread, i.e. λ1 ≳ 1% of λ2.
constexpr int kMinFitPoints = 4;
constexpr double kMinSpread = 0.04;
// Rayleigh-quotient steps of the plane fit: at most this many; stop after one
// step on flat windows (λ0 ≤ kFlatVariation·trace) or when a step moves the
// normal by less than ~1e-5 rad (1 − cos).
constexpr int kMaxRayleighSteps = 5;
constexpr double kConverged = 5e-11;
constexpr double kFlatVariation = 0.01;

// First and second moments of a set of points: what a plane fit needs.
struct Moments {
  double x, y, z, xx, xy, xz, yy, yz, zz;

  static Moments zero() { return {0, 0, 0, 0, 0, 0, 0, 0, 0}; }

  void add(double px, double py, double pz) {
    x += px;
    y += py;
    z += pz;
    xx += px * px;
    xy += px * py;
    xz += px * pz;
    yy += py * py;
    yz += py * pz;
    zz += pz * pz;
  }
};

// Sum of points: the integral images of the interior normals.
struct Sum3 {
  double x, y, z;
};

struct PlaneFit {
  Eigen::Vector3d normal;  // unit, not yet oriented
  bool ok = false;
};

// Plane through n points with moments m: the eigenvector of the smallest
// eigenvalue λ0 of the covariance C, by Rayleigh-quotient iteration on the
// adjugate: adj(C − μI) ∝ (C − μI)⁻¹ has e0 as dominant eigenvector when μ is
// near λ0. The first step (μ = 0, adj(C) with eigenvalues λ1λ2 ≥ λ0λ2 ≥ λ0λ1)
// starts from adj(C)'s largest column; convergence is cubic afterwards, so a
// few steps are exact to rounding even on noisy, far-from-flat windows.
PlaneFit fit_plane(const Moments& m, double n) {
  PlaneFit f;
  if (n < kMinFitPoints) return f;
  const double k = 1.0 / n;
  const double mx = m.x * k, my = m.y * k, mz = m.z * k;
  const double a = m.xx * k - mx * mx, b = m.xy * k - mx * my, c = m.xz * k - mx * mz;
  const double d = m.yy * k - my * my, e = m.yz * k - my * mz, g = m.zz * k - mz * mz;
  const double trace = a + d + g;
  if (!(trace > 0.0)) return f;
  // adj(C); its diagonal sums to λ1λ2 + λ0(λ1 + λ2) (the collinearity test below).
  const double A00 = d * g - e * e, A11 = a * g - c * c, A22 = a * d - b * b;
  const double A01 = c * e - b * g, A02 = b * e - c * d, A12 = b * c - a * e;
  const double tr_adj = A00 + A11 + A22;
  // Start: the column of adj(C) with the largest diagonal entry (≈ λ1λ2·e0_j²).
  double v0, v1, v2;
  if (A00 >= A11 && A00 >= A22) {
    v0 = A00, v1 = A01, v2 = A02;
  } else if (A11 >= A22) {
    v0 = A01, v1 = A11, v2 = A12;
  } else {
    v0 = A02, v1 = A12, v2 = A22;
  }
  double len = std::sqrt(v0 * v0 + v1 * v1 + v2 * v2);
  if (!(len > 0.0)) return f;
  v0 /= len, v1 /= len, v2 /= len;
  auto rayleigh = [&](double x0, double x1, double x2) {
    return a * x0 * x0 + d * x1 * x1 + g * x2 * x2 + 2.0 * (b * x0 * x1 + c * x0 * x2 + e * x1 * x2);
  };
  double mu = rayleigh(v0, v1, v2);
  for (int it = 0; it < kMaxRayleighSteps; ++it) {
    const double am = a - mu, dm = d - mu, gm = g - mu;
    const double B00 = dm * gm - e * e, B01 = c * e - b * gm, B02 = b * e - c * dm;
    const double B11 = am * gm - c * c, B12 = b * c - am * e, B22 = am * dm - b * b;
    const double w0 = B00 * v0 + B01 * v1 + B02 * v2;
    const double w1 = B01 * v0 + B11 * v1 + B12 * v2;
    const double w2 = B02 * v0 + B12 * v1 + B22 * v2;
    len = std::sqrt(w0 * w0 + w1 * w1 + w2 * w2);
    if (!(len > 0.0)) break;  // μ is λ0 to rounding: v is already the eigenvector
    const double inv = 1.0 / len;
    const double cos_step = std::abs(w0 * v0 + w1 * v1 + w2 * v2) * inv;
    v0 = w0 * inv, v1 = w1 * inv, v2 = w2 * inv;
    mu = rayleigh(v0, v1, v2);
    // A flat window starts within ~λ0/λ1 of e0 and one cubic step leaves
    // (λ0/λ1)³: done. Otherwise step until v stops moving.
    if (mu <= kFlatVariation * trace || 1.0 - cos_step < kConverged) break;
  }
  const double l0 = std::max(0.0, mu);
  // Reject nearly collinear point sets: 4·λ1·λ2 < kMinSpread·(λ1 + λ2)².
  const double l12 = trace - l0;
  const double prod = tr_adj - l0 * l12;
  if (!(l12 > 0.0) || 4.0 * prod < kMinSpread * l12 * l12) return f;
  f.normal = Eigen::Vector3d(v0, v1, v2);
  f.ok = true;
  return f;
}

// Half-size + 1 of the largest square window around each pixel that holds no
// mark (invalid pixel or pixel with an unlinked 4-neighbour) and stays in the
// image: the chessboard distance to the nearest mark or to the outside,
// capped at radius + 1. Counted by successive 3x3 erosions of the mark-free
// mask (the outside is a mark).
Mask mark_distance(const Mask& mark, int radius) {
  const int w = mark.width(), h = mark.height();
  Mask dist(w, h, 0);
  if (mark.empty()) return dist;
  Mask free(w, h, 0), next(w, h, 0);
  for (std::size_t i = 0; i < mark.size(); ++i) free[i] = mark[i] ? 0 : 255;
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  for (int k = 0; k <= radius; ++k) {
    bool any = false;
    for (std::size_t i = 0; i < free.size(); ++i) {
      if (free[i]) {
        ++dist[i];
        any = true;
      }
    }
    if (!any || k == radius) break;
    const cv::Mat src(h, w, CV_8U, free.data());
    cv::Mat dst(h, w, CV_8U, next.data());
    cv::erode(src, dst, kernel, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    std::swap(free, next);
  }
  return dist;
}

Mask dilate_mask(const Mask& m, int radius) {
  Mask out(m.width(), m.height(), 0);
  if (m.empty()) return out;
  const cv::Mat src(m.height(), m.width(), CV_8U, const_cast<std::uint8_t*>(m.data()));
  cv::Mat dst(m.height(), m.width(), CV_8U, out.data());
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * radius + 1, 2 * radius + 1));
  cv::dilate(src, dst, kernel, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

}  // namespace

void validate(const NormalParams& p) {
  if (p.radius < 1 || p.radius > 50) throw std::invalid_argument("normal window radius must be in [1, 50] px");
  if (!(p.jump_sigmas > 0.0) || !std::isfinite(p.jump_sigmas))
    throw std::invalid_argument("depth jump threshold must be > 0 sigmas");
  if (p.curvature && (!(p.max_curvature_radius > 0.0) || !std::isfinite(p.max_curvature_radius)))
    throw std::invalid_argument("maximum curvature radius must be > 0 m");
}

Mask depth_links(const DepthImage& depth, const Mask& valid, double jump_sigmas, const NoiseModel& noise) {
  require_same_size(depth, valid, "depth_links");
  const int w = depth.width(), h = depth.height();
  Mask links(w, h, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      const float* z = depth.row(v);
      const float* below = v + 1 < h ? depth.row(v + 1) : nullptr;
      const std::uint8_t* ok = valid.row(v);
      const std::uint8_t* ok_below = v + 1 < h ? valid.row(v + 1) : nullptr;
      std::uint8_t* out = links.row(v);
      for (int u = 0; u < w; ++u) {
        if (!ok[u]) continue;
        std::uint8_t l = 0;
        if (u + 1 < w && ok[u + 1] && !noise.jump(z[u], z[u + 1], jump_sigmas)) l |= kLinkRight;
        if (below && ok_below[u] && !noise.jump(z[u], below[u], jump_sigmas)) l |= kLinkDown;
        out[u] = l;
      }
    }
  });
  return links;
}

SurfaceMaps estimate_surface(const DepthImage& depth, const CameraIntrinsics& camera, const Mask& valid,
                             const NormalParams& params, const Mask* where) {
  validate(params);
  require_same_size(depth, valid, "estimate_surface");
  if (where) require_same_size(depth, *where, "estimate_surface (region)");
  const int w = depth.width(), h = depth.height();
  SurfaceMaps s;
  s.points = Vec3Image(w, h, Eigen::Vector3f::Zero());
  s.normals = Vec3Image(w, h, Eigen::Vector3f::Zero());
  s.variation = Image<float>(w, h, kUnknownVariation);
  if (params.curvature) s.curvature_radius = Image<float>(w, h, -1.0f);
  s.edge = Mask(w, h, 0);
  s.links = depth_links(depth, valid, params.jump_sigmas, params.noise);
  if (w == 0 || h == 0) return s;
  const Mask& links = s.links;

  // Points, and the marks that bound the fit windows: invalid pixels and
  // pixels with a 4-neighbour they are not linked to (an edge).
  std::vector<float> ray_u(static_cast<std::size_t>(w)), ray_v(static_cast<std::size_t>(h));
  for (int u = 0; u < w; ++u) ray_u[static_cast<std::size_t>(u)] = static_cast<float>((u - camera.cx) / camera.fx);
  for (int v = 0; v < h; ++v) ray_v[static_cast<std::size_t>(v)] = static_cast<float>((v - camera.cy) / camera.fy);
  const bool distorted = !camera.distortion.none();  // then the rays are not separable
  Mask mark(w, h, 1);
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      const float* z = depth.row(v);
      const std::uint8_t* ok = valid.row(v);
      const std::uint8_t* l = links.row(v);
      const std::uint8_t* l_above = v > 0 ? links.row(v - 1) : nullptr;
      Eigen::Vector3f* pts = s.points.row(v);
      for (int u = 0; u < w; ++u) {
        if (!ok[u]) continue;
        pts[u] = distorted ? camera.unproject(u, v, z[u])
                           : Eigen::Vector3f(ray_u[static_cast<std::size_t>(u)] * z[u],
                                             ray_v[static_cast<std::size_t>(v)] * z[u], z[u]);
        const bool linked = (u + 1 >= w || (l[u] & kLinkRight)) && (u == 0 || (l[u - 1] & kLinkRight)) &&
                            (v + 1 >= h || (l[u] & kLinkDown)) && (v == 0 || (l_above[u] & kLinkDown));
        if (linked) {
          mark(u, v) = 0;
        } else {
          s.edge(u, v) = 1;
        }
      }
    }
  });
  const Mask dist = mark_distance(mark, params.radius);

  auto store = [&](int u, int v, Eigen::Vector3d n) {
    if (n.dot(s.points(u, v).cast<double>()) > 0.0) n = -n;
    s.normals(u, v) = n.cast<float>();
  };

  // Direct fit over the pixels of the window that the centre reaches through
  // linked 4-neighbour steps: its side of every jump. The window is a 5x5 bit
  // grid (bit 5·row + column); the flood fill runs on its link masks.
  auto edge_fit = [&](int u, int v) {
    constexpr int kSide = 2 * kEdgeRadius + 1;
    const int r = std::min(params.radius, kEdgeRadius);
    std::uint32_t right = 0, down = 0;  // bit c: cell c is linked to cell c + 1 / c + kSide
    for (int dv = -r; dv <= r; ++dv) {
      const int vv = v + dv;
      if (vv < 0 || vv >= h) continue;
      const std::uint8_t* l = links.row(vv);
      for (int du = -r; du <= r; ++du) {
        const int uu = u + du;
        if (uu < 0 || uu >= w) continue;
        const int c = (dv + kEdgeRadius) * kSide + (du + kEdgeRadius);
        if (du < r && (l[uu] & kLinkRight)) right |= 1u << c;
        if (dv < r && (l[uu] & kLinkDown)) down |= 1u << c;
      }
    }
    const int centre = kEdgeRadius * kSide + kEdgeRadius;
    std::uint32_t reach = 1u << centre;
    for (;;) {
      const std::uint32_t next = reach | ((reach & right) << 1) | ((reach >> 1) & right) | ((reach & down) << kSide) |
                                 ((reach >> kSide) & down);
      if (next == reach) break;
      reach = next;
    }
    const Eigen::Vector3f& pc = s.points(u, v);
    Moments m = Moments::zero();
    int n = 0;
    for (std::uint32_t bits = reach; bits; bits &= bits - 1) {
      const int c = __builtin_ctz(bits);
      const Eigen::Vector3f q = s.points(u + c % kSide - kEdgeRadius, v + c / kSide - kEdgeRadius) - pc;
      m.add(q.x(), q.y(), q.z());  // relative to the centre: better conditioned
      ++n;
    }
    const PlaneFit f = fit_plane(m, n);
    if (f.ok) store(u, v, f.normal);
  };

  // Normals are needed `radius` px around the region: the variation and the
  // curvature of a pixel compare it with its neighbours at ± radius.
  const int b = params.radius;
  Mask normal_region;
  if (where) normal_region = dilate_mask(*where, b);

  // Interior normals, in bands of kBand rows. Each band has its own integral
  // image of the valid points over its rows ± radius (the band layout is
  // fixed: the sums, and so the normals, do not depend on the region or on
  // the thread count; and they stay small, which keeps them exact).
  const int R = params.radius;
  const int bands = (h + kBand - 1) / kBand;
  const int W = w + 1;
  // (static_partitioner: one chunk of bands per thread, one integral buffer each.)
  tbb::parallel_for(
      tbb::blocked_range<int>(0, bands, 1),
      [&](const tbb::blocked_range<int>& range) {
        std::vector<Sum3> integral;
        for (int band = range.begin(); band != range.end(); ++band) {
          const int v0 = band * kBand, v1 = std::min(h, v0 + kBand);
          const int lo = std::max(0, v0 - R), hi = std::min(h, v1 + R);
          integral.assign(static_cast<std::size_t>(W) * static_cast<std::size_t>(hi - lo + 1), Sum3{0, 0, 0});
          for (int v = lo; v < hi; ++v) {
            double rx = 0, ry = 0, rz = 0;
            const Sum3* above = &integral[static_cast<std::size_t>(v - lo) * W];
            Sum3* out = &integral[static_cast<std::size_t>(v - lo + 1) * W];
            const std::uint8_t* ok = valid.row(v);
            const Eigen::Vector3f* pts = s.points.row(v);
            for (int u = 0; u < w; ++u) {
              if (ok[u]) {
                rx += pts[u].x();
                ry += pts[u].y();
                rz += pts[u].z();
              }
              out[u + 1] = Sum3{above[u + 1].x + rx, above[u + 1].y + ry, above[u + 1].z + rz};
            }
          }
          // Sum of the points in columns [u0, u1) x rows [r0, r1).
          auto box = [&](int u0, int r0, int u1, int r1) {
            const std::size_t a0 = static_cast<std::size_t>(r0 - lo) * W, a1 = static_cast<std::size_t>(r1 - lo) * W;
            const Sum3& p11 = integral[a1 + static_cast<std::size_t>(u1)];
            const Sum3& p10 = integral[a1 + static_cast<std::size_t>(u0)];
            const Sum3& p01 = integral[a0 + static_cast<std::size_t>(u1)];
            const Sum3& p00 = integral[a0 + static_cast<std::size_t>(u0)];
            return Eigen::Vector3d(p11.x - p10.x - p01.x + p00.x, p11.y - p10.y - p01.y + p00.y,
                                   p11.z - p10.z - p01.z + p00.z);
          };
          for (int v = v0; v < v1; ++v) {
            const std::uint8_t* ok = valid.row(v);
            const std::uint8_t* in = where ? normal_region.row(v) : nullptr;
            const std::uint8_t* dv = dist.row(v);
            for (int u = 0; u < w; ++u) {
              if (!ok[u] || (in && !in[u])) continue;
              const int d = dv[u];
              if (d < 2) {
                edge_fit(u, v);
                continue;
              }
              // Average 3D gradients over the window: right half minus left half,
              // lower half minus upper half; the normal is their cross product.
              const int r = std::min(R, d - 1);
              const Eigen::Vector3d tu = box(u + 1, v - r, u + r + 1, v + r + 1) - box(u - r, v - r, u, v + r + 1);
              const Eigen::Vector3d tv = box(u - r, v + 1, u + r + 1, v + r + 1) - box(u - r, v - r, u + r + 1, v);
              const Eigen::Vector3d n = tv.cross(tu);
              const double len = n.norm();
              if (len > 0.0) store(u, v, n / len);
            }
          }
        }
      },
      tbb::static_partitioner());

  // Per pixel, over its neighbours q at ± radius px along the row and the
  // column that it reaches through links and that have a normal:
  //  variation = mean |n_p − n_q| (the chord of the angle the normal turns);
  //  curvature radius of the sphere through p and q with normals n_p, n_q:
  //  |p − q| = R·|n_p − n_q| (exact on a sphere), Σ|p − q| / Σ|n_p − n_q|.
  // Linked run lengths, capped at b: right[i] = steps to the right from pixel
  // i through links, down[i] the same downwards; q = p ± b is reachable when
  // the run from the left one of the two is b.
  const std::size_t np = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  std::vector<std::uint8_t> right(np, 0), down(np, 0);
  const std::uint8_t cap = static_cast<std::uint8_t>(b);
  for (int v = 0; v < h; ++v) {
    const std::uint8_t* l = links.row(v);
    std::uint8_t* run = &right[static_cast<std::size_t>(v) * w];
    for (int u = w - 2; u >= 0; --u)
      run[u] = (l[u] & kLinkRight) ? static_cast<std::uint8_t>(std::min<int>(cap, run[u + 1] + 1)) : 0;
  }
  for (int v = h - 2; v >= 0; --v) {
    const std::uint8_t* l = links.row(v);
    const std::uint8_t* below = &down[static_cast<std::size_t>(v + 1) * w];
    std::uint8_t* run = &down[static_cast<std::size_t>(v) * w];
    for (int u = 0; u < w; ++u)
      run[u] = (l[u] & kLinkDown) ? static_cast<std::uint8_t>(std::min<int>(cap, below[u] + 1)) : 0;
  }
  const float rmax = static_cast<float>(params.max_curvature_radius);
  const std::size_t stride = static_cast<std::size_t>(w), vstep = stride * static_cast<std::size_t>(b);
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      for (int u = 0; u < w; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * stride + static_cast<std::size_t>(u);
        if (!valid[i] || (where && !(*where)[i])) continue;
        const Eigen::Vector3f& np_ = s.normals[i];
        if (np_.squaredNorm() == 0.0f) continue;
        const Eigen::Vector3f& pp = s.points[i];
        float sx = 0.0f, sn = 0.0f;
        int pairs = 0;
        auto pair = [&](std::size_t j) {
          const Eigen::Vector3f& nq = s.normals[j];
          if (nq.squaredNorm() == 0.0f) return;
          if (params.curvature) sx += (s.points[j] - pp).norm();
          sn += (nq - np_).norm();
          ++pairs;
        };
        if (right[i] == cap) pair(i + static_cast<std::size_t>(b));
        if (u >= b && right[i - static_cast<std::size_t>(b)] == cap) pair(i - static_cast<std::size_t>(b));
        if (down[i] == cap) pair(i + vstep);
        if (v >= b && down[i - vstep] == cap) pair(i - vstep);
        if (pairs == 0) continue;
        s.variation[i] = sn / static_cast<float>(pairs);
        if (params.curvature) s.curvature_radius[i] = (sn * rmax > sx) ? sx / sn : rmax;
      }
    }
  });
  return s;
}

}  // namespace gtbuild

#include "gtbuild/normals.hpp"

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace gtbuild {
namespace {

// Half-size of the direct fit of pixels on an edge (at most the window radius).
constexpr int kEdgeRadius = 2;
// A fit needs this many points, and points that are not (nearly) collinear:
// 4·λ1·λ2/(λ1+λ2)² ≥ kMinSpread, i.e. λ1 ≳ 1% of λ2.
constexpr int kMinFitPoints = 4;
constexpr double kMinSpread = 0.04;
// Above this surface variation the plane fit uses a direct eigen-solver.
constexpr double kDirectSolveVariation = 0.01;

// First and second moments of a set of points: what a plane fit needs.
struct Moments {
  double x = 0, y = 0, z = 0, xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;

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
  // Box sum from four integral-image corners: a − b − c + d.
  static Moments box(const Moments& a, const Moments& b, const Moments& c, const Moments& d) {
    Moments m;
    m.x = a.x - b.x - c.x + d.x;
    m.y = a.y - b.y - c.y + d.y;
    m.z = a.z - b.z - c.z + d.z;
    m.xx = a.xx - b.xx - c.xx + d.xx;
    m.xy = a.xy - b.xy - c.xy + d.xy;
    m.xz = a.xz - b.xz - c.xz + d.xz;
    m.yy = a.yy - b.yy - c.yy + d.yy;
    m.yz = a.yz - b.yz - c.yz + d.yz;
    m.zz = a.zz - b.zz - c.zz + d.zz;
    return m;
  }
};

struct PlaneFit {
  Eigen::Vector3d normal;  // unit, not yet oriented
  double variation = 1.0;  // λ0 / trace
  bool ok = false;
};

// Plane through n points with moments m: the eigenvector of the smallest
// eigenvalue of the covariance. It is the dominant eigenvector of adj(C)
// (eigenvalues λ1λ2 ≥ λ0λ2 ≥ λ0λ1): start from adj(C)'s largest column and
// refine by two power steps (error ∝ (λ0/λ1)³, negligible on surfaces).
PlaneFit fit_plane(const Moments& m, double n) {
  PlaneFit f;
  if (n < kMinFitPoints) return f;
  const double mx = m.x / n, my = m.y / n, mz = m.z / n;
  const double a = m.xx / n - mx * mx, b = m.xy / n - mx * my, c = m.xz / n - mx * mz;
  const double d = m.yy / n - my * my, e = m.yz / n - my * mz, g = m.zz / n - mz * mz;
  const double trace = a + d + g;
  if (!(trace > 0.0)) return f;
  const double A00 = d * g - e * e, A01 = c * e - b * g, A02 = b * e - c * d;
  const double A11 = a * g - c * c, A12 = b * c - a * e, A22 = a * d - b * b;
  const Eigen::Vector3d c0(A00, A01, A02), c1(A01, A11, A12), c2(A02, A12, A22);
  const double n0 = c0.squaredNorm(), n1 = c1.squaredNorm(), n2 = c2.squaredNorm();
  Eigen::Vector3d v = n0 >= n1 && n0 >= n2 ? c0 : (n1 >= n2 ? c1 : c2);
  const double vmax = std::max(n0, std::max(n1, n2));
  if (!(vmax > 0.0)) return f;
  Eigen::Matrix3d adj;
  adj << A00, A01, A02, A01, A11, A12, A02, A12, A22;
  v /= std::sqrt(vmax);
  for (int it = 0; it < 2; ++it) {
    v = adj * v;
    const double len = v.norm();
    if (!(len > 0.0)) return f;
    v /= len;
  }
  Eigen::Matrix3d cov;
  cov << a, b, c, b, d, e, c, e, g;
  double l0 = std::max(0.0, v.dot(cov * v));
  if (l0 > kDirectSolveVariation * trace) {
    // Far from planar (creases, small curved patches): λ0/λ1 is no longer
    // small and the power steps converge slowly; solve directly (rare).
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(cov);
    v = es.eigenvectors().col(0);
    l0 = std::max(0.0, es.eigenvalues()(0));
  }
  // λ1·λ2 = tr(adj) − λ0(λ1 + λ2): reject nearly collinear point sets.
  const double l12 = trace - l0;
  const double prod = (A00 + A11 + A22) - l0 * l12;
  if (!(l12 > 0.0) || 4.0 * prod < kMinSpread * l12 * l12) return f;
  f.normal = v;
  f.variation = l0 / trace;
  f.ok = true;
  return f;
}

// Chessboard distance of each pixel to the nearest "mark" (invalid pixel or
// pixel with a depth jump to a 4-neighbour), capped so that it fits a byte.
Image<float> distance_to_marks(const Mask& mark) {
  Image<float> dist(mark.width(), mark.height(), 0.0f);
  if (mark.empty()) return dist;
  Mask keep(mark.width(), mark.height(), 0);
  for (std::size_t i = 0; i < mark.size(); ++i) keep[i] = mark[i] ? 0 : 255;
  const cv::Mat src(mark.height(), mark.width(), CV_8U, keep.data());
  cv::Mat dst(mark.height(), mark.width(), CV_32F, dist.data());
  cv::distanceTransform(src, dst, cv::DIST_C, 3, CV_32F);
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

SurfaceMaps estimate_surface(const DepthImage& depth, const CameraIntrinsics& camera, const Mask& valid,
                             const NormalParams& params, const Mask* where) {
  validate(params);
  require_same_size(depth, valid, "estimate_surface");
  if (where) require_same_size(depth, *where, "estimate_surface (region)");
  const int w = depth.width(), h = depth.height();
  SurfaceMaps s;
  s.points = Vec3Image(w, h, Eigen::Vector3f::Zero());
  s.normals = Vec3Image(w, h, Eigen::Vector3f::Zero());
  s.variation = Image<float>(w, h, 1.0f);
  s.curvature_radius = Image<float>(w, h, -1.0f);
  s.edge = Mask(w, h, 0);
  if (w == 0 || h == 0) return s;
  const double sigmas = params.jump_sigmas;

  // Points, and the marks that bound the fit windows.
  Mask mark(w, h, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      const float* z = depth.row(v);
      const std::uint8_t* ok = valid.row(v);
      for (int u = 0; u < w; ++u) {
        if (!ok[u]) {
          mark(u, v) = 1;
          continue;
        }
        s.points(u, v) = camera.unproject(u, v, z[u]);
        bool e = false;
        auto check = [&](int uu, int vv) {
          if (uu < 0 || vv < 0 || uu >= w || vv >= h) return;
          if (!valid(uu, vv) || depth_jump(z[u], depth(uu, vv), sigmas)) e = true;
        };
        check(u - 1, v);
        check(u + 1, v);
        check(u, v - 1);
        check(u, v + 1);
        if (e) {
          s.edge(u, v) = 1;
          mark(u, v) = 1;
        }
      }
    }
  });
  const Image<float> dist = distance_to_marks(mark);

  // Integral image of the moments of the valid points (sequential: the same
  // sums whatever the region and thread count).
  const int W = w + 1;
  std::vector<Moments> integral(static_cast<std::size_t>(W) * (h + 1));
  for (int v = 0; v < h; ++v) {
    Moments row;
    const Moments* above = &integral[static_cast<std::size_t>(v) * W];
    Moments* out = &integral[static_cast<std::size_t>(v + 1) * W];
    for (int u = 0; u < w; ++u) {
      if (valid(u, v)) {
        const Eigen::Vector3f& p = s.points(u, v);
        row.add(p.x(), p.y(), p.z());
      }
      Moments& o = out[u + 1];
      const Moments& a = above[u + 1];
      o.x = a.x + row.x;
      o.y = a.y + row.y;
      o.z = a.z + row.z;
      o.xx = a.xx + row.xx;
      o.xy = a.xy + row.xy;
      o.xz = a.xz + row.xz;
      o.yy = a.yy + row.yy;
      o.yz = a.yz + row.yz;
      o.zz = a.zz + row.zz;
    }
  }
  auto at = [&](int u, int v) -> const Moments& { return integral[static_cast<std::size_t>(v) * W + u]; };

  auto store = [&](int u, int v, const PlaneFit& f) {
    if (!f.ok) return;
    Eigen::Vector3f n = f.normal.cast<float>();
    if (n.dot(s.points(u, v)) > 0.0f) n = -n;
    s.normals(u, v) = n;
    s.variation(u, v) = static_cast<float>(f.variation);
  };

  // Direct fit over the pixels of the window that the centre reaches through
  // 4-neighbour steps without a depth jump: its side of every jump.
  auto edge_fit = [&](int u, int v) {
    constexpr int kSide = 2 * kEdgeRadius + 1;
    const int r = std::min(params.radius, kEdgeRadius);
    const Eigen::Vector3f& pc = s.points(u, v);
    bool seen[kSide * kSide] = {};
    int queue[kSide * kSide];
    int head = 0, tail = 0;
    auto cell = [&](int du, int dv) { return (dv + kEdgeRadius) * kSide + (du + kEdgeRadius); };
    queue[tail++] = cell(0, 0);
    seen[cell(0, 0)] = true;
    Moments m;
    while (head < tail) {
      const int c = queue[head++];
      const int du = c % kSide - kEdgeRadius, dv = c / kSide - kEdgeRadius;
      const Eigen::Vector3f q = s.points(u + du, v + dv) - pc;  // relative to the centre: better conditioned
      m.add(q.x(), q.y(), q.z());
      const int su[4] = {-1, 1, 0, 0}, sv[4] = {0, 0, -1, 1};
      for (int k = 0; k < 4; ++k) {
        const int nu = du + su[k], nv = dv + sv[k];
        if (std::abs(nu) > r || std::abs(nv) > r) continue;
        const int uu = u + nu, vv = v + nv;
        if (uu < 0 || vv < 0 || uu >= w || vv >= h || seen[cell(nu, nv)] || !valid(uu, vv)) continue;
        if (depth_jump(depth(u + du, v + dv), depth(uu, vv), sigmas)) continue;
        seen[cell(nu, nv)] = true;
        queue[tail++] = cell(nu, nv);
      }
    }
    store(u, v, fit_plane(m, tail));
  };

  Mask normal_region;
  const Mask* eval = where;
  if (where && params.curvature) {
    normal_region = dilate_mask(*where, params.radius);
    eval = &normal_region;
  }

  tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      for (int u = 0; u < w; ++u) {
        if (!valid(u, v) || (eval && !(*eval)(u, v))) continue;
        // Distance to a mark, the image border counting as one.
        const int d = std::min({static_cast<int>(std::min(dist(u, v), 1e6f)), u + 1, v + 1, w - u, h - v});
        if (d < 2) {
          edge_fit(u, v);
          continue;
        }
        const int r = std::min(params.radius, d - 1);
        const Moments m = Moments::box(at(u + r + 1, v + r + 1), at(u - r, v + r + 1), at(u + r + 1, v - r),
                                       at(u - r, v - r));
        const double n = static_cast<double>((2 * r + 1) * (2 * r + 1));
        store(u, v, fit_plane(m, n));
      }
    }
  });

  if (!params.curvature) return s;
  // Radius of the sphere through p and q with normals n_p, n_q:
  // |p − q| = R·|n_p − n_q| (exact on a sphere); summed over the four
  // neighbours at ± radius px that lie on the same surface.
  const int b = params.radius;
  const float rmax = static_cast<float>(params.max_curvature_radius);
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      for (int u = 0; u < w; ++u) {
        if (!valid(u, v) || (where && !(*where)(u, v))) continue;
        const Eigen::Vector3f& np = s.normals(u, v);
        if (np.squaredNorm() == 0.0f) continue;
        const Eigen::Vector3f& pp = s.points(u, v);
        float sx = 0.0f, sn = 0.0f;
        int pairs = 0;
        // Neighbour at (u + b·su, v + b·sv), reached along the row or column without a jump.
        auto pair = [&](int su, int sv) {
          const int uu = u + b * su, vv = v + b * sv;
          if (uu < 0 || vv < 0 || uu >= w || vv >= h) return;
          for (int k = 1; k <= b; ++k) {
            const int a = u + k * su, c = v + k * sv;
            if (!valid(a, c) || depth_jump(depth(a - su, c - sv), depth(a, c), sigmas)) return;
          }
          const Eigen::Vector3f& nq = s.normals(uu, vv);
          if (nq.squaredNorm() == 0.0f) return;
          sx += (s.points(uu, vv) - pp).norm();
          sn += (nq - np).norm();
          ++pairs;
        };
        pair(-1, 0);
        pair(1, 0);
        pair(0, -1);
        pair(0, 1);
        if (pairs == 0) continue;
        s.curvature_radius(u, v) = (sn * rmax > sx) ? sx / sn : rmax;
      }
    }
  });
  return s;
}

}  // namespace gtbuild

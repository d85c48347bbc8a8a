#include "gtbuild/core/registration.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace gtbuild {

namespace {

/// Where a depth pixel lands in the colour image.
struct Landing {
  float u = 0.0f, v = 0.0f;  ///< colour pixel coordinates [px]
  float z = 0.0f;            ///< depth in the colour camera [m]; 0 = no landing (undefined, behind the camera)
};

}  // namespace

RgbImage register_colour(const DepthImage& depth, const CameraIntrinsics& depth_camera, const RgbImage& colour,
                         const ColourCamera& camera, RegistrationCounts* counts, const RegistrationParams& params) {
  const CameraIntrinsics& ci = camera.intrinsics;
  if (!colour.same_size(ci.width, ci.height))
    throw std::invalid_argument("register_colour: the colour image is " + std::to_string(colour.width()) + "x" +
                                std::to_string(colour.height()) + ", its camera's calibration is for " +
                                std::to_string(ci.width) + "x" + std::to_string(ci.height));
  const int w = depth.width(), h = depth.height(), cw = colour.width(), ch = colour.height();
  const Eigen::Matrix3d& R = camera.rotation;
  const Eigen::Vector3d& t = camera.translation;

  // 1. Each defined depth pixel's point in the colour camera and its pixel there.
  std::vector<Landing> land(depth.size());
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      const float* z = depth.row(v);
      Landing* out = land.data() + static_cast<std::size_t>(v) * w;
      for (int u = 0; u < w; ++u) {
        if (!(z[u] > 0.0f)) continue;
        const Eigen::Vector3d p = R * depth_camera.unproject(u, v, z[u]).cast<double>() + t;
        if (!(p.z() > 1e-6)) continue;
        const Eigen::Vector2d q = ci.project(p);
        if (!std::isfinite(q.x()) || !std::isfinite(q.y())) continue;
        out[u] = {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(p.z())};
      }
    }
  });

  // 2. The z-buffer of the colour image: each depth pixel covers its footprint,
  // the colour pixels within half its size (scaled by the ratio of focal
  // lengths and of depths) around its landing. A minimum: the order does not
  // matter, so the result is the same whatever the threads (it runs serially).
  const double su = 0.5 * ci.fx / depth_camera.fx, sv = 0.5 * ci.fy / depth_camera.fy;
  std::vector<float> zbuf(colour.size(), std::numeric_limits<float>::infinity());
  for (int v = 0; v < h; ++v) {
    const float* z = depth.row(v);
    const Landing* l = land.data() + static_cast<std::size_t>(v) * w;
    for (int u = 0; u < w; ++u) {
      if (!(l[u].z > 0.0f)) continue;
      const double ratio = z[u] / l[u].z;
      const double hu = su * ratio, hv = sv * ratio;
      const int u0 = std::max(0, static_cast<int>(std::lround(l[u].u - hu)));
      const int u1 = std::min(cw - 1, static_cast<int>(std::lround(l[u].u + hu)));
      const int v0 = std::max(0, static_cast<int>(std::lround(l[u].v - hv)));
      const int v1 = std::min(ch - 1, static_cast<int>(std::lround(l[u].v + hv)));
      for (int y = v0; y <= v1; ++y) {
        float* row = zbuf.data() + static_cast<std::size_t>(y) * cw;
        for (int x = u0; x <= u1; ++x) row[x] = std::min(row[x], l[u].z);
      }
    }
  }

  // 3. The colour at the nearest colour pixel, unless a nearer surface covers it.
  RgbImage out(w, h);
  const RegistrationCounts total = tbb::parallel_reduce(
      tbb::blocked_range<int>(0, h, 16), RegistrationCounts{},
      [&](const tbb::blocked_range<int>& rows, RegistrationCounts c) {
        for (int v = rows.begin(); v != rows.end(); ++v) {
          const float* z = depth.row(v);
          const Landing* l = land.data() + static_cast<std::size_t>(v) * w;
          Rgb* dst = out.row(v);
          for (int u = 0; u < w; ++u) {
            if (!(z[u] > 0.0f)) continue;
            const long cu = l[u].z > 0.0f ? std::lround(l[u].u) : -1, cv = l[u].z > 0.0f ? std::lround(l[u].v) : -1;
            if (cu < 0 || cv < 0 || cu >= cw || cv >= ch) {
              ++c.outside;
              continue;
            }
            const std::size_t i = static_cast<std::size_t>(cv) * cw + static_cast<std::size_t>(cu);
            const double tolerance = std::max(params.occlusion_min, params.occlusion_fraction * l[u].z);
            if (l[u].z > zbuf[i] + tolerance) {
              ++c.occluded;
              continue;
            }
            dst[u] = colour[i];
            ++c.registered;
          }
        }
        return c;
      },
      [](RegistrationCounts a, const RegistrationCounts& b) {
        a.registered += b.registered;
        a.occluded += b.occluded;
        a.outside += b.outside;
        return a;
      });
  if (counts) *counts = total;
  return out;
}

}  // namespace gtbuild

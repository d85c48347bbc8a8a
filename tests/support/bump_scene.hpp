// A noisy scene for the bump search (tests/core/test_bump_search.cpp and
// bench/bench_bump.cpp): five objects at 1.05-3.05 m on a support seen from
// above (1.0-3.6 m), then the first shifted by 4 px, the third turned by 9°,
// the far ones in place (noise only) and a new object placed. Depth noise of
// a structured-light sensor (Nguyen et al. 2012) in both frames.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "gtbuild/core/camera.hpp"
#include "gtbuild/core/image.hpp"

namespace gtbuild::test {

namespace bump_scene_detail {
constexpr int W = 320, H = 240;

inline CameraIntrinsics half_kinect() {
  CameraIntrinsics c;
  c.fx = c.fy = 262.5;
  c.cx = 159.5;
  c.cy = 119.5;
  return c;
}

/// Nguyen et al. 2012: σ_z of a structured-light sensor [m].
inline double sigma_z(double z) { return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4); }

struct Box {
  double cu, cv;     ///< centre [px]
  double half;       ///< half side [px]
  double angle_deg;  ///< in-image rotation
  float depth;       ///< [m]
};

/// The support: a plane seen from above, nearer at the bottom rows (1.0 to 3.6 m).
inline float support_depth(int v) { return static_cast<float>(3.6 - 2.6 * v / (H - 1.0)); }

/// Depth of the scene with `boxes` (label 2 + index where inside), noise from `rng`.
inline DepthImage render(const std::vector<Box>& boxes, std::mt19937& rng, LabelImage* labels = nullptr) {
  DepthImage d(W, H, 0.0f);
  if (labels) *labels = LabelImage(W, H, kLabelBackground);
  std::normal_distribution<double> unit(0.0, 1.0);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      float z = support_depth(v);
      for (std::size_t k = 0; k < boxes.size(); ++k) {
        const Box& b = boxes[k];
        const double a = b.angle_deg * 3.14159265358979 / 180.0, du = u - b.cu, dv = v - b.cv;
        const double x = std::cos(a) * du + std::sin(a) * dv, y = -std::sin(a) * du + std::cos(a) * dv;
        if (std::abs(x) < b.half && std::abs(y) < b.half && b.depth < z) {
          z = b.depth;
          if (labels) (*labels)(u, v) = static_cast<std::uint16_t>(2 + k);
        }
      }
      d(u, v) = static_cast<float>(z + sigma_z(z) * unit(rng));
    }
  return d;
}

}  // namespace bump_scene_detail

struct BumpScene {
  CameraIntrinsics camera;     ///< a Kinect's at half resolution (320 x 240)
  LabelImage previous_labels;  ///< S_{k-1}: background 1, the five objects 2-6
  DepthImage previous;         ///< D_{k-1} [m]
  DepthImage current;          ///< D_k [m]
};

inline BumpScene noisy_bump_scene(std::uint32_t seed = 20261213) {
  using namespace bump_scene_detail;
  const std::vector<Box> before = {{60, 200, 14, 0, 1.05f},
                                   {160, 190, 12, 0, 1.20f},
                                   {250, 150, 10, 0, 1.70f},
                                   {90, 80, 9, 0, 2.45f},
                                   {200, 40, 8, 0, 3.05f}};
  std::vector<Box> after = before;
  after[0].cu += 4;
  after[2].angle_deg = 9;
  after.push_back({200, 200, 12, 0, 1.10f});
  std::mt19937 rng(seed);
  BumpScene s;
  s.camera = half_kinect();
  s.previous = render(before, rng, &s.previous_labels);
  s.current = render(after, rng);
  return s;
}

}  // namespace gtbuild::test

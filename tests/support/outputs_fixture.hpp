// A small dataset for the tests of the user-facing outputs (clouds, meshes,
// COCO, report): known objects, colour, a hole, a far region, own intrinsics.
#pragma once

#include <string>
#include <vector>

#include "gtbuild/core/camera.hpp"
#include "test_support.hpp"

namespace gtbuild::test {

constexpr int kOutW = 80, kOutH = 60;

/// fx, fy, cx, cy of the fixture's camera.json (not the Kinect default).
inline CameraIntrinsics fixture_camera() {
  CameraIntrinsics c;
  c.fx = 100.0;
  c.fy = 110.0;
  c.cx = 40.0;
  c.cy = 29.5;
  c.depth_scale = 0.001;
  return c;
}

/// Three frames: a table at 1.5 m with a hole (undefined) and a far corner
/// (2.5 m, beyond the default d_max); box A (label 2, 40x30 px at 1.3 m),
/// then box B (label 3, 30x35 px at 1.1 m) partly in front of A.
inline std::vector<DepthImage> fixture_frames() {
  DepthImage f0 = flat(kOutW, kOutH, 1.5f);
  paint(f0, 0, 0, 8, 6, 0.0f);     // hole: undefined
  paint(f0, 70, 0, 80, 10, 2.5f);  // beyond d_max
  DepthImage f1 = f0;
  paint(f1, 10, 10, 50, 40, 1.3f);
  DepthImage f2 = f1;
  paint(f2, 40, 20, 70, 55, 1.1f);
  return {f0, f1, f2};
}

/// Colour that identifies the pixel and the frame.
inline RgbImage fixture_rgb(int frame) {
  RgbImage rgb(kOutW, kOutH);
  for (int v = 0; v < kOutH; ++v)
    for (int u = 0; u < kOutW; ++u)
      rgb(u, v) = {static_cast<std::uint8_t>(3 * u), static_cast<std::uint8_t>(4 * v),
                   static_cast<std::uint8_t>(60 + 50 * frame)};
  return rgb;
}

/// seq/depth, seq/rgb and seq/camera.json.
inline void write_fixture_sequence(const fs::path& seq, bool with_rgb = true) {
  write_sequence(seq, fixture_frames());
  if (with_rgb)
    for (int k = 0; k < 3; ++k) write_rgb(seq / "rgb" / ("000" + std::to_string(k) + ".png"), fixture_rgb(k));
  const CameraIntrinsics c = fixture_camera();
  write_text(seq / "camera.json", "{\"fx\": " + std::to_string(c.fx) + ", \"fy\": " + std::to_string(c.fy) +
                                      ", \"cx\": " + std::to_string(c.cx) + ", \"cy\": " + std::to_string(c.cy) +
                                      ", \"depth_scale\": 0.001}");
}

inline std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

}  // namespace gtbuild::test

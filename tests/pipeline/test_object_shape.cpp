// The segment descriptor of each placed object in the sequence's statistics
// (issue 4): a ball is convex, a slab lying flat is planar, and the figures
// read back from stats.json.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "gtbuild/core/descriptor.hpp"
#include "gtbuild/core/normals.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "pipeline/sequence_writer.hpp"
#include "pipeline/stats_json.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {
namespace fs = std::filesystem;
using test::TempDir;

constexpr int kW = 200, kH = 150;
constexpr double kF = 250.0, kCx = 100.0, kCy = 75.0;

/// A ball of radius r [m] whose centre is at depth zc on the optical axis
/// through pixel (uc, vc): the nearer hemisphere, by ray casting.
void paint_ball(DepthImage& d, double uc, double vc, double zc, double r) {
  const double xc = (uc - kCx) / kF * zc, yc = (vc - kCy) / kF * zc;
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const double dx = (u - kCx) / kF, dy = (v - kCy) / kF;  // ray (dx, dy, 1)
      // |t·ray − c|² = r²: t² |ray|² − 2 t ray·c + |c|² − r² = 0
      const double a = dx * dx + dy * dy + 1.0, b = dx * xc + dy * yc + zc, c = xc * xc + yc * yc + zc * zc - r * r,
                   disc = b * b - a * c;
      if (disc < 0.0) continue;
      const double t = (b - std::sqrt(disc)) / a;
      if (t > 0.0 && t < d(u, v)) d(u, v) = static_cast<float>(t);
    }
}

TEST(ObjectShape, BallIsConvexSlabIsPlanarAndBothReadBack) {
  TempDir t;
  const fs::path seq = t / "data/seq";
  DepthImage empty = test::flat(kW, kH, 1.2f), ball = empty, slab = empty;
  paint_ball(ball, 60, 75, 1.05, 0.08);
  slab = ball;
  test::paint(slab, 120, 50, 170, 100, 1.1f);  // 10 cm in front of the background, facing the camera
  test::write_sequence(seq, {empty, ball, slab});
  test::write_text(seq / "camera.json", R"({"fx": 250, "fy": 250, "cx": 100, "cy": 75, "depth_scale": 0.001})");
  BuildOptions o;
  o.dataset = t / "data";
  o.out = t / "out";
  o.progress = false;
  const BuildResult r = run_build(o);
  ASSERT_EQ(r.exit_code(), 0) << (r.failures.empty() ? "" : r.failures[0].message);
  const SequenceResult parsed = parse_sequence_stats(test::slurp(t / "out/seq/stats.json"), "stats.json");
  ASSERT_EQ(parsed.frames.size(), 3u);
  EXPECT_FALSE(parsed.frames[0].shape.has_value());  // the empty scene places nothing
  ASSERT_TRUE(parsed.frames[1].shape.has_value());
  ASSERT_TRUE(parsed.frames[2].shape.has_value());
  const ObjectShape& b = *parsed.frames[1].shape;
  const ObjectShape& s = *parsed.frames[2].shape;
  EXPECT_EQ(b.surface, "convex") << b.mean_deg;
  EXPECT_GT(b.mean_deg, 95.0);
  EXPECT_GT(b.points, 500);
  EXPECT_EQ(s.surface, "planar") << s.mean_deg;
  EXPECT_NEAR(s.mean_deg, 90.0, 5.0);
  EXPECT_LT(s.std_deg, b.std_deg + 10.0);
  // As in the build's own result.
  ASSERT_EQ(r.sequences.size(), 1u);
  ASSERT_TRUE(r.sequences[0].frames.at(1).shape.has_value());
  EXPECT_DOUBLE_EQ(r.sequences[0].frames[1].shape->mean_deg, b.mean_deg);
}

/// The descriptor of object k from the normals of the whole frame: the
/// reference every box must reproduce.
ObjectShape whole_frame_shape(const LabelImage& labels, const DepthImage& depth, const CameraIntrinsics& camera,
                              std::uint16_t k) {
  Mask object(depth.width(), depth.height(), 0), defined(depth.width(), depth.height(), 0);
  for (std::size_t i = 0; i < depth.size(); ++i) {
    defined[i] = depth[i] > 0.0f;
    object[i] = defined[i] && labels[i] == k;
  }
  const SurfaceMaps maps = estimate_surface(depth, camera, defined, NormalParams{}, &object);
  const RegionDescriptor d = describe_region(maps, object);
  return ObjectShape{d.mean_deg, d.std_deg, to_string(d.surface), d.points};
}

void expect_same_shape(const std::optional<ObjectShape>& a, const ObjectShape& b) {
  ASSERT_TRUE(a.has_value());
  EXPECT_EQ(a->mean_deg, b.mean_deg);  // bit for bit
  EXPECT_EQ(a->std_deg, b.std_deg);
  EXPECT_EQ(a->surface, b.surface);
  EXPECT_EQ(a->points, b.points);
}

/// A sweep computes object k's surface once for all its points' labellings
/// (object_surface over the union of their boxes): each labelling's
/// descriptor from it equals the one from its own box and the one from the
/// whole frame's normals, however far the other labellings reach.
TEST(ObjectShape, ASharedSurfaceGivesEachLabellingTheWholeFramesDescriptor) {
  DepthImage depth = test::flat(kW, kH, 1.2f);
  paint_ball(depth, 60, 75, 1.05, 0.08);
  test::paint(depth, 150, 20, 190, 60, 1.1f);
  for (int u = 0; u < kW; u += 7) depth(u, 90) = 0.0f;  // holes through the ball and the floor
  CameraIntrinsics camera;
  camera.fx = camera.fy = kF, camera.cx = kCx, camera.cy = kCy;
  const std::uint16_t k = 3;
  LabelImage ball(kW, kH, kLabelBackground), trimmed(kW, kH, kLabelBackground), reaching(kW, kH, kLabelBackground),
      none(kW, kH, kLabelBackground);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const bool on_ball = depth(u, v) > 0.0f && depth(u, v) < 1.19f && u < 120;
      if (on_ball) ball(u, v) = k;
      if (on_ball && u > 50 && v > 60) trimmed(u, v) = k;       // a labelling that lost part of the ball
      if (on_ball || (u >= 150 && v < 60)) reaching(u, v) = k;  // one that also took the slab, far to the right
    }
  none(5, 5) = 2;  // another object only
  const std::vector<const LabelImage*> all{&ball, &trimmed, &reaching, &none};
  const std::optional<ObjectSurface> shared = object_surface(all, depth, camera, k);
  ASSERT_TRUE(shared.has_value());
  EXPECT_GT(shared->maps.points.width(), 120);  // the union of the boxes
  EXPECT_TRUE(shared->box_independent);         // whole-pixel principal point: every window sum is exact
  for (const LabelImage* l : {&ball, &trimmed, &reaching}) {
    const ObjectShape reference = whole_frame_shape(*l, depth, camera, k);
    const std::optional<ObjectSurface> own = object_surface({l}, depth, camera, k);
    ASSERT_TRUE(own.has_value());
    EXPECT_LT(own->maps.points.size(), depth.size());
    expect_same_shape(object_shape(*l, *own), reference);
    expect_same_shape(object_shape(*l, *shared), reference);
  }
  EXPECT_NE(whole_frame_shape(ball, depth, camera, k).mean_deg, whole_frame_shape(trimmed, depth, camera, k).mean_deg);
  // A principal point a hair off the ball's column: x there is ~4e-8 m, its
  // last bit 2^-48, and the box's sums of x are no longer exact in double -
  // a box that begins elsewhere could give other normals, so the surface says
  // it must not be shared (each labelling then cuts its own box, as a build).
  CameraIntrinsics off = camera;
  off.cx = kCx + 1e-5;
  const std::optional<ObjectSurface> inexact = object_surface(all, depth, off, k);
  ASSERT_TRUE(inexact.has_value());
  EXPECT_FALSE(inexact->box_independent);
  // A labelling of another frame size is refused.
  EXPECT_THROW(object_shape(LabelImage(kW + 1, kH, k), *shared), std::invalid_argument);
  // No pixel of the object: no descriptor, and no surface of its own.
  EXPECT_FALSE(object_shape(none, *shared).has_value());
  EXPECT_FALSE(object_surface({&none}, depth, camera, k).has_value());
}

}  // namespace
}  // namespace gtbuild

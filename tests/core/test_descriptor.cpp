// The segment descriptor of the multimodal segmentation paper (issue 4, item 3).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "gtbuild/core/changes.hpp"
#include "gtbuild/core/descriptor.hpp"
#include "synthetic_scene.hpp"

namespace gtbuild {
namespace {

using test::render;
using test::Scene;

// Points of a spherical cap of radius R and half-angle `cap` around the axis
// pointing at the camera (origin), centre at distance `dist`; normals facing
// the camera: outward for a ball seen from outside, inward for a bowl.
struct Cloud {
  std::vector<Eigen::Vector3f> points, normals;
};

Cloud cap(double radius, double cap_deg, double dist, bool bowl) {
  Cloud c;
  const Eigen::Vector3d centre(0, 0, dist);
  for (int i = 0; i <= 40; ++i) {
    const double polar = cap_deg * M_PI / 180.0 * i / 40.0;
    const int ring = i == 0 ? 1 : 8 * i;
    for (int j = 0; j < ring; ++j) {
      const double az = 2 * M_PI * j / ring;
      // Direction from the centre: towards the camera (−z) for a ball's cap;
      // away from it (+z) for the bottom of a bowl seen through its opening.
      const Eigen::Vector3d dir(std::sin(polar) * std::cos(az), std::sin(polar) * std::sin(az),
                                bowl ? std::cos(polar) : -std::cos(polar));
      const Eigen::Vector3d p = centre + radius * dir;
      c.points.push_back(p.cast<float>());
      c.normals.push_back((bowl ? -dir : dir).cast<float>());  // both face the camera
    }
  }
  return c;
}

TEST(Descriptor, PlaneIsPlanarWithMeanNinetyDegrees) {
  Cloud c;
  for (int i = -20; i <= 20; ++i)
    for (int j = -20; j <= 20; ++j) {
      c.points.emplace_back(0.01f * i, 0.01f * j, 1.0f + 0.003f * i);        // tilted plane
      c.normals.push_back(Eigen::Vector3f(0.3f, 0.0f, -1.0f).normalized());  // ⟂ (1, 0, 0.3), facing the camera
    }
  const RegionDescriptor d = describe_region(c.points, c.normals);
  EXPECT_NEAR(d.mean_deg, 90.0, 1e-3);
  EXPECT_LT(d.std_deg, 1e-2);
  EXPECT_EQ(d.surface, SurfaceClass::kPlanar);
  EXPECT_EQ(d.points, 41 * 41 - 1) << "the point at the centroid has no direction to it";
}

TEST(Descriptor, BallSeenFromOutsideIsConvex) {
  const Cloud c = cap(0.05, 60.0, 0.8, false);
  const RegionDescriptor d = describe_region(c.points, c.normals);
  EXPECT_GT(d.mean_deg, 95.0);
  EXPECT_EQ(d.surface, SurfaceClass::kConvex);
  EXPECT_STREQ(to_string(d.surface), "convex");
}

TEST(Descriptor, BowlIsConcave) {
  const Cloud c = cap(0.08, 60.0, 0.8, true);
  const RegionDescriptor d = describe_region(c.points, c.normals);
  EXPECT_LT(d.mean_deg, 85.0);
  EXPECT_EQ(d.surface, SurfaceClass::kConcave);
  // Mirror image of the ball: the same angles about 90°.
  const RegionDescriptor ball =
      describe_region(cap(0.08, 60.0, 0.8, false).points, cap(0.08, 60.0, 0.8, false).normals);
  EXPECT_NEAR(d.mean_deg - 90.0, 90.0 - ball.mean_deg, 1e-3);
  EXPECT_NEAR(d.std_deg, ball.std_deg, 1e-3);
}

TEST(Descriptor, FlatterCapsAreCloserToNinetyDegrees) {
  // A cap of half-angle φ deviates from 90° by about 0.7 φ (a point at polar
  // angle θ sees the centroid at ~90° + (θ/2 + φ²/4θ)).
  auto mean = [](double cap_deg) {
    const Cloud c = cap(0.05, cap_deg, 0.8, false);
    return describe_region(c.points, c.normals).mean_deg;
  };
  EXPECT_GT(mean(70.0), mean(30.0));
  EXPECT_GT(mean(30.0), mean(10.0));
  EXPECT_GT(mean(4.0), 90.0);
  EXPECT_LT(mean(4.0), 95.0) << "a 4° cap is nearly flat";
  const Cloud c = cap(0.05, 4.0, 0.8, false);
  EXPECT_EQ(describe_region(c.points, c.normals, 5.0).surface, SurfaceClass::kPlanar);
  EXPECT_EQ(describe_region(c.points, c.normals, 0.5).surface, SurfaceClass::kConvex);
}

// End to end: rendered depth -> estimate_surface -> descriptor of the object's pixels.
TEST(Descriptor, OfRenderedObjectsThroughTheSurfaceMaps) {
  Scene s = Scene::scaled(640, 480);
  s.spheres.push_back({{-0.12, 0.05, 0.75}, 0.05, {60, 160, 60}, 1});
  s.bowls.push_back({{0.12, 0.08, 0.75}, 0.08, {220, 220, 220}, 2});
  s.boxes.push_back({{0.0, 0.05, 0.95}, {0.12, 0.10, 0.12}, 0.0, {200, 60, 40}, 3});
  const auto r = render(s, {0.3, true, 0, 5});
  const Mask valid = valid_mask(r.depth, 2.0);
  const SurfaceMaps m = estimate_surface(r.depth, s.camera, valid, NormalParams{});
  auto region = [&](std::uint16_t surface) {
    Mask k(640, 480, 0);
    for (std::size_t i = 0; i < k.size(); ++i) k[i] = valid[i] && r.surface[i] == surface && !m.edge[i];
    return k;
  };
  EXPECT_EQ(describe_region(m, region(200)).surface, SurfaceClass::kConvex) << "sphere";
  EXPECT_EQ(describe_region(m, region(300)).surface, SurfaceClass::kConcave) << "inside of the bowl";
  const RegionDescriptor top = describe_region(m, region(10 + 6 * 0 + 3));  // the box's top (+y face)
  EXPECT_EQ(top.surface, SurfaceClass::kPlanar);
  EXPECT_NEAR(top.mean_deg, 90.0, 2.0);
}

TEST(Descriptor, RejectsBadInput) {
  std::vector<Eigen::Vector3f> p(3, Eigen::Vector3f(0, 0, 1)), n(2, Eigen::Vector3f(0, 0, -1));
  EXPECT_THROW(describe_region(p, n), std::invalid_argument);
  n.assign(3, Eigen::Vector3f::Zero());
  EXPECT_THROW(describe_region(p, n), std::invalid_argument) << "no normal at all";
  const Cloud c = cap(0.05, 30.0, 0.8, false);
  EXPECT_THROW(describe_region(c.points, c.normals, 90.0), std::invalid_argument);
  EXPECT_THROW(describe_region(c.points, c.normals, -1.0), std::invalid_argument);
}

}  // namespace
}  // namespace gtbuild

// Colour registered to depth (issue 21) on a ray-cast scene whose answer is
// known for every pixel (tests/support/rgbd_scene.hpp): the colour each depth
// pixel's point has, whether the colour camera sees it past the box, whether
// it is in the colour image at all.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "gtbuild/core/registration.hpp"
#include "rgbd_scene.hpp"

namespace gtbuild {
namespace {

using test::RgbdScene;

struct Tally {
  int clear = 0, right = 0, occluded = 0, outside = 0, coloured = 0;
};

Tally check(const RgbdScene& scene, const RgbImage& registered) {
  Tally t;
  const Rgb black{};
  for (int v = 0; v < registered.height(); ++v)
    for (int u = 0; u < registered.width(); ++u) {
      const RgbdScene::Expected e = scene.expected(u, v);
      if (!e.clear) continue;
      ++t.clear;
      const Rgb got = registered(u, v);
      if (e.kind == RgbdScene::Expected::kColour) {
        ++t.coloured;
        if (got == e.colour)
          ++t.right;
        else
          ADD_FAILURE() << "pixel (" << u << ", " << v << "): colour " << int(got.r) << "," << int(got.g) << ","
                        << int(got.b) << ", expected " << int(e.colour.r) << "," << int(e.colour.g) << ","
                        << int(e.colour.b);
      } else {
        (e.kind == RgbdScene::Expected::kOccluded ? t.occluded : t.outside) += 1;
        if (got == black)
          ++t.right;
        else
          ADD_FAILURE() << "pixel (" << u << ", " << v
                        << "): " << (e.kind == RgbdScene::Expected::kOccluded ? "occluded" : "outside")
                        << ", got a colour";
      }
    }
  return t;
}

TEST(Registration, EveryClearPixelGetsTheColourOfItsPoint) {
  const RgbdScene scene;
  const DepthImage depth = scene.depth();
  const RgbImage colour = scene.colour();
  RegistrationCounts counts;
  const RgbImage r = register_colour(depth, scene.depth_camera, colour, scene.colour_camera, &counts);
  ASSERT_TRUE(r.same_size(depth));
  const Tally t = check(scene, r);
  EXPECT_EQ(t.right, t.clear);
  // The scene has all three cases, and most pixels are clear of borders.
  EXPECT_GT(t.coloured, 5000);
  EXPECT_GT(t.occluded, 150);
  EXPECT_GT(t.outside, 100);
  EXPECT_EQ(counts.registered + counts.occluded + counts.outside, static_cast<std::int64_t>(depth.size()));
  EXPECT_GE(counts.occluded, t.occluded);
  EXPECT_GE(counts.outside, t.outside);
}

TEST(Registration, WithoutTheZBufferTheBoxColourLeaksOntoHiddenWall) {
  // The occlusion test is what keeps the box's colour off the wall it hides:
  // sampling the nearest colour pixel alone (the reference without occlusion
  // handling) paints those wall pixels with the box.
  const RgbdScene scene;
  const DepthImage depth = scene.depth();
  const RgbImage colour = scene.colour();
  int hidden = 0, box_coloured = 0;
  for (int v = 0; v < depth.height(); ++v)
    for (int u = 0; u < depth.width(); ++u) {
      const RgbdScene::Expected e = scene.expected(u, v);
      if (!e.clear || e.kind != RgbdScene::Expected::kOccluded) continue;
      ++hidden;
      const Eigen::Vector3d p =
          scene.colour_camera.rotation * scene.depth_camera.unproject(u, v, depth(u, v)).cast<double>() +
          scene.colour_camera.translation;
      const Eigen::Vector2d q = scene.colour_camera.intrinsics.project(p);
      const Rgb naive = colour(static_cast<int>(std::lround(q.x())), static_cast<int>(std::lround(q.y())));
      box_coloured += naive.b == 230;
    }
  EXPECT_GT(hidden, 150);
  EXPECT_EQ(box_coloured, hidden);
}

TEST(Registration, UndefinedDepthGetsNoColour) {
  const RgbdScene scene;
  DepthImage depth = scene.depth();
  for (int v = 40; v < 50; ++v)
    for (int u = 60; u < 90; ++u) depth(u, v) = 0.0f;
  const RgbImage r = register_colour(depth, scene.depth_camera, scene.colour(), scene.colour_camera);
  for (int v = 40; v < 50; ++v)
    for (int u = 60; u < 90; ++u) EXPECT_EQ(r(u, v), Rgb{});
}

TEST(Registration, SameBytesForOneAndManyThreads) {
  const RgbdScene scene;
  const DepthImage depth = scene.depth();
  const RgbImage colour = scene.colour();
  RgbImage one;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = register_colour(depth, scene.depth_camera, colour, scene.colour_camera);
  }
  EXPECT_EQ(register_colour(depth, scene.depth_camera, colour, scene.colour_camera), one);
}

TEST(Registration, ColourOfAnotherSizeThanItsCalibrationIsRefused) {
  const RgbdScene scene;
  EXPECT_THROW(register_colour(scene.depth(), scene.depth_camera, RgbImage(320, 240), scene.colour_camera),
               std::invalid_argument);
}

}  // namespace
}  // namespace gtbuild

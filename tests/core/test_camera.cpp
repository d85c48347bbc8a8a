// The camera model (issue 21): Brown–Conrady distortion, its inverse, and the
// unprojection and projection that use them.
#include <gtest/gtest.h>

#include <cmath>

#include "gtbuild/core/camera.hpp"
#include "rgbd_scene.hpp"

namespace gtbuild {
namespace {

TEST(Distortion, FormulaByHand) {
  // k1 only: x_d = x (1 + k1 r²).
  Distortion k;
  k.k1 = 0.1;
  Eigen::Vector2d d = k.distort({0.5, 0.0});
  EXPECT_DOUBLE_EQ(d.x(), 0.5 * (1.0 + 0.1 * 0.25));
  EXPECT_DOUBLE_EQ(d.y(), 0.0);
  // p1, p2 only at (0.2, 0.1): r² = 0.05; dx = 2 p1 x y + p2 (r² + 2x²), dy = p1 (r² + 2y²) + 2 p2 x y.
  Distortion t;
  t.p1 = 0.01;
  t.p2 = -0.02;
  d = t.distort({0.2, 0.1});
  EXPECT_NEAR(d.x(), 0.2 + 2 * 0.01 * 0.02 - 0.02 * (0.05 + 0.08), 1e-15);
  EXPECT_NEAR(d.y(), 0.1 + 0.01 * (0.05 + 0.02) + 2 * -0.02 * 0.02, 1e-15);
  EXPECT_TRUE(Distortion{}.none());
  EXPECT_FALSE(t.none());
}

TEST(Distortion, FormulaMatchesTheReference) {
  const Distortion k{-0.12, 0.03, -0.001, 0.0008, 0.004};
  for (double x = -0.8; x <= 0.8; x += 0.1)
    for (double y = -0.6; y <= 0.6; y += 0.1) {
      const Eigen::Vector2d a = k.distort({x, y}), b = test::reference_distort(k, x, y);
      EXPECT_NEAR(a.x(), b.x(), 1e-15);
      EXPECT_NEAR(a.y(), b.y(), 1e-15);
    }
}

TEST(Distortion, UndistortInvertsDistortOverTheImage) {
  // Barrel and pincushion lenses, with tangential terms, out to the corners of a 60-degree field.
  for (const Distortion& k : {Distortion{-0.28, 0.09, 0.001, -0.0012, -0.01},
                              Distortion{0.06, -0.02, 0.0015, -0.001, 0.004}, Distortion{0.2, 0.05, 0.0, 0.0, 0.0}}) {
    double worst = 0.0;
    for (double x = -0.6; x <= 0.6; x += 0.02)
      for (double y = -0.45; y <= 0.45; y += 0.02) {
        const Eigen::Vector2d d = k.distort({x, y});
        const Eigen::Vector2d back = k.undistort(d);
        worst = std::max(worst, (back - Eigen::Vector2d(x, y)).norm());
      }
    EXPECT_LT(worst, 1e-12) << "k1 " << k.k1;
  }
}

TEST(Distortion, NewtonAgreesWithFixedPointIteration) {
  CameraIntrinsics c;
  c.fx = 300;
  c.fy = 301;
  c.cx = 160.5;
  c.cy = 119.5;
  c.width = 320;
  c.height = 240;
  c.distortion = {-0.12, 0.03, -0.001, 0.0008, 0.0};
  for (int v = 0; v < 240; v += 7)
    for (int u = 0; u < 320; u += 7) {
      const Eigen::Vector2d a = c.ray(u, v), b = test::reference_ray(c, u, v);
      EXPECT_NEAR(a.x(), b.x(), 1e-12);
      EXPECT_NEAR(a.y(), b.y(), 1e-12);
    }
}

TEST(Camera, UnprojectAndProjectAreInverse) {
  test::RgbdScene scene;
  const CameraIntrinsics& c = scene.depth_camera;
  for (int v = 0; v < c.height; v += 5)
    for (int u = 0; u < c.width; u += 5) {
      const Eigen::Vector3f p = c.unproject(u, v, 1.7f);
      EXPECT_FLOAT_EQ(p.z(), 1.7f);
      const Eigen::Vector2d q = c.project(p.cast<double>());
      EXPECT_NEAR(q.x(), u, 1e-4);
      EXPECT_NEAR(q.y(), v, 1e-4);
    }
  // Without distortion: the pinhole formulas, bit for bit.
  CameraIntrinsics pin = c;
  pin.distortion = {};
  const Eigen::Vector3f p = pin.unproject(10, 20, 1.5f);
  EXPECT_EQ(p.x(), static_cast<float>((10 - pin.cx) * 1.5f / pin.fx));
  EXPECT_EQ(p.y(), static_cast<float>((20 - pin.cy) * 1.5f / pin.fy));
  const Eigen::Vector2d q = pin.project(Eigen::Vector3d(0.1, -0.2, 1.3));
  EXPECT_EQ(q.x(), pin.fx * 0.1 / 1.3 + pin.cx);
  EXPECT_EQ(q.y(), pin.fy * -0.2 / 1.3 + pin.cy);
}

TEST(Camera, DistortedUnprojectionIsTheRaysPoint) {
  // A pixel's point lies on its undistorted ray: at the corners of the test
  // camera the pinhole point is off by centimetres at 2 m.
  test::RgbdScene scene;
  const CameraIntrinsics& c = scene.depth_camera;
  CameraIntrinsics pin = c;
  pin.distortion = {};
  const Eigen::Vector2d r = test::reference_ray(c, 0, 0);
  const Eigen::Vector3f p = c.unproject(0, 0, 2.0f), q = pin.unproject(0, 0, 2.0f);
  EXPECT_NEAR(p.x(), r.x() * 2.0, 1e-5);
  EXPECT_NEAR(p.y(), r.y() * 2.0, 1e-5);
  EXPECT_GT((p - q).norm(), 0.02f);
}

TEST(Camera, ValidationNamesTheField) {
  CameraIntrinsics c;
  c.distortion.k1 = 0.1;
  try {
    c.validate();
    FAIL() << "distortion without the image size";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("width, height"), std::string::npos) << e.what();
  }
  c.width = 640;
  c.height = 480;
  EXPECT_NO_THROW(c.validate());
  c.distortion.k2 = std::nan("");
  EXPECT_THROW(c.validate(), std::invalid_argument);
  // A lens that folds back inside the image: r (1 - 2 r²) turns at r = 0.41, the corners are at 0.76.
  c.distortion = {};
  c.distortion.k1 = -2.0;
  try {
    c.validate();
    FAIL() << "a folding lens";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fold"), std::string::npos) << e.what();
  }
  c.width = 0;
  c.distortion = {};
  c.height = 480;
  EXPECT_THROW(c.validate(), std::invalid_argument);  // one of the two
}

TEST(ColourCamera, ValidationNamesTheField) {
  test::RgbdScene scene;
  ColourCamera c = scene.colour_camera;
  EXPECT_NO_THROW(c.validate());
  c.rotation(0, 0) = 1.5;
  try {
    c.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("depth_to_colour.rotation"), std::string::npos) << e.what();
  }
  c = scene.colour_camera;
  c.rotation = -c.rotation;  // a reflection
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = scene.colour_camera;
  c.translation = Eigen::Vector3d(50.0, 0.0, 0.0);  // millimetres given as metres
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = scene.colour_camera;
  c.intrinsics.width = 0;
  c.intrinsics.height = 0;
  try {
    c.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("colour."), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gtbuild

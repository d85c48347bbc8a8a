// Lens distortion in the outputs (issue 21): the PCD and PLY points of a
// distorted depth camera are the undistorted ones. A tilted plane seen through
// a distorting lens (each pixel's depth from its true ray, tests/support/
// rgbd_scene.hpp's reference model): the written points lie on the plane;
// the pinhole points, read from the same pixels, do not.
#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include "gtbuild/io/pcd_io.hpp"
#include "gtbuild/io/ply_io.hpp"
#include "rgbd_scene.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

/// The plane n·X = d: tilted 30 degrees, 1.5 m in front of the camera.
const Eigen::Vector3d kNormal = Eigen::Vector3d(0.0, std::sin(0.52), -std::cos(0.52));
const double kOffset = -1.5 * std::cos(0.52);

struct DistortedPlane {
  CameraIntrinsics camera;
  DepthImage depth;
  DistortedPlane() {
    camera.fx = 200.0;
    camera.fy = 200.0;
    camera.cx = 80.5;
    camera.cy = 60.5;
    camera.width = 160;
    camera.height = 120;
    camera.distortion = {-0.25, 0.08, 0.002, -0.001, -0.01};
    depth = DepthImage(160, 120, 0.0f);
    for (int v = 0; v < 120; ++v)
      for (int u = 0; u < 160; ++u) {
        const Eigen::Vector2d r = test::reference_ray(camera, u, v);
        const Eigen::Vector3d ray(r.x(), r.y(), 1.0);
        depth(u, v) = static_cast<float>(kOffset / kNormal.dot(ray));  // z of the hit: the ray has z = 1
      }
  }
};

double residual(const Eigen::Vector3d& p) { return std::abs(kNormal.dot(p) - kOffset); }

TEST(UndistortedOutputs, PcdPointsLieOnThePlane) {
  test::TempDir t;
  const DistortedPlane s;
  write_labelled_pcd(t / "c.pcd", s.depth, RgbImage(), LabelImage(), s.camera);
  pcl::PointCloud<pcl::PointXYZRGBL> cloud;
  ASSERT_EQ(pcl::io::loadPCDFile((t / "c.pcd").string(), cloud), 0);
  ASSERT_EQ(cloud.width, 160u);
  double worst = 0.0;
  for (const auto& p : cloud.points) worst = std::max(worst, residual(Eigen::Vector3d(p.x, p.y, p.z)));
  EXPECT_LT(worst, 2e-5);
  // The same pixels read as a pinhole camera's: a centimetre and more off at the corners.
  CameraIntrinsics pinhole = s.camera;
  pinhole.distortion = {};
  EXPECT_GT(residual(pinhole.unproject(0, 0, s.depth(0, 0)).cast<double>()), 0.01);
}

TEST(UndistortedOutputs, PlyVerticesLieOnThePlane) {
  const DistortedPlane s;
  const LabelledMesh mesh = mesh_from_depth(s.depth, RgbImage(), LabelImage(), s.camera, 0.5);
  ASSERT_EQ(mesh.vertices.size(), 160u * 120u);
  ASSERT_GT(mesh.faces.size(), 30000u);
  double worst = 0.0;
  for (const auto& v : mesh.vertices) worst = std::max(worst, residual(Eigen::Vector3d(v.x, v.y, v.z)));
  EXPECT_LT(worst, 2e-5);
}

}  // namespace
}  // namespace gtbuild

// Writing small ROS 1 bags for the tests of the bag input (tests/io/test_bag.cpp,
// tests/app/test_inputs.cpp), with the library gtbuild reads them with
// (rosbag_storage, GTBUILD_ROSBAG builds only).
#pragma once

#ifdef GTBUILD_ROSBAG

#include <geometry_msgs/Transform.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Empty.h>
#include <std_msgs/Float32.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>

#include "gtbuild/core/camera.hpp"
#include "gtbuild/core/image.hpp"

namespace gtbuild::test {

inline ros::Time bag_time(double seconds) { return ros::Time(100.0 + seconds); }

/// The path of a bag to write, its directory created (rosbag does not create it).
inline std::string new_bag(const std::filesystem::path& file) {
  std::filesystem::create_directories(file.parent_path());
  return file.string();
}

/// Depth as 16UC1 (or mono16) in units of `scale` metres, rounded.
inline sensor_msgs::Image depth16_message(const DepthImage& d, double scale, const std::string& encoding = "16UC1") {
  sensor_msgs::Image m;
  m.width = static_cast<std::uint32_t>(d.width());
  m.height = static_cast<std::uint32_t>(d.height());
  m.encoding = encoding;
  m.step = m.width * 2;
  m.data.resize(static_cast<std::size_t>(m.step) * m.height);
  for (int v = 0; v < d.height(); ++v)
    for (int u = 0; u < d.width(); ++u) {
      const auto x = static_cast<std::uint16_t>(std::lround(d(u, v) / scale));
      std::memcpy(&m.data[static_cast<std::size_t>(v) * m.step + 2 * static_cast<std::size_t>(u)], &x, 2);
    }
  return m;
}

/// Depth as 32FC1 in metres, with a padded row step (the reader must honour `step`).
inline sensor_msgs::Image depth32_message(const DepthImage& d) {
  sensor_msgs::Image m;
  m.width = static_cast<std::uint32_t>(d.width());
  m.height = static_cast<std::uint32_t>(d.height());
  m.encoding = "32FC1";
  m.step = m.width * 4 + 8;
  m.data.assign(static_cast<std::size_t>(m.step) * m.height, 0xAB);
  for (int v = 0; v < d.height(); ++v)
    std::memcpy(&m.data[static_cast<std::size_t>(v) * m.step], d.row(v), 4 * static_cast<std::size_t>(d.width()));
  return m;
}

/// Colour as rgb8 or bgr8.
inline sensor_msgs::Image colour_message(const RgbImage& c, const std::string& encoding = "rgb8") {
  sensor_msgs::Image m;
  m.width = static_cast<std::uint32_t>(c.width());
  m.height = static_cast<std::uint32_t>(c.height());
  m.encoding = encoding;
  m.step = m.width * 3;
  m.data.resize(static_cast<std::size_t>(m.step) * m.height);
  const bool bgr = encoding == "bgr8";
  for (int v = 0; v < c.height(); ++v)
    for (int u = 0; u < c.width(); ++u) {
      std::uint8_t* p = &m.data[static_cast<std::size_t>(v) * m.step + 3 * static_cast<std::size_t>(u)];
      const Rgb x = c(u, v);
      p[0] = bgr ? x.b : x.r;
      p[1] = x.g;
      p[2] = bgr ? x.r : x.b;
    }
  return m;
}

/// A CameraInfo of `c` (plumb_bob) for an image of c.width x c.height.
inline sensor_msgs::CameraInfo camera_info(const CameraIntrinsics& c, const std::string& model = "plumb_bob") {
  sensor_msgs::CameraInfo m;
  m.width = static_cast<std::uint32_t>(c.width);
  m.height = static_cast<std::uint32_t>(c.height);
  m.distortion_model = model;
  m.D = {c.distortion.k1, c.distortion.k2, c.distortion.p1, c.distortion.p2, c.distortion.k3};
  m.K = {c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0};
  m.P = {c.fx, 0.0, c.cx, 0.0, 0.0, c.fy, c.cy, 0.0, 0.0, 0.0, 1.0, 0.0};
  return m;
}

/// A geometry_msgs/Transform of the rotation `r` and translation `t`.
inline geometry_msgs::Transform transform_message(const Eigen::Matrix3d& r, const Eigen::Vector3d& t) {
  const Eigen::Quaterniond q(r);
  geometry_msgs::Transform m;
  m.rotation.w = q.w();
  m.rotation.x = q.x();
  m.rotation.y = q.y();
  m.rotation.z = q.z();
  m.translation.x = t.x();
  m.translation.y = t.y();
  m.translation.z = t.z();
  return m;
}

}  // namespace gtbuild::test

#endif  // GTBUILD_ROSBAG

// ROS 1 bag input (issue 21) on bags this test writes with the library
// gtbuild reads them with: the acquisitions found by a pause or by a marker
// topic, the cameras from camera_info (ROS layout) or from a RealSense
// recording's metadata topics, every error naming the bag and the topic.
#include <gtest/gtest.h>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/bag.hpp"
#include "gtbuild/io/dataset.hpp"
#include "gtbuild/io/frame_loader.hpp"
#include "test_support.hpp"

#ifdef GTBUILD_ROSBAG
#include <tbb/parallel_for.h>

#include "bag_writer.hpp"
#include "gtbuild/core/registration.hpp"
#include "rgbd_scene.hpp"
#endif

namespace gtbuild {
namespace {

using test::TempDir;
namespace fs = std::filesystem;

#ifdef GTBUILD_ROSBAG

constexpr int W = 48, H = 36;

/// Acquisition k (0: the empty scene, then one more box each), burst image n:
/// depth with a few millimetres of deterministic noise.
DepthImage burst_depth(int k, int n) {
  DepthImage d = test::flat(W, H, 1.5f);
  if (k >= 1) test::paint(d, 5, 5, 20, 18, 1.3f);
  if (k >= 2) test::paint(d, 25, 12, 44, 30, 1.1f);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) d(u, v) += 0.001f * static_cast<float>((u * 3 + v * 5 + n * 7) % 5 - 2);
  d(7, 30) = 0.0f;  // a hole
  return d;
}

RgbImage acquisition_colour(int k, int w = W, int h = H) {
  RgbImage c(w, h);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      c(u, v) = {static_cast<std::uint8_t>(u * 5), static_cast<std::uint8_t>(v * 7), static_cast<std::uint8_t>(40 * k)};
  return c;
}

CameraIntrinsics ros_camera() {
  CameraIntrinsics c;
  c.fx = 61.5;
  c.fy = 62.0;
  c.cx = 23.7;
  c.cy = 17.2;
  c.width = W;
  c.height = H;
  return c;
}

/// Millimetre values of `d` (what a 16UC1 message of it holds), in metres.
DepthImage in_millimetres(DepthImage d) {
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = static_cast<float>(std::lround(d[i] / 0.001) * 0.001);
  return d;
}

/// A `rosbag record` of a depth camera (ROS layout): 3 acquisitions of a
/// 3-image burst at 30 Hz, 2 s apart, colour of the same size (aligned) at
/// every depth image, the two camera_info topics.
void write_ros_bag(const fs::path& file) {
  rosbag::Bag bag(test::new_bag(file), rosbag::bagmode::Write);
  bag.write("/camera/depth/camera_info", test::bag_time(0.0), test::camera_info(ros_camera()));
  for (int k = 0; k < 3; ++k)
    for (int n = 0; n < 3; ++n) {
      const double t = 0.5 + 2.0 * k + n / 30.0;
      bag.write("/camera/depth/image_rect_raw", test::bag_time(t), test::depth16_message(burst_depth(k, n), 0.001));
      bag.write("/camera/color/image_raw", test::bag_time(t + 0.004), test::colour_message(acquisition_colour(k)));
    }
}

/// The same recording as a PNG sequence: raw/<stem>/<n>.png bursts, rgb/, camera.json.
void write_png_equivalent(const fs::path& seq) {
  for (int k = 0; k < 3; ++k) {
    const std::string stem = "000" + std::to_string(k);
    test::write_depth(seq / "depth" / (stem + ".png"), burst_depth(k, 0));
    for (int n = 0; n < 3; ++n) test::write_depth(seq / "raw" / stem / (std::to_string(n) + ".png"), burst_depth(k, n));
    test::write_rgb(seq / "rgb" / (stem + ".png"), acquisition_colour(1));  // the middle image's colour below
  }
  const CameraIntrinsics c = ros_camera();
  test::write_text(seq / "camera.json", "{\"fx\": " + std::to_string(c.fx) + ", \"fy\": " + std::to_string(c.fy) +
                                            ", \"cx\": " + std::to_string(c.cx) + ", \"cy\": " + std::to_string(c.cy) +
                                            ", \"depth_scale\": 0.001}");
}

SequenceSource only_sequence(const Discovery& d) {
  if (!d.failures.empty()) ADD_FAILURE() << d.failures[0].message;
  if (d.sequences.size() != 1)
    throw std::runtime_error("expected one sequence, got " + std::to_string(d.sequences.size()));
  return d.sequences.front();
}

TEST(BagInput, PauseGroupingGivesTheRawPngSequence) {
  TempDir t;
  write_ros_bag(t / "bags/rec.bag");
  write_png_equivalent(t / "png/rec");
  for (int k = 0; k < 3; ++k)  // the colour nearest each burst's middle: that of its image n = 1
    test::write_rgb(t / "png/rec/rgb" / ("000" + std::to_string(k) + ".png"), acquisition_colour(k));
  const Discovery bags = discover_dataset(t / "bags");
  const SequenceSource s = only_sequence(bags);
  EXPECT_EQ(s.id, "rec");
  EXPECT_EQ(s.form, SequenceForm::kBag);
  ASSERT_EQ(s.frames.size(), 3u);
  EXPECT_EQ(s.frames[0].stem, "0000");
  EXPECT_EQ(s.frames[2].stem, "0002");
  EXPECT_EQ(s.frames[1].bag->depth_ns.size(), 3u);
  EXPECT_EQ(s.bag->depth_topic, "/camera/depth/image_rect_raw");
  EXPECT_EQ(s.bag->colour_topic, "/camera/color/image_raw");  // found: the one colour topic
  EXPECT_EQ(s.camera_origin, CameraOrigin::kRecording);
  EXPECT_EQ(s.camera_source, "camera_info topic /camera/depth/camera_info of rec.bag");
  EXPECT_DOUBLE_EQ(s.camera.fx, 61.5);
  EXPECT_DOUBLE_EQ(s.camera.cy, 17.2);
  EXPECT_DOUBLE_EQ(s.camera.depth_scale, 0.001) << "16UC1: millimetres (REP 118)";
  EXPECT_FALSE(s.colour_camera);
  const SequenceSource p = only_sequence(discover_dataset(t / "png"));
  for (std::size_t k = 0; k < 3; ++k) {
    const Frame a = load_frame(s, k, FilterConfig{}), b = load_frame(p, k, FilterConfig{});
    EXPECT_EQ(a.depth_source, "bag-burst");
    EXPECT_EQ(a.depth, b.depth) << "acquisition " << k;
    EXPECT_EQ(a.rgb, b.rgb) << "acquisition " << k;
    EXPECT_TRUE(a.rgb_registered) << "no input file holds it: the build writes rgb/";
  }
  // Loading in parallel (each call opens the bag) gives the same frames.
  std::vector<DepthImage> parallel(3);
  tbb::parallel_for(std::size_t{0}, std::size_t{3},
                    [&](std::size_t k) { parallel[k] = load_frame(s, k, FilterConfig{}).depth; });
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(parallel[k], load_frame(s, k, FilterConfig{}).depth);
}

TEST(BagInput, MarkerTopicFloatDepthAndBgr) {
  TempDir t;
  {
    rosbag::Bag bag(test::new_bag(t / "rec.bag"), rosbag::bagmode::Write);
    // Continuous 10 Hz streams; markers at 1.0, 3.0 and 5.0 s; what comes before the first is not used.
    for (int i = 0; i < 70; ++i) {
      const double time = 0.05 + i / 10.0;
      const int k = time < 1.0 ? 0 : time < 3.0 ? 0 : time < 5.0 ? 1 : 2;
      DepthImage d = in_millimetres(burst_depth(k, i % 3));
      d(1, 1) = std::numeric_limits<float>::quiet_NaN();  // REP 117: NaN, ±Inf: no depth
      d(2, 1) = std::numeric_limits<float>::infinity();
      bag.write("/depth", test::bag_time(time), test::depth32_message(d));
      bag.write("/colour", test::bag_time(time), test::colour_message(acquisition_colour(k), "bgr8"));
    }
    for (double m : {1.0, 3.0, 5.0}) bag.write("/gtbuild/acquire", test::bag_time(m), std_msgs::Empty());
  }
  DiscoveryOptions o;
  o.bag.grouping = BagGrouping::marker;
  o.bag.marker_topic = "/gtbuild/acquire";
  o.bag.burst_frames = 4;
  const SequenceSource s = only_sequence(discover_dataset(t.path(), o));
  ASSERT_EQ(s.frames.size(), 3u);
  EXPECT_EQ(s.bag->depth_encoding, "32FC1");
  EXPECT_EQ(s.bag->colour_encoding, "bgr8");
  EXPECT_EQ(s.camera_origin, CameraOrigin::kDefault) << "no camera_info: the default (and its warning)";
  for (std::size_t k = 0; k < 3; ++k) {
    ASSERT_EQ(s.frames[k].bag->depth_ns.size(), 4u) << "Bag.BurstFrames";
    EXPECT_EQ(s.frames[k].bag->depth_ns.front(), static_cast<std::int64_t>(test::bag_time(1.05 + 2.0 * k).toNSec()));
  }
  const Frame f = load_frame(s, 1, FilterConfig{});
  EXPECT_EQ(f.depth(1, 1), 0.0f);
  EXPECT_EQ(f.depth(2, 1), 0.0f);
  EXPECT_EQ(f.depth(7, 30), 0.0f);
  EXPECT_NEAR(f.depth(10, 10), 1.3f, 0.0025f);
  EXPECT_NEAR(f.depth(30, 20), 1.5f, 0.0025f);
  EXPECT_EQ(f.rgb, acquisition_colour(1)) << "bgr8 read as colour";
  // Without Bag.BurstFrames: every depth image until the next marker (20 at 10 Hz).
  o.bag.burst_frames = 0;
  EXPECT_EQ(only_sequence(discover_dataset(t.path(), o)).frames[0].bag->depth_ns.size(), 20u);
  // Pause grouping of the same bag: one continuous acquisition.
  EXPECT_EQ(only_sequence(discover_dataset(t.path())).frames.size(), 1u);
}

TEST(BagInput, RealSenseRecording) {
  // The layout of librealsense's recorder: streams under /device_0/sensor_<i>/<Stream>_<j>/,
  // intrinsics in info/camera_info, extrinsics in tf/<reference>, the depth unit an option.
  TempDir t;
  const test::RgbdScene scene;
  // The depth stream's pose from a reference stream, and the colour's: depth-to-colour is the scene's.
  const Eigen::Matrix3d rd = Eigen::AngleAxisd(0.2, Eigen::Vector3d(0.3, 1.0, 0.1).normalized()).toRotationMatrix();
  const Eigen::Vector3d td(0.01, -0.02, 0.005);
  const Eigen::Matrix3d rc = scene.colour_camera.rotation * rd;
  const Eigen::Vector3d tc = scene.colour_camera.rotation * td + scene.colour_camera.translation;
  const double units = 0.0001;
  {
    rosbag::Bag bag(test::new_bag(t / "d435.bag"), rosbag::bagmode::Write);
    std_msgs::Float32 u;
    u.data = static_cast<float>(units);
    bag.write("/device_0/sensor_0/option/Depth Units/value", test::bag_time(0), u);
    bag.write("/device_0/sensor_0/Depth_0/info/camera_info", test::bag_time(0),
              test::camera_info(scene.depth_camera, "Brown Conrady"));
    bag.write("/device_0/sensor_1/Color_0/info/camera_info", test::bag_time(0),
              test::camera_info(scene.colour_camera.intrinsics, "Brown Conrady"));
    bag.write("/device_0/sensor_0/Depth_0/tf/0", test::bag_time(0), test::transform_message(rd, td));
    bag.write("/device_0/sensor_1/Color_0/tf/0", test::bag_time(0), test::transform_message(rc, tc));
    sensor_msgs::Image ir;  // an 8-bit infrared stream: neither depth nor colour
    ir.width = ir.height = 8;
    ir.encoding = "8UC1";
    ir.step = 8;
    ir.data.assign(64, 9);
    bag.write("/device_0/sensor_0/Infrared_1/image/data", test::bag_time(0.5), ir);
    bag.write("/device_0/sensor_0/Depth_0/image/data", test::bag_time(0.5),
              test::depth16_message(scene.depth(), units, "mono16"));
    bag.write("/device_0/sensor_1/Color_0/image/data", test::bag_time(0.51), test::colour_message(scene.colour()));
  }
  const SequenceSource s = only_sequence(discover_dataset(t.path()));
  EXPECT_EQ(s.bag->depth_topic, "/device_0/sensor_0/Depth_0/image/data");
  EXPECT_EQ(s.bag->colour_topic, "/device_0/sensor_1/Color_0/image/data");
  EXPECT_DOUBLE_EQ(s.camera.depth_scale, units) << "the recording's Depth Units";
  EXPECT_DOUBLE_EQ(s.camera.fx, scene.depth_camera.fx);
  EXPECT_EQ(s.camera.width, scene.depth_camera.width);
  EXPECT_DOUBLE_EQ(s.camera.distortion.k1, scene.depth_camera.distortion.k1);
  EXPECT_DOUBLE_EQ(s.camera.distortion.k3, scene.depth_camera.distortion.k3);
  ASSERT_TRUE(s.colour_camera) << "camera_info and tf of both streams: colour is registered";
  EXPECT_LT((s.colour_camera->rotation - scene.colour_camera.rotation).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((s.colour_camera->translation - scene.colour_camera.translation).norm(), 1e-9);
  EXPECT_DOUBLE_EQ(s.colour_camera->intrinsics.distortion.k1, scene.colour_camera.intrinsics.distortion.k1);
  const Frame f = load_frame(s, 0, FilterConfig{});
  EXPECT_EQ(f.depth_source, "bag");
  ASSERT_TRUE(f.rgb.same_size(f.depth));
  EXPECT_EQ(f.rgb, register_colour(f.depth, s.camera, scene.colour(), *s.colour_camera));
  // And against the scene's answer: the colour of each clear pixel's point.
  int clear = 0, right = 0;
  for (int v = 0; v < f.rgb.height(); ++v)
    for (int u = 0; u < f.rgb.width(); ++u) {
      const auto e = scene.expected(u, v);
      if (!e.clear || e.kind != test::RgbdScene::Expected::kColour) continue;
      ++clear;
      right += f.rgb(u, v) == e.colour;
    }
  EXPECT_GT(clear, 5000);
  EXPECT_EQ(right, clear);
}

std::string failure_of(const fs::path& root, const DiscoveryOptions& o = {}) {
  const Discovery d = discover_dataset(root, o);
  if (d.failures.size() != 1) {
    ADD_FAILURE() << d.failures.size() << " failures, " << d.sequences.size() << " sequences";
    return "";
  }
  return d.failures[0].message;
}

TEST(BagInput, ErrorsNameTheBagAndTheTopic) {
  TempDir t;
  {
    rosbag::Bag bag(test::new_bag(t / "two/rec.bag"), rosbag::bagmode::Write);
    bag.write("/a/depth", test::bag_time(0), test::depth16_message(burst_depth(0, 0), 0.001));
    bag.write("/b/depth", test::bag_time(0), test::depth16_message(burst_depth(0, 0), 0.001));
  }
  std::string m = failure_of(t / "two");
  EXPECT_NE(m.find((t / "two/rec.bag").string()), std::string::npos) << m;
  EXPECT_NE(m.find("/a/depth (16UC1), /b/depth (16UC1)"), std::string::npos) << m;
  EXPECT_NE(m.find("Bag.DepthTopic"), std::string::npos) << m;
  DiscoveryOptions o;
  o.bag.depth_topic = "/b/depth";
  EXPECT_EQ(discover_dataset(t / "two", o).sequences.size(), 1u) << "named: no ambiguity";
  o.bag.depth_topic = "/c/depth";
  EXPECT_NE(failure_of(t / "two", o).find("Bag.DepthTopic /c/depth: no such topic"), std::string::npos);
  o = {};
  o.bag.depth_topic = "/a/depth";
  o.bag.grouping = BagGrouping::marker;
  o.bag.marker_topic = "/go";
  EXPECT_NE(failure_of(t / "two", o).find("Bag.MarkerTopic /go: no such topic"), std::string::npos);

  {
    rosbag::Bag bag(test::new_bag(t / "colour/rec.bag"), rosbag::bagmode::Write);
    for (int k = 0; k < 2; ++k)
      bag.write("/depth", test::bag_time(3.0 * k), test::depth16_message(burst_depth(k, 0), 0.001));
    bag.write("/rgb", test::bag_time(0.01), test::colour_message(acquisition_colour(0)));  // only for the first
  }
  m = failure_of(t / "colour");
  EXPECT_NE(m.find("acquisition 0001"), std::string::npos) << m;
  EXPECT_NE(m.find("no colour image on /rgb within 0.5 s"), std::string::npos) << m;
  o = {};
  o.bag.colour_topic = "none";
  EXPECT_EQ(discover_dataset(t / "colour", o).sequences.size(), 1u) << "Bag.ColourTopic none";
  o.bag.colour_topic = "/depth";
  EXPECT_NE(failure_of(t / "colour", o).find("Bag.ColourTopic /depth: encoding '16UC1'"), std::string::npos);

  {
    rosbag::Bag bag(test::new_bag(t / "nodepth/rec.bag"), rosbag::bagmode::Write);
    bag.write("/rgb", test::bag_time(0.01), test::colour_message(acquisition_colour(0)));
  }
  m = failure_of(t / "nodepth");
  EXPECT_NE(m.find("no depth image topic"), std::string::npos) << m;
  EXPECT_NE(m.find("/rgb (rgb8)"), std::string::npos) << m;

  write_ros_bag(t / "cut/rec.bag");
  Bytes b = read_file(t / "cut/rec.bag");
  b.resize(b.size() / 2);
  write_file_atomic(t / "cut/rec.bag", b);
  m = failure_of(t / "cut");
  EXPECT_NE(m.find("cannot read the ROS bag"), std::string::npos) << m;
  test::write_text(t / "junk/rec.bag", "not a bag");
  EXPECT_NE(failure_of(t / "junk").find("cannot read the ROS bag"), std::string::npos);

  // A truncated image message: named with its topic and time when loaded.
  {
    rosbag::Bag bag(test::new_bag(t / "short/rec.bag"), rosbag::bagmode::Write);
    sensor_msgs::Image im = test::depth16_message(burst_depth(0, 0), 0.001);
    im.data.resize(im.data.size() - 10);
    bag.write("/depth", test::bag_time(0.25), im);
  }
  const SequenceSource s = only_sequence(discover_dataset(t / "short"));
  try {
    load_frame(s, 0, FilterConfig{});
    FAIL() << "a short message was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), (t / "short/rec.bag").string());
    EXPECT_NE(e.reason().find("topic /depth at 100.250000000 s"), std::string::npos) << e.reason();
    EXPECT_NE(e.reason().find("bytes of data"), std::string::npos) << e.reason();
  }
}

TEST(BagInput, DiscoveryIdsCamerasAndEditFiles) {
  TempDir t;
  write_ros_bag(t / "D/lab/rec1.bag");
  {
    rosbag::Bag bag(test::new_bag(t / "D/lab/rec2.bag"), rosbag::bagmode::Write);  // no camera_info
    bag.write("/depth", test::bag_time(0), test::depth16_message(burst_depth(0, 0), 0.001));
  }
  test::write_text(t / "D/lab/camera.json", R"({"fx": 70, "fy": 70, "cx": 24, "cy": 18, "depth_scale": 0.0005})");
  test::write_text(t / "D/lab/rec2.edits.json", R"({"edits": []})");
  test::write_sequence(t / "D/png/seq", {burst_depth(0, 0), burst_depth(1, 0)});
  const Discovery d = discover_dataset(t / "D");
  ASSERT_EQ(d.sequences.size(), 3u) << (d.failures.empty() ? "" : d.failures[0].message);
  EXPECT_EQ(d.sequences[0].id, "lab/rec1");
  EXPECT_EQ(d.sequences[1].id, "lab/rec2");
  EXPECT_EQ(d.sequences[2].id, "png/seq");
  // rec1 has camera_info: it replaces camera.json; rec2 has none: camera.json's, with its depth scale.
  EXPECT_EQ(d.sequences[0].camera_origin, CameraOrigin::kRecording);
  EXPECT_TRUE(d.sequences[0].camera_file.empty()) << "camera.json is no input of rec1";
  EXPECT_DOUBLE_EQ(d.sequences[0].camera.depth_scale, 0.001);
  EXPECT_EQ(d.sequences[1].camera_origin, CameraOrigin::kFile);
  EXPECT_DOUBLE_EQ(d.sequences[1].camera.fx, 70.0);
  EXPECT_DOUBLE_EQ(d.sequences[1].camera.depth_scale, 0.0005);
  EXPECT_EQ(d.sequences[1].camera_file, (t / "D/lab/camera.json").string());
  ASSERT_TRUE(d.sequences[1].edits);
  EXPECT_EQ(*d.sequences[1].edits, t / "D/lab/rec2.edits.json");
  EXPECT_FALSE(d.sequences[0].edits);
  // A bag given as the dataset: a dataset of that one sequence.
  const SequenceSource one = only_sequence(discover_dataset(t / "D/lab/rec1.bag"));
  EXPECT_EQ(one.id, "rec1");
  EXPECT_EQ(one.frames.size(), 3u);
  // A bag beside a sequence directory of its name would share its output path.
  write_ros_bag(t / "D/png/seq.bag");
  const Discovery clash = discover_dataset(t / "D");
  ASSERT_EQ(clash.failures.size(), 1u);
  EXPECT_NE(clash.failures[0].message.find("also that of"), std::string::npos) << clash.failures[0].message;
}

#else  // GTBUILD_ROSBAG

TEST(BagInput, WithoutSupportABagIsAFailedSequenceThatSaysSo) {
  TempDir t;
  test::write_text(t / "D/rec.bag", "#ROSBAG V2.0\n");
  test::write_sequence(t / "D/seq", {test::flat(8, 8, 1.0f), test::flat(8, 8, 1.0f)});
  const Discovery d = discover_dataset(t / "D");
  EXPECT_FALSE(bag_support());
  ASSERT_EQ(d.sequences.size(), 1u) << "the other sequence is built";
  ASSERT_EQ(d.failures.size(), 1u);
  EXPECT_EQ(d.failures[0].id, "rec");
  EXPECT_NE(d.failures[0].message.find("has no ROS bag support"), std::string::npos) << d.failures[0].message;
  EXPECT_NE(d.failures[0].message.find((t / "D/rec.bag").string()), std::string::npos) << d.failures[0].message;
}

#endif  // GTBUILD_ROSBAG

}  // namespace
}  // namespace gtbuild

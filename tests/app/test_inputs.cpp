// The input forms of issue 21, built by the gtbuild program as a user runs it:
// float depth in TIFF, colour of another size registered through camera.json,
// ROS bags, no silent default camera, and `gtbuild config --explain`.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "gtbuild/core/registration.hpp"
#include "gtbuild/io/dataset.hpp"
#include "gtbuild/io/frame_loader.hpp"
#include "gtbuild/io/image_io.hpp"
#include "rgbd_scene.hpp"
#include "test_support.hpp"
#ifdef GTBUILD_ROSBAG
#include "bag_writer.hpp"
#endif

namespace gtbuild {
namespace {

using test::paint;
using test::q;
using test::run_gtbuild;
using test::RunResult;
using test::TempDir;
namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr int W = 80, H = 60;
const std::string kSmall = " --set GT.minConnectedComponentSize=20 --set Output.Report=false";

std::vector<DepthImage> two_boxes() {
  DepthImage f0 = test::flat(W, H, 1.5f), f1 = f0, f2;
  paint(f1, 10, 10, 50, 40, 1.3f);
  f2 = f1;
  paint(f2, 40, 20, 70, 55, 1.1f);
  return {f0, f1, f2};
}

std::map<std::string, LabelImage> labels_of(const fs::path& dir) {
  std::map<std::string, LabelImage> m;
  for (const auto& e : fs::directory_iterator(dir / "labels"))
    m[e.path().filename().string()] = test::read_labels(e.path());
  return m;
}

const std::string kCamera = R"({"fx": 70, "fy": 70, "cx": 39.5, "cy": 29.5, "depth_scale": 0.001})";

TEST(Inputs, FloatTiffDepthBuildsLikeItsPng) {
  TempDir t;
  const std::vector<DepthImage> frames = two_boxes();
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const std::string stem = "000" + std::to_string(k);
    test::write_depth(t / "png/seq/depth" / (stem + ".png"), frames[k]);
    write_file_atomic(t / "tif/seq/depth" / (stem + ".tif"), encode_depth_tiff(frames[k]));
  }
  test::write_text(t / "png/seq/camera.json", kCamera);
  test::write_text(t / "tif/seq/camera.json", kCamera);
  ASSERT_EQ(run_gtbuild("build " + q(t / "png") + " --out " + q(t / "a") + kSmall).status, 0);
  const RunResult r = run_gtbuild("build " + q(t / "tif") + " --out " + q(t / "b") + kSmall);
  ASSERT_EQ(r.status, 0) << r.output;
  const auto a = labels_of(t / "a/seq"), b = labels_of(t / "b/seq");
  ASSERT_EQ(a.size(), 3u);
  EXPECT_TRUE(a == b);
  EXPECT_EQ(test::count(b.at("0002.png"), 3), 30 * 35);  // the second box, whole
}

/// Two acquisitions of tests/support/rgbd_scene.hpp (the wall, then the box in
/// front of it), colour at 300x240 for a 160x120 depth camera with lens distortion.
void write_registered_sequence(const fs::path& seq, bool with_colour_camera) {
  const test::RgbdScene scene;
  const DepthImage wall(160, 120, static_cast<float>(test::RgbdScene::kWall));  // a plane z = const: every ray
  test::write_depth(seq / "depth/0000.png", wall);
  test::write_depth(seq / "depth/0001.png", scene.depth());
  test::write_rgb(seq / "rgb/0000.png", scene.colour());
  test::write_rgb(seq / "rgb/0001.png", scene.colour());
  const CameraIntrinsics& d = scene.depth_camera;
  const CameraIntrinsics& c = scene.colour_camera.intrinsics;
  auto lens = [](const CameraIntrinsics& k) {
    char buf[400];
    std::snprintf(
        buf, sizeof buf,
        R"("fx": %.17g, "fy": %.17g, "cx": %.17g, "cy": %.17g, "width": %d, "height": %d, "distortion": [%.17g, %.17g, %.17g, %.17g, %.17g])",
        k.fx, k.fy, k.cx, k.cy, k.width, k.height, k.distortion.k1, k.distortion.k2, k.distortion.p1, k.distortion.p2,
        k.distortion.k3);
    return std::string(buf);
  };
  std::string text = "{" + lens(d) + R"(, "depth_scale": 0.001)";
  if (with_colour_camera) {
    const Eigen::Matrix3d& rot = scene.colour_camera.rotation;
    const Eigen::Vector3d& tr = scene.colour_camera.translation;
    char ext[600];
    std::snprintf(
        ext, sizeof ext,
        R"("depth_to_colour": {"rotation": [[%.17g, %.17g, %.17g], [%.17g, %.17g, %.17g], [%.17g, %.17g, %.17g]], "translation": [%.17g, %.17g, %.17g]})",
        rot(0, 0), rot(0, 1), rot(0, 2), rot(1, 0), rot(1, 1), rot(1, 2), rot(2, 0), rot(2, 1), rot(2, 2), tr.x(),
        tr.y(), tr.z());
    text += ", \"colour\": {" + lens(c) + "}, " + ext;
  }
  test::write_text(seq / "camera.json", text + "}");
}

TEST(Inputs, ColourOfAnotherSizeIsRegisteredToTheDepth) {
  TempDir t;
  write_registered_sequence(t / "data/seq", true);
  const RunResult r =
      run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + kSmall + " --set Output.Clouds=true");
  ASSERT_EQ(r.status, 0) << r.output;
  // The registered colour is an output (no input file holds it), at the depth's size.
  const fs::path rgb = t / "out/seq/rgb/0001.png";
  ASSERT_TRUE(fs::exists(rgb));
  const RgbImage written = decode_rgb(read_file(rgb), rgb.string());
  const SequenceSource s = discover_dataset(t / "data").sequences.at(0);
  const Frame f = load_frame(s, 1, FilterConfig{});
  EXPECT_TRUE(f.rgb_registered);
  EXPECT_EQ(written, f.rgb);
  const test::RgbdScene scene;
  int clear = 0, right = 0;
  for (int v = 0; v < 120; ++v)
    for (int u = 0; u < 160; ++u) {
      const auto e = scene.expected(u, v, 0.02);  // 2 cm: the millimetre depth PNG moves points a little
      if (!e.clear || e.kind != test::RgbdScene::Expected::kColour) continue;
      ++clear;
      right += written(u, v) == e.colour;
    }
  EXPECT_GT(clear, 3000);
  EXPECT_EQ(right, clear);
  // coco.json points at it; the box is labelled 2.
  const json coco = json::parse(test::slurp(t / "out/seq/coco.json"));
  EXPECT_EQ(coco["images"][1]["file_name"], "rgb/0001.png");
  EXPECT_EQ(coco["images"][1]["file_root"], "output");
  EXPECT_EQ(coco["images"][1]["width"], 160);
  EXPECT_GT(test::count(test::read_labels(t / "out/seq/labels/0001.png"), 2), 1000);
  EXPECT_TRUE(fs::exists(t / "out/seq/clouds/0001.pcd"));

  // Without the colour camera the sizes must match: a named error, the other sequence unaffected.
  write_registered_sequence(t / "data2/bad", false);
  test::write_sequence(t / "data2/good", two_boxes());
  const RunResult bad = run_gtbuild("build " + q(t / "data2") + " --out " + q(t / "out2") + kSmall);
  EXPECT_EQ(bad.status, 1) << bad.output;
  EXPECT_NE(bad.output.find("data2/bad/rgb/0000.png: size 300x240 differs from the depth's 160x120"), std::string::npos)
      << bad.output;
  EXPECT_NE(bad.output.find("\"colour\" and \"depth_to_colour\""), std::string::npos) << bad.output;
  EXPECT_TRUE(fs::exists(t / "out2/good/labels/0002.png"));
}

TEST(Inputs, DefaultCameraIsNeverSilent) {
  TempDir t;
  test::write_sequence(t / "data/calibrated", two_boxes());
  test::write_text(t / "data/calibrated/camera.json", kCamera);
  test::write_sequence(t / "data/uncalibrated", two_boxes());
  const std::string build =
      "build " + q(t / "data") + " --out " + q(t / "out") + " --set GT.minConnectedComponentSize=20";
  const RunResult r = run_gtbuild(build);
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string warning = "uncalibrated: no camera.json: the Kinect v1 default intrinsics are used";
  EXPECT_NE(r.output.find("gtbuild: warning: " + warning), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("warning: calibrated:"), std::string::npos) << "only the sequence without a camera";
  // In the statistics: the sequence's and the corpus's.
  const json stats = json::parse(test::slurp(t / "out/uncalibrated/stats.json"));
  ASSERT_EQ(stats["warnings"].size(), 1u);
  EXPECT_NE(stats["warnings"][0].get<std::string>().find("Kinect v1 default"), std::string::npos);
  EXPECT_EQ(stats["camera"]["source"], "default (Kinect v1)");
  EXPECT_TRUE(json::parse(test::slurp(t / "out/calibrated/stats.json"))["warnings"].empty());
  const json corpus = json::parse(test::slurp(t / "out/dataset_stats.json"));
  ASSERT_EQ(corpus["warnings"].size(), 1u);
  EXPECT_EQ(corpus["warnings"][0].get<std::string>().rfind(warning, 0), 0u);
  // On the report, and in the run log.
  EXPECT_NE(test::slurp(t / "out/report/index.html").find("Kinect v1 default intrinsics"), std::string::npos);
  std::string log;
  for (const auto& e : fs::directory_iterator(t / "out/logs")) log += test::slurp(e.path());
  bool logged = false;
  std::istringstream lines(log);
  for (std::string line; std::getline(lines, line);) {
    const json j = json::parse(line);
    if (j["event"] == "built" && j["sequence"] == "uncalibrated")
      logged = j.contains("warnings") && j["warnings"][0].get<std::string>().find("Kinect v1") != std::string::npos;
  }
  EXPECT_TRUE(logged) << log;
  // A second run reuses the output: still warned.
  const RunResult again = run_gtbuild(build);
  EXPECT_NE(again.output.find("gtbuild: warning: " + warning), std::string::npos) << again.output;
}

TEST(Inputs, ConfigExplainSaysWhereEachCameraCameFrom) {
  TempDir t;
  test::write_sequence(t / "D/lab/seq1", two_boxes());
  test::write_text(t / "D/lab/camera.json", kCamera);
  test::write_sequence(t / "D/field/seq2", two_boxes());
  write_registered_sequence(t / "D/lab/seq3", true);
  const RunResult r = run_gtbuild("config --explain " + q(t / "D") + " --set GT.MaxDist=1.4");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("configuration: the built-in defaults, then --set GT.MaxDist=1.4"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("lab/seq1 (png, 3 frames)\n  camera: " + (t / "D/lab/camera.json").string()),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("field/seq2 (png, 3 frames)\n  camera: default (Kinect v1)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("  warning: no camera.json: the Kinect v1 default intrinsics are used"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("lab/seq3 (png, 2 frames)\n  camera: " + (t / "D/lab/seq3/camera.json").string() +
                          ", with lens distortion"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("  colour: rgb/, registered to the depth through the colour camera"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("1 sequences use the default camera"), std::string::npos) << r.output;
}

#ifdef GTBUILD_ROSBAG

DepthImage burst_depth(int k, int n) {
  DepthImage d = two_boxes()[static_cast<std::size_t>(k)];
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) d(u, v) += 0.001f * static_cast<float>((u * 3 + v * 5 + n * 7) % 5 - 2);
  return d;
}

/// A recording of the three acquisitions of two_boxes(): bursts of 5 at 15 Hz, 3 s apart.
void write_bag(const fs::path& file) {
  rosbag::Bag bag(test::new_bag(file), rosbag::bagmode::Write);
  CameraIntrinsics c;
  c.fx = c.fy = 70;
  c.cx = 39.5;
  c.cy = 29.5;
  c.width = W;
  c.height = H;
  bag.write("/camera/depth/camera_info", test::bag_time(0.0), test::camera_info(c));
  for (int k = 0; k < 3; ++k)
    for (int n = 0; n < 5; ++n)
      bag.write("/camera/depth/image_rect_raw", test::bag_time(1.0 + 3.0 * k + n / 15.0),
                test::depth16_message(burst_depth(k, n), 0.001));
}

TEST(Inputs, BagBuildsLikeItsRawPngSequence) {
  TempDir t;
  write_bag(t / "rec.bag");
  for (int k = 0; k < 3; ++k)
    for (int n = 0; n < 5; ++n) {
      const std::string stem = "000" + std::to_string(k);
      test::write_depth(t / "png/rec/depth" / (stem + ".png"), burst_depth(k, 0));
      test::write_depth(t / "png/rec/raw" / stem / (std::to_string(n) + ".png"), burst_depth(k, n));
    }
  test::write_text(t / "png/rec/camera.json", kCamera);
  // The bag given as the dataset.
  const RunResult r = run_gtbuild("build " + q(t / "rec.bag") + " --out " + q(t / "a") + kSmall);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("warning"), std::string::npos) << "camera_info: no default camera\n" << r.output;
  ASSERT_EQ(run_gtbuild("build " + q(t / "png") + " --out " + q(t / "b") + kSmall).status, 0);
  const auto a = labels_of(t / "a/rec"), b = labels_of(t / "b/rec");
  ASSERT_EQ(a.size(), 3u);
  EXPECT_TRUE(a == b);
  const json stats = json::parse(test::slurp(t / "a/rec/stats.json"));
  EXPECT_EQ(stats["camera"]["source"], "camera_info topic /camera/depth/camera_info of rec.bag");
  EXPECT_EQ(stats["frame_stats"][1]["depth_source"], "bag-burst");
  // No input file holds a bag's depth: the output does (depth/<stem>.png, mm), and COCO points at it.
  const json coco = json::parse(test::slurp(t / "a/rec/coco.json"));
  EXPECT_EQ(coco["images"][1]["depth_file_name"], "depth/0001.png");
  EXPECT_EQ(coco["images"][1]["depth_file_root"], "output");
  EXPECT_EQ(coco["images"][1]["depth_scale"], 0.001);
  const DepthImage written = decode_depth_png(read_file(t / "a/rec/depth/0001.png"), 0.001, "depth/0001.png");
  const DepthImage truth = two_boxes()[1];  // the burst's offsets average to zero
  ASSERT_TRUE(written.same_size(truth));
  double worst = 0.0;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) worst = std::max(worst, std::abs(static_cast<double>(written(u, v) - truth(u, v))));
  EXPECT_LE(worst, 0.0011) << "the labelled (burst-averaged) depth, in millimetres";
  EXPECT_FALSE(fs::exists(t / "b/rec/depth")) << "a PNG sequence's depth stays in the dataset";
  // A directory of bags: one sequence each; the second build reuses both.
  write_bag(t / "D/site/rec1.bag");
  write_bag(t / "D/site/rec2.bag");
  const std::string build = "build " + q(t / "D") + " --out " + q(t / "c") + kSmall;
  ASSERT_EQ(run_gtbuild(build).status, 0);
  EXPECT_TRUE(labels_of(t / "c/site/rec2") == b);
  ASSERT_EQ(run_gtbuild(build).status, 0);
  EXPECT_EQ(json::parse(test::slurp(t / "c/dataset_stats.json"))["run"]["sequences"]["skipped"], 2);
  // Bag.* items reach discovery: a pause longer than the gaps makes one acquisition.
  const RunResult one = run_gtbuild("config --explain " + q(t / "D") + " --set Bag.Pause=5");
  EXPECT_NE(one.output.find("site/rec1 (bag, 1 frames)"), std::string::npos) << one.output;
  EXPECT_NE(one.output.find("  depth: topic /camera/depth/image_rect_raw (16UC1)"), std::string::npos) << one.output;
}

#endif  // GTBUILD_ROSBAG

}  // namespace
}  // namespace gtbuild

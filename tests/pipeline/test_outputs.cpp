// Labelled clouds (PCD) and meshes (PLY) of every frame, read back with PCL.
#include <gtest/gtest.h>
#include <pcl/PolygonMesh.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "gtbuild/io/pcd_io.hpp"
#include "gtbuild/io/ply_io.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "outputs_fixture.hpp"

namespace gtbuild {
namespace {

using test::kOutH;
using test::kOutW;
using test::TempDir;
namespace fs = std::filesystem;

BuildOptions fixture_options(const fs::path& data, const fs::path& out) {
  BuildOptions o;
  o.dataset = data;
  o.out = out;
  o.config.label.min_component_size = 50;
  o.progress = false;
  return o;
}

// ---------------------------------------------------------------- clouds

TEST(OutputsCloud, OrganizedWithIntrinsicsColourLabelsAndNaN) {
  TempDir t;
  test::write_fixture_sequence(t / "data/seq");
  BuildOptions o = fixture_options(t / "data", t / "out");
  o.config.output.clouds = true;
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);  // the reference reader below
  const BuildResult r = run_build(o);
  ASSERT_EQ(r.exit_code(), 0);
  const CameraIntrinsics cam = test::fixture_camera();
  const std::vector<DepthImage> depth = test::fixture_frames();
  for (int k = 0; k < 3; ++k) {
    const std::string stem = "000" + std::to_string(k);
    const fs::path file = t / ("out/seq/clouds/" + stem + ".pcd");
    // The header says binary_compressed, organized.
    const std::string head = test::slurp(file).substr(0, 400);
    EXPECT_NE(head.find("DATA binary_compressed"), std::string::npos) << head;
    EXPECT_NE(head.find("FIELDS x y z rgba label"), std::string::npos) << head;
    pcl::PointCloud<pcl::PointXYZRGBL> cloud;
    ASSERT_EQ(pcl::io::loadPCDFile(file.string(), cloud), 0) << file;
    ASSERT_EQ(cloud.width, static_cast<std::uint32_t>(kOutW));
    ASSERT_EQ(cloud.height, static_cast<std::uint32_t>(kOutH));
    EXPECT_FALSE(cloud.is_dense);
    const LabelImage labels = test::read_labels(t / ("out/seq/labels/" + stem + ".png"));
    const RgbImage rgb = test::fixture_rgb(k);
    int nan = 0, labelled_objects = 0;
    for (int v = 0; v < kOutH; ++v)
      for (int u = 0; u < kOutW; ++u) {
        const pcl::PointXYZRGBL& p = cloud.at(u, v);
        const float z = depth[static_cast<std::size_t>(k)](u, v);
        if (z == 0.0f) {
          EXPECT_TRUE(std::isnan(p.x) && std::isnan(p.y) && std::isnan(p.z)) << u << "," << v;
          ++nan;
        } else {
          // x = (u - cx) z / fx, y = (v - cy) z / fy with the sequence's camera.json.
          EXPECT_NEAR(p.z, z, 1e-6);
          EXPECT_NEAR(p.x, (u - cam.cx) * z / cam.fx, 1e-5);
          EXPECT_NEAR(p.y, (v - cam.cy) * z / cam.fy, 1e-5);
        }
        ASSERT_EQ(p.label, labels(u, v)) << u << "," << v;
        labelled_objects += p.label >= 2;
        EXPECT_EQ(p.r, rgb(u, v).r);
        EXPECT_EQ(p.g, rgb(u, v).g);
        EXPECT_EQ(p.b, rgb(u, v).b);
      }
    EXPECT_EQ(nan, 8 * 6);  // the hole
    // Beyond d_max: a point (defined) with label 0.
    EXPECT_FALSE(std::isnan(cloud.at(75, 5).z));
    EXPECT_EQ(cloud.at(75, 5).label, 0u);
    EXPECT_EQ(labelled_objects, k == 0 ? 0 : k == 1 ? 40 * 30 : 40 * 30 - 10 * 20 + 30 * 35);
  }
}

TEST(OutputsCloud, OffByDefault) {
  TempDir t;
  test::write_fixture_sequence(t / "data/seq");
  const BuildResult r = run_build(fixture_options(t / "data", t / "out"));
  ASSERT_EQ(r.exit_code(), 0);
  EXPECT_FALSE(fs::exists(t / "out/seq/clouds"));
  EXPECT_FALSE(fs::exists(t / "out/seq/meshes"));
  EXPECT_TRUE(fs::exists(t / "out/coco.json"));
  EXPECT_TRUE(fs::exists(t / "out/report/index.html"));
}

// ---------------------------------------------------------------- meshes: the rule

/// z of a vertex back in pixel terms: the mesh keeps the defined pixels in row-major order.
std::vector<std::pair<int, int>> defined_pixels(const DepthImage& d) {
  std::vector<std::pair<int, int>> px;
  for (int v = 0; v < d.height(); ++v)
    for (int u = 0; u < d.width(); ++u)
      if (d(u, v) > 0.0f) px.emplace_back(u, v);
  return px;
}

TEST(OutputsMesh, FlatGridHasTwoTrianglesPerBlock) {
  const DepthImage d(4, 3, 1.0f);
  const LabelledMesh m = mesh_from_depth(d, {}, {}, CameraIntrinsics{}, 0.01);
  EXPECT_EQ(m.vertices.size(), 12u);
  EXPECT_EQ(m.faces.size(), 2u * 3 * 2);
  // Every triangle faces the camera: its normal points to -z (towards the origin).
  for (const auto& f : m.faces) {
    const auto& a = m.vertices[static_cast<std::size_t>(f[0])];
    const auto& b = m.vertices[static_cast<std::size_t>(f[1])];
    const auto& c = m.vertices[static_cast<std::size_t>(f[2])];
    const Eigen::Vector3f n = (Eigen::Vector3f(b.x, b.y, b.z) - Eigen::Vector3f(a.x, a.y, a.z))
                                  .cross(Eigen::Vector3f(c.x, c.y, c.z) - Eigen::Vector3f(a.x, a.y, a.z));
    EXPECT_LT(n.z(), 0.0f);
  }
  // Grey without colour, label 0 without labels.
  EXPECT_EQ(m.vertices[5].colour, (Rgb{128, 128, 128}));
  EXPECT_EQ(m.vertices[5].label, 0u);
}

TEST(OutputsMesh, HolesAndJumpsCutTriangles) {
  // 3x3 pixels; the centre undefined: each of the 4 blocks loses the triangles that use it.
  DepthImage hole(3, 3, 1.0f);
  hole(1, 1) = 0.0f;
  // Block (0,0): a=(0,0) b=(1,0) c=(0,1) d=(1,1)=hole -> only (a,c,b).
  // Block (1,0): a=(1,0) b=(2,0) c=(1,1)=hole -> none (both use c).
  // Block (0,1): a=(0,1) b=(1,1)=hole -> none.
  // Block (1,1): a=(1,1)=hole b=(2,1) c=(1,2) d=(2,2) -> only (b,c,d).
  const LabelledMesh mh = mesh_from_depth(hole, {}, {}, CameraIntrinsics{}, 0.01);
  EXPECT_EQ(mh.vertices.size(), 8u);
  EXPECT_EQ(mh.faces.size(), 2u);

  // A step of 5 cm between columns 1 and 2 of a 4x2 image: jump 3 cm cuts the middle block, 6 cm keeps it.
  DepthImage step(4, 2, 1.0f);
  for (int v = 0; v < 2; ++v) step(2, v) = step(3, v) = 1.05f;
  EXPECT_EQ(mesh_from_depth(step, {}, {}, CameraIntrinsics{}, 0.03).faces.size(), 4u);
  EXPECT_EQ(mesh_from_depth(step, {}, {}, CameraIntrinsics{}, 0.06).faces.size(), 6u);
  EXPECT_THROW(mesh_from_depth(step, {}, {}, CameraIntrinsics{}, 0.0), std::invalid_argument);
  EXPECT_THROW(mesh_from_depth(step, {}, LabelImage(3, 2), CameraIntrinsics{}, 0.03), std::invalid_argument);
}

TEST(OutputsMesh, NoTriangleSpansAJumpOnTheFixture) {
  const std::vector<DepthImage> frames = test::fixture_frames();
  const DepthImage& d = frames[2];
  const double jump = 0.03;
  const LabelledMesh m = mesh_from_depth(d, {}, {}, test::fixture_camera(), jump);
  const auto px = defined_pixels(d);
  ASSERT_EQ(m.vertices.size(), px.size());
  // Reference count: every 2x2 block's two triangles, kept when defined and flat enough.
  std::size_t expected = 0;
  auto ok = [&](int u0, int v0, int u1, int v1, int u2, int v2) {
    const float a = d(u0, v0), b = d(u1, v1), c = d(u2, v2);
    if (a <= 0 || b <= 0 || c <= 0) return false;
    return std::max({a, b, c}) - std::min({a, b, c}) <= static_cast<float>(jump);
  };
  for (int v = 0; v + 1 < d.height(); ++v)
    for (int u = 0; u + 1 < d.width(); ++u)
      expected += ok(u, v, u, v + 1, u + 1, v) + ok(u + 1, v, u, v + 1, u + 1, v + 1);
  EXPECT_EQ(m.faces.size(), expected);
  for (const auto& f : m.faces) {
    float lo = 1e9f, hi = -1e9f;
    for (int i = 0; i < 3; ++i) {
      const auto [u, v] = px[static_cast<std::size_t>(f[static_cast<std::size_t>(i)])];
      lo = std::min(lo, d(u, v));
      hi = std::max(hi, d(u, v));
    }
    EXPECT_LE(hi - lo, jump);
  }
  // The flat parts are meshed: far fewer faces lost than pixels on box edges would allow.
  EXPECT_GT(m.faces.size(), 2u * 79 * 59 * 8 / 10);
}

// ---------------------------------------------------------------- meshes: the file, read by PCL

TEST(OutputsMesh, BinaryPlyReadsBackWithPclPlyReader) {
  TempDir t;
  const std::vector<DepthImage> frames = test::fixture_frames();
  const DepthImage& d = frames[2];
  const RgbImage rgb = test::fixture_rgb(2);
  LabelImage labels(kOutW, kOutH, 1);
  for (int v = 0; v < kOutH; ++v)
    for (int u = 0; u < kOutW; ++u) labels(u, v) = static_cast<std::uint16_t>((u / 10) + 300 * (v / 30));
  const CameraIntrinsics cam = test::fixture_camera();
  const fs::path file = t / "m.ply";
  write_labelled_ply(file, d, rgb, labels, cam, 0.03);
  EXPECT_EQ(test::slurp(file).rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);

  pcl::PolygonMesh mesh;
  pcl::PLYReader reader;
  ASSERT_EQ(reader.read(file.string(), mesh), 0);
  const LabelledMesh expected = mesh_from_depth(d, rgb, labels, cam, 0.03);
  ASSERT_EQ(mesh.cloud.width * mesh.cloud.height, expected.vertices.size());
  ASSERT_EQ(mesh.polygons.size(), expected.faces.size());
  bool has_label = false;
  for (const auto& f : mesh.cloud.fields) has_label |= f.name == "label";
  ASSERT_TRUE(has_label);
  pcl::PointCloud<pcl::PointXYZRGBL> cloud;
  pcl::fromPCLPointCloud2(mesh.cloud, cloud);
  const auto px = defined_pixels(d);
  for (std::size_t i = 0; i < px.size(); ++i) {
    const auto [u, v] = px[i];
    const pcl::PointXYZRGBL& p = cloud[i];
    EXPECT_NEAR(p.z, d(u, v), 1e-6);
    EXPECT_NEAR(p.x, (u - cam.cx) * d(u, v) / cam.fx, 1e-5);
    EXPECT_NEAR(p.y, (v - cam.cy) * d(u, v) / cam.fy, 1e-5);
    ASSERT_EQ(p.label, labels(u, v)) << u << "," << v;
    ASSERT_EQ(p.r, rgb(u, v).r);
    ASSERT_EQ(p.g, rgb(u, v).g);
    ASSERT_EQ(p.b, rgb(u, v).b);
  }
  for (std::size_t i = 0; i < mesh.polygons.size(); ++i) {
    ASSERT_EQ(mesh.polygons[i].vertices.size(), 3u);
    for (int j = 0; j < 3; ++j)
      ASSERT_EQ(mesh.polygons[i].vertices[static_cast<std::size_t>(j)],
                static_cast<std::uint32_t>(expected.faces[i][static_cast<std::size_t>(j)]));
  }
}

TEST(OutputsMesh, BuildWritesOnePlyPerFrameWithTheLabels) {
  TempDir t;
  test::write_fixture_sequence(t / "data/seq");
  const test::RunResult r =
      test::run_gtbuild("--quiet build " + test::quoted(t / "data") + " --out " + test::quoted(t / "out") +
                        " --set GT.minConnectedComponentSize=50 --set Output.Meshes=true");
  ASSERT_EQ(r.status, 0) << r.output;
  for (int k = 0; k < 3; ++k) {
    const std::string stem = "000" + std::to_string(k);
    pcl::PolygonMesh mesh;
    ASSERT_EQ(pcl::io::loadPLYFile((t / ("out/seq/meshes/" + stem + ".ply")).string(), mesh), 0);
    pcl::PointCloud<pcl::PointXYZRGBL> cloud;
    pcl::fromPCLPointCloud2(mesh.cloud, cloud);
    const LabelImage labels = test::read_labels(t / ("out/seq/labels/" + stem + ".png"));
    const auto px = defined_pixels(test::fixture_frames()[static_cast<std::size_t>(k)]);
    ASSERT_EQ(cloud.size(), px.size());
    std::int64_t objects = 0;
    for (std::size_t i = 0; i < px.size(); ++i) {
      ASSERT_EQ(cloud[i].label, labels(px[i].first, px[i].second));
      objects += cloud[i].label >= 2;
    }
    EXPECT_EQ(objects, k == 0 ? 0 : k == 1 ? 1200 : 1000 + 1050);
  }
}

// ---------------------------------------------------------------- determinism

/// Every regular file under `root` but the run logs and the lock, relative path -> bytes.
std::map<std::string, std::string> tree(const fs::path& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    const std::string rel = fs::relative(e.path(), root).generic_string();
    if (!e.is_regular_file() || rel.rfind("logs/", 0) == 0 || rel.rfind(".gtbuild", 0) == 0) continue;
    out[rel] = test::slurp(e.path());
  }
  return out;
}

TEST(OutputsDeterminism, EveryOutputByteIdenticalWhateverThreads) {
  TempDir t;
  test::write_fixture_sequence(t / "data/a");
  test::write_fixture_sequence(t / "data/b/c", false);
  const std::string common = " --set GT.minConnectedComponentSize=50 --set Output.Clouds=true --set Output.Meshes=true";
  ASSERT_EQ(test::run_gtbuild("--quiet --threads 1 build " + test::quoted(t / "data") + " --out " +
                              test::quoted(t / "o1") + common)
                .status,
            0);
  ASSERT_EQ(test::run_gtbuild("--quiet --threads 2 build " + test::quoted(t / "data") + " --out " +
                              test::quoted(t / "o2") + common)
                .status,
            0);
  const auto a = tree(t / "o1"), b = tree(t / "o2");
  ASSERT_EQ(a.size(), b.size());
  int compared = 0;
  for (const auto& [name, bytes] : a) {
    ASSERT_TRUE(b.count(name)) << name;
    if (name == "report/run.html") continue;  // this run's times: the documented exception
    if (name == "dataset_stats.json") {
      auto ja = nlohmann::json::parse(bytes), jb = nlohmann::json::parse(b.at(name));
      ja.erase("run");
      jb.erase("run");
      EXPECT_EQ(ja, jb);
      continue;
    }
    EXPECT_EQ(bytes, b.at(name)) << name;
    ++compared;
  }
  EXPECT_TRUE(a.count("a/clouds/0002.pcd") && a.count("b/c/meshes/0001.ply") && a.count("coco.json") &&
              a.count("a/coco.json") && a.count("a/thumbs/0002.jpg") && a.count("report/index.html"));
  EXPECT_GE(compared, 2 * 3 * 5 + 2 + 5);
}

}  // namespace
}  // namespace gtbuild

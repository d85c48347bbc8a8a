// The OCID layout of a build (Output.OcidLayout, --layout ocid): each sequence
// also holds rgb/, depth/ (mm), label/ (OCID's values) and pcd/ (organized
// XYZRGBA), read back with PCL's PCD reader and gtbuild's own.
#include <gtest/gtest.h>

#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>

#include "gtbuild/io/image_io.hpp"
#include "gtbuild/io/ocid.hpp"
#include "gtbuild/io/pcd_io.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "outputs_fixture.hpp"

namespace gtbuild {
namespace {

namespace fs = std::filesystem;
using test::kOutH;
using test::kOutW;
using test::TempDir;

BuildOptions ocid_options(const fs::path& data, const fs::path& out) {
  BuildOptions o;
  o.dataset = data;
  o.out = out;
  o.config.label.min_component_size = 50;
  o.config.output.ocid_layout = true;
  o.progress = false;
  return o;
}

TEST(OcidLayout, EverySequenceHasTheFourFoldersWithTheSameStems) {
  TempDir t;
  test::write_fixture_sequence(t / "data/floor/seq01");
  test::write_fixture_sequence(t / "data/table/seq02");
  ASSERT_EQ(run_build(ocid_options(t / "data", t / "out")).exit_code(), 0);
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);  // the reference reader below
  const CameraIntrinsics cam = test::fixture_camera();
  const std::vector<DepthImage> depth = test::fixture_frames();
  for (const std::string seq : {"floor/seq01", "table/seq02"}) {
    const fs::path dir = t / "out" / seq;
    const bool table = seq.find("table") != std::string::npos;
    for (int k = 0; k < 3; ++k) {
      const std::string stem = "000" + std::to_string(k);
      // rgb/: the frame's colour.
      const RgbImage rgb = decode_rgb(read_file(dir / "rgb" / (stem + ".png")), stem);
      EXPECT_EQ(rgb, test::fixture_rgb(k));
      // depth/: millimetres.
      const DepthImage d = decode_depth_png(read_file(dir / "depth" / (stem + ".png")), 0.001, stem);
      for (std::size_t i = 0; i < d.size(); ++i) ASSERT_NEAR(d[i], depth[static_cast<std::size_t>(k)][i], 1e-6);
      // label/: the labels in OCID's values: objects one up in a table scene (2 = OCID's table, unused).
      const LabelImage labels = test::read_labels(dir / "labels" / (stem + ".png"));
      const LabelImage ocid = test::read_labels(dir / "label" / (stem + ".png"));
      for (std::size_t i = 0; i < labels.size(); ++i) {
        const std::uint16_t expect = labels[i] >= 2 && table ? labels[i] + 1 : labels[i];
        ASSERT_EQ(ocid[i], expect) << seq << " " << stem << " pixel " << i;
      }
      if (table) {
        EXPECT_EQ(test::count(ocid, 2), 0);
      }
      // pcd/: organized XYZRGBA, as PCL reads it.
      const fs::path pcd = dir / "pcd" / (stem + ".pcd");
      EXPECT_NE(test::slurp(pcd).substr(0, 300).find("FIELDS x y z rgba\n"), std::string::npos);
      pcl::PointCloud<pcl::PointXYZRGBA> cloud;
      ASSERT_EQ(pcl::io::loadPCDFile(pcd.string(), cloud), 0) << pcd;
      ASSERT_EQ(cloud.width, static_cast<std::uint32_t>(kOutW));
      ASSERT_EQ(cloud.height, static_cast<std::uint32_t>(kOutH));
      for (int v = 0; v < kOutH; ++v)
        for (int u = 0; u < kOutW; ++u) {
          const pcl::PointXYZRGBA& p = cloud.at(u, v);
          const float z = depth[static_cast<std::size_t>(k)](u, v);
          if (z == 0.0f) {
            ASSERT_TRUE(std::isnan(p.x) && std::isnan(p.y) && std::isnan(p.z));
          } else {
            ASSERT_EQ(p.z, z);
            ASSERT_EQ(p.x, cam.unproject(u, v, z).x());
            ASSERT_EQ(p.y, cam.unproject(u, v, z).y());
          }
          ASSERT_EQ(p.r, rgb(u, v).r);
          ASSERT_EQ(p.g, rgb(u, v).g);
          ASSERT_EQ(p.b, rgb(u, v).b);
          ASSERT_EQ(p.a, 255);
        }
      // gtbuild's own PCD reader (the PCD input form) reads it too: the same depth and colour.
      const PcdFrame back = read_organized_pcd(pcd);
      EXPECT_EQ(back.depth, depth[static_cast<std::size_t>(k)]);
      EXPECT_EQ(back.rgb, rgb);
    }
  }
}

TEST(OcidLayout, NoRgbFolderWithoutColourAndOffByDefault) {
  TempDir t;
  test::write_fixture_sequence(t / "data/seq", /*with_rgb=*/false);
  ASSERT_EQ(run_build(ocid_options(t / "data", t / "out")).exit_code(), 0);
  EXPECT_FALSE(fs::exists(t / "out/seq/rgb"));
  EXPECT_TRUE(fs::exists(t / "out/seq/pcd/0002.pcd"));
  BuildOptions o = ocid_options(t / "data", t / "plain");
  o.config.output.ocid_layout = false;
  ASSERT_EQ(run_build(o).exit_code(), 0);
  for (const char* d : {"rgb", "depth", "label", "pcd", "amodal"}) EXPECT_FALSE(fs::exists(t / "plain/seq" / d)) << d;
}

TEST(OcidLabels, TableScenesShiftTheObjectsAndReadBack) {
  EXPECT_TRUE(ocid_table_scene("ARID20/table/top/seq03"));
  EXPECT_TRUE(ocid_table_scene("indoor-table/seq000"));
  EXPECT_FALSE(ocid_table_scene("ARID10/floor/bottom/seq01"));
  LabelImage l(4, 1, 0);
  l[1] = 1, l[2] = 2, l[3] = 7;
  const LabelImage floor = to_ocid_labels(l, false), table = to_ocid_labels(l, true);
  EXPECT_EQ(floor, l);
  EXPECT_EQ(table[0], 0);
  EXPECT_EQ(table[1], 1);
  EXPECT_EQ(table[2], 3);
  EXPECT_EQ(table[3], 8);
  LabelImage back = table;
  from_ocid_labels(back, true);
  EXPECT_EQ(back, l);
  // OCID's own table (2) reads back as background.
  LabelImage with_table(2, 1, 2);
  with_table[1] = 3;
  from_ocid_labels(with_table, true);
  EXPECT_EQ(with_table[0], kLabelBackground);
  EXPECT_EQ(with_table[1], 2);
  LabelImage full(1, 1, 65535);
  EXPECT_THROW(to_ocid_labels(full, true), std::invalid_argument);
}

}  // namespace
}  // namespace gtbuild

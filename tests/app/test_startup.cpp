// What the gtbuild process loads: PCL only when it clusters with VCCS (the
// VCCS module, lib/gtbuild/gtbuild-vccs.so, dlopen'ed then), ROS's
// rosbag_storage (and the Python runtime it brings) only when a dataset has a
// bag (the bag module, lib/gtbuild/gtbuild-bag.so), never VTK, GDAL or
// OpenCV's imgcodecs (docs/performance.md, "Start-up"). The dynamic loader
// itself says what it loads (LD_DEBUG=libs). A binary without its modules
// fails a vccs build, and a bag sequence, with a message that names the
// module and where it was looked for, and still builds the rest.
#include <gtest/gtest.h>

#include <algorithm>

#include "outputs_fixture.hpp"
#include "test_support.hpp"

namespace gtbuild::test {
namespace {

/// The shared objects the dynamic loader opened (its "calling init:" lines).
std::vector<std::string> loaded(const std::string& output) {
  std::vector<std::string> libs;
  const std::string mark = "calling init: ";
  for (std::size_t p = output.find(mark); p != std::string::npos; p = output.find(mark, p + 1)) {
    const std::size_t end = output.find('\n', p);
    libs.push_back(output.substr(p + mark.size(), end - p - mark.size()));
  }
  return libs;
}

bool any_contains(const std::vector<std::string>& libs, const std::string& part) {
  return std::any_of(libs.begin(), libs.end(), [&](const std::string& l) { return l.find(part) != std::string::npos; });
}

TEST(Startup, PclOnlyWithVccsNeverVtkGdalOrImgcodecs) {
  TempDir t;
  write_fixture_sequence(t / "data/seq");
  const std::string out = q(t / "out");
  const RunResult version = run_gtbuild_env("LD_DEBUG=libs", "--version");
  ASSERT_EQ(version.status, 0) << version.output;
  const RunResult plain = run_gtbuild_env("LD_DEBUG=libs", "--quiet build " + q(t / "data") + " --out " + out);
  ASSERT_EQ(plain.status, 0) << plain.output;
  const RunResult vccs = run_gtbuild_env(
      "LD_DEBUG=libs", "--quiet build " + q(t / "data") + " --out " + q(t / "out-vccs") +
                           " --set Cluster.Method=vccs --set VCCS.VoxelResolution=0.01 --set VCCS.SeedResolution=0.05");
  ASSERT_EQ(vccs.status, 0) << vccs.output;
  for (const RunResult* r : {&version, &plain, &vccs}) {
    const std::vector<std::string> libs = loaded(r->output);
    ASSERT_GT(libs.size(), 5u) << "LD_DEBUG=libs said nothing: " << r->output.substr(0, 2000);
    EXPECT_FALSE(any_contains(libs, "libvtk"));
    EXPECT_FALSE(any_contains(libs, "libgdal"));
    EXPECT_FALSE(any_contains(libs, "libopencv_imgcodecs"));
    EXPECT_FALSE(any_contains(libs, "libpcl_io"));
    EXPECT_FALSE(any_contains(libs, "librosbag"));
    EXPECT_FALSE(any_contains(libs, "libpython"));
    EXPECT_FALSE(any_contains(libs, "gtbuild-bag.so"));
  }
  EXPECT_FALSE(any_contains(loaded(version.output), "libpcl_"));
  EXPECT_FALSE(any_contains(loaded(plain.output), "libpcl_"));
  EXPECT_FALSE(any_contains(loaded(plain.output), "gtbuild-vccs.so"));
  EXPECT_TRUE(any_contains(loaded(vccs.output), "gtbuild-vccs.so"));
  EXPECT_TRUE(any_contains(loaded(vccs.output), "libpcl_segmentation"));
  EXPECT_TRUE(fs::exists(t / "out-vccs/seq/labels/0002.png"));
}

TEST(Startup, WithoutItsModuleAVccsBuildFailsByNameOthersBuild) {
  TempDir t;
  write_fixture_sequence(t / "data/seq");
  fs::create_directories(t / "bin");
  fs::copy_file(GTBUILD_BINARY, t / "bin/gtbuild");
  const std::string bin = q(t / "bin/gtbuild");
  const RunResult vccs = run_command(bin + " --quiet build " + q(t / "data") + " --out " + q(t / "out-vccs") +
                                     " --set Cluster.Method=vccs 2>&1");
  EXPECT_NE(vccs.status, 0);
  EXPECT_NE(vccs.output.find("the VCCS module gtbuild-vccs.so is not installed"), std::string::npos) << vccs.output;
  EXPECT_NE(vccs.output.find((t / "bin/lib/gtbuild/gtbuild-vccs.so").string()), std::string::npos) << vccs.output;
  const RunResult plain = run_command(bin + " --quiet build " + q(t / "data") + " --out " + q(t / "out") + " 2>&1");
  EXPECT_EQ(plain.status, 0) << plain.output;
  EXPECT_TRUE(fs::exists(t / "out/seq/labels/0002.png"));
  // A bag needs the bag module: that sequence fails by name (exit 1), the other is built.
  write_text(t / "data/rec.bag", "#ROSBAG V2.0\n");
  const RunResult bag = run_command(bin + " --quiet build " + q(t / "data") + " --out " + q(t / "out-bag") + " 2>&1");
  EXPECT_EQ(bag.status, 1) << bag.output;
  EXPECT_NE(bag.output.find("the module gtbuild-bag.so is not installed"), std::string::npos) << bag.output;
  EXPECT_NE(bag.output.find((t / "bin/lib/gtbuild/gtbuild-bag.so").string()), std::string::npos) << bag.output;
  EXPECT_TRUE(fs::exists(t / "out-bag/seq/labels/0002.png"));
}

#ifdef GTBUILD_ROSBAG
TEST(Startup, ABagLoadsTheBagModuleAndRosbag) {
  TempDir t;
  write_fixture_sequence(t / "data/seq");
  write_text(t / "data/rec.bag", "#ROSBAG V2.0\nnot a bag\n");  // the module opens it, rosbag refuses it
  const RunResult r = run_gtbuild_env("LD_DEBUG=libs", "--quiet build " + q(t / "data") + " --out " + q(t / "out"));
  EXPECT_EQ(r.status, 1) << r.output;
  const std::vector<std::string> libs = loaded(r.output);
  EXPECT_TRUE(any_contains(libs, "gtbuild-bag.so"));
  EXPECT_TRUE(any_contains(libs, "librosbag_storage"));
  EXPECT_NE(r.output.find("cannot read the ROS bag"), std::string::npos)
      << r.output.substr(r.output.size() > 3000 ? r.output.size() - 3000 : 0);
  EXPECT_TRUE(fs::exists(t / "out/seq/labels/0002.png"));
}
#endif

}  // namespace
}  // namespace gtbuild::test

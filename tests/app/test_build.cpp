// End-to-end builds through the pipeline and the real binary.
#include <gtest/gtest.h>

#include <thread>

#include <nlohmann/json.hpp>

#include "gtbuild/io/pcd_io.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

using test::count;
using test::paint;
using test::read_labels;
using test::run_gtbuild;
using test::RunResult;
using test::TempDir;
namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr int W = 80, H = 60;

/// Three frames: empty table, box A, box B partly in front of A.
std::vector<DepthImage> two_boxes() {
  DepthImage f0 = test::flat(W, H, 1.5f), f1 = f0, f2;
  paint(f1, 10, 10, 50, 40, 1.3f);
  f2 = f1;
  paint(f2, 40, 20, 70, 55, 1.1f);
  return {f0, f1, f2};
}

void make_dataset(const fs::path& root) {
  test::write_sequence(root / "indoor/good", two_boxes());
  test::write_sequence(root / "indoor/corrupt", two_boxes());
  Bytes b = read_file(root / "indoor/corrupt/depth/0002.png");
  b.resize(60);
  write_file_atomic(root / "indoor/corrupt/depth/0002.png", b);
  test::write_sequence(root / "outdoor/mismatch", two_boxes());
  test::write_depth(root / "outdoor/mismatch/depth/0001.png", test::flat(W, H + 1, 1.5f));
}

using test::q;

BuildOptions options(const fs::path& data, const fs::path& out) {
  BuildOptions o;
  o.dataset = data;
  o.out = out;
  o.config = test::handmade_config();
  o.config.label.min_component_size = 50;
  o.progress = false;
  return o;
}

TEST(Build, LabelsAreExact) {
  TempDir t;
  test::write_sequence(t / "data/seq", two_boxes());
  const BuildResult r = run_build(options(t / "data", t / "out"));
  ASSERT_EQ(r.exit_code(), 0) << (r.failures.empty() ? "" : r.failures[0].message);
  const LabelImage s1 = read_labels(t / "out/seq/labels/0000.png");
  const LabelImage s2 = read_labels(t / "out/seq/labels/0001.png");
  const LabelImage s3 = read_labels(t / "out/seq/labels/0002.png");
  EXPECT_EQ(count(s1, 1), W * H);
  EXPECT_EQ(count(s2, 2), 40 * 30);
  EXPECT_EQ(count(s3, 3), 30 * 35);
  EXPECT_EQ(count(s3, 2), 40 * 30 - 10 * 20);  // occluded by B
  EXPECT_TRUE(fs::exists(t / "out/seq/overlay/0002.png"));
  const json stats = json::parse(test::slurp(t / "out/seq/stats.json"));
  EXPECT_EQ(stats["frames"], 3);
  EXPECT_EQ(stats["objects"][0]["pixels_placed"], 1200);
  EXPECT_EQ(stats["objects"][0]["pixels_last_frame"], 1000);
  EXPECT_EQ(stats["frame_stats"][2]["changed"], 30 * 35);
  EXPECT_EQ(stats["frame_stats"][2]["pixels_per_label"]["2"], 1000);
  const json ds = json::parse(test::slurp(t / "out/dataset_stats.json"));
  EXPECT_EQ(ds["images_with_objects"], 2);
  EXPECT_EQ(ds["objects_found"], 2);
  EXPECT_EQ(ds["objects_per_image"]["1"], 1);
  EXPECT_EQ(ds["objects_per_image"]["2"], 1);
  EXPECT_EQ(ds["config"]["GT.minConnectedComponentSize"], 50);
  const std::string csv = test::slurp(t / "out/frames.csv");
  EXPECT_NE(csv.find("seq,0002,3,depth,4800,1050,0,0,4800,1050,0,1050,2,1.000000"), std::string::npos) << csv;
}

TEST(Build, BrokenSequencesFailAloneWithTheFileNamed) {
  TempDir t;
  make_dataset(t / "data");
  const RunResult run = run_gtbuild("build " + q(t / "data") + test::handmade() + " --out " + q(t / "out") +
                                    " --set GT.minConnectedComponentSize=50 -q");
  EXPECT_EQ(run.status, 1) << run.output;
  EXPECT_NE(run.output.find("indoor/corrupt/depth/0002.png"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("outdoor/mismatch/depth/0001.png: size 80x61 differs"), std::string::npos) << run.output;
  EXPECT_TRUE(fs::exists(t / "out/indoor/good/labels/0002.png"));
  EXPECT_FALSE(fs::exists(t / "out/indoor/corrupt")) << "a failed sequence leaves nothing behind";
  EXPECT_FALSE(fs::exists(t / "out/outdoor/mismatch"));
  const json ds = json::parse(test::slurp(t / "out/dataset_stats.json"));
  EXPECT_EQ(ds["sequences"]["complete"], 1);
  EXPECT_EQ(ds["sequences"]["failed"], 2);
  ASSERT_EQ(ds["failures"].size(), 2u);
  EXPECT_EQ(ds["failures"][0]["sequence"], "indoor/corrupt");
  EXPECT_NE(ds["failures"][0]["reason"].get<std::string>().find("0002.png"), std::string::npos);
  // No temporary or staging files anywhere (the lock file of OUT aside).
  for (const auto& e : fs::recursive_directory_iterator(t / "out"))
    if (e.path() != t / "out/.gtbuild.lock") {
      EXPECT_EQ(e.path().filename().string().rfind(".", 0), std::string::npos) << e.path();
    }
}

TEST(Build, FailedRebuildKeepsThePreviousOutput) {
  TempDir t;
  test::write_sequence(t / "data/seq", two_boxes());
  ASSERT_EQ(run_build(options(t / "data", t / "out")).exit_code(), 0);
  const Bytes before = read_file(t / "out/seq/labels/0002.png");
  test::write_text(t / "data/seq/depth/0002.png", "garbage");
  EXPECT_EQ(run_build(options(t / "data", t / "out")).exit_code(), 1);
  EXPECT_EQ(read_file(t / "out/seq/labels/0002.png"), before);
  EXPECT_TRUE(fs::exists(t / "out/seq/stats.json"));
}

}  // namespace

/// Every output file except the run logs, the lock, dataset_stats.json's
/// "run" section and report/run.html (times of this run).
std::map<std::string, std::string> output_files(const fs::path& out) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), out).string();
    if (rel.rfind("logs/", 0) == 0 || e.path().filename().string().rfind(".gtbuild", 0) == 0) continue;
    if (rel == "report/run.html") continue;
    std::string content = test::slurp(e.path());
    if (e.path().filename() == "dataset_stats.json") {
      json j = json::parse(content);
      j.erase("run");
      content = j.dump();
    }
    m[rel] = content;
  }
  return m;
}

namespace {

TEST(Build, IdenticalBytesForOneAndTwoThreads) {
  TempDir t;
  for (int i = 0; i < 4; ++i) test::write_sequence(t / ("data/s" + std::to_string(i)), two_boxes());
  const std::string common =
      "build " + q(t / "data") + test::handmade() + " --set GT.minConnectedComponentSize=50 -q --out ";
  ASSERT_EQ(run_gtbuild("--threads 1 " + common + q(t / "o1")).status, 0);
  ASSERT_EQ(run_gtbuild("--threads 2 " + common + q(t / "o2")).status, 0);
  const auto a = output_files(t / "o1"), b = output_files(t / "o2");
  ASSERT_EQ(a.size(), b.size());
  EXPECT_GE(a.size(), 4u * 7u);
  for (const auto& [name, content] : a) EXPECT_TRUE(b.count(name) && b.at(name) == content) << name;
  // The run record says how many threads it was allowed (it once printed the core count whatever --threads said).
  const auto threads = [&](const char* out) {
    return nlohmann::json::parse(test::slurp(t / out / "dataset_stats.json"))["run"]["threads"].get<int>();
  };
  EXPECT_EQ(threads("o1"), 1);
  EXPECT_EQ(threads("o2"), std::min(2, static_cast<int>(std::max(1u, std::thread::hardware_concurrency()))));
}

TEST(Build, BadConfigurationFailsBeforeAnyWork) {
  TempDir t;
  test::write_sequence(t / "data/seq", two_boxes());
  RunResult r =
      run_gtbuild("build " + q(t / "data") + test::handmade() + " --out " + q(t / "out") + " --set GT.PercThreshold=2");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("GT.PercThreshold"), std::string::npos);
  EXPECT_FALSE(fs::exists(t / "out"));
  r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "data/seq/out"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("inside the dataset"), std::string::npos) << r.output;
  r = run_gtbuild("build " + q(t / "nothing") + " --out " + q(t / "out"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("does not exist"), std::string::npos) << r.output;
  r = run_gtbuild("build --out x");
  EXPECT_EQ(r.status, 2);
  test::write_text(t / "bad.json", "{\"GT.MaxDist\": }");
  r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "out") + " --config " + q(t / "bad.json"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("bad.json: invalid JSON at line 1"), std::string::npos) << r.output;
}

TEST(Build, ThreadCountOutOfRangeIsAShortUsageError) {
  TempDir t;
  for (const char* bad : {"-1", "5000", "two"}) {
    const RunResult r =
        run_gtbuild(std::string("--threads ") + bad + " build " + q(t / "data") + " --out " + q(t / "out"));
    EXPECT_EQ(r.status, 2) << bad;
    EXPECT_NE(r.output.find("--threads"), std::string::npos) << r.output;
    // The range is readable (CLI11's NonNegativeNumber printed DBL_MAX in full, 300 digits).
    EXPECT_LT(r.output.find('\n'), 120u) << r.output;
  }
  EXPECT_FALSE(fs::exists(t / "out"));
}

TEST(Build, RealKinectCameraMotionFailsInBothInputForms) {
  TempDir t;
  const fs::path src = fs::path(GTBUILD_SOURCE_DIR) / "tests/data/kinect-moved";
  fs::create_directories(t / "data/png");
  fs::copy(src, t / "data/png", fs::copy_options::recursive);
  // The organized-PCD form of the same frames, written with PCL's writer.
  CameraIntrinsics cam;
  cam.cx = 320;
  cam.cy = 240;
  for (const char* stem : {"0000", "0001", "0002"}) {
    const fs::path png = t / "data/png/depth" / (std::string(stem) + ".png");
    const DepthImage d = decode_depth_png(read_file(png), 0.001, png.string());
    write_labelled_pcd(t / "data/pcd" / (std::string(stem) + ".pcd"), d, RgbImage{}, LabelImage{}, cam);
  }
  const RunResult r = run_gtbuild("build " + q(t / "data") + test::handmade() + " --out " + q(t / "out") + " -q");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("png: "), std::string::npos);
  EXPECT_NE(r.output.find("pcd: "), std::string::npos);
  // Both forms fail at frame 0001 with the reason, nothing of them written.
  auto expect_refused = [](const fs::path& out, const std::string& what) {
    const json ds = json::parse(test::slurp(out / "dataset_stats.json"));
    ASSERT_EQ(ds["failures"].size(), 2u) << what;
    for (const auto& f : ds["failures"]) {
      const std::string why = f["reason"];
      EXPECT_NE(why.find("0001"), std::string::npos) << what << ": " << why;
      EXPECT_NE(why.find("camera or scene moved"), std::string::npos) << what << ": " << why;
    }
    EXPECT_FALSE(fs::exists(out / "png/labels")) << what;
  };
  expect_refused(t / "out", "handmade");
  // The defaults (configs/default.json: the motion check against the noise model,
  // issue 18) refuse it too, also with the smallest τ of issue 18's range.
  for (const std::string& sets : {std::string(), std::string(" --set GT.DifferenceThreshold=0.003")}) {
    const fs::path out = t / (sets.empty() ? "out-defaults" : "out-3mm");
    const RunResult d = run_gtbuild("build " + q(t / "data") + " --out " + q(out) + " -q" + sets);
    EXPECT_EQ(d.status, 1) << d.output;
    expect_refused(out, sets.empty() ? "defaults" : sets);
  }
  // Flagged instead of failed when configured so; the bogus object is still reported in the warnings.
  const RunResult w = run_gtbuild("build " + q(t / "data") + test::handmade() + " --out " + q(t / "out2") +
                                  " --set Motion.Action=warn -q");
  EXPECT_EQ(w.status, 0) << w.output;
  const json ws = json::parse(test::slurp(t / "out2/dataset_stats.json"));
  // Frame 0001 of both forms is flagged (0002 is then relative to the published bogus object).
  ASSERT_GE(ws["warnings"].size(), 2u);
  EXPECT_NE(ws["warnings"][0].get<std::string>().find("frame 0001: camera or scene moved"), std::string::npos);
  EXPECT_NE(ws["warnings"][1].get<std::string>().find("frame 0001: camera or scene moved"), std::string::npos);
  // Both forms label identically (the PCD intrinsics are fitted to the cloud).
  EXPECT_EQ(read_file(t / "out2/png/labels/0002.png"), read_file(t / "out2/pcd/labels/0002.png"));
}

TEST(Build, VccsFindsTheObject) {
  // A 160x120 table seen from above with a box on it, with colour.
  const int w = 160, h = 120;
  DepthImage f0 = test::flat(w, h, 1.2f), f1 = f0;
  RgbImage c0(w, h, Rgb{150, 140, 120}), c1 = c0;
  for (int v = 40; v < 80; ++v)
    for (int u = 60; u < 110; ++u) {
      f1(u, v) = 1.1f;
      c1(u, v) = {30, 60, 200};
    }
  TempDir t;
  test::write_sequence(t / "data/seq", {f0, f1});
  test::write_rgb(t / "data/seq/rgb/0000.png", c0);
  test::write_rgb(t / "data/seq/rgb/0001.png", c1);
  BuildOptions o = options(t / "data", t / "out");
  o.config.cluster.method = ClusterMethod::vccs;
  o.config.cluster.vccs.voxel_resolution = 0.005;
  o.config.cluster.vccs.seed_resolution = 0.03;
  const BuildResult r = run_build(o);
  ASSERT_EQ(r.exit_code(), 0) << (r.failures.empty() ? "" : r.failures[0].message);
  const LabelImage s = read_labels(t / "out/seq/labels/0001.png");
  std::int64_t inter = 0, uni = 0;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const bool truth = u >= 60 && u < 110 && v >= 40 && v < 80;
      const bool got = s(u, v) == 2;
      inter += truth && got;
      uni += truth || got;
    }
  EXPECT_GT(static_cast<double>(inter) / static_cast<double>(uni), 0.95);
  EXPECT_GT(r.sequences[0].frames[1].counters.clusters, 5);
  EXPECT_LT(r.sequences[0].frames[1].counters.clusters, w * h / 10) << "supervoxels, not pixels";
}

}  // namespace
}  // namespace gtbuild

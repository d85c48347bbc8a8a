// `gtbuild eval` end to end: the real binary on hand-written trees, and on the
// output of a real `gtbuild build` of a hand-made sequence.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace gtbuild {
namespace {
using test::run_gtbuild;
using test::TempDir;
namespace fs = std::filesystem;
using json = nlohmann::json;

using test::q;

void write_labels(const fs::path& file, const LabelImage& l) { write_file_atomic(file, encode_label_png(l, 1)); }

/// Reference 8x4: background, object 2 = columns 2..5 of rows 1..2 (8 px).
/// Labels: object 2 shifted by one column (columns 3..6): TP 6, IoU 6/10.
struct SmallTrees {
  TempDir dir;
  fs::path ref = dir / "ref", out = dir / "out";
  SmallTrees() {
    LabelImage r(8, 4, 1), p(8, 4, 1);
    for (int v = 1; v <= 2; ++v)
      for (int u = 2; u <= 5; ++u) r(u, v) = 2;
    for (int v = 1; v <= 2; ++v)
      for (int u = 3; u <= 6; ++u) p(u, v) = 2;
    write_labels(ref / "seq/0000.png", LabelImage(8, 4, 1));
    write_labels(ref / "seq/0001.png", r);
    write_labels(out / "seq/labels/0000.png", LabelImage(8, 4, 1));
    write_labels(out / "seq/labels/0001.png", p);
    test::write_text(out / "dataset_stats.json", R"({"config": {"GT.MaxDist": 2.0}})");
  }
};

TEST(EvalCli, TableAndJsonOnHandWrittenTrees) {
  const SmallTrees t;
  const fs::path js = t.dir / "report/eval.json";
  fs::create_directories(js.parent_path());  // --json creates no directory (issue 24)
  const auto r = run_gtbuild("eval --reference " + q(t.ref) + " --labels " + q(t.out) + " --json " + q(js));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("corpus"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("0.600"), std::string::npos) << r.output;  // mean IoU in the table
  EXPECT_NE(r.output.find("seq/0001"), std::string::npos) << r.output;
  const json j = json::parse(test::slurp(js));
  EXPECT_DOUBLE_EQ(j["corpus"]["summary"]["mean_iou"].get<double>(), 0.6);
  EXPECT_DOUBLE_EQ(j["corpus"]["summary"]["mean_precision"].get<double>(), 0.75);
  EXPECT_EQ(j["corpus"]["summary"]["missed"], 0);
  // Background: 32 + 24 px, of which 2 given the object.
  EXPECT_DOUBLE_EQ(j["corpus"]["summary"]["background_as_object_share"].get<double>(), 2.0 / 56.0);
  EXPECT_EQ(j["worst_frames"][0]["stem"], "0001");

  // Same figures whatever the thread count: byte-identical JSON.
  const fs::path js1 = t.dir / "one.json";
  const auto r1 =
      run_gtbuild("--threads 1 eval --reference " + q(t.ref) + " --labels " + q(t.out) + " --json " + q(js1));
  ASSERT_EQ(r1.status, 0) << r1.output;
  EXPECT_EQ(test::slurp(js), test::slurp(js1));
}

TEST(EvalCli, ExitStatus) {
  SmallTrees t;
  // A missing label file: exit 1, the file named.
  fs::remove(t.out / "seq/labels/0001.png");
  auto r = run_gtbuild("eval --reference " + q(t.ref) + " --labels " + q(t.out));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find((t.out / "seq/labels/0001.png").string()), std::string::npos) << r.output;
  // Bad command lines: exit 2.
  EXPECT_EQ(run_gtbuild("eval --reference " + q(t.ref)).status, 2);
  EXPECT_EQ(run_gtbuild("eval --reference " + q(t.ref) + " --labels " + q(t.out) + " --max-dist -1").status, 2);
  EXPECT_EQ(run_gtbuild("eval --reference " + q(t.ref) + " --labels " + q(t.out) + " --worst x").status, 2);
  r = run_gtbuild("eval --reference " + q(t.dir / "missing") + " --labels " + q(t.out));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find((t.dir / "missing").string()), std::string::npos) << r.output;
}

/// A real build: 80x60 frames; background at 1.5 m except columns 0..9 at 2.5 m
/// (beyond d_max = 2.0); frame 0001 adds a 40x30 box at 1.2 m, frame 0002 a
/// 30x40 box at 1.0 m right of it. The reference is drawn from the same
/// geometry, not cut at d_max, with the true depth in depth/.
TEST(EvalCli, RealBuildAgainstHandMadeReference) {
  TempDir dir;
  const fs::path data = dir / "data/lab/seq01", ref = dir / "ref/lab/seq01", out = dir / "out";
  DepthImage d0 = test::flat(80, 60, 1.5f);
  test::paint(d0, 0, 0, 10, 60, 2.5f);
  DepthImage d1 = d0;
  test::paint(d1, 12, 10, 52, 40, 1.2f);
  DepthImage d2 = d1;
  test::paint(d2, 50, 15, 80, 55, 1.0f);
  test::write_sequence(data, {d0, d1, d2});

  LabelImage r0(80, 60, 1);
  LabelImage r1 = r0;
  for (int v = 10; v < 40; ++v)
    for (int u = 12; u < 52; ++u) r1(u, v) = 2;
  LabelImage r2 = r1;
  for (int v = 15; v < 55; ++v)
    for (int u = 50; u < 80; ++u) r2(u, v) = 3;
  const std::vector<LabelImage> refs = {r0, r1, r2};
  const std::vector<DepthImage> depths = {d0, d1, d2};
  for (int k = 0; k < 3; ++k) {
    const std::string stem = "000" + std::to_string(k);
    write_labels(ref / (stem + ".png"), refs[static_cast<std::size_t>(k)]);
    test::write_depth(ref / "depth" / (stem + ".png"), depths[static_cast<std::size_t>(k)]);
  }
  test::write_text(ref / "objects.json",
                   R"({"objects": [{"label": 2, "kind": "box"}, {"label": 3, "kind": "cylinder"}]})");

  auto b = run_gtbuild("-q build " + q(dir / "data") + " --out " + q(out) + test::handmade() + " --set Output.Clusters=true");
  ASSERT_EQ(b.status, 0) << b.output;
  const fs::path js = dir / "eval.json";
  auto r = run_gtbuild("eval --reference " + q(dir / "ref") + " --labels " + q(out) + " --json " + q(js));
  ASSERT_EQ(r.status, 0) << r.output;
  json j = json::parse(test::slurp(js));
  const auto& s = j["corpus"]["summary"];
  // Object 2 in frames 0001 and 0002 (partly covered by object 3 in 0002), object 3 in 0002.
  EXPECT_EQ(s["instances"], 3);
  EXPECT_DOUBLE_EQ(s["mean_iou"].get<double>(), 1.0) << r.output;
  EXPECT_EQ(s["missed"], 0);
  EXPECT_DOUBLE_EQ(s["background_as_object_share"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(s["background_unlabelled_share"].get<double>(), 0.0);
  // The 10 columns beyond d_max are no reference: 600 px in each of the 3 frames.
  EXPECT_EQ(s["ignored_pixels"], 1800);
  EXPECT_EQ(j["max_dist"], 2.0);
  EXPECT_EQ(j["corpus"]["by_kind"]["box"]["instances"], 2);
  EXPECT_EQ(j["corpus"]["by_kind"]["cylinder"]["instances"], 1);
  // Object 2 has 1200 px in 0001 and 1200 - 2x25 = 1150 in 0002 (under object 3's edge); object 3 1200 px.
  EXPECT_EQ(j["corpus"]["by_size"][">=1000"]["instances"], 3);
  // Per-pixel clusters (frames 0001 and 0002): no under-segmentation, every boundary found,
  // one cluster per valid pixel (70 x 60).
  const auto& c = j["clustering"];
  EXPECT_EQ(c["frames"], 2);
  EXPECT_DOUBLE_EQ(c["mean_undersegmentation_error"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(c["mean_boundary_recall"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(c["mean_clusters"].get<double>(), 4200.0);

  // Evaluated as if d_max were 3 m, the reference keeps the far columns that the
  // build (at 2.0 m) left unlabelled: 600 of the background pixels per frame.
  r = run_gtbuild("eval --reference " + q(dir / "ref") + " --labels " + q(out) + " --max-dist 3 --json " + q(js));
  ASSERT_EQ(r.status, 0) << r.output;
  j = json::parse(test::slurp(js));
  const auto& s3 = j["corpus"]["summary"];
  EXPECT_EQ(s3["ignored_pixels"], 0);
  const double bg = 4800.0 + (4800.0 - 1200.0) + (4800.0 - 1150.0 - 1200.0);
  EXPECT_DOUBLE_EQ(s3["background_unlabelled_share"].get<double>(), 1800.0 / bg);
  EXPECT_DOUBLE_EQ(s3["mean_iou"].get<double>(), 1.0);
}

}  // namespace
}  // namespace gtbuild

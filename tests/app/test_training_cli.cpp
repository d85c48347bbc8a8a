// The command line of issue 20 end to end: build --layout ocid, eval of a
// model's predictions (--predictions, --objects-from, --boundary-map), and the
// amodal masks from synth through build to eval.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace gtbuild {
namespace {
using test::q;
using test::run_gtbuild;
using test::TempDir;
namespace fs = std::filesystem;
using json = nlohmann::json;

void write_labels(const fs::path& file, const LabelImage& l) { write_file_atomic(file, encode_label_png(l, 1)); }

/// REF/seq (a gtbuild output): object 2 = columns 2..5 of rows 1..2 of an 8x4 frame.
/// PRED/seq: a model's map (0 background) with the object as id 1, one column to the right.
struct Trees {
  TempDir dir;
  fs::path ref = dir / "ref", pred = dir / "pred";
  Trees() {
    LabelImage r(8, 4, 1), p(8, 4, 0);
    for (int v = 1; v <= 2; ++v)
      for (int u = 2; u <= 5; ++u) r(u, v) = 2;
    for (int v = 1; v <= 2; ++v)
      for (int u = 3; u <= 6; ++u) p(u, v) = 1;
    write_labels(ref / "seq/labels/0000.png", LabelImage(8, 4, 1));
    write_labels(ref / "seq/labels/0001.png", r);
    test::write_text(ref / "seq/stats.json", "{}");
    write_labels(pred / "seq/0000.png", LabelImage(8, 4, 0));
    write_labels(pred / "seq/0001.png", p);
  }
};

TEST(TrainingCli, PredictionsAreScoredAgainstGtbuildLabels) {
  const Trees t;
  const fs::path js = t.dir / "eval.json";
  auto r = run_gtbuild("eval --reference " + q(t.ref) + " --predictions " + q(t.pred) +
                       " --objects-from 1 --boundary-map davis --json " + q(js));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("predictions, matched to the reference objects"), std::string::npos) << r.output;
  const json j = json::parse(test::slurp(js));
  EXPECT_EQ(j["mode"], "predictions");
  EXPECT_EQ(j["segmentation_config"]["boundary_map"], "davis");
  // The model's object 1 is matched to object 2: TP 6 of 8 and 8 -> IoU 6/10, overlap F 0.75 in frame 0001.
  EXPECT_DOUBLE_EQ(j["corpus"]["summary"]["mean_iou"].get<double>(), 0.6);
  EXPECT_DOUBLE_EQ(j["sequences"][0]["frame_results"][1]["segmentation"]["overlap_f"].get<double>(), 0.75);
  EXPECT_DOUBLE_EQ(j["segmentation"]["overlap_f"].get<double>(), (1.0 + 0.75) / 2);
}

TEST(TrainingCli, BadEvalOptionsAreUsageErrors) {
  const Trees t;
  auto r = run_gtbuild("eval --reference " + q(t.ref) + " --predictions " + q(t.pred));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--objects-from"), std::string::npos) << r.output;
  r = run_gtbuild("eval --reference " + q(t.ref) + " --predictions " + q(t.pred) + " --labels " + q(t.ref));
  EXPECT_EQ(r.status, 2) << r.output;
  r = run_gtbuild("eval --reference " + q(t.ref) + " --labels " + q(t.ref) + " --objects-from 1");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("only with --predictions"), std::string::npos) << r.output;
  r = run_gtbuild("eval --reference " + q(t.ref));
  EXPECT_EQ(r.status, 2) << r.output;
  r = run_gtbuild("eval --reference " + q(t.ref) + " --labels " + q(t.ref) + " --boundary-map sobel");
  EXPECT_EQ(r.status, 2) << r.output;
}

TEST(TrainingCli, SynthBuildEvalOfAmodalMasksAndTheOcidLayout) {
  TempDir t;
  auto r = run_gtbuild("--quiet synth --out " + q(t / "data") + " --reference " + q(t / "ref") +
                       " --sequences 2 --objects 3 --width 160 --height 120 --seed 4");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(t / "ref/indoor-table/seq000/amodal/0003/2.png"));
  r = run_gtbuild("--quiet build " + q(t / "data") + " --out " + q(t / "out") +
                  " --layout ocid --set Output.AmodalMasks=true --set Motion.Action=warn --set Output.Report=false");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* d : {"rgb", "depth", "label", "pcd", "amodal"})
    EXPECT_TRUE(fs::is_directory(t / "out/indoor-table/seq000" / d)) << d;
  const fs::path js = t / "eval.json";
  r = run_gtbuild("--quiet eval --reference " + q(t / "ref") + " --labels " + q(t / "out") + " --json " + q(js));
  ASSERT_EQ(r.status, 0) << r.output;
  const json j = json::parse(test::slurp(js));
  ASSERT_FALSE(j["amodal"].is_null());
  // Every reference instance has a true amodal mask (it contains the visible one).
  EXPECT_EQ(j["amodal"]["instances"], j["corpus"]["summary"]["instances"]);
  for (const json& s : j["sequences"])
    for (const json& f : s["frame_results"])
      for (const json& a : f["amodal"]) {
        EXPECT_GE(a["amodal_iou"].get<double>(), 0.0);
        EXPECT_LE(a["amodal_iou"].get<double>(), 1.0);
        EXPECT_GE(a["reference_pixels"].get<long long>(), 1);
        EXPECT_EQ(a["age"].get<long long>(), f["index"].get<long long>() - a["label"].get<long long>());
      }
  // The OCID layout of the build is a reference too: the build scores perfectly against itself.
  r = run_gtbuild("--quiet eval --reference " + q(t / "out") + " --labels " + q(t / "out") + " --json " +
                  q(t / "self.json"));
  ASSERT_EQ(r.status, 0) << r.output;
  const json self = json::parse(test::slurp(t / "self.json"));
  EXPECT_EQ(self["sequences"][0]["reference_layout"], "gtbuild");  // labels/ is preferred over label/
  EXPECT_DOUBLE_EQ(self["segmentation"]["overlap_f"].get<double>(), 1.0);
  r = run_gtbuild("build " + q(t / "data") + " --out " + q(t / "x") + " --layout coco");
  EXPECT_EQ(r.status, 2) << r.output;
}

}  // namespace
}  // namespace gtbuild

// gtbuild eval with the metrics of the field (issue 20): the unseen-object
// segmentation figures, OCID-layout and gtbuild-output references, a model's
// predictions matched to the reference, amodal masks against the true ones.
// Hand-made trees whose figures are counted by hand.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/pipeline/evaluate.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {
using test::TempDir;
namespace fs = std::filesystem;

void write_labels(const fs::path& file, const LabelImage& l) { write_file_atomic(file, encode_label_png(l, 1)); }

void fill_box(LabelImage& img, int row0, int col0, int rows, int cols, std::uint16_t label) {
  for (int v = row0; v < row0 + rows; ++v)
    for (int u = col0; u < col0 + cols; ++u) img(u, v) = label;
}

void write_mask(const fs::path& file, const LabelImage& labels, std::uint16_t label) {
  Mask m(labels.width(), labels.height(), 0);
  for (std::size_t i = 0; i < labels.size(); ++i) m[i] = labels[i] == label ? 255 : 0;
  write_file_atomic(file, encode_grey8_png(m, 1));
}

// 20x20: object 2 = 4x4 at rows 2-5, cols 2-5; object 3 = 4x4 at rows 10-13, cols 10-13.
LabelImage two_squares(int shift3 = 0) {
  LabelImage l(20, 20, 1);
  fill_box(l, 2, 2, 4, 4, 2);
  fill_box(l, 10, 10 + shift3, 4, 4, 3);
  return l;
}

EvalResult eval(const fs::path& ref, const fs::path& labels, bool predictions = false, std::uint16_t first = 2) {
  EvalOptions o;
  o.reference = ref;
  o.labels = labels;
  o.predictions = predictions;
  o.segmentation.prediction_first_object = first;
  o.segmentation.boundary_radius = 0;
  return run_eval(o);
}

TEST(EvalField, SegmentationFiguresAreMeansOverFrames) {
  TempDir t;
  write_labels(t / "ref/s/0000.png", LabelImage(20, 20, 1));
  write_labels(t / "ref/s/0001.png", two_squares());
  write_labels(t / "out/s/labels/0000.png", LabelImage(20, 20, 1));
  write_labels(t / "out/s/labels/0001.png", two_squares(2));  // object 3 two columns off
  const EvalResult r = eval(t / "ref", t / "out");
  ASSERT_EQ(r.exit_code(), 0) << (r.failures.empty() ? "" : r.failures[0].message);
  // Frame 0000: nothing in either (all figures 1); frame 0001: overlap F 0.75,
  // boundary F 16/24 (test_segmentation_metrics.cpp counts them), 1 of 2 objects F > 0.75.
  const SegmentationTotals& s = r.segmentation;
  EXPECT_EQ(s.images, 2);
  EXPECT_DOUBLE_EQ(*s.mean(s.overlap_f), (1.0 + 0.75) / 2);
  EXPECT_DOUBLE_EQ(*s.mean(s.overlap_precision), (1.0 + 0.75) / 2);
  EXPECT_DOUBLE_EQ(*s.mean(s.boundary_f), (1.0 + 16.0 / 24.0) / 2);
  EXPECT_DOUBLE_EQ(*s.mean(s.detected_share), (1.0 + 0.5) / 2);
  EXPECT_EQ(s.reference_objects, 2);
  EXPECT_EQ(s.detected_objects, 1);
  EXPECT_EQ(r.sequences[0].frames[1].segmentation.matches.size(), 2u);
  // In the JSON and the table.
  const nlohmann::json j = nlohmann::json::parse(eval_json(r, 5));
  EXPECT_DOUBLE_EQ(j["segmentation"]["overlap_f"].get<double>(), 0.875);
  EXPECT_EQ(j["segmentation_config"]["boundary_map"], "contour");
  EXPECT_EQ(j["sequences"][0]["frame_results"][1]["segmentation"]["matches"][1]["prediction"], 3);
  EXPECT_EQ(j["mode"], "labels");
  EXPECT_TRUE(j["amodal"].is_null());
  const std::string table = eval_table(r, 5);
  EXPECT_NE(table.find("unseen-object segmentation"), std::string::npos) << table;
  EXPECT_NE(table.find("0.875"), std::string::npos) << table;
}

TEST(EvalField, OcidLayoutReference) {
  TempDir t;
  // OCID values: table scene 2 = the table, objects from 3; floor scene objects from 2.
  LabelImage ocid_table = two_squares();
  for (std::size_t i = 0; i < ocid_table.size(); ++i) ocid_table[i] = ocid_table[i] >= 2 ? ocid_table[i] + 1 : 2;
  ocid_table(0, 0) = 0;
  ocid_table(1, 0) = 1;  // OCID's 1: background, as 2 is in table scenes
  const fs::path table = t / "ocid/ARID20/table/top/seq01", floor = t / "ocid/ARID10/floor/bottom/seq02";
  for (const fs::path& seq : {table, floor})
    for (const char* stem : {"result_2018-08-21-14-44-31", "result_2018-08-21-14-44-45"}) {
      write_labels(seq / "rgb" / (std::string(stem) + ".png"), LabelImage(20, 20, 0));  // any PNG: not read
      write_labels(seq / "label" / (std::string(stem) + ".png"), seq == table ? ocid_table : two_squares());
    }
  // gtbuild labels of the same frames: the table is background.
  LabelImage gt = two_squares();
  gt(0, 0) = 0;
  for (const std::string id : {"ARID20/table/top/seq01", "ARID10/floor/bottom/seq02"})
    for (const char* stem : {"result_2018-08-21-14-44-31", "result_2018-08-21-14-44-45"})
      write_labels(t / "out" / id / "labels" / (std::string(stem) + ".png"),
                   id.find("table") != std::string::npos ? gt : two_squares());
  const EvalResult r = eval(t / "ocid", t / "out");
  ASSERT_EQ(r.exit_code(), 0) << (r.failures.empty() ? "" : r.failures[0].message);
  ASSERT_EQ(r.sequences.size(), 2u);  // the sequences, not their rgb/ and label/ folders
  EXPECT_EQ(r.sequences[0].id, "ARID10/floor/bottom/seq02");
  EXPECT_EQ(r.sequences[0].reference_layout, "ocid");
  EXPECT_EQ(r.sequences[1].id, "ARID20/table/top/seq01");
  EXPECT_EQ(r.quality.all.instances, 8);
  EXPECT_DOUBLE_EQ(*r.quality.all.mean_iou(), 1.0);  // table 2 -> background, 3, 4 -> objects 2, 3
  EXPECT_EQ(r.quality.all.spurious_objects, 0);
  EXPECT_DOUBLE_EQ(*r.segmentation.mean(r.segmentation.overlap_f), 1.0);
  EXPECT_FALSE(r.sequences[1].depth_masked);  // OCID depth/ only with a known d_max
}

TEST(EvalField, GtbuildOutputAsReference) {
  TempDir t;
  for (const char* root : {"a", "b"}) {
    write_labels(t / root / "seq/labels/0000.png", LabelImage(20, 20, 1));
    write_labels(t / root / "seq/labels/0001.png", two_squares());
    write_labels(t / root / "seq/overlay/0001.png", LabelImage(20, 20, 9));  // not a reference
    test::write_text(t / root / "seq/stats.json", "{}");
  }
  const EvalResult r = eval(t / "a", t / "b");
  ASSERT_EQ(r.exit_code(), 0) << (r.failures.empty() ? "" : r.failures[0].message);
  ASSERT_EQ(r.sequences.size(), 1u);
  EXPECT_EQ(r.sequences[0].reference_layout, "gtbuild");
  EXPECT_DOUBLE_EQ(*r.quality.all.mean_iou(), 1.0);
}

TEST(EvalField, PredictionsAreMatchedToTheReferenceThenScored) {
  TempDir t;
  write_labels(t / "ref/s/labels/0001.png", two_squares());
  test::write_text(t / "ref/s/stats.json", "{}");
  // A model's instance map, UCN style: 0 background, objects 1.. in its own order.
  LabelImage pred(20, 20, 0);
  fill_box(pred, 2, 2, 4, 4, 5);    // = reference object 2
  fill_box(pred, 10, 12, 4, 4, 1);  // reference object 3, two columns off
  fill_box(pred, 16, 16, 2, 2, 9);  // nothing there
  write_labels(t / "pred/s/0001.png", pred);
  const EvalResult r = eval(t / "ref", t / "pred", /*predictions=*/true, /*first=*/1);
  ASSERT_EQ(r.exit_code(), 0) << (r.failures.empty() ? "" : r.failures[0].message);
  EXPECT_TRUE(r.predictions);
  const FrameEval& f = r.sequences[0].frames[0];
  ASSERT_EQ(f.metrics.instances.size(), 2u);
  EXPECT_DOUBLE_EQ(f.metrics.instances[0].iou(), 1.0);         // 5 -> 2
  EXPECT_DOUBLE_EQ(f.metrics.instances[1].iou(), 8.0 / 24.0);  // 1 -> 3: 8 of 16 + 16 - 8
  ASSERT_EQ(f.metrics.spurious.size(), 1u);                    // 9, unmatched
  EXPECT_EQ(f.metrics.spurious[0].pixels, 4);
  EXPECT_EQ(f.metrics.background_as_object, 8 + 4);  // object 3's two columns off, and 9
  // Overlap: matched 16 + 8 of 36 predicted and 32 reference object pixels.
  EXPECT_DOUBLE_EQ(f.segmentation.overlap_precision, 24.0 / 36.0);
  EXPECT_DOUBLE_EQ(f.segmentation.overlap_recall, 24.0 / 32.0);
  // Read with objects from 2, the model's object 1 is background: object 3 has no match.
  const EvalResult r2 = eval(t / "ref", t / "pred", true, 2);
  EXPECT_DOUBLE_EQ(r2.sequences[0].frames[0].metrics.instances[1].iou(), 0.0);
  // A predictions tree without the sequence fails it, naming the predictions.
  fs::remove_all(t / "pred/s");
  fs::create_directories(t / "pred/other");
  const EvalResult r3 = eval(t / "ref", t / "pred", true, 1);
  ASSERT_EQ(r3.failures.size(), 1u);
  EXPECT_NE(r3.failures[0].message.find("no predictions"), std::string::npos) << r3.failures[0].message;
  EvalOptions bad;
  bad.reference = t / "ref";
  bad.labels = t / "pred";
  bad.predictions = true;
  bad.segmentation.prediction_first_object = 0;
  EXPECT_THROW(run_eval(bad), ConfigError);
}

TEST(EvalField, AmodalMasksAgainstTheTrueOnes) {
  TempDir t;
  // Frame 3 (stem 0002): object 3 (rows 4-7, cols 4-7) in front of object 2 (rows 2-5, cols 2-5).
  LabelImage s3(12, 10, 1);
  fill_box(s3, 2, 2, 4, 4, 2);
  fill_box(s3, 4, 4, 4, 4, 3);
  s3(11, 9) = 0;                            // no reference there
  LabelImage a2(12, 10, 0), a3(12, 10, 0);  // true amodal masks as label images (value = label)
  fill_box(a2, 2, 2, 4, 4, 2);
  fill_box(a3, 4, 4, 4, 4, 3);
  for (const char* stem : {"0000", "0001"}) {
    LabelImage early(12, 10, 1);
    if (std::string(stem) == "0001") fill_box(early, 2, 2, 4, 4, 2);
    write_labels(t / "ref/s" / (std::string(stem) + ".png"), early);
    write_labels(t / "out/s/labels" / (std::string(stem) + ".png"), early);
  }
  write_mask(t / "ref/s/amodal/0001/2.png", a2, 2);
  write_labels(t / "ref/s/0002.png", s3);
  write_labels(t / "out/s/labels/0002.png", s3);
  write_mask(t / "ref/s/amodal/0002/2.png", a2, 2);
  write_mask(t / "ref/s/amodal/0002/3.png", a3, 3);
  // The build's amodal masks: object 2 exact; object 3 only its upper half (rows 4-5).
  write_mask(t / "out/s/amodal/0001/2.png", a2, 2);
  write_mask(t / "out/s/amodal/0002/2.png", a2, 2);
  LabelImage half3(12, 10, 0);
  fill_box(half3, 4, 4, 2, 4, 3);
  write_mask(t / "out/s/amodal/0002/3.png", half3, 3);
  const EvalResult r = eval(t / "ref", t / "out");
  ASSERT_EQ(r.exit_code(), 0) << (r.failures.empty() ? "" : r.failures[0].message);
  ASSERT_TRUE(r.amodal_evaluated);
  const std::vector<AmodalInstance>& f3 = r.sequences[0].frames[2].amodal;
  ASSERT_EQ(f3.size(), 2u);
  EXPECT_EQ(f3[0].label, 2);
  EXPECT_EQ(f3[0].age, 1);
  EXPECT_DOUBLE_EQ(f3[0].iou, 1.0);
  EXPECT_DOUBLE_EQ(f3[0].reference_occlusion, 4.0 / 16.0);  // 12 visible of 16
  EXPECT_DOUBLE_EQ(f3[0].predicted_occlusion, 4.0 / 16.0);
  EXPECT_EQ(f3[1].label, 3);
  EXPECT_EQ(f3[1].age, 0);
  EXPECT_DOUBLE_EQ(f3[1].iou, 8.0 / 16.0);
  const AmodalBreakdown& a = r.amodal;
  EXPECT_EQ(a.all.instances, 3);  // object 2 in frames 2 and 3, object 3 in frame 3
  EXPECT_DOUBLE_EQ(a.all.iou_sum, 1.0 + 1.0 + 0.5);
  EXPECT_EQ(a.by_occlusion[0].instances, 2);  // none occluded
  EXPECT_EQ(a.by_occlusion[2].instances, 1);  // 25%: the class 25-50%
  EXPECT_EQ(a.by_age[0].instances, 2);
  EXPECT_EQ(a.by_age[1].instances, 1);
  EXPECT_EQ(a.all.occluded_instances, 1);
  const nlohmann::json j = nlohmann::json::parse(eval_json(r, 3));
  EXPECT_EQ(j["amodal"]["instances"], 3);
  EXPECT_DOUBLE_EQ(j["amodal"]["mean_amodal_iou"].get<double>(), 2.5 / 3);
  EXPECT_EQ(j["sequences"][0]["frame_results"][2]["amodal"].size(), 2u);
  // A missing predicted mask is an empty one.
  fs::remove(t / "out/s/amodal/0002/3.png");
  EXPECT_DOUBLE_EQ(eval(t / "ref", t / "out").sequences[0].frames[2].amodal[1].iou, 0.0);
  // Without amodal/ in the labels tree: not evaluated.
  fs::remove_all(t / "out/s/amodal");
  EXPECT_FALSE(eval(t / "ref", t / "out").amodal_evaluated);
}

}  // namespace
}  // namespace gtbuild

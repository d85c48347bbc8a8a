// The evaluator (evaluate.hpp) on hand-written reference and labels trees:
// figures computed by hand, d_max from the reference depth, breakdowns,
// worst-frame ordering, clustering measures, error cases, determinism.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>
#include <nlohmann/json.hpp>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/pipeline/evaluate.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {
using test::TempDir;
namespace fs = std::filesystem;

LabelImage labels_from(int w, int h, std::initializer_list<int> values) {
  LabelImage img(w, h, 0);
  std::size_t i = 0;
  for (int v : values) img[i++] = static_cast<std::uint16_t>(v);
  EXPECT_EQ(i, img.size());
  return img;
}

void write_labels(const fs::path& file, const LabelImage& l) { write_file_atomic(file, encode_label_png(l, 1)); }

void write_stats(const fs::path& out, double max_dist) {
  test::write_text(out / "dataset_stats.json", "{\"config\": {\"GT.DifferenceThreshold\": 0.01, \"GT.MaxDist\": " +
                                                   std::to_string(max_dist) + "}}");
}

// Same pairs as test_metrics.cpp, figures counted by hand there:
//   reference        labels               object 2: IoU 3/7, P 3/5, R 3/5 (missed)
//   1 1 2 2 2 0      1 2 2 2 0 5          object 3: IoU 3/4, P 1,   R 3/4
//   1 1 2 2 3 3      1 1 2 1 3 2          background 7 px: 1 given an object
//   0 1 1 1 3 3      2 0 1 1 3 3
const LabelImage kRefA = labels_from(6, 3, {1, 1, 2, 2, 2, 0, 1, 1, 2, 2, 3, 3, 0, 1, 1, 1, 3, 3});
const LabelImage kPredA = labels_from(6, 3, {1, 2, 2, 2, 0, 5, 1, 1, 2, 1, 3, 2, 2, 0, 1, 1, 3, 3});
//   reference   labels     object 2 missing entirely (2 px unlabelled, 2 px background),
//   1 2 2 1     1 0 0 4    label 4 spurious (2 px, both on background)
//   1 2 2 1     1 1 1 4
const LabelImage kRefB = labels_from(4, 2, {1, 2, 2, 1, 1, 2, 2, 1});
const LabelImage kPredB = labels_from(4, 2, {1, 0, 0, 4, 1, 1, 1, 4});

/// REF/indoor/s1: 0000 (background only, perfect), 0001 (pair A), objects.json {2: box}
/// REF/outdoor:   0000 (background only, perfect), 0001 (pair B)
struct Trees {
  TempDir dir;
  fs::path ref = dir / "ref", out = dir / "out";
  Trees() {
    write_labels(ref / "indoor/s1/0000.png", LabelImage(6, 3, 1));
    write_labels(ref / "indoor/s1/0001.png", kRefA);
    test::write_text(ref / "indoor/s1/objects.json",
                     R"({"objects": [{"label": 2, "kind": "box", "size_m": [0.1, 0.2, 0.3]}]})");
    write_labels(out / "indoor/s1/labels/0000.png", LabelImage(6, 3, 1));
    write_labels(out / "indoor/s1/labels/0001.png", kPredA);
    write_labels(ref / "outdoor/0000.png", LabelImage(4, 2, 1));
    write_labels(ref / "outdoor/0001.png", kRefB);
    write_labels(out / "outdoor/labels/0000.png", LabelImage(4, 2, 1));
    write_labels(out / "outdoor/labels/0001.png", kPredB);
    write_stats(out, 2.0);
  }
  EvalResult run(std::optional<double> max_dist = std::nullopt) const {
    EvalOptions o;
    o.reference = ref;
    o.labels = out;
    o.max_dist = max_dist;
    return run_eval(o);
  }
};

TEST(Eval, CorpusFiguresOnHandMadeTrees) {
  const Trees t;
  const EvalResult r = t.run();
  EXPECT_EQ(r.exit_code(), 0);
  ASSERT_EQ(r.sequences.size(), 2u);
  EXPECT_EQ(r.sequences[0].id, "indoor/s1");
  EXPECT_EQ(r.sequences[1].id, "outdoor");
  EXPECT_TRUE(r.failures.empty());
  EXPECT_EQ(*r.max_dist, 2.0);
  EXPECT_EQ(r.max_dist_source, (t.out / "dataset_stats.json").string());

  const QualityTotals& c = r.quality.all;
  EXPECT_EQ(c.frames, 4);
  EXPECT_EQ(c.instances, 3);
  EXPECT_EQ(c.missed, 2);
  EXPECT_DOUBLE_EQ(*c.mean_iou(), (3.0 / 7.0 + 0.75 + 0.0) / 3.0);
  EXPECT_DOUBLE_EQ(*c.mean_precision(), (0.6 + 1.0 + 0.0) / 3.0);
  EXPECT_DOUBLE_EQ(*c.mean_recall(), (0.6 + 0.75 + 0.0) / 3.0);
  EXPECT_EQ(c.object_pixels, 13);
  EXPECT_EQ(c.object_unlabelled, 3);
  EXPECT_EQ(c.object_as_background, 3);
  EXPECT_EQ(c.object_as_other, 1);
  // Background: 18 + 7 + 8 + 4 pixels; given an object: 1 (pair A) + 2 (pair B).
  EXPECT_EQ(c.background_pixels, 37);
  EXPECT_EQ(c.background_as_object, 3);
  EXPECT_EQ(c.spurious_objects, 1);
  EXPECT_EQ(c.ignored_pixels, 2);

  const QualityTotals& s1 = r.sequences[0].quality.all;
  EXPECT_EQ(s1.instances, 2);
  EXPECT_DOUBLE_EQ(*s1.mean_iou(), (3.0 / 7.0 + 0.75) / 2.0);
  EXPECT_EQ(r.sequences[1].quality.all.spurious_objects, 1);
  EXPECT_FALSE(r.clustering.frames);  // no clusters/ written
}

TEST(Eval, BreakdownByKindFromObjectsJson) {
  const Trees t;
  const EvalResult r = t.run();
  EXPECT_TRUE(r.kinds_known);
  ASSERT_EQ(r.quality.by_kind.size(), 2u);
  const QualityTotals& box = r.quality.by_kind.at("box");
  EXPECT_EQ(box.instances, 1);
  EXPECT_DOUBLE_EQ(*box.mean_iou(), 3.0 / 7.0);
  const QualityTotals& unknown = r.quality.by_kind.at("unknown");  // object 3 of s1, object 2 of outdoor
  EXPECT_EQ(unknown.instances, 2);
  EXPECT_DOUBLE_EQ(*unknown.mean_iou(), 0.75 / 2.0);
  // Every instance here is below 300 px.
  EXPECT_EQ(r.quality.by_size[0].instances, 3);
  EXPECT_EQ(r.quality.by_size[1].instances, 0);
  EXPECT_EQ(r.quality.by_size[2].instances, 0);
}

TEST(Eval, BreakdownBySizeBuckets) {
  // 100x30: object 2 = 299 px (rows 0-2 minus one pixel), object 3 = 300 px (rows 3-5),
  // object 4 = 1000 px (rows 10-19); background the rest.
  LabelImage ref(100, 30, 1), pred(100, 30, 1);
  for (int v = 0; v < 3; ++v)
    for (int u = 0; u < 100; ++u) ref(u, v) = 2;
  ref(99, 2) = 1;
  for (int v = 3; v < 6; ++v)
    for (int u = 0; u < 100; ++u) ref(u, v) = 3;
  for (int v = 10; v < 20; ++v)
    for (int u = 0; u < 100; ++u) ref(u, v) = pred(u, v) = 4;  // 4 perfect
  for (int v = 3; v < 6; ++v)
    for (int u = 0; u < 50; ++u) pred(u, v) = 3;  // 3: half of it -> IoU 0.5
  // 2 is missed entirely.
  QualityBreakdown b;
  b.add(compare_labels(ref, pred), 4, {{4, "board"}});  // frame 4: object 4 placed in it, 2 and 3 earlier
  EXPECT_EQ(b.by_size[0].instances, 1);
  EXPECT_EQ(b.by_size[0].missed, 1);
  EXPECT_DOUBLE_EQ(*b.by_size[0].mean_iou(), 0.0);
  EXPECT_EQ(b.by_size[1].instances, 1);
  EXPECT_EQ(b.by_size[1].missed, 0);  // IoU 0.5 is not below 0.5
  EXPECT_DOUBLE_EQ(*b.by_size[1].mean_iou(), 0.5);
  EXPECT_EQ(b.by_size[2].instances, 1);
  EXPECT_DOUBLE_EQ(*b.by_size[2].mean_iou(), 1.0);
  EXPECT_EQ(b.by_age[0].instances, 1);  // placed in this frame: 4
  EXPECT_DOUBLE_EQ(*b.by_age[0].mean_iou(), 1.0);
  EXPECT_EQ(b.by_age[1].instances, 2);  // earlier: 2 and 3
  EXPECT_DOUBLE_EQ(*b.by_age[1].mean_iou(), 0.25);
  EXPECT_EQ(b.by_kind.at("board").instances, 1);
  EXPECT_EQ(b.by_kind.at("unknown").instances, 2);
  EXPECT_EQ(b.all.instances, 3);
  EXPECT_EQ(b.all.object_pixels, 1599);
}

TEST(Eval, WorstFramesFirst) {
  const Trees t;
  const EvalResult r = t.run();
  const std::vector<FrameRef> w = worst_frames(r, 10);
  ASSERT_EQ(w.size(), 4u);
  // outdoor/0001: score 0; indoor/s1/0001: (3/7 + 3/4) / 2; then the perfect frames by sequence, stem.
  EXPECT_EQ(w[0].sequence->id, "outdoor");
  EXPECT_EQ(w[0].frame->stem, "0001");
  EXPECT_DOUBLE_EQ(w[0].frame->metrics.score(), 0.0);
  EXPECT_EQ(w[1].sequence->id, "indoor/s1");
  EXPECT_EQ(w[1].frame->stem, "0001");
  EXPECT_DOUBLE_EQ(w[1].frame->metrics.score(), (3.0 / 7.0 + 0.75) / 2.0);
  EXPECT_EQ(w[2].sequence->id, "indoor/s1");
  EXPECT_EQ(w[2].frame->stem, "0000");
  EXPECT_EQ(w[3].sequence->id, "outdoor");
  EXPECT_EQ(w[3].frame->stem, "0000");
  EXPECT_EQ(worst_frames(r, 1).size(), 1u);
  EXPECT_TRUE(worst_frames(r, 0).empty());
  // The table lists them in that order.
  const std::string table = eval_table(r, 2);
  const std::size_t a = table.find("outdoor/0001"), b = table.find("indoor/s1/0001");
  ASSERT_NE(a, std::string::npos);
  ASSERT_NE(b, std::string::npos);
  EXPECT_LT(a, b);
  EXPECT_EQ(table.find("outdoor/0000"), std::string::npos);
}

TEST(Eval, MaxDistFromReferenceDepth) {
  // Reference 4x1: 1 2 2 1 with true depth 1.5 2.5 1.5 2.5 m: at d_max 2.0 the second
  // and fourth pixels are not reference any more. The labels (a build at d_max 2.0) left them 0.
  TempDir dir;
  const fs::path ref = dir / "ref", out = dir / "out";
  write_labels(ref / "seq/0000.png", labels_from(4, 1, {1, 2, 2, 1}));
  DepthImage depth(4, 1, 1.5f);
  depth[1] = depth[3] = 2.5f;
  test::write_depth(ref / "seq/depth/0000.png", depth);
  write_labels(out / "seq/labels/0000.png", labels_from(4, 1, {1, 0, 2, 0}));
  write_stats(out, 2.0);
  EvalOptions o{ref, out, std::nullopt};
  EvalResult r = run_eval(o);
  ASSERT_EQ(r.exit_code(), 0) << (r.failures.empty() ? "" : r.failures[0].message);
  EXPECT_TRUE(r.sequences[0].depth_masked);
  EXPECT_EQ(r.quality.all.ignored_pixels, 2);
  EXPECT_DOUBLE_EQ(*r.quality.all.mean_iou(), 1.0);
  EXPECT_EQ(r.quality.all.background_unlabelled, 0);

  // --max-dist 3.0 overrides the build's 2.0: nothing is masked, the labels miss pixels.
  o.max_dist = 3.0;
  r = run_eval(o);
  EXPECT_EQ(r.max_dist_source, "--max-dist");
  EXPECT_EQ(r.quality.all.ignored_pixels, 0);
  EXPECT_DOUBLE_EQ(*r.quality.all.mean_iou(), 0.5);  // object 2: 2 px, 1 labelled
  EXPECT_EQ(r.quality.all.background_unlabelled, 1);

  // Without dataset_stats.json and without --max-dist the depth cannot be applied.
  fs::remove(out / "dataset_stats.json");
  o.max_dist.reset();
  try {
    run_eval(o);
    ADD_FAILURE() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("dataset_stats.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--max-dist"), std::string::npos) << e.what();
  }
  // A reference without depth needs no d_max.
  fs::remove_all(ref / "seq/depth");
  r = run_eval(o);
  EXPECT_EQ(r.exit_code(), 0);
  EXPECT_FALSE(r.max_dist.has_value());
  EXPECT_EQ(r.max_dist_source, "none");
}

TEST(Eval, BadDatasetStatsOrMaxDist) {
  Trees t;
  test::write_text(t.out / "dataset_stats.json", "{\"config\": {}}");
  EXPECT_THROW(t.run(), ConfigError);
  test::write_text(t.out / "dataset_stats.json", "not json");
  EXPECT_THROW(t.run(), ConfigError);
  EXPECT_NO_THROW(t.run(1.0));  // --max-dist makes the build's file irrelevant
  EXPECT_THROW(t.run(-1.0), ConfigError);
}

TEST(Eval, ClusteringMeasuresFromClusterMaps) {
  Trees t;
  // indoor/s1/0001: the clustering of the hand-made case of test_metrics (USE 2/8 there)
  // on a 4x2 reference; outdoor/0001: one cluster per reference segment.
  // Replace indoor/s1 with 4x2 frames for this test.
  fs::remove_all(t.ref / "indoor");
  fs::remove_all(t.out / "indoor");
  const LabelImage ref = labels_from(4, 2, {1, 1, 2, 2, 1, 1, 2, 2});
  write_labels(t.ref / "indoor/s1/0000.png", ref);
  write_labels(t.out / "indoor/s1/labels/0000.png", ref);
  Image<std::int32_t> ids(4, 2, 0);
  const int a[8] = {0, 0, 0, 1, 0, 0, 1, 1};
  for (int i = 0; i < 8; ++i) ids[static_cast<std::size_t>(i)] = a[i];
  write_file_atomic(t.out / "indoor/s1/clusters/0000.png", encode_cluster_png(ids, 1));
  Image<std::int32_t> perfect(4, 2, 0);
  for (std::size_t i = 0; i < 8; ++i) perfect[i] = kRefB[i] == 2 ? 1 : 0;
  write_file_atomic(t.out / "outdoor/clusters/0001.png", encode_cluster_png(perfect, 1));  // 0000 has none
  const EvalResult r = t.run();
  ASSERT_EQ(r.exit_code(), 0) << r.failures[0].message;
  EXPECT_EQ(r.clustering.frames, 2);
  // USE 0.25 and 0; boundary recall at 2 px tolerance 1 and 1; clusters 2 and 2.
  EXPECT_DOUBLE_EQ(*r.clustering.mean_undersegmentation_error(), 0.125);
  EXPECT_DOUBLE_EQ(*r.clustering.mean_boundary_recall(), 1.0);
  EXPECT_DOUBLE_EQ(*r.clustering.mean_clusters(), 2.0);
  EXPECT_FALSE(r.sequences[1].frames[0].clustering.has_value());
  ASSERT_TRUE(r.sequences[1].frames[1].clustering.has_value());
  EXPECT_EQ(r.sequences[1].frames[1].clustering->use_sum, 0);
}

// ---------------------------------------------------------------- errors

TEST(Eval, MissingLabelFileFailsThatSequenceOnly) {
  Trees t;
  fs::remove(t.out / "outdoor/labels/0001.png");
  const EvalResult r = t.run();
  EXPECT_EQ(r.exit_code(), 1);
  ASSERT_EQ(r.failures.size(), 1u);
  EXPECT_EQ(r.failures[0].id, "outdoor");
  EXPECT_NE(r.failures[0].message.find((t.out / "outdoor/labels/0001.png").string()), std::string::npos)
      << r.failures[0].message;
  EXPECT_NE(r.failures[0].message.find("missing"), std::string::npos);
  // The other sequence is evaluated and alone in the corpus.
  EXPECT_TRUE(r.sequences[0].ok);
  EXPECT_FALSE(r.sequences[1].ok);
  EXPECT_EQ(r.quality.all.instances, 2);
  EXPECT_EQ(r.evaluated(), 1u);
  const std::string table = eval_table(r, 5);
  EXPECT_NE(table.find("FAILED"), std::string::npos);
}

TEST(Eval, SequenceNotBuilt) {
  Trees t;
  fs::remove_all(t.out / "outdoor");
  const EvalResult r = t.run();
  ASSERT_EQ(r.failures.size(), 1u);
  EXPECT_NE(r.failures[0].message.find((t.out / "outdoor/labels").string()), std::string::npos)
      << r.failures[0].message;
}

TEST(Eval, SizeMismatchNamesBothFiles) {
  Trees t;
  write_labels(t.out / "outdoor/labels/0001.png", LabelImage(5, 2, 1));
  const EvalResult r = t.run();
  ASSERT_EQ(r.failures.size(), 1u);
  const std::string& m = r.failures[0].message;
  EXPECT_NE(m.find((t.out / "outdoor/labels/0001.png").string()), std::string::npos) << m;
  EXPECT_NE(m.find((t.ref / "outdoor/0001.png").string()), std::string::npos) << m;
  EXPECT_NE(m.find("5x2"), std::string::npos) << m;
  EXPECT_NE(m.find("4x2"), std::string::npos) << m;
}

TEST(Eval, UnreadablePngsAndJson) {
  {
    Trees t;
    test::write_text(t.out / "outdoor/labels/0000.png", "this is not a PNG");
    const EvalResult r = t.run();
    ASSERT_EQ(r.failures.size(), 1u);
    EXPECT_NE(r.failures[0].message.find((t.out / "outdoor/labels/0000.png").string()), std::string::npos);
  }
  {
    Trees t;
    test::write_text(t.ref / "outdoor/0001.png", "\x89PNG\r\n\x1a\n truncated");
    const EvalResult r = t.run();
    ASSERT_EQ(r.failures.size(), 1u);
    EXPECT_NE(r.failures[0].message.find((t.ref / "outdoor/0001.png").string()), std::string::npos);
  }
  {
    Trees t;
    write_file_atomic(t.out / "outdoor/clusters/0001.png", encode_label_png(LabelImage(4, 2, 1), 1));  // 16-bit grey
    const EvalResult r = t.run();
    ASSERT_EQ(r.failures.size(), 1u);
    EXPECT_NE(r.failures[0].message.find((t.out / "outdoor/clusters/0001.png").string()), std::string::npos);
  }
  {
    Trees t;
    test::write_text(t.ref / "indoor/s1/objects.json", R"({"objects": [{"label": 1, "kind": "box"}]})");
    const EvalResult r = t.run();
    ASSERT_EQ(r.failures.size(), 1u);
    EXPECT_NE(r.failures[0].message.find("objects.json"), std::string::npos);
    EXPECT_NE(r.failures[0].message.find("objects[0]"), std::string::npos);
  }
  {
    Trees t;  // depth/ exists, but not for every frame
    test::write_depth(t.ref / "outdoor/depth/0000.png", DepthImage(4, 2, 1.0f));
    const EvalResult r = t.run();
    ASSERT_EQ(r.failures.size(), 1u);
    EXPECT_NE(r.failures[0].message.find((t.ref / "outdoor/depth/0001.png").string()), std::string::npos)
        << r.failures[0].message;
  }
}

TEST(Eval, BadRoots) {
  TempDir dir;
  EvalOptions o{dir / "nope", dir.path(), 2.0};
  EXPECT_THROW(run_eval(o), InputError);
  o.reference = dir.path();
  o.labels = dir / "nope";
  EXPECT_THROW(run_eval(o), InputError);
  fs::create_directories(dir / "empty");
  o.reference = dir / "empty";
  o.labels = dir.path();
  EXPECT_THROW(run_eval(o), InputError);  // no reference sequence
}

TEST(Eval, WarnsAboutLabelsWithoutReference) {
  Trees t;
  write_labels(t.out / "extra/labels/0000.png", LabelImage(4, 2, 1));
  write_labels(t.out / "outdoor/labels/0002.png", LabelImage(4, 2, 1));
  const EvalResult r = t.run();
  EXPECT_EQ(r.exit_code(), 0);
  ASSERT_EQ(r.warnings.size(), 2u);
  EXPECT_NE(r.warnings[0].find("outdoor/labels: 1 label image"), std::string::npos) << r.warnings[0];
  EXPECT_NE(r.warnings[1].find("extra"), std::string::npos) << r.warnings[1];
}

TEST(Eval, ReferenceRootIsOneSequence) {
  // REFDIR itself holds the images: its name is the sequence id, as in gtbuild build.
  TempDir dir;
  write_labels(dir / "seq7/0000.png", kRefB);
  write_labels(dir / "out/seq7/labels/0000.png", kRefB);
  const EvalResult r = run_eval(EvalOptions{dir / "seq7", dir / "out", std::nullopt});
  ASSERT_EQ(r.sequences.size(), 1u);
  EXPECT_EQ(r.sequences[0].id, "seq7");
  EXPECT_TRUE(r.sequences[0].ok);
  EXPECT_DOUBLE_EQ(*r.quality.all.mean_iou(), 1.0);
}

// ---------------------------------------------------------------- output

TEST(Eval, JsonHasEverythingAndIsDeterministic) {
  Trees t;
  // Several more frames so that threads really interleave.
  for (int k = 2; k < 40; ++k) {
    char stem[16];
    std::snprintf(stem, sizeof stem, "%04d", k);
    write_labels(t.ref / "outdoor" / (std::string(stem) + ".png"), kRefB);
    write_labels(t.out / "outdoor/labels" / (std::string(stem) + ".png"), k % 2 ? kRefB : kPredB);
  }
  std::string one, two;
  tbb::task_arena(1).execute([&] { one = eval_json(t.run(), 5); });
  tbb::task_arena(2).execute([&] { two = eval_json(t.run(), 5); });
  EXPECT_EQ(one, two);

  const auto j = nlohmann::json::parse(one);
  EXPECT_EQ(j["sequences_found"], 2);
  EXPECT_EQ(j["max_dist"], 2.0);
  for (const char* key : {"summary", "by_size", "by_kind"}) EXPECT_TRUE(j["corpus"].contains(key)) << key;
  for (const char* key : {"frames", "instances", "mean_iou", "mean_precision", "mean_recall", "missed", "missed_share",
                          "object_unlabelled_share", "object_as_background_share", "object_as_other_share",
                          "background_as_object_share", "spurious_objects"})
    EXPECT_TRUE(j["corpus"]["summary"].contains(key)) << key;
  EXPECT_TRUE(j["corpus"]["by_size"].contains("300-1000"));
  EXPECT_TRUE(j["corpus"]["by_age"].contains("placed"));
  EXPECT_TRUE(j["corpus"]["by_age"].contains("earlier"));
  EXPECT_TRUE(j["corpus"]["erosion"].contains("pooled_lost_share"));
  EXPECT_EQ(j["corpus"]["by_kind"]["box"]["instances"], 1);
  EXPECT_EQ(j["worst_frames"].size(), 5u);
  EXPECT_EQ(j["worst_frames"][0]["sequence"], "outdoor");
  EXPECT_EQ(j["worst_frames"][0]["stem"], "0001");
  EXPECT_TRUE(j["clustering"].is_null());
  const auto& s1 = j["sequences"][0];
  EXPECT_EQ(s1["sequence"], "indoor/s1");
  EXPECT_EQ(s1["status"], "evaluated");
  const auto& inst = s1["frame_results"][1]["instances"];
  ASSERT_EQ(inst.size(), 2u);
  EXPECT_EQ(inst[0]["label"], 2);
  EXPECT_EQ(inst[0]["kind"], "box");
  EXPECT_EQ(inst[0]["size"], "<300");
  EXPECT_DOUBLE_EQ(inst[0]["iou"].get<double>(), 3.0 / 7.0);
  EXPECT_EQ(inst[0]["missed"], true);
  EXPECT_EQ(inst[1]["kind"], "unknown");
  EXPECT_EQ(j["sequences"][1]["frame_results"][1]["spurious"][0]["label"], 4);
  // 20 of the 40 outdoor frames are pair B (one instance each, IoU 0), 20 perfect; s1 as before.
  EXPECT_DOUBLE_EQ(j["corpus"]["summary"]["mean_iou"].get<double>(), (3.0 / 7.0 + 0.75 + 20 * 0.0 + 19 * 1.0) / 41.0);
}

}  // namespace
}  // namespace gtbuild

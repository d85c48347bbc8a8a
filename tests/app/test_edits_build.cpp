// Edits in a real build: replay after the automatic steps of their frame,
// carry-over into later frames and occlusion, robustness to a change of τ_GT
// and of the clustering, statistics, failures that leave the previous output,
// `gtbuild edits check` through the binary.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/edits_io.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

using ::testing::HasSubstr;
using json = nlohmann::json;
namespace fs = std::filesystem;

constexpr int kW = 40, kH = 30;

/// A label image: `fill` everywhere, then the rectangles [u0, u1) x [v0, v1) in order.
struct Rect {
  int u0, v0, u1, v1;
  std::uint16_t label;
};
LabelImage label_image(std::uint16_t fill, const std::vector<Rect>& rects) {
  LabelImage l(kW, kH, fill);
  for (const Rect& r : rects)
    for (int v = r.v0; v < r.v1; ++v)
      for (int u = r.u0; u < r.u1; ++u) l(u, v) = r.label;
  return l;
}

// The scene, a floor at 1 m seen from above:
//  0000  empty
//  0001  box A (u 5..14, v 5..14) 40 mm tall; beside it its flat lid T
//        (u 15..19, v 5..14), 7 mm tall; and a cable F (u 30..33, v 20..23)
//        that someone moved 15 mm nearer: not an object.
//  0002  box B (u 10..19, v 10..19) on top of A and T, occluding part of them
//  0003  nothing placed
// Object 2 is A and T; F is floor. τ = 5 mm finds A, T and F; τ = 10 mm finds
// A and F; τ = 20 mm finds A only.
const Rect kA{5, 5, 15, 15, 2}, kT{15, 5, 20, 15, 2}, kF{30, 20, 34, 24, 2}, kB{10, 10, 20, 20, 3};

void write_scene(const fs::path& seq) {
  DepthImage d0 = test::flat(kW, kH, 1.0f);
  DepthImage d1 = d0;
  test::paint(d1, kA.u0, kA.v0, kA.u1, kA.v1, 0.960f);
  test::paint(d1, kT.u0, kT.v0, kT.u1, kT.v1, 0.993f);
  test::paint(d1, kF.u0, kF.v0, kF.u1, kF.v1, 0.985f);
  DepthImage d2 = d1;
  test::paint(d2, kB.u0, kB.v0, kB.u1, kB.v1, 0.900f);
  test::write_sequence(seq, {d0, d1, d2, d2});
}

// The right answer: A and T are object 2, F is floor, B occludes part of A and T.
const LabelImage kTruth1 = label_image(1, {kA, kT});
const LabelImage kTruth2 = label_image(1, {kA, kT, kB});

// The corrections a person made once, looking at a τ = 10 mm build.
const char* kSceneEdits = R"({"edits": [
  {"frame": "0001", "op": "fill_polygon", "points": [[15,5],[19,5],[19,14],[15,14]], "label": 2, "comment": "lid"},
  {"frame": "0001", "op": "erase", "points": [[30,20],[33,20],[33,23],[30,23]], "to": "background"},
  {"op": "set_class", "label": 2, "class": "box"},
  {"op": "set_class", "label": 3, "class": "box"}
]})";

Config scene_config(double tau) {
  Config c = test::handmade_config();
  c.label.difference_threshold = tau;
  c.label.min_component_size = 10;
  c.output.overlay = false;
  return c;
}

BuildResult build(const fs::path& data, const fs::path& out, const Config& config,
                  std::optional<fs::path> edits_root = std::nullopt) {
  BuildOptions o;
  o.dataset = data;
  o.out = out;
  o.config = config;
  o.edits_root = std::move(edits_root);
  o.progress = false;
  return run_build(o);
}

json read_json(const fs::path& f) { return json::parse(test::slurp(f)); }

TEST(EditsBuild, SameEditFileFixesTheSameObjectWhateverTau) {
  test::TempDir t;
  write_scene(t / "data" / "seq");
  // Without edits, τ = 10 mm misses the lid and takes the cable.
  {
    const BuildResult r = build(t / "data", t / "plain", scene_config(0.010));
    ASSERT_EQ(r.exit_code(), 0) << (r.failures.empty() ? "" : r.failures[0].message);
    EXPECT_EQ(test::read_labels(t / "plain" / "seq" / "labels" / "0001.png"), label_image(1, {kA, kF}));
  }
  test::write_text(t / "data" / "seq" / "edits.json", kSceneEdits);
  // stale[i] = whether edit i (fill lid, erase cable) changes nothing at that τ.
  const std::vector<std::tuple<double, bool, bool>> runs = {
      {0.005, true, false}, {0.010, false, false}, {0.020, false, true}};
  for (const auto& [tau, lid_stale, cable_stale] : runs) {
    SCOPED_TRACE("tau = " + std::to_string(tau));
    const fs::path out = t / ("out" + std::to_string(static_cast<int>(tau * 1000)));
    const BuildResult r = build(t / "data", out, scene_config(tau));
    ASSERT_EQ(r.exit_code(), 0) << (r.failures.empty() ? "" : r.failures[0].message);
    EXPECT_EQ(test::read_labels(out / "seq" / "labels" / "0000.png"), label_image(1, {}));
    EXPECT_EQ(test::read_labels(out / "seq" / "labels" / "0001.png"), kTruth1);
    EXPECT_EQ(test::read_labels(out / "seq" / "labels" / "0002.png"), kTruth2);
    EXPECT_EQ(test::read_labels(out / "seq" / "labels" / "0003.png"), kTruth2);

    const json s = read_json(out / "seq" / "stats.json");
    const json& e = s["edits"];
    EXPECT_EQ(e["file"], (t / "data" / "seq" / "edits.json").string());
    EXPECT_EQ(e["edits"], 4);
    ASSERT_EQ(e["per_edit"].size(), 4u);
    EXPECT_EQ(e["per_edit"][0]["stale"], lid_stale);
    EXPECT_EQ(e["per_edit"][0]["pixels_changed"], lid_stale ? 0 : 50);
    EXPECT_EQ(e["per_edit"][1]["stale"], cable_stale);
    EXPECT_EQ(e["per_edit"][1]["pixels_changed"], cable_stale ? 0 : 16);
    EXPECT_EQ(e["stale"], int(lid_stale) + int(cable_stale));
    EXPECT_EQ(e["applied"], 4 - int(lid_stale) - int(cable_stale));
    EXPECT_EQ(e["pixels_changed"], (lid_stale ? 0 : 50) + (cable_stale ? 0 : 16));
    if (lid_stale) {
      EXPECT_THAT(e["per_edit"][0]["stale_reason"].get<std::string>(), HasSubstr("already has label 2"));
    }
    EXPECT_EQ(s["frame_stats"][1]["edits_applied"], 2 - int(lid_stale) - int(cable_stale));
    EXPECT_EQ(s["frame_stats"][1]["edit_pixels_changed"], e["pixels_changed"]);
    EXPECT_EQ(s["frame_stats"][1]["object_pixels"], 150) << "pixels placed count the corrected object";
    EXPECT_EQ(s["objects"][0]["class"], "box");
    EXPECT_EQ(s["objects"][0]["pixels_last_frame"], 150 - 50);
    EXPECT_TRUE(s["objects"][0]["merged_into"].is_null());

    const json d = read_json(out / "dataset_stats.json");
    EXPECT_EQ(d["edits"]["files"], 1);
    EXPECT_EQ(d["edits"]["edits"], 4);
    EXPECT_EQ(d["edits"]["stale"], e["stale"]);
    EXPECT_EQ(d["edits"]["pixels_changed"], e["pixels_changed"]);
    ASSERT_EQ(d["edits"]["stale_edits"].size(), e["stale"].get<std::size_t>());
    if (lid_stale) {
      EXPECT_EQ(d["edits"]["stale_edits"][0]["sequence"], "seq");
      EXPECT_EQ(d["edits"]["stale_edits"][0]["index"], 0);
      EXPECT_EQ(d["edits"]["stale_edits"][0]["frame"], "0001");
    }
  }
}

TEST(EditsBuild, CorrectionsCarryIntoLaterFramesAndCanBeOccluded) {
  test::TempDir t;
  write_scene(t / "data" / "seq");
  test::write_text(t / "data" / "seq" / "edits.json", kSceneEdits);
  ASSERT_EQ(build(t / "data", t / "out", scene_config(0.010)).exit_code(), 0);
  const LabelImage s2 = test::read_labels(t / "out" / "seq" / "labels" / "0002.png");
  const LabelImage s3 = test::read_labels(t / "out" / "seq" / "labels" / "0003.png");
  // The lid was filled in 0001 only: its unoccluded part is still object 2 two frames later,
  EXPECT_EQ(s2(17, 6), 2);
  EXPECT_EQ(s3(19, 9), 2);
  // its part under box B is B's,
  EXPECT_EQ(s2(17, 12), 3);
  // and the cable, erased in 0001, stays floor (it did not move again).
  EXPECT_EQ(s2(31, 21), 1);
  EXPECT_EQ(s3(31, 21), 1);
}

TEST(EditsBuild, ReassignHitsTheClusterAtThePixelWhateverTheClustering) {
  // With VCCS the expected result is the automatic one with the cluster of the
  // pixel (read from Output.Clusters) relabelled, and frame 0002 carrying the
  // edited labels wherever step 5 did not overwrite them.
  test::TempDir t;
  write_scene(t / "data" / "seq");
  Config c = scene_config(0.010);
  c.cluster.method = ClusterMethod::vccs;
  c.cluster.vccs.voxel_resolution = 0.004;
  c.cluster.vccs.seed_resolution = 0.012;
  c.output.clusters = true;
  ASSERT_EQ(build(t / "data", t / "plain", c).exit_code(), 0);
  const LabelImage plain1 = test::read_labels(t / "plain" / "seq" / "labels" / "0001.png");
  const LabelImage plain2 = test::read_labels(t / "plain" / "seq" / "labels" / "0002.png");
  const fs::path cluster_png = t / "plain" / "seq" / "clusters" / "0001.png";
  const Image<std::int32_t> clusters = decode_cluster_png(read_file(cluster_png), cluster_png.string());

  test::write_text(t / "data" / "seq" / "edits.json", R"({"edits": [
      {"frame": "0001", "op": "reassign", "cluster_at": [31, 21], "label": 1},
      {"frame": "0001", "op": "reassign", "cluster_at": [17, 8], "label_at": [7, 7]}
    ]})");
  const BuildResult r = build(t / "data", t / "out", c);
  ASSERT_EQ(r.exit_code(), 0) << (r.failures.empty() ? "" : r.failures[0].message);

  LabelImage expect1 = plain1;
  const std::int32_t cable = clusters(31, 21), lid = clusters(17, 8);
  ASSERT_NE(cable, lid);
  std::int64_t changed0 = 0, changed1 = 0;
  for (std::size_t i = 0; i < expect1.size(); ++i) {
    if (clusters[i] == cable && expect1[i] != 1) ++changed0, expect1[i] = 1;
    if (clusters[i] == lid && expect1[i] != plain1(7, 7)) ++changed1, expect1[i] = plain1(7, 7);
  }
  ASSERT_GT(changed0, 0) << "the cable's cluster voted: the edit must change something";
  ASSERT_GT(changed1, 0) << "the lid's cluster did not vote: the edit must change something";
  EXPECT_EQ(test::read_labels(t / "out" / "seq" / "labels" / "0001.png"), expect1);

  LabelImage expect2 = plain2;
  for (std::size_t i = 0; i < expect2.size(); ++i)
    if (plain2[i] != 0 && plain2[i] != 3) expect2[i] = expect1[i];
  EXPECT_EQ(test::read_labels(t / "out" / "seq" / "labels" / "0002.png"), expect2);

  const json e = read_json(t / "out" / "seq" / "stats.json")["edits"];
  EXPECT_EQ(e["per_edit"][0]["pixels_changed"], changed0);
  EXPECT_EQ(e["per_edit"][1]["pixels_changed"], changed1);
}

TEST(EditsBuild, FirstFrameEditsUseItsClustering) {
  // Frame 0000 has no clustering of its own; an erase of a cluster there gets one.
  test::TempDir t;
  write_scene(t / "data" / "seq");
  test::write_text(t / "data" / "seq" / "edits.json", R"({"edits": [
      {"frame": "0000", "op": "erase", "cluster_at": [2, 3]},
      {"frame": "0000", "op": "fill_polygon", "points": [[36,0],[39,0],[39,2],[36,2]], "label": 0}
    ]})");
  ASSERT_EQ(build(t / "data", t / "out", scene_config(0.010)).exit_code(), 0);
  LabelImage expect0 = label_image(1, {{36, 0, 40, 3, 0}});
  expect0(2, 3) = 0;  // the pixel method: the cluster is that pixel
  EXPECT_EQ(test::read_labels(t / "out" / "seq" / "labels" / "0000.png"), expect0);
  LabelImage expect3 = label_image(1, {kA, kF, kB, {36, 0, 40, 3, 0}});
  expect3(2, 3) = 0;  // unchanged depth: nothing relabels them
  EXPECT_EQ(test::read_labels(t / "out" / "seq" / "labels" / "0003.png"), expect3);
}

TEST(EditsBuild, MergeAndFilterComponentsCarryOver) {
  test::TempDir t;
  write_scene(t / "data" / "seq");
  test::write_text(t / "data" / "seq" / "edits.json", R"({"edits": [
      {"frame": "0001", "op": "filter_components", "min_size": 20},
      {"frame": "0002", "op": "merge", "from": 3, "into": 2},
      {"op": "set_class", "label": 2, "class": "stack"}
    ]})");
  ASSERT_EQ(build(t / "data", t / "out", scene_config(0.010)).exit_code(), 0);
  // The C key drops the cable (16 px < 20) back to floor; box B is merged into A.
  EXPECT_EQ(test::read_labels(t / "out" / "seq" / "labels" / "0001.png"), label_image(1, {kA}));
  EXPECT_EQ(test::read_labels(t / "out" / "seq" / "labels" / "0002.png"), label_image(1, {kA, {10, 10, 20, 20, 2}}));
  EXPECT_EQ(test::read_labels(t / "out" / "seq" / "labels" / "0003.png"), label_image(1, {kA, {10, 10, 20, 20, 2}}));
  const json s = read_json(t / "out" / "seq" / "stats.json");
  EXPECT_EQ(s["objects"][1]["label"], 3);
  EXPECT_EQ(s["objects"][1]["merged_into"], 2);
  EXPECT_EQ(s["objects"][1]["pixels_placed"], 0);
  EXPECT_EQ(s["objects"][0]["class"], "stack");
  EXPECT_EQ(s["edits"]["per_edit"][0]["pixels_changed"], 16);
  EXPECT_EQ(s["edits"]["per_edit"][1]["pixels_changed"], 100);
}

TEST(EditsBuild, EditsTreeGivenWithEditsDir) {
  test::TempDir t;
  write_scene(t / "data" / "site" / "seq");
  test::write_text(t / "edits" / "site" / "seq.json", kSceneEdits);
  const BuildResult r = build(t / "data", t / "out", scene_config(0.010), t / "edits");
  ASSERT_EQ(r.exit_code(), 0);
  EXPECT_EQ(test::read_labels(t / "out" / "site" / "seq" / "labels" / "0001.png"), kTruth1);
  EXPECT_EQ(read_json(t / "out" / "site" / "seq" / "stats.json")["edits"]["file"],
            (t / "edits" / "site" / "seq.json").string());
  // The other form of the tree, <id>/edits.json.
  fs::remove(t / "edits" / "site" / "seq.json");
  test::write_text(t / "edits" / "site" / "seq" / "edits.json", kSceneEdits);
  ASSERT_EQ(build(t / "data", t / "out2", scene_config(0.010), t / "edits").exit_code(), 0);
  EXPECT_EQ(test::read_labels(t / "out2" / "site" / "seq" / "labels" / "0001.png"), kTruth1);
  // An edit file of no sequence is reported, not silently ignored.
  test::write_text(t / "edits" / "site" / "seq4.json", kSceneEdits);
  const BuildResult r3 = build(t / "data", t / "out3", scene_config(0.010), t / "edits");
  // (The scene has no camera.json: its default-camera warning is the other one, issue 21.)
  ASSERT_EQ(r3.warnings.size(), 2u);
  const std::string& edit_warning =
      r3.warnings[0].find("edit file") != std::string::npos ? r3.warnings[0] : r3.warnings[1];
  const std::string& camera_warning = &edit_warning == &r3.warnings[0] ? r3.warnings[1] : r3.warnings[0];
  EXPECT_THAT(edit_warning, HasSubstr("seq4.json: edit file of no sequence"));
  EXPECT_THAT(camera_warning, HasSubstr("the Kinect v1 default intrinsics are used"));
}

// ---------------------------------------------------------------- failures

/// Every file under `dir` with its bytes.
std::map<std::string, std::string> tree(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out[relative_id(e.path(), dir)] = test::slurp(e.path());
  return out;
}

/// Build "good" and "bad" once without edits, then with `bad_edits` in bad/.
struct FailedRebuild {
  test::TempDir t;
  std::map<std::string, std::string> bad_before;
  test::RunResult run;
  explicit FailedRebuild(const std::string& bad_edits) {
    write_scene(t / "data" / "bad");
    write_scene(t / "data" / "good");
    const std::string args = "-q build '" + (t / "data").string() + "' --out '" + (t / "out").string() + "'" +
                             test::handmade() + " --set GT.minConnectedComponentSize=10 --set Output.Overlay=false";
    const test::RunResult first = test::run_gtbuild(args);
    if (first.status != 0) throw std::runtime_error("first build failed: " + first.output);
    bad_before = tree(t / "out" / "bad");
    test::write_text(t / "data" / "bad" / "edits.json", bad_edits);
    test::write_text(t / "data" / "good" / "edits.json", kSceneEdits);
    run = test::run_gtbuild(args);
  }
  std::string edits_file() const { return (t / "data" / "bad" / "edits.json").string(); }
};

void expect_failed_alone(const FailedRebuild& f, const std::string& message) {
  EXPECT_EQ(f.run.status, 1) << f.run.output;
  EXPECT_THAT(f.run.output, HasSubstr(message));
  EXPECT_EQ(tree(f.t / "out" / "bad"), f.bad_before) << "the failed sequence's previous output must stay";
  // The other sequence was built, with its edits.
  EXPECT_EQ(test::read_labels(f.t / "out" / "good" / "labels" / "0001.png"), kTruth1);
  const json d = read_json(f.t / "out" / "dataset_stats.json");
  ASSERT_EQ(d["failures"].size(), 1u);
  EXPECT_EQ(d["failures"][0]["sequence"], "bad");
  EXPECT_THAT(d["failures"][0]["reason"].get<std::string>(), HasSubstr(message));
  for (const auto& e : fs::directory_iterator(f.t / "out"))
    EXPECT_THAT(e.path().filename().string(), ::testing::Not(HasSubstr("staging")));
}

TEST(EditsBuildFailure, PixelOutsideTheImage) {
  FailedRebuild f(R"({"edits": [{"frame": "0001", "op": "reassign", "cluster_at": [40, 3], "label": 1}]})");
  expect_failed_alone(f, f.edits_file() + ": edits[0].cluster_at: pixel [40, 3] is outside the 40x30 image");
}

TEST(EditsBuildFailure, NothingOfTheSequenceIsWrittenOnAFreshBuild) {
  test::TempDir t;
  write_scene(t / "data" / "bad");
  write_scene(t / "data" / "good");
  test::write_text(t / "data" / "bad" / "edits.json",
                   R"({"edits": [{"frame": "0003", "op": "merge", "from": 3, "into": 2},
                                 {"frame": "0003", "op": "fill_polygon", "points": [[0,0],[4,0],[4,4]], "label": 3}]})");
  const BuildResult r = build(t / "data", t / "out", scene_config(0.010));
  EXPECT_EQ(r.exit_code(), 1);
  ASSERT_EQ(r.failures.size(), 1u);
  EXPECT_THAT(r.failures[0].message, HasSubstr("edits[1].label: label 3 does not exist in frame 0003"));
  EXPECT_FALSE(fs::exists(t / "out" / "bad"));
  EXPECT_TRUE(fs::exists(t / "out" / "good" / "stats.json"));
  for (const auto& e : fs::directory_iterator(t / "out"))
    EXPECT_THAT(e.path().filename().string(), ::testing::Not(HasSubstr("staging")));
}

TEST(EditsBuildFailure, SyntaxError) {
  FailedRebuild f("{\"edits\": [\n  {\"frame\": \"0001\",, \"op\": \"merge\"}\n]}");
  expect_failed_alone(f, f.edits_file() + ": invalid JSON at line 2, column 20");
}

TEST(EditsBuildFailure, UnknownFrameOpFieldAndPixelAllListed) {
  FailedRebuild f(R"({"edits": [
      {"frame": "0007", "op": "filter_components", "min_size": 5},
      {"frame": "0001", "op": "paint", "label": 2},
      {"frame": "0001", "op": "filter_components", "min_size": 5, "size": 3},
      {"frame": "0001", "op": "erase", "cluster_at": [3, 99]}
    ]})");
  // Every problem of the file in one message.
  expect_failed_alone(f, f.edits_file() + ": edits[1].op: unknown op 'paint'");
  EXPECT_THAT(f.run.output, HasSubstr("edits[3].cluster_at: pixel [3, 99] is outside the 40x30 image"));
  EXPECT_THAT(f.run.output, HasSubstr("edits[2].size: unknown field for op filter_components"));
  EXPECT_THAT(f.run.output, HasSubstr("edits[0].frame: frame '0007' is not a frame of the sequence"));
}

TEST(EditsBuildFailure, PolygonWithTwoPoints) {
  FailedRebuild f(R"({"edits": [{"frame": "0001", "op": "erase", "points": [[1,1],[5,5]]}]})");
  expect_failed_alone(f, f.edits_file() + ": edits[0].points: a polygon needs at least 3 points");
}

TEST(EditsBuildFailure, LabelThatDoesNotExistInItsFrame) {
  // Known only while labelling: object 2 is fully covered... here: merged away
  // in 0002 before an edit of 0003 gives a cluster its label. The sequence
  // fails in frame 0003, after 0000..0002 were labelled: nothing is written.
  FailedRebuild f(R"({"edits": [
      {"frame": "0002", "op": "merge", "from": 2, "into": 3},
      {"frame": "0003", "op": "reassign", "cluster_at": [1, 1], "label": 2}
    ]})");
  expect_failed_alone(f, f.edits_file() + ": edits[1].label: label 2 does not exist in frame 0003 (no pixel has it)");
}

// ---------------------------------------------------------------- determinism

TEST(EditsBuild, OutputIsTheSameWhateverTheThreadCount) {
  test::TempDir t;
  write_scene(t / "data" / "a");
  write_scene(t / "data" / "b");
  test::write_text(t / "data" / "a" / "edits.json", kSceneEdits);
  test::write_text(t / "data" / "b" / "edits.json", R"({"edits": [{"frame": "0002", "op": "merge", "from": 3,
      "into": 2}, {"frame": "0003", "op": "erase", "cluster_at": [0, 0]}]})");
  const std::string set = test::handmade() + " --set GT.minConnectedComponentSize=10";
  for (const char* threads : {"1", "2"}) {
    const test::RunResult r =
        test::run_gtbuild(std::string("-q --threads ") + threads + " build '" + (t / "data").string() + "' --out '" +
                          (t / ("out" + std::string(threads))).string() + "'" + set);
    ASSERT_EQ(r.status, 0) << r.output;
  }
  for (const char* seq : {"a", "b"}) EXPECT_EQ(tree(t / "out1" / seq), tree(t / "out2" / seq)) << seq;
}

// ---------------------------------------------------------------- gtbuild edits check

TEST(EditsCheck, GoodFilesExitZero) {
  test::TempDir t;
  write_scene(t / "data" / "a");
  write_scene(t / "data" / "b");
  test::write_text(t / "data" / "a" / "edits.json", kSceneEdits);
  const test::RunResult r = test::run_gtbuild("edits check '" + (t / "data").string() + "'");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("ok      " + (t / "data" / "a" / "edits.json").string() + ": 4 edits"));
  EXPECT_THAT(r.output, HasSubstr("checked 1 edit file(s) (4 well-formed edits) of 2 sequences: 0 problems"));
  EXPECT_THAT(r.output, HasSubstr("not checked: whether each label exists in its frame"));
  EXPECT_FALSE(fs::exists(t / "data" / "a" / "labels")) << "check writes nothing";
}

TEST(EditsCheck, BadFilesExitOneWithEveryProblemListed) {
  test::TempDir t;
  write_scene(t / "data" / "a");
  write_scene(t / "data" / "b");
  write_scene(t / "data" / "c");
  test::write_text(t / "edits" / "a.json", "{\"edits\": [\n  {\"frame\": \"0001\" \"op\": \"merge\"}\n]}");
  test::write_text(t / "edits" / "b" / "edits.json", R"({"edits": [
      {"frame": "0001", "op": "reassign", "cluster_at": [3, 30], "label": 1},
      {"frame": "0009", "op": "merge", "from": 3, "into": 2},
      {"frame": "0002", "op": "fill_polygon", "points": [[1,1],[2,2],[3,1]], "label": 4}
    ]})");
  test::write_text(t / "edits" / "c.json", kSceneEdits);
  test::write_text(t / "edits" / "d.json", kSceneEdits);  // no sequence d
  const test::RunResult r =
      test::run_gtbuild("edits check '" + (t / "data").string() + "' --edits '" + (t / "edits").string() + "'");
  EXPECT_EQ(r.status, 1) << r.output;
  const std::string a = (t / "edits" / "a.json").string(), b = (t / "edits" / "b" / "edits.json").string();
  EXPECT_THAT(r.output, HasSubstr(a + ": invalid JSON at line 2, column 23"));
  EXPECT_THAT(r.output, HasSubstr(b + ": edits[0].cluster_at: pixel [3, 30] is outside the 40x30 image"));
  EXPECT_THAT(r.output, HasSubstr(b + ": edits[1].frame: frame '0009' is not a frame"));
  EXPECT_THAT(r.output, HasSubstr(b + ": edits[2].label: label 4 does not exist in frame 0002"));
  EXPECT_THAT(r.output, HasSubstr((t / "edits" / "d.json").string() + ": edit file of no sequence"));
  EXPECT_THAT(r.output, HasSubstr("ok      " + (t / "edits" / "c.json").string()));
  EXPECT_THAT(r.output, HasSubstr("5 problems in 3 file(s)"));
}

TEST(EditsCheck, UsageErrors) {
  EXPECT_EQ(test::run_gtbuild("edits").status, 2);
  EXPECT_EQ(test::run_gtbuild("edits check").status, 2);
  EXPECT_EQ(test::run_gtbuild("edits check /nonexistent/dataset").status, 2);
  test::TempDir t;
  write_scene(t / "data" / "a");
  const test::RunResult r =
      test::run_gtbuild("edits check '" + (t / "data").string() + "' --edits '" + (t / "typo").string() + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--edits " + (t / "typo").string() + ": not a directory"));
}

TEST(EditsBuild, MissingEditsDirIsAnError) {
  // A typo in --edits must not build the corpus without its corrections.
  test::TempDir t;
  write_scene(t / "data" / "seq");
  EXPECT_THROW(build(t / "data", t / "out", scene_config(0.010), t / "typo"), ConfigError);
  EXPECT_FALSE(fs::exists(t / "out" / "seq"));
}

}  // namespace
}  // namespace gtbuild

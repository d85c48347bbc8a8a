// The review queue (review.json, the report's "Frames to check") and the
// per-object account (stats.json, dataset_stats.json, the report), on a
// hand-made sequence where each frame's fate follows from SPEC §3: an object
// found, one beyond d_max, one too small, one split in two, one at the image
// border, an object taken away; and a sequence with nothing to check.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <stdexcept>

#include "gtbuild/core/changes.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

using json = nlohmann::json;
using test::paint;
using test::TempDir;
namespace fs = std::filesystem;

constexpr int kW = 64, kH = 48;

/// Table at 1.5 m; columns 44.. are a far wall at 3.0 m (beyond d_max = 2 m).
DepthImage room() {
  DepthImage d = test::flat(kW, kH, 1.5f);
  paint(d, 44, 0, kW, kH, 3.0f);
  return d;
}

/// Frames 0000..0006: k = 2 box A found, k = 3 box beyond d_max, k = 4 a box of
/// 9 px (size filter, n_cc 20), k = 5 an object in two parts, k = 6 an object
/// at the left border, k = 7 box A taken away (nothing new; A loses its pixels).
void write_mixed(const fs::path& seq) {
  std::vector<DepthImage> f(7, room());
  paint(f[1], 4, 4, 14, 14, 1.2f);  // A: 100 px
  f[2] = f[1];
  paint(f[2], 48, 4, 58, 14, 2.6f);  // beyond d_max: 100 px
  f[3] = f[2];
  paint(f[3], 20, 30, 23, 33, 1.2f);  // 9 px
  f[4] = f[3];
  paint(f[4], 20, 16, 26, 22, 1.2f);  // two parts of 36 px
  paint(f[4], 30, 16, 36, 22, 1.2f);
  f[5] = f[4];
  paint(f[5], 0, 36, 8, 44, 1.2f);  // 64 px, 8 of them in column 0
  f[6] = f[5];
  paint(f[6], 4, 4, 14, 14, 1.5f);  // A taken away
  test::write_sequence(seq, f);
}

/// One box found in the middle of the image: nothing to check.
void write_clean(const fs::path& seq) {
  std::vector<DepthImage> f(2, room());
  paint(f[1], 16, 16, 26, 26, 1.2f);
  test::write_sequence(seq, f);
}

BuildOptions options(const fs::path& data, const fs::path& out) {
  BuildOptions o;
  o.dataset = data;
  o.out = out;
  o.config = test::handmade_config();
  o.config.label.min_component_size = 20;
  o.progress = false;
  return o;
}

const json* entry(const json& review, const std::string& seq, const std::string& frame) {
  for (const json& e : review.at("queue"))
    if (e.at("sequence") == seq && e.at("frame") == frame) return &e;
  return nullptr;
}

const json* reason(const json& e, const std::string& code) {
  for (const json& r : e.at("reasons"))
    if (r.at("reason") == code) return &r;
  return nullptr;
}

std::vector<int> bbox(const json& region) { return region.at("bbox").get<std::vector<int>>(); }

/// Builds t/data into t/out and reads its review.json; a failed build throws (the test fails).
json review_of_build(TempDir& t) {
  const BuildResult r = run_build(options(t / "data", t / "out"));
  if (r.exit_code() != 0)
    throw std::runtime_error("the build failed with exit status " + std::to_string(r.exit_code()));
  return json::parse(test::slurp(t / "out/review.json"));
}

class ReviewQueue : public ::testing::Test {
 protected:
  void SetUp() override {
    write_mixed(t / "data/mixed");
    write_clean(t / "data/clean");
    const BuildResult r = run_build(options(t / "data", t / "out"));
    ASSERT_EQ(r.exit_code(), 0);
    review = json::parse(test::slurp(t / "out/review.json"));
    stats = json::parse(test::slurp(t / "out/mixed/stats.json"));
  }
  TempDir t;
  json review, stats;
};

TEST_F(ReviewQueue, EachFrameHasItsReasonsWithTheFiguresAndPixels) {
  EXPECT_EQ(review.at("frames"), 9);
  // Frame 0001 (box A, found in one piece away from the border) and the clean sequence are not in it.
  EXPECT_EQ(entry(review, "mixed", "0001"), nullptr);
  EXPECT_EQ(entry(review, "clean", "0001"), nullptr);
  EXPECT_EQ(review.at("frames_to_check"), 5);

  const json* far = entry(review, "mixed", "0002");
  ASSERT_NE(far, nullptr);
  ASSERT_NE(reason(*far, "no_object"), nullptr);
  const json* dmax = reason(*far, "dropped_max_dist");
  ASSERT_NE(dmax, nullptr);
  EXPECT_EQ(dmax->at("figures").at("pixels"), 100);
  // All of what changed, but its nearest pixel 0.6 m beyond d_max (far more than the noise reaches): what
  // d_max is for, the lowest severity.
  EXPECT_NEAR(dmax->at("figures").at("nearest_m").get<double>(), 2.6, 1e-6);
  EXPECT_DOUBLE_EQ(dmax->at("figures").at("straddle").get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(dmax->at("severity").get<double>(), 0.1);
  // No object beside A: 0.1 / (1 + 1 visible), listed at the least severity.
  EXPECT_EQ(reason(*far, "no_object")->at("figures").at("visible_objects"), 1);
  EXPECT_DOUBLE_EQ(reason(*far, "no_object")->at("severity").get<double>(), 0.1);
  ASSERT_EQ(dmax->at("regions").size(), 1u);
  EXPECT_EQ(bbox(dmax->at("regions")[0]), (std::vector<int>{48, 4, 10, 10}));
  EXPECT_NEAR(dmax->at("regions")[0].at("depth_m").get<double>(), 2.6, 1e-3);

  const json* tiny = entry(review, "mixed", "0003");
  ASSERT_NE(tiny, nullptr);
  const json* size = reason(*tiny, "dropped_size");
  ASSERT_NE(size, nullptr);
  EXPECT_EQ(size->at("figures").at("pixels"), 9);
  EXPECT_EQ(size->at("figures").at("components"), 1);
  EXPECT_EQ(bbox(size->at("regions")[0]), (std::vector<int>{20, 30, 3, 3}));
  // Dropped by the size filter, beside A (B lies beyond d_max): half of the frame's mean object IoU.
  EXPECT_DOUBLE_EQ(reason(*tiny, "no_object")->at("severity").get<double>(), 0.5);
  EXPECT_EQ(reason(*tiny, "missing_earlier"), nullptr);  // object 3 lies well beyond d_max: not missing

  const json* split = entry(review, "mixed", "0004");
  ASSERT_NE(split, nullptr);
  const json* parts = reason(*split, "split");
  ASSERT_NE(parts, nullptr);
  EXPECT_EQ(parts->at("figures").at("components"), 2);
  EXPECT_EQ(parts->at("figures").at("object_pixels"), 72);
  EXPECT_DOUBLE_EQ(parts->at("severity").get<double>(), 1.0);  // 2 x 50% outside the largest
  ASSERT_EQ(parts->at("regions").size(), 2u);
  EXPECT_EQ(bbox(parts->at("regions")[0]), (std::vector<int>{20, 16, 6, 6}));  // equal sizes: raster order
  EXPECT_EQ(bbox(parts->at("regions")[1]), (std::vector<int>{30, 16, 6, 6}));
  EXPECT_EQ(reason(*split, "no_object"), nullptr);
  // Object 4 (the 9 px one) was not found: one of the 3 objects placed before frame 0004 is missing there.
  const json* missing = reason(*split, "missing_earlier");
  ASSERT_NE(missing, nullptr);
  EXPECT_EQ(missing->at("figures").at("missing"), 1);
  EXPECT_EQ(missing->at("figures").at("placed_before"), 3);
  // Its share of the frame's objects: 1 missing beside the 2 visible (A and the split object), the size
  // filter's object counting 0.25 (its missing share).
  EXPECT_EQ(missing->at("figures").at("visible_objects"), 2);
  EXPECT_DOUBLE_EQ(missing->at("figures").at("missing_share_sum").get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(missing->at("severity").get<double>(), 0.25 / 2.25);
  EXPECT_EQ(bbox(missing->at("regions")[0]), (std::vector<int>{20, 30, 3, 3}));

  const json* border = entry(review, "mixed", "0005");
  ASSERT_NE(border, nullptr);
  const json* edge = reason(*border, "border");
  ASSERT_NE(edge, nullptr);
  EXPECT_EQ(edge->at("figures").at("border_pixels"), 8);
  EXPECT_DOUBLE_EQ(edge->at("severity").get<double>(), 1.0);  // 8 / sqrt(64)
  EXPECT_EQ(bbox(edge->at("regions")[0]), (std::vector<int>{0, 36, 8, 8}));
  // Object 4 missing beside the 3 visible: 0.25 / 3.25, below the least severity listed. And the split
  // object 5 visible: of the 3 objects visible, one with a doubt of 1.
  EXPECT_EQ(border->at("reasons").size(), 2u) << border->dump(1);
  EXPECT_EQ(reason(*border, "missing_earlier"), nullptr);
  const json* inherited = reason(*border, "earlier_doubtful");
  ASSERT_NE(inherited, nullptr);
  EXPECT_EQ(inherited->at("figures").at("visible_objects"), 3);
  EXPECT_DOUBLE_EQ(inherited->at("severity").get<double>(), 1.0 / 3.0);

  const json* gone = entry(review, "mixed", "0006");
  ASSERT_NE(gone, nullptr);
  ASSERT_NE(reason(*gone, "no_object"), nullptr);
  const json* lost = reason(*gone, "lost_pixels");
  ASSERT_NE(lost, nullptr);
  EXPECT_EQ(lost->at("figures").at("label"), 2);
  EXPECT_EQ(lost->at("figures").at("pixels_before"), 100);
  EXPECT_EQ(lost->at("figures").at("pixels_lost"), 100);
  EXPECT_EQ(bbox(lost->at("regions")[0]), (std::vector<int>{4, 4, 10, 10}));
  // Objects 5 (split) and 6 (border) are the two visible: both in doubt.
  // Object 5's doubt is its split (severity 1 x the split's weight, / 4, at most 1), object 6's its border
  // (severity 1 x the border's weight, / 4; a doubt below 0.1 is not carried): their mean over the 2
  // objects visible.
  const json& weights = review.at("score").at("weights");
  const auto carried = [](double doubt) { return doubt >= 0.1 ? doubt : 0.0; };
  const double doubt5 = carried(std::min(1.0, weights.at("split").get<double>() / 4.0));
  const double doubt6 = carried(std::min(1.0, weights.at("border").get<double>() / 4.0));
  ASSERT_NE(reason(*gone, "earlier_doubtful"), nullptr);
  EXPECT_DOUBLE_EQ(reason(*gone, "earlier_doubtful")->at("severity").get<double>(), (doubt5 + doubt6) / 2.0);
  // A had 100 px in each frame before and has none now: one shrunk object beside the 2 visible.
  const json* shrunk = reason(*gone, "earlier_shrunk");
  ASSERT_NE(shrunk, nullptr) << gone->dump(1);
  EXPECT_EQ(shrunk->at("figures").at("shrunk_objects"), 1);
  EXPECT_EQ(shrunk->at("figures").at("other_objects_visible"), 2);
  EXPECT_EQ(shrunk->at("figures").at("pixels_before"), 100);
  EXPECT_EQ(shrunk->at("figures").at("pixels_now"), 0);
  EXPECT_DOUBLE_EQ(shrunk->at("severity").get<double>(), 1.0 / 3.0);
  // Before it was taken away no earlier object shrank: no frame before 0006 has the reason.
  for (const json& e : review.at("queue")) {
    if (e.at("sequence") == "mixed" && e.at("frame") != "0006") {
      EXPECT_EQ(reason(e, "earlier_shrunk"), nullptr) << e.dump(1);
    }
  }
  // Object 4 (size) is missing here, beside the 2 objects visible.
  ASSERT_NE(reason(*gone, "missing_earlier"), nullptr);
  EXPECT_EQ(reason(*gone, "missing_earlier")->at("figures").at("visible_objects"), 2);
  EXPECT_DOUBLE_EQ(reason(*gone, "missing_earlier")->at("severity").get<double>(), 0.25 / 2.25);

  // Every entry: score = sum of weight x severity; ranked by score, then sequence and frame.
  double previous = 1e9;
  std::size_t rank = 0;
  for (const json& e : review.at("queue")) {
    EXPECT_EQ(e.at("rank"), ++rank);
    double score = 0.0;
    for (const json& r : e.at("reasons")) {
      EXPECT_EQ(r.at("weight").get<double>(), review.at("score").at("weights").at(r.at("reason").get<std::string>()));
      score += r.at("weight").get<double>() * r.at("severity").get<double>();
      EXPECT_FALSE(r.at("text").get<std::string>().empty());
    }
    EXPECT_DOUBLE_EQ(e.at("score").get<double>(), score);
    EXPECT_LE(e.at("score").get<double>(), previous);
    previous = e.at("score").get<double>();
    EXPECT_EQ(e.at("overlay"),
              e.at("sequence").get<std::string>() + "/overlay/" + e.at("frame").get<std::string>() + ".png");
    EXPECT_TRUE(fs::exists(t / "out" / e.at("overlay").get<std::string>()));
  }
  // The sequence with nothing to check says so.
  for (const json& s : review.at("sequences")) {
    if (s.at("sequence") == "clean") {
      EXPECT_EQ(s.at("frames_to_check"), 0);
      EXPECT_EQ(s.at("note"), "nothing to check");
    } else {
      EXPECT_EQ(s.at("frames_to_check"), 5);
      EXPECT_FALSE(s.contains("note"));
    }
  }
}

TEST_F(ReviewQueue, EveryPlacedObjectIsAccountedFor) {
  const json& objects = stats.at("objects");
  ASSERT_EQ(objects.size(), 6u);
  auto status = [&](int i) { return objects[i].at("status").get<std::string>(); };
  auto cause = [&](int i) { return objects[i].at("cause").is_null() ? "" : objects[i].at("cause").get<std::string>(); };
  EXPECT_EQ(status(0), "found");
  EXPECT_EQ(objects[0].at("region").at("pixels"), 100);
  EXPECT_NEAR(objects[0].at("region").at("depth_m").get<double>(), 1.2, 1e-3);
  EXPECT_TRUE(objects[0].at("reason").is_null());
  EXPECT_EQ(status(1), "dropped");
  EXPECT_EQ(cause(1), "max_dist");
  EXPECT_EQ(objects[1].at("region").at("pixels"), 100);
  EXPECT_NE(objects[1].at("reason").get<std::string>().find("d_max"), std::string::npos);
  EXPECT_EQ(status(2), "dropped");
  EXPECT_EQ(cause(2), "size");
  EXPECT_EQ(objects[2].at("region").at("pixels"), 9);
  EXPECT_EQ(status(3), "found");
  EXPECT_EQ(status(4), "found");
  EXPECT_EQ(status(5), "not_found");
  EXPECT_NE(objects[5].at("reason").get<std::string>().find("0 changed pixels"), std::string::npos);
  // The surface of box A: 100 pixels at 1.2 m, z^2 / (fx fy) each (the Kinect v1 default intrinsics).
  const CameraIntrinsics c = CameraIntrinsics::kinect_v1();
  EXPECT_NEAR(objects[0].at("region").at("area_m2").get<double>(), 100 * 1.2 * 1.2 / (c.fx * c.fy), 1e-6);

  const json corpus = json::parse(test::slurp(t / "out/dataset_stats.json"));
  EXPECT_EQ(corpus.at("objects_account"),
            json::parse(R"({"dropped_max_dist": 1, "dropped_size": 1, "found": 4, "not_found": 1})"));
  EXPECT_EQ(corpus.at("frames_to_check"), 5);

  // The report: "3/6 found" with the reasons for the others, the queue first in the navigation.
  const std::string page = test::slurp(t / "out/report/index.html");
  EXPECT_NE(page.find("<b data-stat=\"found\">3/6 found</b> \u00b7 1 dropped (max_dist) \u00b7 1 dropped (size) "
                      "\u00b7 1 not_found"),
            std::string::npos);
  EXPECT_NE(page.find("<p id=\"objects-not-found\">Objects not found: 1 dropped (max_dist) \u00b7 1 dropped (size) "
                      "\u00b7 1 not_found"),
            std::string::npos);
  EXPECT_NE(page.find("3 / 6 <span class=\"muted\">(1 dropped (max_dist) \u00b7 1 dropped (size) \u00b7 1 not_found)"),
            std::string::npos);
  const std::size_t nav = page.find("<nav>");
  ASSERT_NE(nav, std::string::npos);
  EXPECT_EQ(page.find("<nav><a href=\"#review\">Frames to check (5)</a>"), nav) << page.substr(nav, 60);
  EXPECT_LT(page.find("<section id=\"review\">"), page.find("<section id=\"summary\">"));
  // The outline of the pixels beyond d_max over frame 0002's overlay, in image coordinates.
  const std::size_t li = page.find("id=\"review-mixed-0002\"");
  ASSERT_NE(li, std::string::npos);
  const std::string item = page.substr(li, page.find("</ul></div></li>", li) - li);
  EXPECT_NE(item.find("viewBox=\"0 0 64 48\""), std::string::npos);
  EXPECT_NE(item.find("data-reason=\"dropped_max_dist\" x=\"48\" y=\"4\" width=\"10\" height=\"10\""),
            std::string::npos)
      << item;
  EXPECT_NE(item.find("href=\"../mixed/overlay/0002.png\""), std::string::npos) << item;
  EXPECT_NE(page.find("<code>clean</code>: <span class=\"review-clean\">nothing to check</span>"), std::string::npos);
}

TEST_F(ReviewQueue, ASkippedSequenceGivesTheSameQueue) {
  // The second run skips both sequences (up to date) and reads them back from stats.json.
  const std::string before = test::slurp(t / "out/review.json");
  const BuildResult again = run_build(options(t / "data", t / "out"));
  ASSERT_EQ(again.exit_code(), 0);
  ASSERT_EQ(again.skipped, 2u);
  EXPECT_EQ(test::slurp(t / "out/review.json"), before);
  EXPECT_EQ(json::parse(test::slurp(t / "out/mixed/stats.json")), stats);
}

/// Frames 0000..0004 of the room: k = 2 box A at 1.2 m; k = 3 box B on the far
/// wall at 1.99 m, 1 cm within d_max = 2 m (the noise decides what of it lies
/// beyond); k = 4 box C on the wall at 1.85 m (well within); k = 5 box E at the
/// left border (a reason of another kind, weight x severity 1).
void write_at_max_dist(const fs::path& seq) {
  std::vector<DepthImage> f(5, room());
  paint(f[1], 4, 4, 14, 14, 1.2f);  // A
  f[2] = f[1];
  paint(f[2], 48, 4, 58, 14, 1.99f);  // B
  f[3] = f[2];
  paint(f[3], 48, 30, 58, 40, 1.85f);  // C
  f[4] = f[3];
  paint(f[4], 0, 30, 10, 40, 1.2f);  // E: 10 of its 100 px in column 0
  test::write_sequence(seq, f);
}

TEST(ReviewQueueMaxDist, AnObjectAtMaxDistRanksFirstAndItsLaterFramesCarryIt) {
  TempDir t;
  write_at_max_dist(t / "data/far");
  const json review = review_of_build(t);
  ASSERT_GE(review.at("queue").size(), 3u) << review.dump(1);
  // The band below d_max where the sensor cannot tell: one disparity step + max(tau, k sigma), at d_max
  // (the default noise model, single frames: depth/ only).
  const NoiseModel noise = noise_model(test::handmade_config().label);
  const double band = noise.step(2.0) + noise.significant(2.0);
  const double sev = 1.0 - (2.0 - 1.99) / band;
  const json& first = review.at("queue")[0];
  EXPECT_EQ(first.at("frame"), "0002") << review.dump(1);
  const json* near = reason(first, "near_max_dist");
  ASSERT_NE(near, nullptr) << first.dump(1);
  EXPECT_EQ(first.at("reasons").size(), 1u) << first.dump(1);  // nothing else is wrong with B
  EXPECT_NEAR(near->at("figures").at("object_depth_m").get<double>(), 1.99, 1e-3);
  EXPECT_NEAR(near->at("figures").at("band_m").get<double>(), band, 1e-9);
  EXPECT_NEAR(near->at("severity").get<double>(), sev, 1e-3);
  EXPECT_EQ(bbox(near->at("regions")[0]), (std::vector<int>{48, 4, 10, 10}));
  // Box E at the border comes after it.
  const json* edge = entry(review, "far", "0004");
  ASSERT_NE(edge, nullptr);
  ASSERT_NE(reason(*edge, "border"), nullptr);
  EXPECT_LT(edge->at("score").get<double>(), first.at("score").get<double>());
  EXPECT_EQ(reason(*edge, "near_max_dist"), nullptr);
  // C lies 15 cm within d_max: no reason of its own, but B is visible beside it and keeps its labels:
  // B's doubt (its outline score / 4) over the 3 objects visible.
  const json* later = entry(review, "far", "0003");
  ASSERT_NE(later, nullptr);
  EXPECT_EQ(reason(*later, "near_max_dist"), nullptr);
  const json* carried = reason(*later, "earlier_doubtful");
  ASSERT_NE(carried, nullptr) << later->dump(1);
  EXPECT_EQ(carried->at("figures").at("visible_objects"), 3);
  EXPECT_NEAR(carried->at("severity").get<double>(), near->at("weight").get<double>() * sev / 4.0 / 3.0, 1e-3);
  EXPECT_EQ(entry(review, "far", "0001"), nullptr);  // A: nothing to check
}

/// Frames 0000..0003: k = 2 box A; k = 3 box D on the far wall, its nearest
/// pixels 1 mm beyond d_max = 2 m and the others 5 cm beyond (a surface that
/// crosses d_max, which the noise put just beyond it); k = 4 box F, found.
void write_straddling(const fs::path& seq) {
  std::vector<DepthImage> f(4, room());
  paint(f[1], 4, 4, 14, 14, 1.2f);  // A
  f[2] = f[1];
  paint(f[2], 48, 4, 58, 14, 2.05f);  // D: 100 px beyond d_max...
  paint(f[2], 48, 4, 58, 5, 2.001f);  // ...its top row 1 mm beyond
  f[3] = f[2];
  paint(f[3], 20, 30, 30, 40, 1.2f);  // F
  test::write_sequence(seq, f);
}

TEST(ReviewQueueMaxDist, AnObjectJustBeyondMaxDistIsMissingByItsNearestPixel) {
  TempDir t;
  write_straddling(t / "data/edge");
  const json review = review_of_build(t);
  // The straddle: 1 at d_max, 0 from two noise sigmas at d_max beyond it (single frames: depth/ only).
  const NoiseModel noise = noise_model(test::handmade_config().label);
  const double straddle = 1.0 - 0.001 / (2.0 * noise.sigma(2.0));
  ASSERT_GT(straddle, 0.5);  // the test's geometry: 1 mm is well within the noise at 2 m
  const json* dropped = entry(review, "edge", "0002");
  ASSERT_NE(dropped, nullptr) << review.dump(1);
  const json* dmax = reason(*dropped, "dropped_max_dist");
  ASSERT_NE(dmax, nullptr) << dropped->dump(1);
  EXPECT_NEAR(dmax->at("figures").at("nearest_m").get<double>(), 2.001, 1e-6);
  EXPECT_NEAR(dmax->at("figures").at("straddle").get<double>(), straddle, 1e-4);
  EXPECT_NEAR(dmax->at("severity").get<double>(), 0.1 + 0.9 * straddle, 1e-4);  // all of what changed
  // No object beside A: (0.1 + 0.9 straddle) / (1 + 1 visible).
  EXPECT_NEAR(reason(*dropped, "no_object")->at("severity").get<double>(), (0.1 + 0.9 * straddle) / 2.0, 1e-4);
  // In frame 0003, D counts as missing by its straddle, beside A and F visible.
  const json* later = entry(review, "edge", "0003");
  ASSERT_NE(later, nullptr) << review.dump(1);
  const json* missing = reason(*later, "missing_earlier");
  ASSERT_NE(missing, nullptr) << later->dump(1);
  EXPECT_EQ(missing->at("figures").at("missing"), 1);
  EXPECT_NEAR(missing->at("figures").at("missing_share_sum").get<double>(), straddle, 1e-4);
  EXPECT_EQ(missing->at("figures").at("visible_objects"), 2);
  EXPECT_NEAR(missing->at("severity").get<double>(), straddle / (straddle + 2.0), 1e-4);
}

TEST(ReviewQueueEmpty, ABuildWithNothingToCheckSaysSo) {
  TempDir t;
  write_clean(t / "data/clean");
  const json review = review_of_build(t);
  EXPECT_EQ(review.at("frames_to_check"), 0);
  EXPECT_TRUE(review.at("queue").empty());
  const std::string page = test::slurp(t / "out/report/index.html");
  EXPECT_NE(page.find("<p id=\"review-none\">Nothing to check"), std::string::npos);
}

}  // namespace
}  // namespace gtbuild

// apply_edits (core): each op on small hand-made frames whose right answer is
// written out as a picture; stale edits; label existence; polygons against an
// even-odd reference.
#include <gtest/gtest.h>

#include <cmath>

#include "gtbuild/core/edits.hpp"

namespace gtbuild {
namespace {

// ---------------------------------------------------------------- pictures
// Label images: one character per pixel, '0'..'9'. Clusterings: 'a'.. = cluster
// 0.., '.' = no cluster (not valid). The valid mask is the clustered pixels.

LabelImage labels_of(const std::vector<std::string>& rows) {
  LabelImage out(static_cast<int>(rows[0].size()), static_cast<int>(rows.size()));
  for (int v = 0; v < out.height(); ++v)
    for (int u = 0; u < out.width(); ++u) out(u, v) = static_cast<std::uint16_t>(rows[v][u] - '0');
  return out;
}

std::vector<std::string> picture(const LabelImage& l) {
  std::vector<std::string> rows;
  for (int v = 0; v < l.height(); ++v) {
    std::string r;
    for (int u = 0; u < l.width(); ++u) r += static_cast<char>('0' + l(u, v));
    rows.push_back(r);
  }
  return rows;
}

ClusterMap clusters_of(const std::vector<std::string>& rows) {
  ClusterMap m;
  m.ids = Image<std::int32_t>(static_cast<int>(rows[0].size()), static_cast<int>(rows.size()), ClusterMap::kNoCluster);
  for (int v = 0; v < m.ids.height(); ++v)
    for (int u = 0; u < m.ids.width(); ++u)
      if (rows[v][u] != '.') {
        m.ids(u, v) = rows[v][u] - 'a';
        m.count = std::max(m.count, m.ids(u, v) + 1);
      }
  return m;
}

Mask valid_of(const ClusterMap& m) {
  Mask valid(m.ids.width(), m.ids.height(), 0);
  for (std::size_t i = 0; i < valid.size(); ++i) valid[i] = m.ids[i] >= 0;
  return valid;
}

Edit edit(std::size_t index, EditOp op, std::string frame = "f") {
  return Edit{index, std::move(frame), std::move(op)};
}

/// One frame k with its clustering, valid mask and S_{k-1}.
struct Scene {
  ClusterMap clusters;
  Mask valid;
  LabelImage previous;
  LabelImage labels;  ///< S_k after the automatic steps; edited by run()
  std::uint16_t k = 3;
  int connectivity = 8;

  FrameEditResult run(const std::vector<Edit>& edits) {
    std::vector<const Edit*> ptrs;
    for (const Edit& e : edits) ptrs.push_back(&e);
    const EditFrame f{k, "0002", &valid, &clusters, previous.empty() ? nullptr : &previous, connectivity};
    return apply_edits(labels, f, ptrs);
  }
};

// A 10x6 frame k = 3. Clusters: a = floor (left), b = floor (right), c = the
// new object, d = a patch of floor that changed with it (wrongly voted),
// e = object 2 (placed before), '.' = invalid.
Scene scene() {
  Scene s;
  s.clusters = clusters_of({"aaaaabbbbb",  //
                            "aacccbbddb",  //
                            "aacccbbddb",  //
                            "aacccbb..b",  //
                            "aaeeebbbbb",  //
                            "aaeeebbbbb"});
  s.valid = valid_of(s.clusters);
  s.previous = labels_of({"1111111111",  //
                          "1111111111",  //
                          "1111111111",  //
                          "1111111001",  //
                          "1122211111",  //
                          "1122211111"});
  s.labels = labels_of({"1111111111",  //
                        "1133311331",  //
                        "1133311331",  //
                        "1133311001",  //
                        "1122211111",  //
                        "1122211111"});
  return s;
}

// ---------------------------------------------------------------- reassign

TEST(EditsReassign, ClusterTakesTheGivenLabel) {
  Scene s = scene();
  const FrameEditResult r = s.run({edit(0, Reassign{{8, 2}, std::uint16_t{1}, std::nullopt})});
  EXPECT_EQ(picture(s.labels), (std::vector<std::string>{"1111111111",  //
                                                         "1133311111",  //
                                                         "1133311111",  //
                                                         "1133311001",  //
                                                         "1122211111",  //
                                                         "1122211111"}));
  ASSERT_EQ(r.outcomes.size(), 1u);
  EXPECT_EQ(r.outcomes[0].pixels_changed, 4);
  EXPECT_FALSE(r.outcomes[0].stale);
  EXPECT_EQ(r.outcomes[0].op, "reassign");
  EXPECT_EQ(r.applied, 1);
  EXPECT_EQ(r.stale, 0);
}

TEST(EditsReassign, ClusterTakesTheLabelOfLabelAt) {
  // The report's editor: right-click on an object (label_at), left-click on the cluster.
  Scene s = scene();
  s.run({edit(0, Reassign{{0, 0}, std::nullopt, PixelPos{3, 4}})});     // floor cluster a -> object 2
  EXPECT_EQ(picture(s.labels), (std::vector<std::string>{"2222211111",  //
                                                         "2233311331",  //
                                                         "2233311331",  //
                                                         "2233311001",  //
                                                         "2222211111",  //
                                                         "2222211111"}));
}

TEST(EditsReassign, AddressesPixelsNotClusterIds) {
  // The same edit on a re-clustering with other ids and other shapes moves the
  // cluster that now contains the pixel, whatever its id.
  Scene s = scene();
  s.clusters = clusters_of({"eeeeedddda",  //
                            "eebbbddcca",  //
                            "eebbbddcca",  //
                            "eebbbdd..a",  //
                            "eeffffdddd",  //
                            "eeffffdddd"});
  s.valid = valid_of(s.clusters);
  s.run({edit(0, Reassign{{8, 2}, std::uint16_t{1}, std::nullopt})});
  EXPECT_EQ(picture(s.labels), (std::vector<std::string>{"1111111111",  //
                                                         "1133311111",  //
                                                         "1133311111",  //
                                                         "1133311001",  //
                                                         "1122211111",  //
                                                         "1122211111"}));
}

TEST(EditsReassign, StaleWhenThePixelIsNotValid) {
  Scene s = scene();
  const LabelImage before = s.labels;
  const FrameEditResult r = s.run({edit(4, Reassign{{7, 3}, std::uint16_t{1}, std::nullopt})});
  EXPECT_EQ(s.labels, before);
  ASSERT_EQ(r.outcomes.size(), 1u);
  EXPECT_TRUE(r.outcomes[0].stale);
  EXPECT_EQ(r.outcomes[0].index, 4u);
  EXPECT_NE(r.outcomes[0].stale_reason.find("not a valid pixel"), std::string::npos) << r.outcomes[0].stale_reason;
  EXPECT_EQ(r.stale, 1);
  EXPECT_EQ(r.applied, 0);
}

TEST(EditsReassign, StaleWhenTheClusterAlreadyHasTheLabel) {
  // After a re-parametrisation the wrongly voted patch is background already.
  Scene s = scene();
  s.run({edit(0, Reassign{{8, 2}, std::uint16_t{1}, std::nullopt})});
  const FrameEditResult again = s.run({edit(1, Reassign{{8, 2}, std::uint16_t{1}, std::nullopt})});
  EXPECT_TRUE(again.outcomes[0].stale);
  EXPECT_NE(again.outcomes[0].stale_reason.find("already has label 1"), std::string::npos);
}

TEST(EditsReassign, StaleWhenLabelAtIsUnlabelled) {
  Scene s = scene();
  s.labels(0, 0) = kLabelNone;  // e.g. disturbed
  const LabelImage before = s.labels;
  const FrameEditResult r = s.run({edit(0, Reassign{{8, 2}, std::nullopt, PixelPos{0, 0}})});
  EXPECT_EQ(s.labels, before);
  EXPECT_TRUE(r.outcomes[0].stale);
  EXPECT_NE(r.outcomes[0].stale_reason.find("label_at [0, 0]"), std::string::npos);
}

TEST(EditsReassign, ALabelThatDoesNotExistInTheFrameIsAnError) {
  Scene s = scene();
  // Object 2 is gone from this frame (fully occluded, say).
  for (std::size_t i = 0; i < s.labels.size(); ++i)
    if (s.labels[i] == 2) s.labels[i] = 3;
  try {
    s.run({edit(7, Reassign{{8, 2}, std::uint16_t{2}, std::nullopt})});
    FAIL() << "expected EditError";
  } catch (const EditError& e) {
    EXPECT_EQ(e.index(), 7u);
    EXPECT_EQ(e.field(), "label");
    EXPECT_NE(std::string(e.what()).find("edits[7].label: label 2 does not exist in frame 0002"), std::string::npos)
        << e.what();
  }
  // Above k: never exists.
  EXPECT_THROW(s.run({edit(0, Reassign{{8, 2}, std::uint16_t{4}, std::nullopt})}), EditError);
}

TEST(EditsReassign, TheFramesOwnObjectExistsEvenWhenTheVoteMissedIt) {
  Scene s = scene();
  for (std::size_t i = 0; i < s.labels.size(); ++i)
    if (s.labels[i] == 3) s.labels[i] = 1;  // object 3 missed entirely
  s.run({edit(0, Reassign{{3, 2}, std::uint16_t{3}, std::nullopt})});
  EXPECT_EQ(picture(s.labels), (std::vector<std::string>{"1111111111",  //
                                                         "1133311111",  //
                                                         "1133311111",  //
                                                         "1133311001",  //
                                                         "1122211111",  //
                                                         "1122211111"}));
}

// ---------------------------------------------------------------- filter_components

TEST(EditsFilterComponents, SmallComponentsOfTheNewObjectGoBackToTheirPreviousLabel) {
  Scene s;
  s.k = 3;
  s.clusters = clusters_of({"aaaaaaaaaa",  //
                            "aaaaaaaaaa",  //
                            "aaaaaaaaaa",  //
                            "aaaaaaaaaa",  //
                            "aaaaaaaaaa"});
  s.valid = valid_of(s.clusters);
  s.previous = labels_of({"1111111111",  //
                          "1222111111",  //
                          "1222110111",  //
                          "1111111111",  //
                          "1111111111"});
  s.labels = labels_of({"3311111111",  //
                        "3322113111",  //
                        "1222113311",  //
                        "1111111111",  //
                        "1111133333"});
  // Components of label 3 (8-connected): {(0,0),(1,0),(0,1),(1,1)} = 4 px,
  // {(6,1),(6,2),(7,2)} = 3 px, {(5..9,4)} = 5 px.
  const FrameEditResult r = s.run({edit(0, FilterComponents{4})});
  EXPECT_EQ(picture(s.labels), (std::vector<std::string>{"3311111111",  //
                                                         "3322111111",  //
                                                         "1222110111",  //
                                                         "1111111111",  //
                                                         "1111133333"}));
  EXPECT_EQ(r.outcomes[0].pixels_changed, 3);
}

TEST(EditsFilterComponents, UsesTheConfiguredConnectivity) {
  Scene s;
  s.clusters = clusters_of({"aaaaa",  //
                            "aaaaa",  //
                            "aaaaa"});
  s.valid = valid_of(s.clusters);
  s.previous = labels_of({"11111", "11111", "11111"});
  const LabelImage labels = labels_of({"33111",  //
                                       "11311",  //
                                       "11131"});
  // 8-connected: one component of 4 px, kept by min_size 4.
  s.labels = labels;
  s.connectivity = 8;
  EXPECT_TRUE(s.run({edit(0, FilterComponents{4})}).outcomes[0].stale);
  EXPECT_EQ(s.labels, labels);
  // 4-connected: components of 2, 1 and 1 px, all dropped.
  s.connectivity = 4;
  s.run({edit(0, FilterComponents{4})});
  EXPECT_EQ(picture(s.labels), (std::vector<std::string>{"11111", "11111", "11111"}));
}

TEST(EditsFilterComponents, StaleWhenNothingIsSmaller) {
  Scene s = scene();
  const FrameEditResult r = s.run({edit(2, FilterComponents{4})});
  ASSERT_TRUE(r.outcomes[0].stale);
  EXPECT_NE(r.outcomes[0].stale_reason.find("no component of object 3 is smaller than 4"), std::string::npos)
      << r.outcomes[0].stale_reason;
}

// ---------------------------------------------------------------- fill_polygon

TEST(EditsFillPolygon, ValidPixelsInsideTakeTheLabelOutlineIncluded) {
  Scene s = scene();
  // Rectangle with corners (6,1) and (9,3): columns 6..9, rows 1..3; (7,3) and
  // (8,3) are not valid and stay 0.
  const FrameEditResult r = s.run({edit(0, FillPolygon{{{6, 1}, {9, 1}, {9, 3}, {6, 3}}, 3})});
  EXPECT_EQ(picture(s.labels), (std::vector<std::string>{"1111111111",  //
                                                         "1133313333",  //
                                                         "1133313333",  //
                                                         "1133313003",  //
                                                         "1122211111",  //
                                                         "1122211111"}));
  // Fixed: (6,1),(6,2),(6,3),(9,1),(9,2),(9,3); (7..8, 1..2) were 3 already.
  EXPECT_EQ(r.outcomes[0].pixels_changed, 6);
}

TEST(EditsFillPolygon, RightTriangleIsTheClosedLatticeTriangle) {
  Scene s;
  s.clusters = clusters_of(std::vector<std::string>(7, std::string(7, 'a')));
  s.valid = valid_of(s.clusters);
  s.labels = labels_of(std::vector<std::string>(7, std::string(7, '1')));
  s.run({edit(0, FillPolygon{{{1, 1}, {5, 1}, {1, 5}}, 3})});
  EXPECT_EQ(picture(s.labels), (std::vector<std::string>{"1111111",  //
                                                         "1333331",  //
                                                         "1333311",  //
                                                         "1333111",  //
                                                         "1331111",  //
                                                         "1311111",  //
                                                         "1111111"}));
}

/// Even-odd test of point (x, y) against the polygon (crossings of a ray to +x).
bool inside_even_odd(const std::vector<PixelPos>& p, double x, double y) {
  bool in = false;
  for (std::size_t i = 0, j = p.size() - 1; i < p.size(); j = i++) {
    const double xi = p[i].u, yi = p[i].v, xj = p[j].u, yj = p[j].v;
    if ((yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi) in = !in;
  }
  return in;
}

/// Distance from (x, y) to the polygon's outline.
double outline_distance(const std::vector<PixelPos>& p, double x, double y) {
  double best = 1e9;
  for (std::size_t i = 0, j = p.size() - 1; i < p.size(); j = i++) {
    const double ax = p[j].u, ay = p[j].v, bx = p[i].u, by = p[i].v;
    const double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
    const double t = len2 > 0 ? std::clamp(((x - ax) * dx + (y - ay) * dy) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, std::hypot(x - (ax + t * dx), y - (ay + t * dy)));
  }
  return best;
}

TEST(EditsFillPolygon, PolygonMaskAgreesWithEvenOddOnPixelCentres) {
  // A concave polygon, a self-intersecting star and a slanted quadrilateral:
  // every pixel whose centre is farther than one pixel from the outline is
  // inside exactly when the even-odd rule says so; pixels on the outline are in.
  const std::vector<std::vector<PixelPos>> polygons = {
      {{2, 2}, {40, 3}, {38, 30}, {20, 12}, {4, 33}},
      {{30, 1}, {41, 34}, {12, 13}, {48, 13}, {19, 34}},  // pentagram: its centre is outside
      {{5, 20}, {33, 2}, {47, 25}, {17, 37}},
  };
  for (const auto& poly : polygons) {
    const Mask m = polygon_mask(poly, 50, 40);
    std::int64_t checked = 0;
    for (int v = 0; v < 40; ++v)
      for (int u = 0; u < 50; ++u) {
        const double d = outline_distance(poly, u, v);
        if (d < 1e-9) {
          EXPECT_TRUE(m(u, v)) << "outline pixel " << u << "," << v;
        }
        if (d <= 1.0) continue;
        ++checked;
        EXPECT_EQ(m(u, v) != 0, inside_even_odd(poly, u, v)) << "pixel " << u << "," << v;
      }
    EXPECT_GT(checked, 1000);
  }
  const Mask star = polygon_mask(polygons[1], 50, 40);
  EXPECT_EQ(star(30, 19), 0) << "the centre of a pentagram is outside by the even-odd rule";
  EXPECT_EQ(star(30, 8), 1);
}

TEST(EditsFillPolygon, VerticesOutsideTheImageAreClipped) {
  const Mask m = polygon_mask({{-5, -5}, {4, -5}, {4, 2}, {-5, 2}}, 6, 4);
  for (int v = 0; v < 4; ++v)
    for (int u = 0; u < 6; ++u) EXPECT_EQ(m(u, v), (u <= 4 && v <= 2) ? 1 : 0) << u << "," << v;
}

TEST(EditsFillPolygon, StaleWhenNothingChanges) {
  Scene s = scene();
  const FrameEditResult r =
      s.run({edit(0, FillPolygon{{{2, 1}, {4, 1}, {4, 3}}, 3}), edit(1, FillPolygon{{{7, 3}, {8, 3}, {8, 3}}, 2})});
  EXPECT_TRUE(r.outcomes[0].stale);
  EXPECT_NE(r.outcomes[0].stale_reason.find("already has label 3"), std::string::npos);
  EXPECT_TRUE(r.outcomes[1].stale);
  EXPECT_NE(r.outcomes[1].stale_reason.find("no valid pixel"), std::string::npos);
}

TEST(EditsFillPolygon, LabelMustExist) {
  Scene s = scene();
  for (std::size_t i = 0; i < s.labels.size(); ++i)
    if (s.labels[i] == 2) s.labels[i] = 1;
  try {
    s.run({edit(5, FillPolygon{{{0, 0}, {3, 0}, {3, 3}}, 2})});
    FAIL();
  } catch (const EditError& e) {
    EXPECT_EQ(e.index(), 5u);
    EXPECT_EQ(e.field(), "label");
  }
}

// ---------------------------------------------------------------- erase

TEST(EditsErase, ClusterBackToNoneOrBackground) {
  Scene s = scene();
  s.run({edit(0, Erase{PixelPos{8, 1}, {}, EraseTo::kNone})});
  EXPECT_EQ(picture(s.labels), (std::vector<std::string>{"1111111111",  //
                                                         "1133311001",  //
                                                         "1133311001",  //
                                                         "1133311001",  //
                                                         "1122211111",  //
                                                         "1122211111"}));
  s = scene();
  s.run({edit(0, Erase{PixelPos{8, 1}, {}, EraseTo::kBackground})});
  EXPECT_EQ(picture(s.labels), (std::vector<std::string>{"1111111111",  //
                                                         "1133311111",  //
                                                         "1133311111",  //
                                                         "1133311001",  //
                                                         "1122211111",  //
                                                         "1122211111"}));
}

TEST(EditsErase, PolygonTouchesOnlyValidPixels) {
  Scene s = scene();
  s.labels(7, 3) = 0;
  const FrameEditResult r =
      s.run({edit(0, Erase{std::nullopt, {{5, 1}, {9, 1}, {9, 3}, {5, 3}}, EraseTo::kBackground})});
  EXPECT_EQ(picture(s.labels), (std::vector<std::string>{"1111111111",  //
                                                         "1133311111",  //
                                                         "1133311111",  //
                                                         "1133311001",  //
                                                         "1122211111",  //
                                                         "1122211111"}));
  EXPECT_EQ(r.outcomes[0].pixels_changed, 4);
  s = scene();
  s.run({edit(0, Erase{std::nullopt, {{0, 4}, {9, 4}, {9, 5}, {0, 5}}, EraseTo::kNone})});
  EXPECT_EQ(picture(s.labels)[4], "0000000000");
  EXPECT_EQ(picture(s.labels)[5], "0000000000");
}

TEST(EditsErase, StaleOnAnInvalidPixel) {
  Scene s = scene();
  EXPECT_TRUE(s.run({edit(0, Erase{PixelPos{8, 3}, {}, EraseTo::kNone})}).outcomes[0].stale);
}

// ---------------------------------------------------------------- merge

TEST(EditsMerge, FromTakesInto) {
  Scene s = scene();
  const FrameEditResult r = s.run({edit(0, Merge{3, 2})});
  EXPECT_EQ(picture(s.labels), (std::vector<std::string>{"1111111111",  //
                                                         "1122211221",  //
                                                         "1122211221",  //
                                                         "1122211001",  //
                                                         "1122211111",  //
                                                         "1122211111"}));
  EXPECT_EQ(r.outcomes[0].pixels_changed, 13);
  ASSERT_EQ(r.merges.size(), 1u);
  EXPECT_EQ(r.merges[0].from, 3);
  EXPECT_EQ(r.merges[0].into, 2);
}

TEST(EditsMerge, StaleWhenFromIsAbsentErrorWhenIntoIs) {
  Scene s = scene();
  s.run({edit(0, Merge{3, 2})});
  const FrameEditResult again = s.run({edit(1, Merge{3, 2})});
  EXPECT_TRUE(again.outcomes[0].stale);
  EXPECT_TRUE(again.merges.empty());
  EXPECT_NE(again.outcomes[0].stale_reason.find("label 3 has no pixel"), std::string::npos);
  Scene t = scene();
  t.run({edit(0, Merge{2, 3})});  // 2 -> 3: label 2 is gone
  try {
    t.run({edit(9, Merge{3, 2})});
    FAIL();
  } catch (const EditError& e) {
    EXPECT_EQ(e.index(), 9u);
    EXPECT_EQ(e.field(), "into");
  }
}

// ---------------------------------------------------------------- order, set_class, plan

TEST(Edits, AppliedInFileOrder) {
  // reassign patch d to object 3, then drop 3's components below 10 px: the
  // patch (4 px) goes back to S_{k-1}. In the other order the patch stays 3.
  Scene s = scene();
  s.labels = s.previous;
  for (int v = 1; v <= 3; ++v)
    for (int u = 2; u <= 4; ++u) s.labels(u, v) = 3;  // object 3 = cluster c, 9 px
  const std::vector<Edit> first = {edit(0, Reassign{{8, 1}, std::uint16_t{3}, std::nullopt}),
                                   edit(1, FilterComponents{5})};
  const std::vector<Edit> second = {edit(0, FilterComponents{5}),
                                    edit(1, Reassign{{8, 1}, std::uint16_t{3}, std::nullopt})};
  Scene a = s, b = s;
  a.run(first);
  b.run(second);
  EXPECT_EQ(a.labels, s.labels) << "the patch was dropped again by the later filter";
  EXPECT_EQ(picture(b.labels)[1], "1133311331");
}

TEST(Edits, SetClassIsSequenceWide) {
  const std::vector<Edit> edits = {edit(0, SetClass{2, "mug"}, ""), edit(1, SetClass{5, "box"}, "")};
  const std::vector<const Edit*> ptrs = {&edits[0], &edits[1]};
  const ObjectEdits o = apply_object_edits(ptrs, {10, 500, 40, 0, 0, 0});
  EXPECT_EQ(o.classes.at(2), "mug");
  EXPECT_EQ(o.classes.at(5), "box");
  ASSERT_EQ(o.outcomes.size(), 2u);
  EXPECT_FALSE(o.outcomes[0].stale);
  EXPECT_TRUE(o.outcomes[1].stale);
  EXPECT_NE(o.outcomes[1].stale_reason.find("label 5 has no pixel in any frame"), std::string::npos);
  Scene s = scene();
  EXPECT_THROW(s.run({edits[0]}), std::invalid_argument);
}

TEST(Edits, PlanGroupsByFrameInFileOrder) {
  const std::vector<Edit> edits = {edit(0, FilterComponents{5}, "0002"), edit(1, SetClass{2, "mug"}, ""),
                                   edit(2, Merge{3, 2}, "0001"),
                                   edit(3, Erase{PixelPos{1, 1}, {}, EraseTo::kNone}, "0002")};
  const EditPlan plan = plan_edits(edits, {"0000", "0001", "0002"});
  ASSERT_EQ(plan.per_frame.size(), 3u);
  EXPECT_TRUE(plan.per_frame[0].empty());
  ASSERT_EQ(plan.per_frame[1].size(), 1u);
  EXPECT_EQ(plan.per_frame[1][0]->index, 2u);
  ASSERT_EQ(plan.per_frame[2].size(), 2u);
  EXPECT_EQ(plan.per_frame[2][0]->index, 0u);
  EXPECT_EQ(plan.per_frame[2][1]->index, 3u);
  ASSERT_EQ(plan.sequence_wide.size(), 1u);
  EXPECT_FALSE(plan.frame_needs_clusters(1));
  EXPECT_TRUE(plan.frame_needs_clusters(2));
  EXPECT_THROW(plan_edits({edit(0, Merge{3, 2}, "0009")}, {"0000"}), std::invalid_argument);
}

TEST(Edits, NeedsTheClusteringOnlyWhenAnEditReadsIt) {
  Scene s = scene();
  std::vector<Edit> edits = {edit(0, Reassign{{8, 2}, std::uint16_t{1}, std::nullopt})};
  const EditFrame no_clusters{3, "0002", &s.valid, nullptr, &s.previous, 8};
  EXPECT_THROW(apply_edits(s.labels, no_clusters, {&edits[0]}), std::invalid_argument);
  edits = {edit(0, FillPolygon{{{0, 0}, {2, 0}, {2, 2}}, 3})};
  EXPECT_NO_THROW(apply_edits(s.labels, no_clusters, {&edits[0]}));
}

// ---------------------------------------------------------------- mask

/// A mask of the pixels whose character in `rows` is 'x'.
Mask mask_of(const std::vector<std::string>& rows) {
  Mask m(static_cast<int>(rows[0].size()), static_cast<int>(rows.size()), 0);
  for (int v = 0; v < m.height(); ++v)
    for (int u = 0; u < m.width(); ++u) m(u, v) = rows[v][u] == 'x';
  return m;
}

/// A mask edit of `mask` giving `label`, made on the labels `base`, as the import makes it.
MaskEdit mask_edit(std::uint16_t label, const Mask& mask, const LabelImage& base) {
  MaskEdit m;
  m.label = label;
  m.width = mask.width();
  m.height = mask.height();
  m.counts = mask_runs(mask);
  m.key = mask_key(m.width, m.height, m.counts);
  m.base = labels_under(base, m.counts);
  return m;
}

TEST(MaskRuns, ColumnMajorRunsStartingWithZeros) {
  // 3 wide, 2 high; column-major order: (0,0) (0,1) (1,0) (1,1) (2,0) (2,1).
  const Mask m = mask_of({".x.",  //
                          ".xx"});
  EXPECT_EQ(mask_runs(m), (std::vector<std::uint32_t>{2, 2, 1, 1}));
  const Mask first = mask_of({"x..",  //
                              "..."});
  EXPECT_EQ(mask_runs(first), (std::vector<std::uint32_t>{0, 1, 5}));
  EXPECT_EQ(mask_runs(mask_of({"...", "..."})), (std::vector<std::uint32_t>{6}));
}

TEST(MaskRuns, MaskFromRunsInvertsThemAndRefusesAWrongTotal) {
  std::uint32_t seed = 7;
  for (int trial = 0; trial < 50; ++trial) {
    Mask m(13, 9, 0);
    for (std::size_t i = 0; i < m.size(); ++i) {
      seed = seed * 1664525u + 1013904223u;
      m[i] = (seed >> 28) < 5 ? 1 : 0;
    }
    const std::vector<std::uint32_t> runs = mask_runs(m);
    const Mask back = mask_from_runs(runs, 13, 9);
    ASSERT_EQ(std::vector<std::uint8_t>(back.data(), back.data() + back.size()),
              std::vector<std::uint8_t>(m.data(), m.data() + m.size()));
  }
  EXPECT_THROW(mask_from_runs({2, 3}, 3, 2), std::invalid_argument);
  EXPECT_THROW(mask_from_runs({2, 3, 2}, 3, 2), std::invalid_argument);
}

TEST(MaskKey, NamesSizeAndRunsAndLabelsUnderReadsOnlyTheMask) {
  const std::vector<std::uint32_t> a{2, 3, 1}, b{2, 2, 2};
  EXPECT_EQ(mask_key(3, 2, a), mask_key(3, 2, a));
  EXPECT_NE(mask_key(3, 2, a), mask_key(3, 2, b));
  EXPECT_NE(mask_key(3, 2, a), mask_key(2, 3, a));
  EXPECT_EQ(mask_key(3, 2, a).rfind("xxh3:", 0), 0u);
  EXPECT_EQ(mask_key(3, 2, a).size(), 5u + 16u);
  LabelImage l = labels_of({"123",  //
                            "456"});
  const std::string under = labels_under(l, a);  // positions 2..4: pixels (1,0)=2 (1,1)=5 (2,0)=3
  l(0, 0) = 9;                                   // outside the mask
  l(2, 1) = 9;
  EXPECT_EQ(labels_under(l, a), under);
  l(1, 1) = 7;  // inside
  EXPECT_NE(labels_under(l, a), under);
}

TEST(EditsMask, ValidPixelsTakeTheLabelAndTheEditIsFreshOnItsBase) {
  Scene s = scene();
  // The annotator's correction: the wrongly voted floor patch (d) back to
  // background, and one more pixel of the new object; the mask also covers
  // two invalid pixels, which stay 0.
  const Mask floor = mask_of({"..........",  //
                              ".......xx.",  //
                              ".......xx.",  //
                              ".......xx.",  //
                              "..........",  //
                              ".........."});
  const MaskEdit m = mask_edit(1, floor, s.labels);
  const FrameEditResult r = s.run({edit(0, m)});
  EXPECT_EQ(picture(s.labels), (std::vector<std::string>{"1111111111",  //
                                                         "1133311111",  //
                                                         "1133311111",  //
                                                         "1133311001",  //
                                                         "1122211111",  //
                                                         "1122211111"}));
  ASSERT_EQ(r.outcomes.size(), 1u);
  EXPECT_EQ(r.outcomes[0].op, "mask");
  EXPECT_EQ(r.outcomes[0].pixels_changed, 4);
  EXPECT_FALSE(r.outcomes[0].stale) << r.outcomes[0].stale_reason;
  EXPECT_EQ(r.applied, 1);
  EXPECT_FALSE(needs_clusters(edit(0, m)));
}

TEST(EditsMask, StaleWhenTheLabelsUnderItChangedButStillApplied) {
  Scene s = scene();
  const Mask patch = mask_of({"..........",  //
                              ".......xx.",  //
                              ".......xx.",  //
                              "..........",  //
                              "..........",  //
                              ".........."});
  MaskEdit m = mask_edit(1, patch, s.labels);
  s.labels(7, 1) = 2;  // the automatic labels under the mask changed since the import
  const FrameEditResult r = s.run({edit(0, m)});
  ASSERT_EQ(r.outcomes.size(), 1u);
  EXPECT_TRUE(r.outcomes[0].stale);
  EXPECT_NE(r.outcomes[0].stale_reason.find("no longer those it was imported on"), std::string::npos)
      << r.outcomes[0].stale_reason;
  EXPECT_EQ(r.outcomes[0].pixels_changed, 4);  // the annotator's pixels still win
  EXPECT_EQ(s.labels(7, 1), 1);
  EXPECT_EQ(r.stale, 1);

  // On its own base but already right: stale, "already has".
  Scene t = scene();
  m.label = 3;
  m.base = labels_under(t.labels, m.counts);
  const FrameEditResult again = t.run({edit(0, m)});
  EXPECT_TRUE(again.outcomes[0].stale);
  EXPECT_NE(again.outcomes[0].stale_reason.find("already has label 3"), std::string::npos);
  EXPECT_EQ(again.outcomes[0].pixels_changed, 0);
}

TEST(EditsMask, AMaskOfAnotherSizeBreaksTheContract) {
  Scene s = scene();
  MaskEdit m;
  m.label = 1;
  m.width = 5;
  m.height = 6;
  m.counts = {30};
  m.base = labels_under(s.labels, m.counts);
  EXPECT_THROW(s.run({edit(0, m)}), std::invalid_argument);
}

}  // namespace
}  // namespace gtbuild

// The unseen-object segmentation metrics (segmentation_metrics.hpp) on
// hand-made images whose figures are counted by hand, the Munkres assignment
// against brute force, and the boundary maps against their definitions.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "gtbuild/core/segmentation_metrics.hpp"

namespace gtbuild {
namespace {

void fill_box(LabelImage& img, int row0, int col0, int rows, int cols, std::uint16_t label) {
  for (int v = row0; v < row0 + rows; ++v)
    for (int u = col0; u < col0 + cols; ++u) img(u, v) = label;
}

// 20x20, background 1 (SPEC §3). Reference: object 2 = 4x4 at rows 2-5, cols
// 2-5; object 3 = 4x4 at rows 10-13, cols 10-13. Prediction: 7 = object 2
// exactly, 9 = object 3 shifted right by two columns.
struct TwoSquares {
  LabelImage ref = LabelImage(20, 20, 1), pred = LabelImage(20, 20, 1);
  TwoSquares() {
    fill_box(ref, 2, 2, 4, 4, 2);
    fill_box(ref, 10, 10, 4, 4, 3);
    fill_box(pred, 2, 2, 4, 4, 7);
    fill_box(pred, 10, 12, 4, 4, 9);
  }
};

SegmentationMetricsConfig radius(int r, BoundaryMap map = BoundaryMap::kContour) {
  SegmentationMetricsConfig c;
  c.boundary_radius = r;
  c.boundary_map = map;
  return c;
}

TEST(SegmentationMetrics, OverlapOfTwoMatchedSquares) {
  const TwoSquares s;
  const SegmentationMetrics m = segmentation_metrics(s.ref, s.pred, radius(0));
  // |G2∩P7| = 16 (F 1); |G3∩P9| = 4 rows x 2 cols = 8 (P = R = 0.5, F 0.5).
  ASSERT_EQ(m.matches.size(), 2u);
  EXPECT_EQ(m.matches[0].reference, 2);
  EXPECT_EQ(m.matches[0].prediction, 7);
  EXPECT_DOUBLE_EQ(m.matches[0].f, 1.0);
  EXPECT_EQ(m.matches[1].reference, 3);
  EXPECT_EQ(m.matches[1].prediction, 9);
  EXPECT_DOUBLE_EQ(m.matches[1].f, 0.5);
  EXPECT_EQ(m.matched_true_positive, 24);
  EXPECT_DOUBLE_EQ(m.overlap_precision, 24.0 / 32.0);
  EXPECT_DOUBLE_EQ(m.overlap_recall, 24.0 / 32.0);
  EXPECT_DOUBLE_EQ(m.overlap_f, 0.75);
  EXPECT_EQ(m.reference_objects, 2);
  EXPECT_EQ(m.predicted_objects, 2);
  EXPECT_EQ(m.detected_objects, 1);  // F 1 > 0.75; F 0.5 is not
  EXPECT_DOUBLE_EQ(m.detected_share, 0.5);
}

TEST(SegmentationMetrics, ContourBoundaryWithoutAndWithTolerance) {
  const TwoSquares s;
  // A 4x4 square's outer contour: its 12 border pixels. The shifted pair's
  // contours share (10,12) (10,13) (13,12) (13,13).
  SegmentationMetrics m = segmentation_metrics(s.ref, s.pred, radius(0));
  EXPECT_EQ(m.reference_boundary_pixels, 24);
  EXPECT_EQ(m.predicted_boundary_pixels, 24);
  EXPECT_EQ(m.boundary_precision_hits, 12 + 4);
  EXPECT_EQ(m.boundary_recall_hits, 12 + 4);
  EXPECT_DOUBLE_EQ(m.boundary_precision, 16.0 / 24.0);
  EXPECT_DOUBLE_EQ(m.boundary_recall, 16.0 / 24.0);
  EXPECT_DOUBLE_EQ(m.boundary_f, 16.0 / 24.0);
  // disk(1) is the cross: of the shifted contour, columns 12-14 of rows 10
  // and 13 and (11,12) (12,12) are within one 4-step of the reference's: 8.
  m = segmentation_metrics(s.ref, s.pred, radius(1));
  EXPECT_EQ(m.boundary_radius, 1);
  EXPECT_EQ(m.boundary_precision_hits, 12 + 8);
  EXPECT_EQ(m.boundary_recall_hits, 12 + 8);
  EXPECT_DOUBLE_EQ(m.boundary_f, 20.0 / 24.0);
}

TEST(SegmentationMetrics, DavisBoundaryIsHalfAPixelOff) {
  const TwoSquares s;
  // DAVIS seg2bmap of a 4x4 square at rows 2-5: the ring of rows 1-5, cols 1-5
  // (16 px). The shifted pair's rings share 3 pixels of each of rows 9 and 13.
  const SegmentationMetrics m = segmentation_metrics(s.ref, s.pred, radius(0, BoundaryMap::kDavis));
  EXPECT_EQ(m.reference_boundary_pixels, 32);
  EXPECT_EQ(m.predicted_boundary_pixels, 32);
  EXPECT_EQ(m.boundary_precision_hits, 16 + 6);
  EXPECT_DOUBLE_EQ(m.boundary_precision, 22.0 / 32.0);
  EXPECT_DOUBLE_EQ(m.boundary_recall, 22.0 / 32.0);
  // Overlap figures do not depend on the boundary map.
  EXPECT_DOUBLE_EQ(m.overlap_f, 0.75);
}

TEST(SegmentationMetrics, UnmatchedPredictionAndMissedObject) {
  TwoSquares s;
  fill_box(s.pred, 16, 2, 2, 2, 11);  // a spurious 2x2 prediction
  SegmentationMetrics m = segmentation_metrics(s.ref, s.pred, radius(0));
  ASSERT_EQ(m.matches.size(), 2u);  // 2 -> 7, 3 -> 9; 11 is left over
  EXPECT_DOUBLE_EQ(m.overlap_precision, 24.0 / 36.0);
  EXPECT_DOUBLE_EQ(m.overlap_recall, 24.0 / 32.0);
  EXPECT_DOUBLE_EQ(m.overlap_f, 2 * (2.0 / 3) * 0.75 / (2.0 / 3 + 0.75));
  EXPECT_EQ(m.predicted_boundary_pixels, 24 + 4);  // a 2x2 square is all contour
  EXPECT_DOUBLE_EQ(m.boundary_precision, 16.0 / 28.0);
  EXPECT_DOUBLE_EQ(m.boundary_recall, 16.0 / 24.0);
  EXPECT_DOUBLE_EQ(m.detected_share, 0.5);

  fill_box(s.ref, 16, 16, 2, 2, 4);  // a reference object nothing predicts
  m = segmentation_metrics(s.ref, s.pred, radius(0));
  ASSERT_EQ(m.matches.size(), 3u);  // three by three: 4 is paired with 11 (F 0), as munkres does
  EXPECT_EQ(m.matches[2].reference, 4);
  EXPECT_EQ(m.matches[2].prediction, 11);
  EXPECT_DOUBLE_EQ(m.matches[2].f, 0.0);
  EXPECT_DOUBLE_EQ(m.overlap_recall, 24.0 / 36.0);
  EXPECT_EQ(m.reference_objects, 3);
  EXPECT_EQ(m.detected_objects, 1);
  EXPECT_DOUBLE_EQ(m.detected_share, 1.0 / 3.0);
}

TEST(SegmentationMetrics, EmptyCasesGiveThePublishedConstants) {
  const TwoSquares s;
  const LabelImage background(20, 20, 1), none(20, 20, 0);
  SegmentationMetrics m = segmentation_metrics(s.ref, background);  // all false negatives
  EXPECT_EQ(m.overlap_f, 0.0);
  EXPECT_EQ(m.overlap_precision, 1.0);
  EXPECT_EQ(m.overlap_recall, 0.0);
  EXPECT_EQ(m.boundary_precision, 1.0);
  EXPECT_EQ(m.boundary_recall, 0.0);
  EXPECT_EQ(m.detected_share, 0.0);
  m = segmentation_metrics(none, s.pred);  // all false positives
  EXPECT_EQ(m.overlap_f, 0.0);
  EXPECT_EQ(m.overlap_precision, 0.0);
  EXPECT_EQ(m.overlap_recall, 1.0);
  EXPECT_EQ(m.boundary_recall, 1.0);
  EXPECT_EQ(m.detected_share, 0.0);
  m = segmentation_metrics(background, none);  // correctly nothing
  EXPECT_EQ(m.overlap_f, 1.0);
  EXPECT_EQ(m.boundary_f, 1.0);
  EXPECT_EQ(m.detected_share, 1.0);
}

TEST(SegmentationMetrics, ObjectLabelThresholds) {
  // A UCN-style prediction (0 background, 1.. objects) scores like the
  // gtbuild-style one when its first object label is 1.
  const TwoSquares s;
  LabelImage ucn(20, 20, 0);
  fill_box(ucn, 2, 2, 4, 4, 1);
  fill_box(ucn, 10, 12, 4, 4, 2);
  SegmentationMetricsConfig c = radius(1);
  c.prediction_first_object = 1;
  const SegmentationMetrics a = segmentation_metrics(s.ref, ucn, c);
  const SegmentationMetrics b = segmentation_metrics(s.ref, s.pred, radius(1));
  EXPECT_DOUBLE_EQ(a.overlap_f, b.overlap_f);
  EXPECT_DOUBLE_EQ(a.boundary_f, b.boundary_f);
  // Read with the default first object 2, its object 1 is background.
  const SegmentationMetrics d = segmentation_metrics(s.ref, ucn, radius(1));
  EXPECT_EQ(d.predicted_objects, 1);
}

TEST(SegmentationMetrics, DefaultToleranceIsThreePixelsAt640x480) {
  EXPECT_EQ(boundary_radius(640, 480, 0.003), 3);  // ceil(0.003 * 800)
  EXPECT_EQ(boundary_radius(20, 20, 0.003), 1);
  EXPECT_EQ(boundary_radius(1280, 720, 0.003), 5);  // ceil(4.405...)
  LabelImage a(640, 480, 1), b(640, 480, 1);
  fill_box(a, 100, 100, 50, 50, 2);
  fill_box(b, 100, 103, 50, 50, 2);  // three columns off: every boundary pixel within the disk of radius 3
  const SegmentationMetrics m = segmentation_metrics(a, b);
  EXPECT_EQ(m.boundary_radius, 3);
  // Contours: 196 px each. The top and bottom rows are matched along their
  // overlap (columns 103-149 of a, 100-146 of b shifted) and within 3 px at
  // the ends; the left and right columns are exactly 3 px apart.
  EXPECT_DOUBLE_EQ(m.boundary_precision, 1.0);
  EXPECT_DOUBLE_EQ(m.boundary_recall, 1.0);
  fill_box(b, 100, 100, 50, 50, 1);
  fill_box(b, 100, 104, 50, 50, 2);  // four columns: the vertical sides no longer match
  const SegmentationMetrics n = segmentation_metrics(a, b);
  // Of a's contour: the left column (50 px) is 4 px from everything of b's; of
  // the right column (col 149) only rows 100-103 and 146-149 are within 3 px
  // of b's top and bottom rows: 42 more unmatched.
  EXPECT_EQ(n.boundary_recall_hits, 196 - 50 - 42);
}

TEST(SegmentationMetrics, MismatchedSizesAreRejected) {
  EXPECT_THROW(segmentation_metrics(LabelImage(4, 4, 1), LabelImage(5, 4, 1)), std::invalid_argument);
}

// ---------------------------------------------------------------- boundary maps

Mask random_mask(std::mt19937& rng, int w, int h) {
  Mask m(w, h, 0);
  std::uniform_int_distribution<int> u(0, w - 1), v(0, h - 1), s(1, 6);
  for (int k = 0; k < 4; ++k) {
    const int u0 = u(rng), v0 = v(rng), sw = s(rng), sh = s(rng);
    for (int y = v0; y < std::min(h, v0 + sh); ++y)
      for (int x = u0; x < std::min(w, u0 + sw); ++x) m(x, y) = 1;
  }
  return m;
}

TEST(BoundaryMap, DavisMatchesItsDefinition) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    const int w = 12, h = 9;
    const Mask m = random_mask(rng, w, h);
    const Mask b = boundary_map(m, BoundaryMap::kDavis);
    auto at = [&](int u, int v) { return (u < w && v < h) ? m(u, v) : 0; };
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        int expect;
        if (u == w - 1 && v == h - 1)
          expect = 0;
        else if (v == h - 1)
          expect = m(u, v) != at(u + 1, v);
        else if (u == w - 1)
          expect = m(u, v) != at(u, v + 1);
        else
          expect = m(u, v) != at(u + 1, v) || m(u, v) != at(u, v + 1) || m(u, v) != at(u + 1, v + 1);
        ASSERT_EQ(b(u, v), expect) << "trial " << trial << " (" << u << "," << v << ")";
      }
  }
}

TEST(BoundaryMap, ContourIsOnTheMaskAndIgnoresHoles) {
  Mask m(10, 10, 0);
  for (int v = 2; v <= 7; ++v)
    for (int u = 2; u <= 7; ++u) m(u, v) = 1;
  m(4, 4) = m(5, 4) = m(4, 5) = m(5, 5) = 0;  // a hole
  const Mask b = boundary_map(m, BoundaryMap::kContour);
  int n = 0;
  for (int v = 0; v < 10; ++v)
    for (int u = 0; u < 10; ++u) {
      if (b(u, v)) {
        EXPECT_TRUE(m(u, v)) << u << "," << v;
      }
      n += b(u, v);
    }
  EXPECT_EQ(n, 20);  // the 6x6 square's border; the hole's border is not external
}

TEST(BoundaryMap, PerObjectBoxesEqualTheWholeImage) {
  // segmentation_metrics() computes each object's map in its box plus a
  // margin: the counts must be those of whole-image maps, also for objects on
  // the image border (OpenCV's contour finder treats the border as 0).
  std::mt19937 rng(11);
  for (const BoundaryMap kind : {BoundaryMap::kContour, BoundaryMap::kDavis}) {
    for (int trial = 0; trial < 40; ++trial) {
      const int w = 16, h = 12;
      const Mask m = random_mask(rng, w, h);
      LabelImage ref(w, h, 1);
      std::int64_t whole = 0;
      for (std::size_t i = 0; i < m.size(); ++i) ref[i] = m[i] ? 2 : 1;
      const Mask b = boundary_map(m, kind);
      for (std::size_t i = 0; i < b.size(); ++i) whole += b[i];
      SegmentationMetricsConfig c = radius(0, kind);
      const SegmentationMetrics s = segmentation_metrics(ref, ref, c);
      EXPECT_EQ(s.reference_boundary_pixels, whole) << to_string(kind) << " trial " << trial;
      EXPECT_EQ(s.boundary_recall_hits, whole);
    }
  }
}

// ---------------------------------------------------------------- Munkres

double total(const std::vector<double>& c, std::size_t cols,
             const std::vector<std::pair<std::size_t, std::size_t>>& a) {
  double t = 0;
  for (const auto& [i, j] : a) t += c[i * cols + j];
  return t;
}

/// Minimum over every assignment of min(rows, cols) pairs.
double brute_force(const std::vector<double>& c, std::size_t rows, std::size_t cols) {
  const bool transpose = rows > cols;
  const std::size_t r = transpose ? cols : rows, k = transpose ? rows : cols;
  std::vector<std::size_t> perm(k);
  std::iota(perm.begin(), perm.end(), 0);
  double best = 1e300;
  do {
    double t = 0;
    for (std::size_t i = 0; i < r; ++i) t += transpose ? c[perm[i] * cols + i] : c[i * cols + perm[i]];
    best = std::min(best, t);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

TEST(Munkres, KnownMatrices) {
  // The examples of munkres.py's documentation and self-test.
  std::vector<double> a{5, 9, 1, 10, 3, 2, 8, 7, 4};
  auto r = munkres_assignment(a, 3, 3);
  EXPECT_EQ(r, (std::vector<std::pair<std::size_t, std::size_t>>{{0, 0}, {1, 1}, {2, 2}}));
  EXPECT_EQ(total(a, 3, r), 12);
  std::vector<double> b{400, 150, 400, 1, 400, 450, 600, 2, 300, 225, 300, 3};
  EXPECT_EQ(total(b, 4, munkres_assignment(b, 3, 4)), 452);
  std::vector<double> c{10, 10, 8, 11, 9, 8, 1, 1, 9, 7, 4, 10};
  EXPECT_EQ(total(c, 4, munkres_assignment(c, 3, 4)), 15);
}

TEST(Munkres, TiesAreBrokenAsMunkresPy) {
  // Traced by hand through munkres.py's steps: its zero search takes the last
  // uncovered zero of the first row that has one, so of the two optimal
  // assignments (cost 1) it ends with (2, 2), not (2, 1).
  const std::vector<double> c{1, 0, 0, 0, 1, 1, 0, 1, 1};
  EXPECT_EQ(munkres_assignment(c, 3, 3), (std::vector<std::pair<std::size_t, std::size_t>>{{0, 1}, {1, 0}, {2, 2}}));
}

TEST(Munkres, OptimalAgainstBruteForce) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 400; ++trial) {
    const std::size_t rows = 1 + rng() % 6, cols = 1 + rng() % 6;
    std::vector<double> c(rows * cols);
    const bool ties = trial % 2 == 0;  // small integers: many optimal assignments
    for (double& x : c) x = ties ? static_cast<double>(rng() % 3) : std::uniform_real_distribution<double>(0, 1)(rng);
    const auto a = munkres_assignment(c, rows, cols);
    ASSERT_EQ(a.size(), std::min(rows, cols));
    std::vector<bool> row_used(rows, false), col_used(cols, false);
    for (const auto& [i, j] : a) {
      ASSERT_FALSE(row_used[i]);
      ASSERT_FALSE(col_used[j]);
      row_used[i] = col_used[j] = true;
    }
    EXPECT_NEAR(total(c, cols, a), brute_force(c, rows, cols), 1e-12) << "trial " << trial;
  }
}

TEST(SegmentationTotals, MeansOverImagesAndPooledShare) {
  const TwoSquares s;
  SegmentationTotals t;
  t.add(segmentation_metrics(s.ref, s.pred, radius(0)));                      // F 0.75, detected 1 of 2
  t.add(segmentation_metrics(LabelImage(20, 20, 1), LabelImage(20, 20, 1)));  // nothing: F 1, share 1
  EXPECT_EQ(t.images, 2);
  EXPECT_DOUBLE_EQ(*t.mean(t.overlap_f), (0.75 + 1.0) / 2);
  EXPECT_DOUBLE_EQ(*t.mean(t.detected_share), (0.5 + 1.0) / 2);
  EXPECT_DOUBLE_EQ(t.pooled_detected_share(), 0.5);  // 1 detected of 2 reference objects
  EXPECT_FALSE(SegmentationTotals{}.mean(0.0).has_value());
}

}  // namespace
}  // namespace gtbuild

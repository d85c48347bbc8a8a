// Connected components and the CC filter against a plain flood-fill reference,
// and the labelling against OpenCV's (the backend it replaced) on frame-size masks.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <queue>
#include <random>

#include "gtbuild/core/components.hpp"

namespace gtbuild {
namespace {

/// Reference: BFS flood fill, component sizes in raster order of first pixel.
std::vector<std::int64_t> reference_sizes(const Mask& m, int connectivity, Image<std::int32_t>* ids_out) {
  Image<std::int32_t> ids(m.width(), m.height(), -1);
  std::vector<std::int64_t> sizes;
  for (int v = 0; v < m.height(); ++v)
    for (int u = 0; u < m.width(); ++u) {
      if (!m(u, v) || ids(u, v) >= 0) continue;
      const auto id = static_cast<std::int32_t>(sizes.size());
      sizes.push_back(0);
      std::queue<std::pair<int, int>> q;
      q.push({u, v});
      ids(u, v) = id;
      while (!q.empty()) {
        auto [x, y] = q.front();
        q.pop();
        ++sizes.back();
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            if ((dx == 0 && dy == 0) || (connectivity == 4 && dx != 0 && dy != 0)) continue;
            const int nx = x + dx, ny = y + dy;
            if (m.contains(nx, ny) && m(nx, ny) && ids(nx, ny) < 0) {
              ids(nx, ny) = id;
              q.push({nx, ny});
            }
          }
      }
    }
  if (ids_out) *ids_out = ids;
  return sizes;
}

class ComponentsVsReference : public ::testing::TestWithParam<int> {};

TEST_P(ComponentsVsReference, RandomMasks) {
  const int connectivity = GetParam();
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    Mask m(53, 37, 0);
    const double p = 0.2 + 0.03 * trial;
    std::bernoulli_distribution on(p);
    for (std::size_t i = 0; i < m.size(); ++i) m[i] = on(rng) ? 1 : 0;
    Image<std::int32_t> ref_ids;
    const auto ref = reference_sizes(m, connectivity, &ref_ids);
    const Components cc = connected_components(m, connectivity);
    ASSERT_EQ(cc.sizes, ref) << "trial " << trial;
    ASSERT_EQ(cc.ids(), ref_ids) << "trial " << trial;

    const std::int64_t min_size = 1 + trial % 6;
    Mask filtered = m;
    const ComponentFilterResult r = remove_small_components(filtered, min_size, connectivity);
    std::int64_t removed = 0;
    std::int32_t removed_n = 0;
    for (auto s : ref)
      if (s < min_size) {
        removed += s;
        ++removed_n;
      }
    EXPECT_EQ(r.removed_pixels, removed);
    EXPECT_EQ(r.removed_components, removed_n);
    EXPECT_EQ(r.kept_components, static_cast<std::int32_t>(ref.size()) - removed_n);
    for (std::size_t i = 0; i < m.size(); ++i) {
      const bool keep = m[i] && ref[static_cast<std::size_t>(ref_ids[i])] >= min_size;
      ASSERT_EQ(filtered[i] != 0, keep);
    }
  }
}

TEST_P(ComponentsVsReference, SparseMasksInPartOfTheFrame) {
  // Blobs in a box of the frame (an object mask), touching the frame's edges
  // in some trials, and an empty mask: only the box is labelled.
  const int connectivity = GetParam();
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> coord(0, 79);
  for (int trial = 0; trial < 30; ++trial) {
    Mask m(80, 60, 0);
    const int n_blobs = trial % 5;
    for (int b = 0; b < n_blobs; ++b) {
      const int u = coord(rng), v = coord(rng) % 60, du = 1 + coord(rng) % 9, dv = 1 + coord(rng) % 7;
      for (int y = v; y < std::min(60, v + dv); ++y)
        for (int x = u; x < std::min(80, u + du); ++x) m(x, y) = (x + y + trial) % 7 != 0 ? 1 : 0;
    }
    Image<std::int32_t> ref_ids;
    const auto ref = reference_sizes(m, connectivity, &ref_ids);
    const Components cc = connected_components(m, connectivity);
    ASSERT_EQ(cc.sizes, ref) << "trial " << trial;
    ASSERT_EQ(cc.ids(), ref_ids) << "trial " << trial;
  }
}

/// OpenCV's labelling of `m` (CCL_WU; background 0, components 1..n) as Components' ids (-1, 0..n-1).
Image<std::int32_t> opencv_ids(const Mask& m, int connectivity) {
  const cv::Mat src(m.height(), m.width(), CV_8U, const_cast<std::uint8_t*>(m.data()));
  cv::Mat labels;
  cv::connectedComponents(src, labels, connectivity, CV_32S, cv::CCL_WU);
  Image<std::int32_t> ids(m.width(), m.height(), -1);
  for (int v = 0; v < m.height(); ++v)
    for (int u = 0; u < m.width(); ++u) ids(u, v) = labels.at<std::int32_t>(v, u) - 1;
  return ids;
}

TEST_P(ComponentsVsReference, FrameSizeMasksAsOpenCvLabelsThem) {
  // 640x480 and an odd width (rows not a multiple of 8 bytes): blobs, U shapes
  // whose arms meet rows below their tops (sets joined under the earlier root),
  // diagonal chains (8- but not 4-connected), salt noise, values other than 1.
  const int connectivity = GetParam();
  std::mt19937 rng(23);
  for (int trial = 0; trial < 8; ++trial) {
    const int w = trial % 2 ? 637 : 640, h = 480;
    Mask m(w, h, 0);
    std::uniform_int_distribution<int> x(0, w - 1), y(0, h - 1), size(1, 60);
    for (int b = 0; b < 10 + 5 * trial; ++b) {
      const int u = x(rng), v = y(rng), du = size(rng), dv = size(rng);
      const std::uint8_t value = b % 3 == 0 ? 255 : 1;
      for (int yy = v; yy < std::min(h, v + dv); ++yy)
        for (int xx = u; xx < std::min(w, u + du); ++xx) m(xx, yy) = value;
      if (b % 4 == 1 && u + du + 3 < w && v + dv < h) {  // a U: its right arm from the top, joined at the bottom
        for (int yy = v; yy < std::min(h, v + dv); ++yy) m(u + du + 2, yy) = 1;
        for (int xx = u; xx <= u + du + 2; ++xx) m(xx, std::min(h - 1, v + dv)) = 1;
      }
      if (b % 5 == 2)  // a diagonal chain
        for (int i = 0; i < 40 && u + i < w && v + i < h; ++i) m(u + i, v + i) = 1;
    }
    std::bernoulli_distribution salt(0.002 * trial);
    for (std::size_t i = 0; i < m.size(); ++i)
      if (salt(rng)) m[i] = 1;
    Image<std::int32_t> ref_ids;
    const auto ref = reference_sizes(m, connectivity, &ref_ids);
    const Components cc = connected_components(m, connectivity);
    ASSERT_EQ(cc.sizes, ref) << "trial " << trial;
    ASSERT_EQ(cc.ids(), ref_ids) << "trial " << trial;
    const Image<std::int32_t> ids = cc.ids();
    ASSERT_EQ(ids, opencv_ids(m, connectivity)) << "trial " << trial;
    EXPECT_TRUE(cc.same_size(m));
    // The runs: every pixel of the mask once, in raster order, with its id.
    std::size_t run = 0;
    std::int64_t covered = 0;
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        if (!m(u, v)) continue;
        while (run < cc.runs.size() && (cc.runs[run].row < v || (cc.runs[run].row == v && cc.runs[run].end <= u)))
          ++run;
        ASSERT_LT(run, cc.runs.size()) << "pixel " << u << "," << v;
        const ComponentRun& r = cc.runs[run];
        ASSERT_TRUE(r.row == v && r.begin <= u && u < r.end) << "pixel " << u << "," << v << " not in a run";
        ASSERT_EQ(r.id, ids(u, v));
        ++covered;
      }
    std::int64_t in_runs = 0;
    for (const ComponentRun& r : cc.runs) in_runs += r.end - r.begin;
    EXPECT_EQ(in_runs, covered);
  }
}

TEST(Components, AnEmptyMaskHasNoComponentAndNoRun) {
  const Components cc = connected_components(Mask(17, 9, 0), 8);
  EXPECT_TRUE(cc.sizes.empty());
  EXPECT_TRUE(cc.runs.empty());
  EXPECT_EQ(cc.ids(), Image<std::int32_t>(17, 9, -1));
}

INSTANTIATE_TEST_SUITE_P(FourAndEight, ComponentsVsReference, ::testing::Values(4, 8));

TEST(Components, RejectsBadConnectivity) {
  Mask m(4, 4, 1);
  EXPECT_THROW(connected_components(m, 6), std::invalid_argument);
}

}  // namespace
}  // namespace gtbuild

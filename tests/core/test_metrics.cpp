// Label-quality metrics (metrics.hpp) on hand-made label pairs whose figures
// are computed by hand, and against brute-force implementations on random data.
#include <gtest/gtest.h>

#include <map>
#include <random>
#include <set>

#include "gtbuild/core/metrics.hpp"

namespace gtbuild {
namespace {

LabelImage labels_from(int w, int h, std::initializer_list<int> values) {
  LabelImage img(w, h, 0);
  std::size_t i = 0;
  for (int v : values) img[i++] = static_cast<std::uint16_t>(v);
  EXPECT_EQ(i, img.size());
  return img;
}

Image<std::int32_t> ids_from(int w, int h, std::initializer_list<int> values) {
  Image<std::int32_t> img(w, h, -1);
  std::size_t i = 0;
  for (int v : values) img[i++] = v;
  EXPECT_EQ(i, img.size());
  return img;
}

const InstanceMetrics& instance(const FrameMetrics& m, std::uint16_t label) {
  for (const auto& i : m.instances)
    if (i.label == label) return i;
  throw std::runtime_error("no instance " + std::to_string(label));
}

// Reference / labels of 6x3 pixels; the figures below are counted by hand.
//   reference        labels
//   1 1 2 2 2 0      1 2 2 2 0 5
//   1 1 2 2 3 3      1 1 2 1 3 2
//   0 1 1 1 3 3      2 0 1 1 3 3
const LabelImage kRef = labels_from(6, 3, {1, 1, 2, 2, 2, 0, 1, 1, 2, 2, 3, 3, 0, 1, 1, 1, 3, 3});
const LabelImage kPred = labels_from(6, 3, {1, 2, 2, 2, 0, 5, 1, 1, 2, 1, 3, 2, 2, 0, 1, 1, 3, 3});

TEST(Metrics, HandMadePairInstances) {
  const FrameMetrics m = compare_labels(kRef, kPred);
  ASSERT_EQ(m.instances.size(), 2u);
  EXPECT_EQ(m.instances[0].label, 2);
  EXPECT_EQ(m.instances[1].label, 3);

  // Object 2: 5 reference pixels, of which 3 labelled 2, 1 labelled 0, 1 labelled 1.
  // Label 2 on non-ignored pixels: (1,0) (2,0) (3,0) (2,1) (5,1) = 5; (0,2) is ignored.
  const InstanceMetrics& a = instance(m, 2);
  EXPECT_EQ(a.ref_pixels, 5);
  EXPECT_EQ(a.pred_pixels, 5);
  EXPECT_EQ(a.true_positive, 3);
  EXPECT_EQ(a.unlabelled, 1);
  EXPECT_EQ(a.as_background, 1);
  EXPECT_EQ(a.as_other_object, 0);
  EXPECT_DOUBLE_EQ(a.iou(), 3.0 / 7.0);
  EXPECT_DOUBLE_EQ(a.precision(), 3.0 / 5.0);
  EXPECT_DOUBLE_EQ(a.recall(), 3.0 / 5.0);
  EXPECT_TRUE(a.missed());  // 0.43 < 0.5

  // Object 3: 4 reference pixels, 3 labelled 3, one labelled 2 (another object).
  const InstanceMetrics& b = instance(m, 3);
  EXPECT_EQ(b.ref_pixels, 4);
  EXPECT_EQ(b.pred_pixels, 3);
  EXPECT_EQ(b.true_positive, 3);
  EXPECT_EQ(b.as_other_object, 1);
  EXPECT_DOUBLE_EQ(b.iou(), 0.75);
  EXPECT_DOUBLE_EQ(b.precision(), 1.0);
  EXPECT_DOUBLE_EQ(b.recall(), 0.75);
  EXPECT_FALSE(b.missed());
}

TEST(Metrics, HandMadePairFrameCounts) {
  const FrameMetrics m = compare_labels(kRef, kPred);
  EXPECT_EQ(m.pixels, 18);
  EXPECT_EQ(m.ignored, 2);
  EXPECT_EQ(m.ref_background, 7);
  EXPECT_EQ(m.background_as_object, 1);   // (1,0)
  EXPECT_EQ(m.background_unlabelled, 1);  // (1,2)
  EXPECT_EQ(m.labelled, 14);              // 16 non-ignored, 2 of them labelled 0
  // Label 5 sits only on an ignored pixel: not spurious.
  EXPECT_TRUE(m.spurious.empty());
  EXPECT_DOUBLE_EQ(m.score(), (3.0 / 7.0 + 0.75) / 2.0);
}

TEST(Metrics, IgnoredReferencePixelsChangeNothing) {
  // Whatever the labels say where the reference is 0, the figures stay the same.
  LabelImage other = kPred;
  other(5, 0) = 2;
  other(0, 2) = 9;
  const FrameMetrics a = compare_labels(kRef, kPred), b = compare_labels(kRef, other);
  EXPECT_EQ(instance(a, 2).pred_pixels, instance(b, 2).pred_pixels);
  EXPECT_DOUBLE_EQ(instance(a, 2).iou(), instance(b, 2).iou());
  EXPECT_TRUE(b.spurious.empty());
  EXPECT_EQ(a.labelled, b.labelled);
}

TEST(Metrics, ObjectMissingEntirelyAndSpuriousObject) {
  //   reference   labels
  //   1 2 2 1     1 0 0 4
  //   1 2 2 1     1 1 1 4
  const LabelImage ref = labels_from(4, 2, {1, 2, 2, 1, 1, 2, 2, 1});
  const LabelImage pred = labels_from(4, 2, {1, 0, 0, 4, 1, 1, 1, 4});
  const FrameMetrics m = compare_labels(ref, pred);
  ASSERT_EQ(m.instances.size(), 1u);
  const InstanceMetrics& i = m.instances[0];
  EXPECT_EQ(i.ref_pixels, 4);
  EXPECT_EQ(i.pred_pixels, 0);
  EXPECT_EQ(i.unlabelled, 2);
  EXPECT_EQ(i.as_background, 2);
  EXPECT_DOUBLE_EQ(i.iou(), 0.0);
  EXPECT_DOUBLE_EQ(i.precision(), 0.0);  // nothing labelled 2: precision 0 by convention
  EXPECT_DOUBLE_EQ(i.recall(), 0.0);
  EXPECT_TRUE(i.missed());
  ASSERT_EQ(m.spurious.size(), 1u);
  EXPECT_EQ(m.spurious[0].label, 4);
  EXPECT_EQ(m.spurious[0].pixels, 2);
  EXPECT_EQ(m.background_as_object, 2);
  EXPECT_DOUBLE_EQ(m.score(), 0.0);  // object 2: IoU 0, spurious 4: IoU 0
}

TEST(Metrics, PerfectLabelsAndEmptyFrames) {
  const FrameMetrics m = compare_labels(kRef, kRef);
  for (const auto& i : m.instances) {
    EXPECT_DOUBLE_EQ(i.iou(), 1.0);
    EXPECT_DOUBLE_EQ(i.precision(), 1.0);
  }
  EXPECT_DOUBLE_EQ(m.score(), 1.0);
  const LabelImage bg(5, 4, 1);
  const FrameMetrics e = compare_labels(bg, bg);
  EXPECT_TRUE(e.instances.empty());
  EXPECT_DOUBLE_EQ(e.score(), 1.0);
  const LabelImage none(5, 4, 0);
  const FrameMetrics z = compare_labels(none, bg);
  EXPECT_EQ(z.ignored, 20);
  EXPECT_EQ(z.labelled, 0);
}

TEST(Metrics, SizeMismatchIsAnError) {
  EXPECT_THROW(compare_labels(LabelImage(4, 3, 1), LabelImage(3, 4, 1)), std::invalid_argument);
  EXPECT_THROW(compare_clustering(LabelImage(4, 3, 1), Image<std::int32_t>(4, 4, 0)), std::invalid_argument);
  EXPECT_THROW(compare_clustering(LabelImage(4, 3, 1), Image<std::int32_t>(4, 3, 0), -1), std::invalid_argument);
  LabelImage r(4, 3, 1);
  EXPECT_THROW(mask_beyond(r, DepthImage(3, 3, 1.0f), 2.0), std::invalid_argument);
}

TEST(Metrics, MaskBeyondMaxDistFromTrueDepth) {
  // True depth [m]; d_max = 2.0: 2.0 stays (<= d_max), 2.001 and 3.5 go to 0, undefined (0) stays.
  LabelImage ref = labels_from(4, 1, {1, 2, 2, 1});
  DepthImage depth(4, 1, 0.0f);
  depth[0] = 2.0f;
  depth[1] = 2.001f;
  depth[2] = 0.0f;
  depth[3] = 3.5f;
  mask_beyond(ref, depth, 2.0);
  EXPECT_EQ(ref, labels_from(4, 1, {1, 0, 2, 0}));

  // With the mask, labels that leave beyond-d_max pixels unlabelled are perfect.
  const LabelImage pred = labels_from(4, 1, {1, 0, 2, 0});
  const FrameMetrics m = compare_labels(ref, pred);
  ASSERT_EQ(m.instances.size(), 1u);
  EXPECT_DOUBLE_EQ(m.instances[0].iou(), 1.0);
  EXPECT_EQ(m.background_unlabelled, 0);
  EXPECT_EQ(m.ignored, 2);
}

TEST(Metrics, SizeBuckets) {
  EXPECT_EQ(size_bucket(1), 0u);
  EXPECT_EQ(size_bucket(299), 0u);
  EXPECT_EQ(size_bucket(300), 1u);
  EXPECT_EQ(size_bucket(999), 1u);
  EXPECT_EQ(size_bucket(1000), 2u);
  EXPECT_STREQ(size_bucket_name(0), "<300");
  EXPECT_STREQ(size_bucket_name(1), "300-1000");
  EXPECT_STREQ(size_bucket_name(2), ">=1000");
  EXPECT_THROW(size_bucket_name(3), std::out_of_range);
}

TEST(Metrics, TotalsOverFrames) {
  QualityTotals t;
  t.add(compare_labels(kRef, kPred));
  const LabelImage ref = labels_from(4, 2, {1, 2, 2, 1, 1, 2, 2, 1});
  const LabelImage pred = labels_from(4, 2, {1, 0, 0, 4, 1, 1, 1, 4});
  t.add(compare_labels(ref, pred));
  EXPECT_EQ(t.frames, 2);
  EXPECT_EQ(t.instances, 3);
  EXPECT_EQ(t.missed, 2);  // 3/7 and 0
  EXPECT_DOUBLE_EQ(*t.mean_iou(), (3.0 / 7.0 + 0.75 + 0.0) / 3.0);
  EXPECT_DOUBLE_EQ(*t.mean_precision(), (0.6 + 1.0 + 0.0) / 3.0);
  EXPECT_DOUBLE_EQ(*t.mean_recall(), (0.6 + 0.75 + 0.0) / 3.0);
  EXPECT_DOUBLE_EQ(*t.missed_share(), 2.0 / 3.0);
  // Object pixels 5 + 4 + 4 = 13: unlabelled 1 + 0 + 2, background 1 + 0 + 2, other 0 + 1 + 0.
  EXPECT_EQ(t.object_pixels, 13);
  EXPECT_DOUBLE_EQ(*t.object_share(t.object_unlabelled), 3.0 / 13.0);
  EXPECT_DOUBLE_EQ(*t.object_share(t.object_as_background), 3.0 / 13.0);
  EXPECT_DOUBLE_EQ(*t.object_share(t.object_as_other), 1.0 / 13.0);
  EXPECT_DOUBLE_EQ(*t.object_share(t.object_correct), 6.0 / 13.0);
  // Background 7 + 4 = 11, given an object 1 + 2.
  EXPECT_DOUBLE_EQ(*t.background_share(t.background_as_object), 3.0 / 11.0);
  EXPECT_EQ(t.spurious_objects, 1);
  EXPECT_EQ(t.spurious_pixels, 2);
  // Labelled: 14 of 16 and 6 of 8.
  EXPECT_DOUBLE_EQ(*t.labelled_share(), 20.0 / 24.0);

  QualityTotals empty;
  EXPECT_FALSE(empty.mean_iou().has_value());
  EXPECT_FALSE(empty.object_share(0).has_value());
  QualityTotals sum;
  sum.add(t);
  sum.add(empty);
  EXPECT_EQ(sum.instances, 3);
  EXPECT_DOUBLE_EQ(*sum.mean_iou(), *t.mean_iou());
}

// ---------------------------------------------------------------- clustering

TEST(Clustering, HandMadeUseAndBoundaryRecall) {
  //   reference   clusters
  //   1 1 2 2     0 0 0 1
  //   1 1 2 2     0 0 1 1
  // Cluster 0 has 4 pixels of segment 1 and 1 of segment 2: min(4, 1) + min(1, 4) = 2.
  // Cluster 1 lies in segment 2: 0. USE = 2 / 8.
  const LabelImage ref = labels_from(4, 2, {1, 1, 2, 2, 1, 1, 2, 2});
  const Image<std::int32_t> ids = ids_from(4, 2, {0, 0, 0, 1, 0, 0, 1, 1});
  const ClusteringMetrics m = compare_clustering(ref, ids, 0);
  EXPECT_EQ(m.clusters, 2);
  EXPECT_EQ(m.pixels, 8);
  EXPECT_EQ(m.use_sum, 2);
  EXPECT_DOUBLE_EQ(m.undersegmentation_error(), 0.25);
  // Reference boundary: (1,0) (2,0) (1,1) (2,1). Cluster boundary: (2,0) (3,0) (1,1) (2,1).
  EXPECT_EQ(m.boundary_pixels, 4);
  EXPECT_EQ(m.boundary_hits, 3);
  EXPECT_DOUBLE_EQ(*m.boundary_recall(), 0.75);
  // With 1 px of tolerance (1,0) is next to (2,0).
  EXPECT_DOUBLE_EQ(*compare_clustering(ref, ids, 1).boundary_recall(), 1.0);
}

TEST(Clustering, IgnoredPixelsAndPixelsWithoutCluster) {
  //   reference   clusters
  //   1 1 0 2     0 0 0  0
  //   1 1 2 2     0 -1 1 1
  // Domain: reference >= 1 and a cluster: 6 pixels ((2,0) ignored, (1,1) has no cluster).
  // Cluster 0 on the domain: (0,0) (1,0) (0,1) of segment 1 and (3,0) of segment 2: 1 + 1.
  const LabelImage ref = labels_from(4, 2, {1, 1, 0, 2, 1, 1, 2, 2});
  const Image<std::int32_t> ids = ids_from(4, 2, {0, 0, 0, 0, 0, -1, 1, 1});
  const ClusteringMetrics m = compare_clustering(ref, ids, 0);
  EXPECT_EQ(m.reference_pixels, 7);
  EXPECT_EQ(m.pixels, 6);
  EXPECT_DOUBLE_EQ(m.coverage(), 6.0 / 7.0);
  EXPECT_EQ(m.use_sum, 2);
  // Reference boundary (the 0 pixel makes none): (1,1)-(2,1) -> (1,1) (2,1). Cluster boundary
  // includes both sides of the no-cluster pixel (1,1) and of 0|1 between rows.
  EXPECT_EQ(m.boundary_pixels, 2);
  EXPECT_EQ(m.boundary_hits, 2);
}

TEST(Clustering, PerPixelClustersHaveNoUnderSegmentation) {
  const LabelImage ref = labels_from(3, 2, {1, 2, 2, 1, 1, 3});
  Image<std::int32_t> ids(3, 2, 0);
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = static_cast<std::int32_t>(i);
  const ClusteringMetrics m = compare_clustering(ref, ids);
  EXPECT_EQ(m.use_sum, 0);
  EXPECT_EQ(m.clusters, 6);
  EXPECT_DOUBLE_EQ(*m.boundary_recall(), 1.0);
  // One cluster over everything: every segment but the largest counts fully.
  const ClusteringMetrics one = compare_clustering(ref, Image<std::int32_t>(3, 2, 7));
  EXPECT_EQ(one.clusters, 1);
  // segment 1: min(3, 3) = 3; segment 2: min(2, 4) = 2; segment 3: min(1, 5) = 1.
  EXPECT_EQ(one.use_sum, 6);
  EXPECT_EQ(one.boundary_hits, 0);
  EXPECT_FALSE(compare_clustering(LabelImage(3, 2, 1), ids).boundary_recall().has_value());
}

/// Brute force: every (segment, cluster) pair by a full scan; boundaries by
/// checking each pixel's neighbours and scanning the tolerance window.
ClusteringMetrics brute_force_clustering(const LabelImage& ref, const Image<std::int32_t>& ids, int tol) {
  ClusteringMetrics m;
  std::set<std::int32_t> all_ids;
  std::set<std::uint16_t> segs;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    if (ids[i] >= 0) all_ids.insert(ids[i]);
    if (ref[i] != 0) {
      ++m.reference_pixels;
      segs.insert(ref[i]);
      if (ids[i] >= 0) ++m.pixels;
    }
  }
  m.clusters = static_cast<std::int32_t>(all_ids.size());
  for (std::uint16_t g : segs)
    for (std::int32_t s : all_ids) {
      std::int64_t in = 0, out = 0;
      for (std::size_t i = 0; i < ref.size(); ++i) {
        if (ref[i] == 0 || ids[i] != s) continue;
        (ref[i] == g ? in : out)++;
      }
      if (in > 0) m.use_sum += std::min(in, out);
    }
  const int w = ref.width(), h = ref.height();
  auto ref_edge = [&](int u, int v) {
    if (ref(u, v) == 0) return false;
    const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const int x = u + du[k], y = v + dv[k];
      if (ref.contains(x, y) && ref(x, y) != 0 && ref(x, y) != ref(u, v)) return true;
    }
    return false;
  };
  auto cluster_edge = [&](int u, int v) {
    const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const int x = u + du[k], y = v + dv[k];
      if (!ids.contains(x, y)) continue;
      const std::int32_t a = ids(u, v) < 0 ? -1 : ids(u, v), b = ids(x, y) < 0 ? -1 : ids(x, y);
      if (a != b) return true;
    }
    return false;
  };
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      if (!ref_edge(u, v)) continue;
      ++m.boundary_pixels;
      bool hit = false;
      for (int y = v - tol; y <= v + tol && !hit; ++y)
        for (int x = u - tol; x <= u + tol && !hit; ++x) hit = ids.contains(x, y) && cluster_edge(x, y);
      m.boundary_hits += hit;
    }
  return m;
}

/// Random blocky images: rectangles of random values painted over each other.
template <class T, class Gen>
Image<T> random_blocks(int w, int h, int rects, Gen&& value, std::mt19937& rng, T fill) {
  Image<T> img(w, h, fill);
  std::uniform_int_distribution<int> U(0, w - 1), V(0, h - 1);
  for (int r = 0; r < rects; ++r) {
    int u0 = U(rng), u1 = U(rng), v0 = V(rng), v1 = V(rng);
    if (u0 > u1) std::swap(u0, u1);
    if (v0 > v1) std::swap(v0, v1);
    const T x = value();
    for (int v = v0; v <= v1; ++v)
      for (int u = u0; u <= u1; ++u) img(u, v) = x;
  }
  return img;
}

TEST(Clustering, FastAgreesWithBruteForceOnRandomMaps) {
  std::mt19937 rng(20240611);
  for (int trial = 0; trial < 60; ++trial) {
    const int w = 8 + trial % 17, h = 6 + (trial * 7) % 13;
    std::uniform_int_distribution<int> label(0, 5), small_id(-1, 30);
    // Every third trial uses huge, sparse ids (the ranking path of the fast code).
    std::uniform_int_distribution<int> huge_id(0, 9);
    const bool sparse = trial % 3 == 2;
    const LabelImage ref = random_blocks<std::uint16_t>(
        w, h, 12, [&] { return static_cast<std::uint16_t>(label(rng)); }, rng, 1);
    Image<std::int32_t> ids = random_blocks<std::int32_t>(
        w, h, 25, [&] { return sparse ? (huge_id(rng) == 0 ? -1 : 1000000 + 99991 * huge_id(rng)) : small_id(rng); },
        rng, sparse ? 5000000 : 0);
    if (trial % 5 == 0)  // single-pixel clusters here and there
      for (int k = 0; k < 10; ++k) ids(k % w, (k * 3) % h) = 100 + k;
    for (int tol : {0, 1, 2, 3}) {
      const ClusteringMetrics fast = compare_clustering(ref, ids, tol);
      const ClusteringMetrics slow = brute_force_clustering(ref, ids, tol);
      SCOPED_TRACE("trial " + std::to_string(trial) + " tolerance " + std::to_string(tol));
      EXPECT_EQ(fast.clusters, slow.clusters);
      EXPECT_EQ(fast.pixels, slow.pixels);
      EXPECT_EQ(fast.reference_pixels, slow.reference_pixels);
      EXPECT_EQ(fast.use_sum, slow.use_sum);
      EXPECT_EQ(fast.boundary_pixels, slow.boundary_pixels);
      EXPECT_EQ(fast.boundary_hits, slow.boundary_hits);
    }
  }
}

/// Brute force of compare_labels: one full scan per label.
TEST(Metrics, FastAgreesWithBruteForceOnRandomLabels) {
  std::mt19937 rng(77);
  for (int trial = 0; trial < 40; ++trial) {
    const int w = 10 + trial % 9, h = 7 + trial % 5;
    std::uniform_int_distribution<int> L(0, 6);
    // Labels up to 65535 appear in some trials.
    auto value = [&] { return static_cast<std::uint16_t>(trial % 4 == 3 && L(rng) == 6 ? 65535 : L(rng)); };
    const LabelImage ref = random_blocks<std::uint16_t>(w, h, 10, value, rng, 1);
    const LabelImage pred = random_blocks<std::uint16_t>(w, h, 10, value, rng, 1);
    const FrameMetrics m = compare_labels(ref, pred);
    std::set<std::uint16_t> ref_objects, pred_objects;
    std::int64_t ignored = 0, bg = 0, bg_obj = 0, labelled = 0;
    for (std::size_t i = 0; i < ref.size(); ++i) {
      if (ref[i] == 0) {
        ++ignored;
        continue;
      }
      if (ref[i] >= 2) ref_objects.insert(ref[i]);
      if (pred[i] >= 2) pred_objects.insert(pred[i]);
      if (ref[i] == 1) {
        ++bg;
        bg_obj += pred[i] >= 2;
      }
      labelled += pred[i] != 0;
    }
    EXPECT_EQ(m.ignored, ignored);
    EXPECT_EQ(m.ref_background, bg);
    EXPECT_EQ(m.background_as_object, bg_obj);
    EXPECT_EQ(m.labelled, labelled);
    ASSERT_EQ(m.instances.size(), ref_objects.size());
    std::size_t k = 0;
    for (std::uint16_t g : ref_objects) {
      const InstanceMetrics& i = m.instances[k++];
      EXPECT_EQ(i.label, g);
      std::int64_t G = 0, P = 0, TP = 0;
      for (std::size_t p = 0; p < ref.size(); ++p) {
        if (ref[p] == 0) continue;
        G += ref[p] == g;
        P += pred[p] == g;
        TP += ref[p] == g && pred[p] == g;
      }
      EXPECT_EQ(i.ref_pixels, G);
      EXPECT_EQ(i.pred_pixels, P);
      EXPECT_EQ(i.true_positive, TP);
      EXPECT_EQ(i.ref_pixels, i.true_positive + i.unlabelled + i.as_background + i.as_other_object);
    }
    std::vector<std::uint16_t> spurious;
    for (std::uint16_t p : pred_objects)
      if (!ref_objects.count(p)) spurious.push_back(p);
    ASSERT_EQ(m.spurious.size(), spurious.size());
    for (std::size_t s = 0; s < spurious.size(); ++s) EXPECT_EQ(m.spurious[s].label, spurious[s]);
  }
}

TEST(Clustering, TotalsAreMeansOverFrames) {
  const LabelImage ref = labels_from(4, 2, {1, 1, 2, 2, 1, 1, 2, 2});
  ClusteringTotals t;
  t.add(compare_clustering(ref, ids_from(4, 2, {0, 0, 0, 1, 0, 0, 1, 1}), 0));      // USE 0.25, BR 0.75, 2 clusters
  t.add(compare_clustering(ref, ids_from(4, 2, {0, 0, 1, 1, 2, 2, 3, 3}), 0));      // USE 0, BR 1, 4 clusters
  t.add(compare_clustering(LabelImage(4, 2, 1), Image<std::int32_t>(4, 2, 0), 0));  // USE 0, no boundary, 1 cluster
  EXPECT_EQ(t.frames, 3);
  EXPECT_DOUBLE_EQ(*t.mean_undersegmentation_error(), 0.25 / 3.0);
  EXPECT_DOUBLE_EQ(*t.mean_boundary_recall(), (0.75 + 1.0) / 2.0);
  EXPECT_DOUBLE_EQ(*t.mean_clusters(), 7.0 / 3.0);
  EXPECT_FALSE(ClusteringTotals{}.mean_undersegmentation_error().has_value());
}

}  // namespace
}  // namespace gtbuild

// Clustering only the region that can vote (issue 4, item 4): the changed
// pixels dilated by a margin. For `multimodal` with Compare = border (and for
// `pixel`) the vote is provably the vote of the whole frame (roi.hpp).
#include <gtest/gtest.h>

#include "clustering_scenes.hpp"
#include "gtbuild/core/roi.hpp"

namespace gtbuild {
namespace {

using namespace gtbuild::test;

struct RoiCase {
  Scene scene;
  Rendered before, after;
  Changes changes;
  Mask valid;
  LabelConfig config = scene_label_config();
};

RoiCase roi_case(Scene s) {
  RoiCase c;
  c.scene = s;
  c.before = render(empty_of(s), filtered_noise(31));
  c.after = render(s, filtered_noise(32));
  c.changes = detect_changes(c.before.depth, c.after.depth, c.config);
  c.valid = valid_mask(c.after.depth, c.config.max_dist);
  return c;
}

Scene box_and_sphere() {
  Scene s = two_boxes_scene(640, 480);
  s.boxes.pop_back();
  s.spheres.push_back({{0.12, 0.04, 0.72}, 0.04, {230, 140, 30}, 2});
  return s;
}

std::unique_ptr<Clusterer> border_multimodal() {
  ClusterConfig cc;
  cc.method = ClusterMethod::multimodal;
  cc.multimodal.compare = MultimodalCompare::border;
  cc.multimodal.angle_threshold_deg = 5.0;
  return make_clusterer(cc);
}

TEST(MultimodalRoi, BorderComparisonVotesExactlyAsTheWholeFrame) {
  for (const bool newly : {false, true}) {
    RoiCase c = roi_case(box_and_sphere());
    c.config.newly_defined_changed = newly;
    const auto m = border_multimodal();
    const FrameView whole{c.after.depth, c.after.rgb, c.scene.camera, c.valid};
    const Mask roi = vote_roi(c.changes, c.config, 16);
    FrameView part = whole;
    part.roi = &roi;
    const ClusterMap all = m->cluster(whole);
    const ClusterMap some = m->cluster(part);
    check_cluster_map(some, c.valid, "multimodal");  // every valid pixel still has a cluster
    const VoteResult a = vote(all, c.changes, c.config);
    const VoteResult b = vote(some, c.changes, c.config);
    EXPECT_TRUE(roi_vote_certain(b.object, c.changes, c.config, roi));
    EXPECT_TRUE(a.object == b.object) << "the object masks differ";
    EXPECT_EQ(a.voting_clusters, b.voting_clusters);
    std::int64_t object = 0, in_roi = 0;
    for (std::size_t i = 0; i < roi.size(); ++i) object += a.object[i], in_roi += roi[i];
    EXPECT_GT(object, 3000);
    EXPECT_LT(in_roi, static_cast<std::int64_t>(roi.size()) / 5) << "the roi is a small part of the frame";
    // Through the whole step (CC filter, update): the same labels.
    const LabelImage s1 = first_labels(classify_first(c.before.depth, c.config));
    EXPECT_TRUE(label_step(s1, c.before.depth, c.after.depth, all, c.config, MotionConfig{}, 2).labels ==
                label_step(s1, c.before.depth, c.after.depth, some, c.config, MotionConfig{}, 2).labels);
  }
}

TEST(MultimodalRoi, ClustersInsideTheRoiAreTheWholeFramesClusters) {
  RoiCase c = roi_case(box_and_sphere());
  const auto m = border_multimodal();
  const FrameView whole{c.after.depth, c.after.rgb, c.scene.camera, c.valid};
  const Mask roi = vote_roi(c.changes, c.config, 16);
  FrameView part = whole;
  part.roi = &roi;
  const ClusterMap all = m->cluster(whole), some = m->cluster(part);
  // A cluster of the roi run that does not touch the roi border is, pixel for
  // pixel, a cluster of the whole frame.
  const int w = roi.width(), h = roi.height();
  std::vector<char> touches(static_cast<std::size_t>(some.count), 0);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      if (!roi(u, v) || !c.valid(u, v)) continue;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
          const int a = u + du, b = v + dv;
          if (a >= 0 && b >= 0 && a < w && b < h && !roi(a, b) && c.valid(a, b))
            touches[static_cast<std::size_t>(some.at(u, v))] = 1;
        }
    }
  std::vector<std::int32_t> match(static_cast<std::size_t>(some.count), -1);
  std::vector<std::int64_t> size_all = all.sizes(), size_some = some.sizes();
  int inner = 0;
  for (std::size_t i = 0; i < roi.size(); ++i) {
    if (!roi[i] || !c.valid[i]) continue;
    const std::size_t k = static_cast<std::size_t>(some.ids[i]);
    if (touches[k]) continue;
    if (match[k] < 0) {
      match[k] = all.ids[i];
      ++inner;
      EXPECT_EQ(size_all[static_cast<std::size_t>(all.ids[i])], size_some[k]);
    }
    ASSERT_EQ(match[k], all.ids[i]);
  }
  EXPECT_GT(inner, 20);
}

TEST(MultimodalRoi, CertificateFailsWhenTheObjectReachesTheRoiBorder) {
  // Margin 0: the object's clusters extend beyond its changed pixels (its base
  // is within τ of the table), so they touch the border of the roi.
  RoiCase c = roi_case(box_and_sphere());
  const auto m = border_multimodal();
  const Mask roi = vote_roi(c.changes, c.config, 0);
  FrameView part{c.after.depth, c.after.rgb, c.scene.camera, c.valid};
  part.roi = &roi;
  const VoteResult b = vote(m->cluster(part), c.changes, c.config);
  EXPECT_FALSE(roi_vote_certain(b.object, c.changes, c.config, roi));
  // And a roi that misses changed pixels is never certain.
  Mask small(roi.width(), roi.height(), 0);
  EXPECT_FALSE(roi_vote_certain(Mask(roi.width(), roi.height(), 0), c.changes, c.config, small));
  EXPECT_THROW(vote_roi(c.changes, c.config, -1), std::invalid_argument);
}

// Compare = mean grows in a global seed order (and the running means depend on
// where a segment started), so exactness cannot be proved; on these scenes the
// votes are the same all the same.
TEST(MultimodalRoi, MeanComparisonVotesAsTheWholeFrameOnTheScenes) {
  for (const Scene& s : {box_and_sphere(), box_wall_scene(640, 480), sheet_scene(640, 480)}) {
    RoiCase c = roi_case(s);
    const auto m = make_clusterer([] {
      ClusterConfig cc;
      cc.method = ClusterMethod::multimodal;
      return cc;
    }());
    const FrameView whole{c.after.depth, c.after.rgb, c.scene.camera, c.valid};
    const Mask roi = vote_roi(c.changes, c.config, 16);
    FrameView part = whole;
    part.roi = &roi;
    // Not guaranteed in general, but on these scenes: identical.
    EXPECT_TRUE(vote(m->cluster(part), c.changes, c.config).object ==
                vote(m->cluster(whole), c.changes, c.config).object);
  }
}

}  // namespace
}  // namespace gtbuild

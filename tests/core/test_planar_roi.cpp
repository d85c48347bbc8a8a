// `planar` with a region of interest (issue 4, item 4). Its segments grow in a
// global seed order and refit their planes to whatever they have grown over,
// so a segment cut by the roi can differ from the whole frame's (and the
// certificate of roi.hpp does not apply); on the scenes the votes are the same.
#include <gtest/gtest.h>

#include "clustering_scenes.hpp"
#include "gtbuild/core/roi.hpp"

namespace gtbuild {
namespace {

using namespace gtbuild::test;

TEST(PlanarRoi, VotesAsTheWholeFrameOnTheScenes) {
  const LabelConfig config = scene_label_config();
  ClusterConfig cc;
  cc.method = ClusterMethod::planar;
  const auto m = make_clusterer(cc);
  for (const Scene& s :
       {two_boxes_scene(640, 480), sphere_scene(640, 480), box_wall_scene(640, 480), sheet_scene(640, 480)}) {
    const Rendered before = render(empty_of(s), filtered_noise(41)), after = render(s, filtered_noise(42));
    const Changes changes = detect_changes(before.depth, after.depth, config);
    const Mask valid = valid_mask(after.depth, config.max_dist);
    const Mask roi = vote_roi(changes, config, 16);
    const FrameView whole{after.depth, after.rgb, s.camera, valid};
    FrameView part = whole;
    part.roi = &roi;
    const ClusterMap some = m->cluster(part);
    check_cluster_map(some, valid, "planar");
    // Not guaranteed in general (see above), but on these scenes: identical.
    EXPECT_TRUE(vote(some, changes, config).object == vote(m->cluster(whole), changes, config).object);
  }
}

}  // namespace
}  // namespace gtbuild

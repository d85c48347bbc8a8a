// Amodal masks from a label sequence (amodal.hpp) on hand-made frames whose
// visible, occluded and amodal pixels are counted by hand.
#include <gtest/gtest.h>

#include "gtbuild/core/amodal.hpp"

namespace gtbuild {
namespace {

void fill_box(LabelImage& img, int row0, int col0, int rows, int cols, std::uint16_t label) {
  for (int v = row0; v < row0 + rows; ++v)
    for (int u = col0; u < col0 + cols; ++u) img(u, v) = label;
}

const AmodalObject& object(const std::vector<AmodalObject>& objects, std::uint16_t label) {
  for (const AmodalObject& o : objects)
    if (o.label == label) return o;
  throw std::runtime_error("no object " + std::to_string(label));
}

// Frame 2: object 2 = 4x4 at rows 2-5, cols 2-5. Frame 3: object 3 = 4x4 at
// rows 4-7, cols 4-7, in front of object 2's lower right 2x2.
struct Scene {
  LabelImage s1 = LabelImage(12, 10, 1), s2, s3;
  Scene() {
    s2 = s1;
    fill_box(s2, 2, 2, 4, 4, 2);
    s3 = s2;
    fill_box(s3, 4, 4, 4, 4, 3);
  }
};

TEST(Amodal, LaterObjectHidesPartOfAnEarlierOne) {
  const Scene s;
  AmodalTracker t;
  t.frame_labelled(s.s1, 1);
  t.frame_labelled(s.s2, 2);
  const std::vector<AmodalObject> in2 = amodal_objects(s.s2, t.extents());
  ASSERT_EQ(in2.size(), 1u);
  EXPECT_EQ(in2[0].visible, 16);
  EXPECT_EQ(in2[0].occluded, 0);
  EXPECT_EQ(in2[0].occlusion_rate(), 0.0);

  t.frame_labelled(s.s3, 3);
  const std::vector<AmodalObject> in3 = amodal_objects(s.s3, t.extents());
  ASSERT_EQ(in3.size(), 2u);
  const AmodalObject& a = object(in3, 2);
  EXPECT_EQ(a.visible, 12);
  EXPECT_EQ(a.occluded, 4);
  EXPECT_EQ(a.amodal.pixels, 16);
  EXPECT_DOUBLE_EQ(a.occlusion_rate(), 0.25);
  // Its amodal mask is its extent of frame 2, exactly.
  EXPECT_EQ(a.amodal.to_mask(12, 10), label_region(s.s2, 2).to_mask(12, 10));
  EXPECT_EQ(a.amodal.u0, 2);
  EXPECT_EQ(a.amodal.v0, 2);
  EXPECT_EQ(a.amodal.width, 4);
  EXPECT_EQ(a.amodal.height, 4);
  const AmodalObject& b = object(in3, 3);  // the newest object hides nothing of itself
  EXPECT_EQ(b.visible, 16);
  EXPECT_EQ(b.occluded, 0);
}

TEST(Amodal, UnlabelledOrBackgroundPixelsOfTheExtentAreNotAdded) {
  const Scene s;
  AmodalTracker t;
  t.frame_labelled(s.s2, 2);
  t.frame_labelled(s.s3, 3);
  LabelImage s4 = s.s3;
  s4(2, 2) = 0;  // undefined in frame 4
  s4(3, 2) = 1;  // given the background
  t.frame_labelled(s4, 4);
  const std::vector<AmodalObject> objects = amodal_objects(s4, t.extents());
  const AmodalObject& a = object(objects, 2);
  EXPECT_EQ(a.visible, 10);
  EXPECT_EQ(a.occluded, 4);
  EXPECT_EQ(a.amodal.pixels, 14);
}

TEST(Amodal, AnEarlierObjectInFrontIsNotSeenThrough) {
  // Object 3 placed behind object 2: its extent is what was visible of it
  // when placed; the part object 2 hides is unknown and not in its mask.
  LabelImage s2(12, 10, 1);
  fill_box(s2, 2, 2, 4, 4, 2);
  LabelImage s3 = s2;
  for (int v = 4; v < 8; ++v)
    for (int u = 4; u < 8; ++u)
      if (s3(u, v) != 2) s3(u, v) = 3;  // 16 - 4 hidden = 12 visible
  AmodalTracker t;
  t.frame_labelled(s2, 2);
  t.frame_labelled(s3, 3);
  const std::vector<AmodalObject> o = amodal_objects(s3, t.extents());
  EXPECT_EQ(object(o, 2).occluded, 0);  // nothing covers 2
  EXPECT_EQ(object(o, 3).visible, 12);
  EXPECT_EQ(object(o, 3).occluded, 0);
}

TEST(Amodal, ABumpedObjectStartsAFreshExtent) {
  const Scene s;
  AmodalTracker t;
  t.frame_labelled(s.s2, 2);
  t.frame_labelled(s.s3, 3);
  // Frame 4: object 2 was pushed one column left (accepted bump); object 4 is elsewhere.
  LabelImage s4 = s.s1;
  fill_box(s4, 2, 1, 4, 4, 2);
  fill_box(s4, 4, 4, 4, 4, 3);
  fill_box(s4, 8, 8, 2, 2, 4);
  t.frame_labelled(s4, 4, {2});
  const std::vector<AmodalObject> objects = amodal_objects(s4, t.extents());
  const AmodalObject& a = object(objects, 2);
  // The new extent is its visible mask in frame 4 (rows 2-5, cols 1-4 minus
  // what object 3 covers: rows 4-5, cols 4): the old extent is forgotten.
  EXPECT_EQ(a.visible, 14);
  EXPECT_EQ(a.occluded, 0);
}

TEST(Amodal, ExtentsAreSharedSnapshots) {
  // A frame's extents stay as they were when a later frame is labelled (the
  // writing stage of a frame may run after later frames were labelled).
  const Scene s;
  AmodalTracker t;
  t.frame_labelled(s.s2, 2);
  const AmodalTracker::Extents snapshot = t.extents();
  LabelImage moved = s.s1;
  fill_box(moved, 6, 6, 2, 2, 2);
  t.frame_labelled(moved, 3, {2});
  EXPECT_EQ(snapshot[2]->pixels, 16);
  EXPECT_EQ(t.extents()[2]->pixels, 4);
}

TEST(Amodal, CompareMasksIgnoresPixelsWithoutReference) {
  Mask ref(4, 1, 0), pred(4, 1, 0);
  ref(0, 0) = ref(1, 0) = ref(2, 0) = 1;
  pred(1, 0) = pred(2, 0) = pred(3, 0) = 1;
  LabelImage domain(4, 1, 1);
  MaskOverlap m = compare_masks(ref, pred, domain);
  EXPECT_EQ(m.intersection, 2);
  EXPECT_DOUBLE_EQ(m.iou(), 2.0 / 4.0);
  domain(3, 0) = 0;  // no reference there: the predicted pixel does not count
  m = compare_masks(ref, pred, domain);
  EXPECT_DOUBLE_EQ(m.iou(), 2.0 / 3.0);
  EXPECT_THROW(compare_masks(ref, Mask(3, 1, 0), domain), std::invalid_argument);
}

}  // namespace
}  // namespace gtbuild

// The bump search prunes: a grid motion's count stops once it can no longer
// reach the best score found so far, and the projection is rounded without
// std::lround. Its result must be the reference's (every motion scored in
// full, std::lround) bit for bit. The scene (tests/support/bump_scene.hpp)
// has noisy frames of five objects at 1-3 m, some shifted or turned, and one
// new object, judged at τ_GT = 5, 10 and 20 mm: at 5 mm the sensor noise beyond
// 2 m disturbs the far objects too (the case that made sweeps slow), so the
// search meets objects that moved, objects that did not and pure noise.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <random>
#include <vector>

#include "bump_scene.hpp"
#include "core/bump_internal.hpp"
#include "gtbuild/core/bump.hpp"
#include "gtbuild/core/changes.hpp"

namespace gtbuild {
namespace {

void expect_same(const BumpResult& fast, const BumpResult& ref, const std::string& where) {
  ASSERT_EQ(fast.objects.size(), ref.objects.size()) << where;
  for (std::size_t i = 0; i < ref.objects.size(); ++i) {
    const BumpedObject &a = fast.objects[i], &b = ref.objects[i];
    const std::string what = where + " object " + std::to_string(b.label);
    EXPECT_EQ(a.label, b.label) << what;
    EXPECT_EQ(a.object_pixels, b.object_pixels) << what;
    EXPECT_EQ(a.disturbed_pixels, b.disturbed_pixels) << what;
    EXPECT_EQ(a.source_points, b.source_points) << what;
    EXPECT_EQ(a.inliers, b.inliers) << what;
    EXPECT_EQ(a.identity_inliers, b.identity_inliers) << what;
    EXPECT_EQ(a.fit, b.fit) << what;  // bit for bit, not near
    EXPECT_EQ(a.shift_m, b.shift_m) << what;
    EXPECT_EQ(a.rotation_deg, b.rotation_deg) << what;
    EXPECT_EQ(a.accepted, b.accepted) << what;
    EXPECT_EQ(a.moved_pixels, b.moved_pixels) << what;
  }
  EXPECT_EQ(fast.moved_pixels, ref.moved_pixels) << where;
  EXPECT_TRUE(
      fast.moved.empty() == ref.moved.empty() &&
      (ref.moved.empty() || std::equal(ref.moved.data(), ref.moved.data() + ref.moved.size(), fast.moved.data())))
      << where << ": the moved-pixel images differ";
}

TEST(BumpSearch, PrunedSearchEqualsTheExhaustiveReference) {
  const test::BumpScene scene = test::noisy_bump_scene();
  std::size_t examined = 0, accepted = 0;
  for (const double tau : {0.005, 0.010, 0.020}) {
    LabelConfig label;
    label.difference_threshold = tau;
    label.max_dist = 3.5;
    const Changes changes = detect_changes(scene.previous, scene.current, label);
    const BumpInputs in{scene.previous_labels, scene.previous, scene.current, changes, scene.camera};
    const BumpResult ref = find_bumped_objects_reference(in, label, label.bump);
    for (const int threads : {1, 2, 4}) {  // the floor is shared between threads: any order, one result
      const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
      const BumpResult fast = find_bumped_objects(in, label, label.bump);
      expect_same(fast, ref, "tau " + std::to_string(tau) + ", " + std::to_string(threads) + " threads");
    }
    examined += ref.objects.size();
    for (const BumpedObject& o : ref.objects) accepted += o.accepted;
  }
  // The comparison means something only if the search ran, both ways.
  EXPECT_GE(examined, 6u);
  EXPECT_GE(accepted, 2u);
  EXPECT_LT(accepted, examined);
}

// A sweep's points share one BumpMemo per frame: a point whose object has the
// same points (same τ, another d_max) takes the motion found by another. The
// result must be the search's own, bit for bit, and a point with another τ
// must search again (τ(z) decides the inliers).
TEST(BumpSearch, MemoGivesTheSearchsOwnResultAndOnlyForTheSameTau) {
  const test::BumpScene scene = test::noisy_bump_scene();
  BumpMemo memo;
  std::int64_t searched = 0;
  for (const double tau : {0.005, 0.010}) {
    LabelConfig label;
    label.difference_threshold = tau;
    label.max_dist = 3.5;
    const Changes changes = detect_changes(scene.previous, scene.current, label);
    const BumpInputs plain{scene.previous_labels, scene.previous, scene.current, changes, scene.camera};
    const BumpResult own = find_bumped_objects(plain, label, label.bump);
    for (const BumpedObject& o : own.objects) searched += o.source_points >= label.bump.min_disturbed_pixels;
    const BumpInputs with_memo{scene.previous_labels, scene.previous, scene.current, changes,
                               scene.camera,          nullptr,        &memo};
    const std::int64_t hits_before = memo.hits(), misses_before = memo.misses();
    expect_same(find_bumped_objects(with_memo, label, label.bump), own, "first, tau " + std::to_string(tau));
    EXPECT_EQ(memo.hits(), hits_before) << "another tau must not reuse a motion";
    EXPECT_GT(memo.misses(), misses_before);
    expect_same(find_bumped_objects(with_memo, label, label.bump), own, "again, tau " + std::to_string(tau));
    EXPECT_EQ(memo.hits() - hits_before, memo.misses() - misses_before) << "the second run searches nothing";
  }
  EXPECT_GE(searched, 4);  // the memo was used for real searches
  EXPECT_EQ(memo.hits(), memo.misses());
}

TEST(BumpSearch, EachObjectsPixelsAndDisturbedPixelsAreCounted) {
  // The counts that decide which earlier objects are examined (Bump.MinDisturbedPixels / Share): pixels per
  // label of S_{k-1} and, of those, the disturbed ones (kDisturbed, or the given mask: the real disturbance),
  // against plain counts. No depth in k-1: every examined object is reported with no points, its counts kept.
  std::mt19937 rng(37);
  const int w = 83, h = 29;
  LabelImage labels(w, h);
  Changes changes{ChangeMap(w, h, 0), {}};
  Mask released(w, h, 0);
  std::uniform_int_distribution<int> label(0, 6), run(1, 30), coin(0, 5);
  for (std::size_t i = 0; i < labels.size();) {
    const auto l = static_cast<std::uint16_t>(label(rng));
    for (int k = run(rng); k > 0 && i < labels.size(); --k) labels[i++] = l;
  }
  for (std::size_t i = 0; i < labels.size();) {  // disturbed in short runs, most pixels not
    const bool on = coin(rng) == 0;
    for (int k = run(rng) / 3 + 1; k > 0 && i < labels.size(); --k, ++i) {
      changes.map[i] =
          on ? static_cast<std::uint8_t>(kComparable | kDisturbed) : static_cast<std::uint8_t>(kComparable);
      released[i] = coin(rng) == 0;
    }
  }
  const DepthImage none(w, h, 0.0f);
  const CameraIntrinsics camera;
  LabelConfig label_config;
  BumpConfig config;
  config.min_disturbed_pixels = 1;
  config.min_disturbed_share = 0.0;
  for (const Mask* given : {static_cast<const Mask*>(nullptr), static_cast<const Mask*>(&released)}) {
    std::vector<std::int64_t> pixels(7, 0), disturbed(7, 0);
    for (std::size_t i = 0; i < labels.size(); ++i) {
      ++pixels[labels[i]];
      disturbed[labels[i]] += given ? released[i] != 0 : (changes.map[i] & kDisturbed) != 0;
    }
    const BumpInputs in{labels, none, none, changes, camera, given};
    const BumpResult r = find_bumped_objects(in, label_config, config);
    std::size_t examined = 0;
    for (std::uint16_t j = 2; j < 7; ++j) {
      if (disturbed[j] == 0) continue;
      ASSERT_LT(examined, r.objects.size()) << "label " << j;
      const BumpedObject& o = r.objects[examined++];
      EXPECT_EQ(o.label, j);
      EXPECT_EQ(o.object_pixels, pixels[j]) << "label " << j << " mask given " << (given != nullptr);
      EXPECT_EQ(o.disturbed_pixels, disturbed[j]) << "label " << j << " mask given " << (given != nullptr);
      EXPECT_EQ(o.source_points, 0);
    }
    EXPECT_EQ(examined, r.objects.size());
    EXPECT_GE(examined, 4u);
  }
}

}  // namespace
}  // namespace gtbuild

// The bump search prunes: a grid motion's count stops once it can no longer
// reach the best score found so far, and the projection is rounded without
// std::lround. Its result must be the reference's (every motion scored in
// full, std::lround) bit for bit. The scenes are noisy frames of several
// objects at 0.8-3.3 m on a tilted support, some shifted or turned, one new
// object, judged at τ_GT = 5, 10 and 20 mm: at 5 mm the sensor noise beyond
// 2 m disturbs the far objects too (the case that made sweeps slow), so the
// search meets objects that moved, objects that did not and pure noise.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/bump_internal.hpp"
#include "gtbuild/bump.hpp"
#include "gtbuild/changes.hpp"

namespace gtbuild {
namespace {

constexpr int W = 320, H = 240;

CameraIntrinsics half_kinect() {
  CameraIntrinsics c;
  c.fx = c.fy = 262.5;
  c.cx = 159.5;
  c.cy = 119.5;
  return c;
}

/// Nguyen et al. 2012: σ_z of a structured-light sensor [m].
double sigma_z(double z) { return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4); }

struct Box {
  double cu, cv;     ///< centre [px]
  double half;       ///< half side [px]
  double angle_deg;  ///< in-image rotation
  float depth;       ///< [m]
};

/// The support: a plane seen from above, nearer at the bottom rows (1.0 to 3.6 m).
float support_depth(int v) { return static_cast<float>(3.6 - 2.6 * v / (H - 1.0)); }

/// Depth of the scene with `boxes` (label 2 + index where inside), noise from `rng`.
DepthImage render(const std::vector<Box>& boxes, std::mt19937& rng, LabelImage* labels = nullptr) {
  DepthImage d(W, H, 0.0f);
  if (labels) *labels = LabelImage(W, H, kLabelBackground);
  std::normal_distribution<double> unit(0.0, 1.0);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      float z = support_depth(v);
      for (std::size_t k = 0; k < boxes.size(); ++k) {
        const Box& b = boxes[k];
        const double a = b.angle_deg * 3.14159265358979 / 180.0, du = u - b.cu, dv = v - b.cv;
        const double x = std::cos(a) * du + std::sin(a) * dv, y = -std::sin(a) * du + std::cos(a) * dv;
        if (std::abs(x) < b.half && std::abs(y) < b.half && b.depth < z) {
          z = b.depth;
          if (labels) (*labels)(u, v) = static_cast<std::uint16_t>(2 + k);
        }
      }
      d(u, v) = static_cast<float>(z + sigma_z(z) * unit(rng));
    }
  return d;
}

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
  const CameraIntrinsics cam = half_kinect();
  // Before: five objects, near (bottom rows) to far (top rows).
  const std::vector<Box> before = {{60, 200, 14, 0, 1.05f},
                                   {160, 190, 12, 0, 1.20f},
                                   {250, 150, 10, 0, 1.70f},
                                   {90, 80, 9, 0, 2.45f},
                                   {200, 40, 8, 0, 3.05f}};
  // After: the first shifted by 4 px, the third turned by 9°, the far ones in
  // place (noise only), and a new object beside the second.
  std::vector<Box> after = before;
  after[0].cu += 4;
  after[2].angle_deg = 9;
  after.push_back({200, 200, 12, 0, 1.10f});
  std::mt19937 rng(20261213);
  LabelImage previous_labels;
  const DepthImage previous = render(before, rng, &previous_labels);
  const DepthImage current = render(after, rng);

  std::size_t examined = 0, accepted = 0;
  for (const double tau : {0.005, 0.010, 0.020}) {
    LabelConfig label;
    label.difference_threshold = tau;
    label.max_dist = 3.5;
    const Changes changes = detect_changes(previous, current, label);
    const BumpInputs in{previous_labels, previous, current, changes, cam};
    const BumpResult fast = find_bumped_objects(in, label, label.bump);
    const BumpResult ref = find_bumped_objects_reference(in, label, label.bump);
    expect_same(fast, ref, "tau " + std::to_string(tau));
    examined += ref.objects.size();
    for (const BumpedObject& o : ref.objects) accepted += o.accepted;
  }
  // The comparison means something only if the search ran, both ways.
  EXPECT_GE(examined, 6u);
  EXPECT_GE(accepted, 2u);
  EXPECT_LT(accepted, examined);
}

}  // namespace
}  // namespace gtbuild

// The Kinect v1-class sensor model: noise statistics against the published model,
// disparity quantization, dropouts, and the burst mean against a plain average.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "gtbuild/synth/synth.hpp"

namespace gtbuild::synth {
namespace {

constexpr int kW = 320, kH = 240;

SceneSpec wall_scene(double z) {
  SceneSpec s;
  s.camera.width = kW;
  s.camera.height = kH;
  s.camera.intrinsics.fx = s.camera.intrinsics.fy = 580.0;
  s.camera.intrinsics.cx = 159.5;
  s.camera.intrinsics.cy = 119.5;
  Primitive wall;
  wall.shape = Shape::kPlane;
  wall.pose.translation = Eigen::Vector3d(0, 0, z);
  wall.size = Eigen::Vector3d::Zero();
  s.background.push_back(wall);
  return s;
}

/// Nguyen, Izadi & Lovell (2012), axial noise of the Kinect v1 [m], written out independently.
double nguyen_sigma(double z, double theta) {
  return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4) +
         0.0001 / std::sqrt(z) * theta * theta / ((M_PI / 2 - theta) * (M_PI / 2 - theta));
}

TEST(SynthSensor, AxialSigmaIsTheNguyenModel) {
  const SensorModel m;
  for (double z : {0.6, 1.0, 2.0, 3.5})
    for (double th : {0.0, 0.3, 0.9}) EXPECT_NEAR(axial_sigma(m, z, th), nguyen_sigma(z, th), 1e-12);
}

// The gaussian profile, measured over many pixels of a fronto-parallel wall, with quantization and dropouts off:
// the error of a single frame has standard deviation sigma_z, whatever the split of the
// variance into static, smooth and white parts. Pixels 40 px apart and separate
// sequences (the static part is fixed per sequence) give independent samples.
void check_sigma(double z) {
  SensorModel m = sensor_model(NoiseProfile::kGaussian);
  m.disparity_subpixel = 0;
  m.random_dropout = 0.0;
  const SceneSpec s = wall_scene(z);
  const RenderedFrame f = render_frame(s, 1);
  double sum2 = 0.0, sum = 0.0, expected2 = 0.0;
  std::int64_t n = 0;
  for (std::uint32_t seq = 0; seq < 60; ++seq) {
    const Sensor sensor(f, s, m, NoiseKey{11, seq, 1});
    for (int b = 0; b < 4; ++b) {
      const DepthImage d = sensor.frame(b);
      for (int v = 20; v < kH; v += 40)
        for (int u = 20; u < kW; u += 40) {
          ASSERT_GT(d(u, v), 0.0f);
          const double e = d(u, v) - f.depth(u, v);
          sum += e;
          sum2 += e * e;
          const double theta = std::acos(f.incidence(u, v));
          // The device reports whole millimetres: add the rounding's variance (1 mm)^2 / 12.
          expected2 += nguyen_sigma(z, theta) * nguyen_sigma(z, theta) + 1e-6 / 12.0;
          ++n;
        }
    }
  }
  const double measured = std::sqrt(sum2 / n), expected = std::sqrt(expected2 / n);
  // 60 x 48 independent static draws, each seen in 4 frames whose other half of the
  // variance is fresh: Var(mean of e^2 / sigma^2) = (2 a^4 + a^2 b^2 + b^4 / 2) / 2880 with
  // a^2 = b^2 = 0.5, i.e. 0.875 / 2880; the relative standard error of sigma is half its root, 0.87%.
  const double tolerance = 4.0 * 0.0087 * expected;
  EXPECT_NEAR(measured, expected, tolerance) << "z = " << z;
  EXPECT_NEAR(sum / n, 0.0, 4.0 * expected / std::sqrt(2880.0)) << "unbiased at z = " << z;
}

TEST(SynthSensor, NoiseMatchesSigmaZAtOneMetre) { check_sigma(1.0); }
TEST(SynthSensor, NoiseMatchesSigmaZAtTwoAndAHalfMetres) { check_sigma(2.5); }

TEST(SynthSensor, DepthLiesOnTheDisparityGrid) {
  SensorModel m;  // 1/8 px disparity steps, baseline 7.5 cm
  const SceneSpec s = wall_scene(3.0);
  const RenderedFrame f = render_frame(s, 1);
  const Sensor sensor(f, s, m, NoiseKey{3, 0, 1});
  const DepthImage d = sensor.frame(0);
  const double bfs = 0.075 * 580.0 * 8.0;  // depth x disparity steps
  std::set<int> levels;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (d[i] == 0.0f) continue;
    const double steps = std::round(bfs / d[i]);
    ASSERT_NEAR(d[i], std::round(bfs / steps * 1000.0) / 1000.0, 1e-6) << i;
    levels.insert(static_cast<int>(std::lround(d[i] * 1000)));
  }
  // Around 3 m one step is z^2 / (8 b f) = 2.6 cm: a handful of levels, not a continuum.
  EXPECT_GE(levels.size(), 3u);
  EXPECT_LE(levels.size(), 12u);
  EXPECT_NEAR(quantize_disparity(m, 580.0, 3.0), bfs / std::round(bfs / 3.0), 1e-12);
}

TEST(SynthSensor, RangeLimitsAndDarkMaterialsGiveNoDepth) {
  for (double z : {0.4, 4.8}) {  // outside 0.5 .. 4.5 m
    const SceneSpec s = wall_scene(z);
    const RenderedFrame f = render_frame(s, 1);
    const DepthImage d = Sensor(f, s, SensorModel{}, NoiseKey{1, 0, 1}).frame(0);
    for (std::size_t i = 0; i < d.size(); ++i) ASSERT_EQ(d[i], 0.0f) << "z = " << z;
  }
  SceneSpec s = wall_scene(2.0);
  Patch dark;
  dark.centre = Eigen::Vector3d(0, 0, 0);
  dark.half_size = Eigen::Vector3d(0.2, 0.2, 0.05);
  dark.round = false;
  dark.material.ir_dropout = 1.0;
  s.background[0].patches.push_back(dark);
  const RenderedFrame f = render_frame(s, 1);
  const Sensor sensor(f, s, SensorModel{}, NoiseKey{1, 0, 1});
  const Sensor::Burst b = sensor.burst(15, 8);
  // The patch covers |x| <= 0.2 m at 2 m: |u - cx| <= 58 px.
  for (int u = 110; u < 210; ++u) EXPECT_EQ(b.filtered(u, 120), 0.0f) << u;
  std::int64_t defined = 0;
  for (int u = 0; u < 90; ++u) defined += b.filtered(u, 120) > 0.0f;
  EXPECT_GT(defined, 85);  // outside the patch only rare dropouts remain after averaging
}

TEST(SynthSensor, RandomDropoutsHaveTheConfiguredRate) {
  SensorModel m;
  m.random_dropout = 0.05;
  const SceneSpec s = wall_scene(2.0);
  const RenderedFrame f = render_frame(s, 1);
  const Sensor sensor(f, s, m, NoiseKey{5, 0, 1});
  std::int64_t undefined = 0, total = 0;
  for (int b = 0; b < 5; ++b) {
    const DepthImage d = sensor.frame(b);
    for (std::size_t i = 0; i < d.size(); ++i) undefined += d[i] == 0.0f;
    total += static_cast<std::int64_t>(d.size());
  }
  const double rate = static_cast<double>(undefined) / total;
  EXPECT_NEAR(rate, 0.05, 4 * std::sqrt(0.05 * 0.95 / total));
}

TEST(SynthSensor, BurstEqualsThePlainAverageOfItsFrames) {
  SynthConfig config;
  config.width = kW;
  config.height = kH;
  config.sequences = 3;
  for (const SequencePlan& plan : plan_corpus(config)) {
    const SceneSpec scene = make_scene(config, plan);
    const RenderedFrame f = render_frame(scene, scene.frames());
    const Sensor sensor(f, scene, config.sensor, NoiseKey{9, static_cast<std::uint32_t>(plan.index), 2});
    const Sensor::Burst b = sensor.burst(15, 8);
    // Reference: the mean of the defined samples of 15 separately drawn frames, by hand.
    std::vector<DepthImage> frames;
    for (int i = 0; i < 15; ++i) frames.push_back(sensor.frame(i));
    EXPECT_TRUE(frames[0] == b.single) << plan.id;
    std::int64_t mismatches = 0, dropped = 0;
    for (std::size_t p = 0; p < f.depth.size(); ++p) {
      double sum = 0;
      int n = 0;
      for (const DepthImage& d : frames)
        if (d[p] > 0.0f) sum += std::round(d[p] * 1000.0), ++n;
      const float expect = n >= 8 ? static_cast<float>(std::round(sum / n) / 1000.0) : 0.0f;
      mismatches += std::fabs(expect - b.filtered[p]) > 1e-7f;
      dropped += n > 0 && n < 8;
    }
    EXPECT_EQ(mismatches, 0) << plan.id;
    EXPECT_GT(dropped, 0) << plan.id << ": some pixels have fewer than 8 samples";
    BurstAverager avg(kW, kH);
    for (const DepthImage& d : frames) avg.add(d);
    EXPECT_TRUE(avg.mean(8) == b.filtered) << plan.id;
  }
}

TEST(SynthSensor, FramesDifferButAreReproducible) {
  const SceneSpec s = wall_scene(1.5);
  const RenderedFrame f = render_frame(s, 1);
  const Sensor a(f, s, SensorModel{}, NoiseKey{1, 0, 1}), b(f, s, SensorModel{}, NoiseKey{1, 0, 1});
  EXPECT_TRUE(a.frame(3) == b.frame(3));
  EXPECT_FALSE(a.frame(3) == a.frame(4));
  const Sensor c(f, s, SensorModel{}, NoiseKey{2, 0, 1});
  EXPECT_FALSE(a.frame(3) == c.frame(3));
}

}  // namespace
}  // namespace gtbuild::synth

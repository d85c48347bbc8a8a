// The synthetic sensor's default noise profile (kinect) against real Kinect v1
// noise: frame-difference statistics of static synthetic pairs (table scenes
// of `gtbuild synth`, synth::static_pair) per depth band against those of
// tests/data/kinect-static-pairs, within stated tolerances; and the share of
// undefined pixels near depth edges. docs/noise.md has both tables
// (tools/noise_stats prints them).
#include <gtest/gtest.h>

#include <filesystem>
#include <vector>

#include "gtbuild/core/noise.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"
#include "gtbuild/synth/synth.hpp"

namespace gtbuild {
namespace {
namespace fs = std::filesystem;

const std::vector<double> kBands{0.6, 0.8, 1.0, 1.2, 1.5};
constexpr double kStep = 2.85e-3;  // Kinect v1 disparity step [1/m]

struct Measured {
  std::vector<NoiseBand> bands;
  double edge_undefined = 0.0;  // share of the pixels near depth edges that are undefined
};

void add_edges(const DepthImage& d, std::int64_t& near, std::int64_t& undefined) {
  const auto [n, u] = edge_dropouts(d, 2, 0.05);
  near += n, undefined += u;
}

Measured real() {
  const fs::path root = fs::path(GTBUILD_SOURCE_DIR) / "tests/data/kinect-static-pairs";
  NoiseStatistics s(kBands, kStep);
  std::int64_t near = 0, undefined = 0;
  for (const char* name :
       {"learn17-learn18", "learn2-learn3", "learn27-learn28", "learn33-learn34", "test36-test37", "test51-test52"}) {
    const fs::path d = root / name;
    const DepthImage a = decode_depth_png(read_file(d / "depth/0000.png"), 0.001, "0000.png");
    const DepthImage b = decode_depth_png(read_file(d / "depth/0001.png"), 0.001, "0001.png");
    const LabelImage marks = decode_label_png(read_file(d / "background.png"), "background.png");
    Mask m(marks.width(), marks.height(), 0);
    for (std::size_t i = 0; i < m.size(); ++i) m[i] = marks[i] == 255;
    s.add(a, b, m);
    add_edges(a, near, undefined);
    add_edges(b, near, undefined);
  }
  return {s.bands(), static_cast<double>(undefined) / static_cast<double>(near)};
}

Measured synthetic(synth::NoiseProfile profile, bool filtered) {
  synth::SynthConfig c;
  c.seed = 1;
  c.sequences = 6;
  c.objects_min = c.objects_max = 3;
  c.sensor = synth::sensor_model(profile);
  NoiseStatistics s(kBands, kStep);
  std::int64_t near = 0, undefined = 0;
  for (synth::SequencePlan plan : synth::plan_corpus(c)) {
    plan.type = synth::SceneType::kTable;  // the real pairs are tabletop scenes
    const synth::StaticPair p = synth::static_pair(c, plan, filtered);
    s.add(p.first, p.second, p.background);
    add_edges(p.first, near, undefined);
    add_edges(p.second, near, undefined);
  }
  return {s.bands(), static_cast<double>(undefined) / static_cast<double>(near)};
}

// Each measurement once for the three tests (640x480 scenes: the bands need
// 20,000 pixels each); test code, so the caches are function-local statics.
const Measured& real_pairs() {
  static const Measured m = real();
  return m;
}
const Measured& kinect_single() {
  static const Measured m = synthetic(synth::NoiseProfile::kKinect, false);
  return m;
}

TEST(SynthNoise, KinectProfileMatchesRealFrameDifferences) {
  const Measured &r = real_pairs(), &s = kinect_single();
  ASSERT_EQ(r.bands.size(), s.bands.size());
  for (std::size_t i = 0; i < r.bands.size(); ++i) {
    const NoiseBand &a = r.bands[i], &b = s.bands[i];
    SCOPED_TRACE(std::to_string(a.z_min) + "-" + std::to_string(a.z_max) + " m");
    ASSERT_GT(b.pixels, 20000);
    // The tolerances (docs/noise.md): σ within 25%, p99 within 2 mm, p99.9
    // within 6 mm, exact repeats within 5 points, the share beyond 1.5 steps
    // within a factor 2 and beyond 3 steps within a factor 4 of the real ones.
    EXPECT_NEAR(b.sigma, a.sigma, 0.25 * a.sigma);
    EXPECT_NEAR(b.p99, a.p99, 0.0020001);
    EXPECT_NEAR(b.p999, a.p999, 0.0060001);
    EXPECT_NEAR(b.exact_share, a.exact_share, 0.05);
    EXPECT_GE(b.beyond_1_5_steps, 0.5 * a.beyond_1_5_steps);
    EXPECT_LE(b.beyond_1_5_steps, 2.0 * a.beyond_1_5_steps);
    EXPECT_GE(b.beyond_3_steps, 0.25 * a.beyond_3_steps);
    EXPECT_LE(b.beyond_3_steps, 4.0 * a.beyond_3_steps);
    // Tails far heavier than a Gaussian of the same σ (p99.9 of |d| ≈ 3.3 σ).
    EXPECT_GT(b.p999, 4.0 * b.sigma);
  }
  // Undefined pixels near depth edges: within a factor 2 of the real frames' share.
  EXPECT_GE(s.edge_undefined, 0.5 * r.edge_undefined);
  EXPECT_LE(s.edge_undefined, 2.0 * r.edge_undefined);
}

TEST(SynthNoise, GaussianProfileIsNotKinectLike) {
  // The profile before issue 18: Gaussian in depth, so far fewer exact repeats
  // at 1.2-1.5 m and light tails; the comparison above would fail on it.
  const Measured &r = real_pairs(), g = synthetic(synth::NoiseProfile::kGaussian, false);
  for (std::size_t i = 0; i < r.bands.size(); ++i)
    EXPECT_LT(g.bands[i].exact_share, r.bands[i].exact_share - 0.1) << i;  // 38-55% against 70-73%
  EXPECT_LT(g.bands.back().p999, 4.0 * g.bands.back().sigma);
}

TEST(SynthNoise, BurstMeansAreQuieterThanSingleFrames) {
  // What a build of a synthetic corpus sees (filtered/ and raw/ are burst
  // means of 15 frames): a fraction of the single frame's noise. Slow (15
  // frames per burst, 12 bursts of 640x480: about 3 s in a release build),
  // labelled slow in tests/CMakeLists.txt.
  const Measured& single = kinect_single();
  const Measured burst = synthetic(synth::NoiseProfile::kKinect, true);
  for (std::size_t i = 0; i < single.bands.size(); ++i) {
    EXPECT_LT(burst.bands[i].sigma, 0.5 * single.bands[i].sigma) << i;
    EXPECT_LT(burst.bands[i].beyond_3_steps, 0.1 * single.bands[i].beyond_3_steps + 1e-4) << i;
  }
}

}  // namespace
}  // namespace gtbuild

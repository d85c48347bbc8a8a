// The sensor noise model (noise.hpp): σ(z), τ(z) and significance, the
// frame-difference statistics, and the calibration on real Kinect v1 frames
// (tests/data/kinect-static-pairs, a copy of shared/data/kinect-static-pairs):
// the statistics reproduce the table of its README, and the default σ(z)
// follows the measured σ per depth band.
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "gtbuild/config/config_io.hpp"
#include "gtbuild/core/changes.hpp"
#include "gtbuild/core/noise.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {
namespace fs = std::filesystem;

TEST(Noise, SigmaTauAndSignificance) {
  NoiseConfig n;
  n.disparity_step = 0.003;
  n.sigma_floor = 0.0005;
  n.sigma_steps = 0.5;
  n.significant_sigmas = 4.0;
  const NoiseModel m(n, 0.010, 0.001);
  EXPECT_NEAR(m.step(2.0), 0.012, 1e-15);
  EXPECT_NEAR(m.sigma(2.0), 0.0005 + 0.5 * 0.012, 1e-15);      // 6.5 mm
  EXPECT_NEAR(m.tau(2.0), 0.010 + 0.004, 1e-15);               // τ_GT + c·z²
  EXPECT_NEAR(m.tau(1.0, 2.0), m.tau(2.0), 1e-15);             // at the farther depth
  EXPECT_NEAR(m.significant(1.0), m.tau(1.0), 1e-15);          // 4σ(1 m) = 8 mm < τ(1 m) = 11 mm
  EXPECT_NEAR(m.significant(2.0), 4.0 * m.sigma(2.0), 1e-15);  // 26 mm > τ(2 m) = 14 mm
  EXPECT_NEAR(m.significant(2.0, 1.0), m.significant(2.0), 1e-15);
  // The configuration's model: GT.DifferenceThreshold and GT.DepthQuadraticThreshold give τ.
  LabelConfig c;
  c.difference_threshold = 0.005;
  c.depth_quadratic = 0.002;
  EXPECT_NEAR(noise_model(c).tau(3.0), 0.005 + 0.018, 1e-15);
  EXPECT_NEAR(noise_model(c).sigma(1.0), c.noise.sigma_floor + c.noise.sigma_steps * c.noise.disparity_step, 1e-15);
}

TEST(Noise, ValidationNamesTheItem) {
  auto message = [](NoiseConfig n) {
    try {
      validate(n);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  NoiseConfig n;
  n.sigma_steps = -1.0;
  EXPECT_NE(message(n).find("Noise.SigmaSteps"), std::string::npos);
  n = NoiseConfig{};
  n.significant_sigmas = 1000.0;
  EXPECT_NE(message(n).find("Noise.SignificantSigmas"), std::string::npos);
  n = NoiseConfig{};
  n.sigma_floor = 0.0;
  n.sigma_steps = 0.0;
  EXPECT_NE(message(n).find("σ(z) > 0"), std::string::npos);
  EXPECT_EQ(message(NoiseConfig{}), "");
  // At the configuration boundary too.
  Config config;
  EXPECT_THROW(set_config_item(config, "Noise.SigmaSteps", "-0.5"), ConfigError);
  set_config_item(config, "Noise.SigmaFloor", "0");
  set_config_item(config, "Noise.SigmaSteps", "0");
  EXPECT_THROW(validate_config(config), ConfigError);
}

TEST(NoiseStatistics, ExactFiguresOfAHandMadePair) {
  // 1000 pixels at 1.0 m in band [0.9, 1.1): d = 0 on 700, +2.85 mm (one step at
  // 1 m) on 200, -5.7 mm on 90, +11.4 mm (4 steps) on 10. Band [1.1, 1.3): empty.
  const int w = 100, h = 10;
  DepthImage a(w, h, 1.0f), b(w, h, 1.0f);
  Mask where(w, h, 1);
  for (int i = 700; i < 900; ++i) b[static_cast<std::size_t>(i)] = 1.00285f;
  for (int i = 900; i < 990; ++i) b[static_cast<std::size_t>(i)] = 0.9943f;
  for (int i = 990; i < 1000; ++i) b[static_cast<std::size_t>(i)] = 1.0114f;
  NoiseStatistics s({0.9, 1.1, 1.3}, 0.00285);
  s.add(a, b, where);
  const std::vector<NoiseBand> bands = s.bands();
  ASSERT_EQ(bands.size(), 2u);
  const NoiseBand& n = bands[0];
  EXPECT_EQ(n.pixels, 1000);
  EXPECT_EQ(bands[1].pixels, 0);
  EXPECT_DOUBLE_EQ(n.exact_share, 0.7);
  EXPECT_DOUBLE_EQ(n.beyond_1_5_steps, 0.1);  // |d| > 4.275 mm: the 90 and the 10
  EXPECT_DOUBLE_EQ(n.beyond_3_steps, 0.01);   // |d| > 8.55 mm: the 10
  EXPECT_NEAR(n.p99, 0.0057, 1e-6);           // rank 990 of the sorted |d|
  EXPECT_NEAR(n.p999, 0.0114, 1e-6);
  const double mean = (200 * 0.00285 - 90 * 0.0057 + 10 * 0.0114) / 1000.0;
  const double mean2 = (200 * 0.00285 * 0.00285 + 90 * 0.0057 * 0.0057 + 10 * 0.0114 * 0.0114) / 1000.0;
  EXPECT_NEAR(n.mean, mean, 1e-7);
  EXPECT_NEAR(n.sigma, std::sqrt(mean2 - mean * mean), 1e-7);
  // Pixels outside `where` or undefined in either frame do not count.
  Mask none(w, h, 0);
  NoiseStatistics t({0.9, 1.1}, 0.00285);
  t.add(a, b, none);
  EXPECT_EQ(t.bands()[0].pixels, 0);
}

TEST(NoiseStatistics, FitRecoversALinearModelInSteps) {
  // Two bands whose σ is exactly 0.2 mm + 0.5 q(z): the fit gives them back.
  const double c_q = 0.00285;
  NoiseStatistics s({0.9, 1.1, 1.9, 2.1}, c_q);
  for (const double z : {1.0, 2.0}) {
    const double sigma = 0.0002 + 0.5 * c_q * z * z;
    DepthImage a(2, 1, static_cast<float>(z)), b(2, 1, 0.0f);
    b[0] = static_cast<float>(z + sigma);
    b[1] = static_cast<float>(z - sigma);  // mean 0, σ = sigma
    s.add(a, b, Mask(2, 1, 1));
  }
  const auto [s0, steps] = s.fit_sigma();
  EXPECT_NEAR(s0, 0.0002, 2e-6);
  EXPECT_NEAR(steps, 0.5, 2e-3);
}

/// background.png: 8-bit, 255 = marked.
Mask read_marks(const fs::path& file) {
  const LabelImage m = decode_label_png(read_file(file), file.string());
  Mask out(m.width(), m.height(), 0);
  for (std::size_t i = 0; i < m.size(); ++i) out[i] = m[i] == 255;
  return out;
}

struct RealPair {
  DepthImage first, second;
  Mask background;
};

std::vector<RealPair> real_pairs() {
  const fs::path root = fs::path(GTBUILD_SOURCE_DIR) / "tests/data/kinect-static-pairs";
  std::vector<RealPair> out;
  for (const char* name :
       {"learn17-learn18", "learn2-learn3", "learn27-learn28", "learn33-learn34", "test36-test37", "test51-test52"}) {
    const fs::path d = root / name;
    RealPair p;
    p.first = decode_depth_png(read_file(d / "depth/0000.png"), 0.001, (d / "depth/0000.png").string());
    p.second = decode_depth_png(read_file(d / "depth/0001.png"), 0.001, (d / "depth/0001.png").string());
    p.background = read_marks(d / "background.png");
    out.push_back(std::move(p));
  }
  return out;
}

TEST(NoiseCalibration, StatisticsReproduceTheRealPairsTable) {
  NoiseStatistics s({0.6, 0.8, 1.0, 1.2, 1.5}, 2.85e-3);
  for (const RealPair& p : real_pairs()) s.add(p.first, p.second, p.background);
  const std::vector<NoiseBand> b = s.bands();
  ASSERT_EQ(b.size(), 4u);
  // shared/data/kinect-static-pairs/README.md, row by row.
  const std::int64_t pixels[] = {425792, 172343, 127623, 102744};
  const double sigma_mm[] = {0.90, 1.49, 2.17, 3.05}, p99[] = {3, 5, 8, 9}, p999[] = {5, 10, 14, 14};
  const double exact[] = {71.8, 72.7, 73.2, 69.8}, b15[] = {1.68, 2.54, 2.09, 1.49}, b3[] = {0.18, 0.43, 0.33, 0.07};
  for (std::size_t i = 0; i < 4; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(b[i].pixels, pixels[i]);
    EXPECT_NEAR(b[i].sigma * 1e3, sigma_mm[i], 0.005);
    EXPECT_NEAR(b[i].p99 * 1e3, p99[i], 1e-3);
    EXPECT_NEAR(b[i].p999 * 1e3, p999[i], 1e-3);
    EXPECT_NEAR(b[i].exact_share * 100.0, exact[i], 0.05);
    EXPECT_NEAR(b[i].beyond_1_5_steps * 100.0, b15[i], 0.005);
    EXPECT_NEAR(b[i].beyond_3_steps * 100.0, b3[i], 0.005);
  }
  // The default noise model is this fit (docs/noise.md): σ(z) = σ_0 + s·q(z).
  const auto [s0, steps] = s.fit_sigma();
  const NoiseConfig def;
  EXPECT_NEAR(s0, def.sigma_floor, 0.0001);
  EXPECT_NEAR(steps, def.sigma_steps, 0.01);
  const NoiseModel model;
  for (const NoiseBand& n : b)
    EXPECT_NEAR(model.sigma(0.5 * (n.z_min + n.z_max)), n.sigma, 0.12 * n.sigma) << n.z_min << " m";
}

}  // namespace
}  // namespace gtbuild

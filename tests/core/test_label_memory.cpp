// The label memory of SPEC §3 (GT.LabelMemory) and the core's SequenceLabeler:
// hand-made frames whose labels follow from the rules, each against the
// report's rule (GT.LabelMemory false), and emit_labels against a plain
// reference implementation (flood fill, per-pixel loops).
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "gtbuild/core/changes.hpp"
#include "gtbuild/core/clustering.hpp"
#include "gtbuild/core/labeler.hpp"
#include "gtbuild/core/sequence_labeler.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

using test::count;
using test::paint;

constexpr int W = 64, H = 48;
const CameraIntrinsics kCam = CameraIntrinsics::kinect_v1();

/// The defaults with per-pixel clusters, every motion ignored.
LabelConfig memory_rules() {
  LabelConfig c;
  c.bump.recover = false;
  return c;
}
LabelConfig report_rules() {
  LabelConfig c = memory_rules();
  c.label_memory = false;
  return c;
}

ClusterMap pixel_clusters(const DepthImage& d, double dmax) {
  ClusterConfig c;
  c.method = ClusterMethod::pixel;
  return cluster_frame(*make_clusterer(c), d, RgbImage(), kCam, c, dmax);
}

/// S_k of every frame, labelled by the core's SequenceLabeler.
std::vector<LabelImage> label(const std::vector<DepthImage>& frames, const LabelConfig& cfg,
                              std::vector<FrameCounters>* counters = nullptr) {
  MotionConfig motion;
  motion.action = MotionAction::ignore;
  SequenceLabeler seq(cfg, motion);
  std::vector<LabelImage> out;
  for (const DepthImage& d : frames) {
    const ClusterMap clusters = pixel_clusters(d, cfg.max_dist);
    SequenceStep s = seq.push({d, &clusters, kCam});
    EXPECT_FALSE(s.refused);
    out.push_back(std::move(s.labels));
    if (counters) counters->push_back(s.counters);
  }
  return out;
}

/// A table at 1.5 m and, from frame 2 on, a 20x12 px box 20 cm nearer (240 px, 15 cm² at 1.3 m).
std::vector<DepthImage> box_sequence(int frames) {
  std::vector<DepthImage> f(static_cast<std::size_t>(frames), DepthImage(W, H, 1.5f));
  for (int k = 1; k < frames; ++k) paint(f[static_cast<std::size_t>(k)], 20, 18, 40, 30, 1.3f);
  return f;
}

TEST(LabelMemory, ALoneNoisyPixelKeepsItsOwner) {
  std::vector<DepthImage> f = box_sequence(4);
  f[2](25, 20) = 1.35f;  // a pixel of the box 50 mm farther (disturbed by noise)
  f[2](5, 5) = 1.55f;    // a background pixel 50 mm farther
  const std::vector<LabelImage> s = label(f, memory_rules());
  EXPECT_EQ(s[1](25, 20), 2);
  EXPECT_EQ(s[2](25, 20), 2);  // a lone pixel is no real disturbance
  EXPECT_EQ(s[2](5, 5), 1);
  EXPECT_EQ(s[3](25, 20), 2);
  EXPECT_EQ(count(s[3], 2), 240);
  // The report's rule: both are 0 for the rest of the sequence.
  const std::vector<LabelImage> r = label(f, report_rules());
  EXPECT_EQ(r[2](25, 20), 0);
  EXPECT_EQ(r[3](25, 20), 0);
  EXPECT_EQ(r[3](5, 5), 0);
  EXPECT_EQ(count(r[3], 2), 239);
}

TEST(LabelMemory, AnUndefinedPixelGetsItsOwnerBack) {
  std::vector<DepthImage> f = box_sequence(4);
  paint(f[2], 22, 20, 26, 24, 0.0f);  // 16 px of the box drop out in frame 3
  paint(f[2], 2, 2, 6, 6, 0.0f);      // and 16 px of the table
  const std::vector<LabelImage> s = label(f, memory_rules());
  EXPECT_EQ(s[2](23, 21), 0);  // not valid in frame 3: not labelled
  EXPECT_EQ(s[2](3, 3), 0);
  EXPECT_EQ(s[3](23, 21), 2);  // back with its owner
  EXPECT_EQ(s[3](3, 3), 1);
  EXPECT_EQ(count(s[3], 2), 240);
  LabelConfig report = report_rules();
  report.fill_dropouts = false;
  const std::vector<LabelImage> r = label(f, report);
  EXPECT_EQ(r[3](23, 21), 0);
  EXPECT_EQ(r[3](3, 3), 0);
}

TEST(LabelMemory, ARealDisturbanceReleasesItsPixels) {
  std::vector<DepthImage> f = box_sequence(4);
  f[2] = DepthImage(W, H, 1.5f);  // the box is taken away in frame 3
  f[3] = f[2];
  std::vector<FrameCounters> c;
  const std::vector<LabelImage> s = label(f, memory_rules(), &c);
  EXPECT_EQ(count(s[1], 2), 240);
  EXPECT_EQ(count(s[2], 2), 0);
  EXPECT_EQ(s[2](30, 24), 0);  // released: the report's "disturbed" 0
  EXPECT_EQ(s[3](30, 24), 0);  // and it stays released (only a newer object takes it)
  EXPECT_EQ(c[2].released_pixels, 240);
  // A small disturbed region (12 px, 1.2 cm² at 1.5 m) is noise, not a disturbance.
  std::vector<DepthImage> g = box_sequence(3);
  paint(g[2], 20, 18, 24, 21, 1.5f);
  const std::vector<LabelImage> t = label(g, memory_rules());
  EXPECT_EQ(t[2](21, 19), 2);
}

TEST(LabelMemory, ANewerObjectTakesThePixels) {
  std::vector<DepthImage> f = box_sequence(3);
  paint(f[2], 30, 18, 40, 30, 1.1f);  // object 3 in front of half of object 2
  const std::vector<LabelImage> s = label(f, memory_rules());
  EXPECT_EQ(count(s[2], 3), 120);
  EXPECT_EQ(count(s[2], 2), 120);
}

TEST(LabelMemory, OffSurfaceRegionsEmitZeroAndTheOwnerReturns) {
  // A 14x14 px region of the table (15 cm²) 60 mm nearer in frame 3, inside a
  // cluster that does not vote (it is 10% of the cluster): not the new object,
  // not the owner's surface either -> emitted 0; in frame 4 it is back -> 1
  // again (judged against the owner's surface, its return is no disturbance).
  std::vector<DepthImage> f(4, DepthImage(W, H, 1.5f));
  paint(f[1], 50, 2, 60, 12, 1.3f);  // object 2, elsewhere
  for (int k = 2; k < 4; ++k) paint(f[static_cast<std::size_t>(k)], 50, 2, 60, 12, 1.3f);
  paint(f[2], 4, 20, 18, 34, 1.44f);  // one cluster: rows 18..47 (1920 px, 196 change); per-pixel elsewhere
  LabelConfig cfg = memory_rules();
  MotionConfig motion;
  motion.action = MotionAction::ignore;
  SequenceLabeler seq(cfg, motion);
  std::vector<LabelImage> s;
  for (std::size_t k = 0; k < f.size(); ++k) {
    ClusterMap m = pixel_clusters(f[k], cfg.max_dist);
    for (int v = 18; v < H; ++v)
      for (int u = 0; u < W; ++u) m.ids(u, v) = 0;
    canonicalize(m, valid_mask(f[k], cfg.max_dist));
    s.push_back(seq.push({f[k], &m, kCam}).labels);
  }
  EXPECT_EQ(count(s[1], 2), 100);
  EXPECT_EQ(s[2](10, 26), 0);  // off its owner's surface: not emitted
  EXPECT_EQ(count(s[2], 3), 0);
  EXPECT_EQ(s[3](10, 26), 1);  // the table is back: its owner too
  EXPECT_EQ(seq.memory()(10, 26), 1);
}

TEST(LabelMemory, CameraMotionIsRefusedOrFlagged) {
  const std::vector<DepthImage> f{DepthImage(W, H, 1.5f), DepthImage(W, H, 1.56f)};  // all 60 mm farther
  for (const MotionAction a : {MotionAction::fail, MotionAction::warn}) {
    const std::string action = choice_name(a);
    MotionConfig motion;
    motion.action = a;
    SequenceLabeler seq(memory_rules(), motion);
    const ClusterMap c0 = pixel_clusters(f[0], 2.0), c1 = pixel_clusters(f[1], 2.0);
    EXPECT_FALSE(seq.push({f[0], &c0, kCam}).refused);
    const SequenceStep s = seq.push({f[1], &c1, kCam});
    EXPECT_EQ(s.refused, action == "fail") << action;
    EXPECT_EQ(s.warning.empty(), action == "fail") << action;
    EXPECT_NE(s.counters.motion.reason.find("camera or scene moved"), std::string::npos);
    EXPECT_EQ(seq.frames(), action == "fail" ? 1 : 2) << "a refused frame changes no state";
  }
}

TEST(LabelMemory, EditsActOnTheMemory) {
  // The hook sees M_k and M_{k-1}; a pixel it gives to the background is emitted as such.
  const std::vector<DepthImage> f = box_sequence(3);
  MotionConfig motion;
  motion.action = MotionAction::ignore;
  SequenceLabeler seq(memory_rules(), motion);
  std::vector<LabelImage> s;
  for (std::size_t k = 0; k < f.size(); ++k) {
    const ClusterMap m = pixel_clusters(f[k], 2.0);
    s.push_back(seq.push({f[k], &m, kCam},
                         [&](LabelImage& memory, const LabelImage* previous) {
                           if (k == 1) {
                             ASSERT_NE(previous, nullptr);
                             EXPECT_EQ((*previous)(30, 24), 1);
                             EXPECT_EQ(memory(30, 24), 2);
                             memory(30, 24) = 1;
                           }
                         })
                    .labels);
  }
  EXPECT_EQ(s[1](30, 24), 1);
  EXPECT_EQ(s[2](30, 24), 1);  // the edit carries into later frames
  EXPECT_EQ(count(s[2], 2), 239);
}

// ------------------------------------------------------------------ reference

/// emit_labels written out plainly: per-pixel tests and components by flood fill.
LabelImage reference_emission(const LabelImage& memory, const DepthImage& depth, const DepthImage& surface,
                              const LabelConfig& cfg) {
  const NoiseModel noise = noise_model(cfg);
  LabelImage out(depth.width(), depth.height(), 0);
  Mask off(depth.width(), depth.height(), 0);
  for (int v = 0; v < depth.height(); ++v)
    for (int u = 0; u < depth.width(); ++u) {
      const float z = depth(u, v), r = surface(u, v);
      if (!(z > 0.0f) || z > cfg.max_dist || memory(u, v) == 0) continue;
      out(u, v) = memory(u, v);
      if (r > 0.0f &&
          std::abs(static_cast<double>(z) - r) >
              std::max(noise.tau(std::max(z, r)), cfg.noise.significant_sigmas * noise.sigma(std::max(z, r))))
        off(u, v) = 1;
    }
  Mask seen(depth.width(), depth.height(), 0);
  for (int v = 0; v < depth.height(); ++v)
    for (int u = 0; u < depth.width(); ++u) {
      if (!off(u, v) || seen(u, v)) continue;
      std::vector<std::pair<int, int>> comp{{u, v}}, stack{{u, v}};
      seen(u, v) = 1;
      while (!stack.empty()) {
        const auto [a, b] = stack.back();
        stack.pop_back();
        for (int dv = -1; dv <= 1; ++dv)
          for (int du = -1; du <= 1; ++du) {
            const int x = a + du, y = b + dv;
            if (cfg.connectivity == 4 && du != 0 && dv != 0) continue;
            if (!off.contains(x, y) || !off(x, y) || seen(x, y)) continue;
            seen(x, y) = 1;
            comp.push_back({x, y});
            stack.push_back({x, y});
          }
      }
      double area = 0.0;
      for (const auto& [x, y] : comp) area += depth(x, y) * depth(x, y) / (kCam.fx * kCam.fy);
      if (static_cast<std::int64_t>(comp.size()) >= cfg.min_component_size && area >= cfg.min_disturbed_area * 1e-4)
        for (const auto& [x, y] : comp) out(x, y) = 0;
    }
  return out;
}

TEST(LabelMemory, EmissionEqualsThePlainReference) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> noise(-0.012f, 0.012f);
  LabelConfig cfg = memory_rules();
  for (int trial = 0; trial < 5; ++trial) {
    LabelImage memory(W, H, 1);
    DepthImage surface(W, H, 1.2f), depth(W, H, 1.2f);
    paint(depth, 10, 10, 34, 28, 1.1f);  // a region off its surface (432 px, 19 cm²)
    paint(depth, 40, 30, 43, 33, 1.1f);  // a small one (9 px)
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        depth(u, v) += noise(rng);  // lone pixels beyond the noise threshold here and there
        if ((u * 7 + v * 3 + trial) % 23 == 0) memory(u, v) = 0;
        if ((u + v * 5 + trial) % 31 == 0) surface(u, v) = 0.0f;
        if ((u * 3 + v + trial) % 37 == 0) depth(u, v) = 0.0f;
      }
    if (trial == 4) cfg.connectivity = 4;
    const Emission e = emit_labels(memory, depth, surface, cfg, kCam);
    EXPECT_TRUE(e.labels == reference_emission(memory, depth, surface, cfg)) << trial;
    EXPECT_GT(e.off_surface_pixels, 350) << trial;
    EXPECT_LT(e.off_surface_pixels, 480) << trial;
  }
}

}  // namespace
}  // namespace gtbuild

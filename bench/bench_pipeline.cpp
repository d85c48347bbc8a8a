// Speed of one build of an 11-frame 640x480 sequence, per clustering method,
// and of the stages of one frame. Single core (tbb::global_control in main).
//
//   build/bench/bench_pipeline --benchmark_min_time=2
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <opencv2/core.hpp>
#include <random>

#include "gtbuild/config/config_io.hpp"
#include "gtbuild/core/changes.hpp"
#include "gtbuild/core/clustering.hpp"
#include "gtbuild/core/labeler.hpp"
#include "gtbuild/core/refine.hpp"
#include "gtbuild/io/image_io.hpp"
#include "gtbuild/pipeline/build.hpp"
#include "gtbuild/pipeline/process.hpp"
#include "pipeline/overlay.hpp"
#include "test_support.hpp"

namespace {
using namespace gtbuild;
namespace fs = std::filesystem;

constexpr int W = 640, H = 480;

/// A table (plane tilted away from the camera) below a wall, boxes placed one
/// by one, filtered-depth noise of ~1 mm, mm quantization, a few holes.
struct Scene {
  std::vector<DepthImage> depth;
  std::vector<RgbImage> rgb;
};

Scene make_scene(int frames) {
  Scene s;
  std::mt19937 rng(42);
  std::normal_distribution<float> noise(0.0f, 0.001f);
  DepthImage truth(W, H);
  RgbImage colour(W, H);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const bool wall = v < 160;
      truth(u, v) = wall ? 2.4f : 2.4f - 1.2f * static_cast<float>(v - 160) / 320.0f;
      colour(u, v) = wall ? Rgb{200, 200, 190} : Rgb{140, 100, 60};
    }
  std::uniform_int_distribution<int> pu(20, W - 120), pv(170, H - 90), size(30, 100);
  for (int k = 0; k < frames; ++k) {
    if (k > 0) {
      const int u0 = pu(rng), v0 = pv(rng), w = size(rng), h = size(rng) / 2 + 15;
      const Rgb c{static_cast<std::uint8_t>(rng() % 255), static_cast<std::uint8_t>(rng() % 255), 90};
      for (int v = v0; v < std::min(H, v0 + h); ++v)
        for (int u = u0; u < std::min(W, u0 + w); ++u) {
          truth(u, v) -= 0.08f;
          colour(u, v) = c;
        }
    }
    DepthImage d = truth;
    for (std::size_t i = 0; i < d.size(); ++i) {
      d[i] = std::round((d[i] + noise(rng)) * 1000.0f) / 1000.0f;
      if (rng() % 50 == 0) d[i] = 0.0f;
    }
    s.depth.push_back(std::move(d));
    s.rgb.push_back(colour);
  }
  return s;
}

struct Fixture {
  test::TempDir dir;
  SequenceSource seq;
  Scene scene = make_scene(11);
  Fixture() {
    test::write_sequence(dir / "data/seq", scene.depth);
    for (std::size_t i = 0; i < scene.rgb.size(); ++i) {
      char stem[32];
      std::snprintf(stem, sizeof stem, "%04zu", i);
      test::write_rgb(dir / "data/seq/rgb" / (std::string(stem) + ".png"), scene.rgb[i]);
    }
    seq = discover_dataset(dir / "data").sequences.at(0);
  }
};

Fixture& fixture() {
  static Fixture f;  // benchmark data, built once per process
  return f;
}

void BM_BuildSequence(benchmark::State& state, const std::string& method) {
  Fixture& f = fixture();
  Config config;
  set_config_item(config, "Cluster.Method", method);
  const fs::path out = f.dir / ("out-" + method);
  StageTimes t;
  for (auto _ : state) {
    const SequenceResult r = build_sequence(f.seq, config, out / "seq");
    if (!r.ok) state.SkipWithError(r.error.c_str());
    t += r.times;
  }
  const double n = static_cast<double>(state.iterations()) * 11.0;
  state.counters["ms_per_frame"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * 11.0, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["load_ms"] = 1000.0 * t.load / n;
  state.counters["cluster_ms"] = 1000.0 * t.cluster / n;
  state.counters["label_ms"] = 1000.0 * t.label / n;
  state.counters["write_ms"] = 1000.0 * t.write / n;
}
BENCHMARK_CAPTURE(BM_BuildSequence, pixel, std::string("pixel"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BuildSequence, multimodal, std::string("multimodal"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BuildSequence, vccs, std::string("vccs"))->Unit(benchmark::kMillisecond);

// Stages of one frame.
void BM_DecodeDepthPng(benchmark::State& state) {
  const Bytes png = read_file(fixture().seq.frames[5].depth);
  for (auto _ : state) benchmark::DoNotOptimize(decode_depth_png(png, 0.001, "x"));
}
BENCHMARK(BM_DecodeDepthPng)->Unit(benchmark::kMillisecond);

void BM_DecodeRgbPng(benchmark::State& state) {
  const Bytes png = read_file(*fixture().seq.frames[5].rgb);
  for (auto _ : state) benchmark::DoNotOptimize(decode_rgb(png, "x"));
}
BENCHMARK(BM_DecodeRgbPng)->Unit(benchmark::kMillisecond);

void BM_DetectChanges(benchmark::State& state) {
  const Scene& s = fixture().scene;
  for (auto _ : state) benchmark::DoNotOptimize(detect_changes(s.depth[4], s.depth[5], LabelConfig{}));
}
BENCHMARK(BM_DetectChanges)->Unit(benchmark::kMillisecond);

void BM_PixelClusters(benchmark::State& state) {
  const Scene& s = fixture().scene;
  const Mask valid = valid_mask(s.depth[5], 2.0);
  const CameraIntrinsics cam;
  const auto c = make_clusterer(ClusterConfig{});
  for (auto _ : state) benchmark::DoNotOptimize(c->cluster(FrameView{s.depth[5], s.rgb[5], cam, valid}));
}
BENCHMARK(BM_PixelClusters)->Unit(benchmark::kMillisecond);

void BM_LabelStepPixel(benchmark::State& state) {
  const Scene& s = fixture().scene;
  const Mask valid = valid_mask(s.depth[5], 2.0);
  const CameraIntrinsics cam;
  const ClusterMap m = make_clusterer(ClusterConfig{})->cluster(FrameView{s.depth[5], s.rgb[5], cam, valid});
  const LabelImage prev(W, H, 1);
  for (auto _ : state)
    benchmark::DoNotOptimize(label_step(prev, s.depth[4], s.depth[5], m, LabelConfig{}, MotionConfig{}, 6));
}
BENCHMARK(BM_LabelStepPixel)->Unit(benchmark::kMillisecond);

void BM_RefineByColour(benchmark::State& state) {  // Refine.*: the outline band of the box placed in frame 5
  const Scene& s = fixture().scene;
  const LabelConfig cfg;
  const Changes ch = detect_changes(s.depth[4], s.depth[5], cfg);
  Mask changed(W, H, 0);
  for (std::size_t i = 0; i < changed.size(); ++i) changed[i] = (ch.map[i] & kChanged) ? 1 : 0;
  for (auto _ : state) {
    Mask object = changed;
    benchmark::DoNotOptimize(refine_by_colour(object, ch, {&s.rgb[4], &s.rgb[5]}, cfg.refine));
  }
}
BENCHMARK(BM_RefineByColour)->Unit(benchmark::kMillisecond);

void BM_EncodeLabelPng(benchmark::State& state) {
  LabelImage l(W, H, 1);
  for (int v = 200; v < 300; ++v)
    for (int u = 100; u < 300; ++u) l(u, v) = 4;
  for (auto _ : state) benchmark::DoNotOptimize(encode_label_png(l, static_cast<int>(state.range(0))));
}
BENCHMARK(BM_EncodeLabelPng)->Arg(1)->Arg(3)->Arg(6)->Unit(benchmark::kMillisecond);

void BM_OverlayPng(benchmark::State& state) {
  const Scene& s = fixture().scene;
  LabelImage l(W, H, 1);
  for (int v = 200; v < 300; ++v)
    for (int u = 100; u < 300; ++u) l(u, v) = 4;
  for (auto _ : state)
    benchmark::DoNotOptimize(encode_rgb_png(make_overlay(l, s.rgb[5], s.depth[5]), static_cast<int>(state.range(0))));
}
BENCHMARK(BM_OverlayPng)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  tune_allocator_for_images();
  tbb::global_control one_core(tbb::global_control::max_allowed_parallelism, 1);
  cv::setNumThreads(0);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

// Connected components (connected_components, SPEC §3 step 4 and every
// component filter of a label step) against OpenCV's labellings, which
// gtbuild used before issue 23 (CCL_WU, sequential: main sets
// cv::setNumThreads(0)), on the masks a label step labels: the changed,
// disturbed and valid pixels of consecutive frames of a synthetic sequence
// (`gtbuild synth --seed 5 --sequences 1 --objects 8 --raw-share 0`, 640x480,
// the default LabelConfig's τ(z) and d_max). Sparse noise spread over the
// frame (changed, disturbed) is the common case; the valid mask is dense.
// Each labelling is checked against gtbuild's before timing (WU: the same
// ids; Spaghetti, OpenCV's default, numbers components in its own order: the
// same components). One core; the time is per mask.
//
//   build/bench/bench_components --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "gtbuild/core/changes.hpp"
#include "gtbuild/core/components.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/image_io.hpp"
#include "test_support.hpp"

namespace {
using namespace gtbuild;

enum Kind { kChangedMask = 0, kDisturbedMask = 1, kValidMask = 2 };

struct Masks {
  test::TempDir dir;
  std::vector<Mask> of[3];        ///< by Kind, one per frame pair
  std::vector<DepthImage> depth;  ///< the frames, for BM_DetectChanges
  double set_share[3] = {0, 0, 0};

  Masks() {
    const std::string bin = std::string("'") + GTBUILD_BINARY + "'";
    const std::string d = "'" + dir.path().string() + "'";
    const std::string cmd = bin + " --quiet synth --out " + d + "/data --reference " + d +
                            "/ref --seed 5 --sequences 1 --objects 8 --raw-share 0 > /dev/null";
    if (std::system(cmd.c_str()) != 0) {
      std::fprintf(stderr, "bench_components: failed: %s\n", cmd.c_str());
      std::exit(2);
    }
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::recursive_directory_iterator(dir.path() / "data"))
      if (e.is_regular_file() && e.path().extension() == ".png" && e.path().parent_path().filename() == "depth")
        files.push_back(e.path());
    std::sort(files.begin(), files.end());
    if (files.size() < 2) {
      std::fprintf(stderr, "bench_components: no depth frames made in %s\n", dir.path().c_str());
      std::exit(2);
    }
    const LabelConfig config;
    for (const auto& f : files) depth.push_back(decode_depth_png(read_file(f), 0.001, f.string()));
    for (std::size_t k = 1; k < depth.size(); ++k) {
      const Changes c = detect_changes(depth[k - 1], depth[k], config);
      const std::uint8_t flags[3] = {kChanged, kDisturbed, kValid};
      for (int kind = 0; kind < 3; ++kind) {
        Mask m(c.map.width(), c.map.height(), 0);
        std::size_t set = 0;
        for (std::size_t i = 0; i < m.size(); ++i) set += (m[i] = (c.map[i] & flags[kind]) ? 1 : 0);
        set_share[kind] += static_cast<double>(set) / static_cast<double>(m.size());
        of[kind].push_back(std::move(m));
      }
    }
    for (double& s : set_share) s /= static_cast<double>(depth.size() - 1);
  }
};

Masks& masks() {
  static Masks m;  // benchmark fixture: made once
  return m;
}

/// OpenCV's labelling of `m` as Components' ids (-1 outside, 0..n-1), for the check.
Image<std::int32_t> opencv_ids(const Mask& m, int algorithm) {
  const cv::Mat src(m.height(), m.width(), CV_8U, const_cast<std::uint8_t*>(m.data()));
  cv::Mat labels, stats, centroids;
  cv::connectedComponentsWithStats(src, labels, stats, centroids, 8, CV_32S, algorithm);
  Image<std::int32_t> ids(m.width(), m.height(), -1);
  for (int v = 0; v < m.height(); ++v)
    for (int u = 0; u < m.width(); ++u) ids(u, v) = labels.at<std::int32_t>(v, u) - 1;
  return ids;
}

/// The same components, whatever their numbering: a one-to-one map between the two ids.
bool same_partition(const Image<std::int32_t>& a, const Image<std::int32_t>& b) {
  std::map<std::int32_t, std::int32_t> ab, ba;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if ((a[i] < 0) != (b[i] < 0)) return false;
    if (a[i] < 0) continue;
    if (ab.emplace(a[i], b[i]).first->second != b[i] || ba.emplace(b[i], a[i]).first->second != a[i]) return false;
  }
  return true;
}

/// WU: the same ids (raster order of the first pixels); Spaghetti numbers
/// them in its own order (2x2 blocks), so only the components are compared.
void check(int algorithm) {
  for (const auto& kind : masks().of)
    for (const Mask& m : kind) {
      const Image<std::int32_t> ours = connected_components(m, 8).ids(), theirs = opencv_ids(m, algorithm);
      if (algorithm == cv::CCL_WU ? !(ours == theirs) : !same_partition(ours, theirs)) {
        std::fprintf(stderr, "bench_components: OpenCV's labelling %d differs from gtbuild's\n", algorithm);
        std::abort();
      }
    }
}

void counters(benchmark::State& state, int kind) {
  state.counters["set_share"] = masks().set_share[kind];
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

/// Steps 1-2 (detect_changes) on the same frame pairs, whose change maps the
/// masks above come from. Arg: 0 the default constant τ, 1 with
/// GT.DepthQuadraticThreshold (τ per pixel).
void BM_DetectChanges(benchmark::State& state) {
  const tbb::global_control one_core(tbb::global_control::max_allowed_parallelism, 1);
  const std::vector<DepthImage>& depth = masks().depth;
  LabelConfig config;
  if (state.range(0) == 1) config.depth_quadratic = 0.0055;
  std::size_t k = 1;
  for (auto _ : state) {
    const Changes c = detect_changes(depth[k - 1], depth[k], config);
    benchmark::DoNotOptimize(c.counts.changed);
    k = k + 1 < depth.size() ? k + 1 : 1;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

/// gtbuild's labelling of the masks of kind state.range(0): the runs and sizes
/// (what the label step uses), and with `ids` also the per-pixel id image
/// (Components::ids(), made on request since stop 37): what OpenCV's
/// labellings below produce.
void gtbuild_labelling(benchmark::State& state, bool ids) {
  const tbb::global_control one_core(tbb::global_control::max_allowed_parallelism, 1);
  const auto kind = static_cast<int>(state.range(0));
  const std::vector<Mask>& all = masks().of[kind];
  std::size_t i = 0;
  for (auto _ : state) {
    const Components cc = connected_components(all[i++ % all.size()], 8);
    benchmark::DoNotOptimize(cc.sizes.data());
    if (ids) benchmark::DoNotOptimize(cc.ids().data());
  }
  counters(state, kind);
}
void BM_Gtbuild(benchmark::State& state) { gtbuild_labelling(state, false); }
void BM_GtbuildWithIds(benchmark::State& state) { gtbuild_labelling(state, true); }

/// As main did before issue 23: OpenCV's labelling, then its 1..n turned into 0..n-1 (-1 outside).
void opencv(benchmark::State& state, int algorithm) {
  cv::setNumThreads(0);
  check(algorithm);
  const auto kind = static_cast<int>(state.range(0));
  const std::vector<Mask>& all = masks().of[kind];
  std::size_t i = 0;
  Image<std::int32_t> ids(all.front().width(), all.front().height(), -1);
  for (auto _ : state) {
    const Mask& m = all[i++ % all.size()];
    const cv::Mat src(m.height(), m.width(), CV_8U, const_cast<std::uint8_t*>(m.data()));
    cv::Mat labels(m.height(), m.width(), CV_32S, ids.data()), stats, centroids;
    const int n = cv::connectedComponentsWithStats(src, labels, stats, centroids, 8, CV_32S, algorithm);
    for (std::size_t p = 0; p < ids.size(); ++p) ids[p] -= 1;
    benchmark::DoNotOptimize(n);
  }
  counters(state, kind);
}
void BM_OpenCvWu(benchmark::State& state) { opencv(state, cv::CCL_WU); }
void BM_OpenCvSpaghetti(benchmark::State& state) { opencv(state, cv::CCL_SPAGHETTI); }

BENCHMARK(BM_DetectChanges)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
// Arg: the mask (0 changed, 1 disturbed, 2 valid).
BENCHMARK(BM_Gtbuild)->Arg(kChangedMask)->Arg(kDisturbedMask)->Arg(kValidMask)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_GtbuildWithIds)->Arg(kChangedMask)->Arg(kDisturbedMask)->Arg(kValidMask)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OpenCvWu)->Arg(kChangedMask)->Arg(kDisturbedMask)->Arg(kValidMask)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OpenCvSpaghetti)->Arg(kChangedMask)->Arg(kDisturbedMask)->Arg(kValidMask)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();

// The bump search (find_bumped_objects, Bump.Recover) on the noisy scene of
// tests/support/bump_scene.hpp (320x240, five earlier objects, two of them
// moved, one new object) at τ_GT = 5, 10 and 20 mm: the pruned search of
// every build against the exhaustive reference it must equal
// (BumpSearch.PrunedSearchEqualsTheExhaustiveReference). Single core.
//
//   build/bench/bench_bump --benchmark_min_time=1
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "bump_scene.hpp"
#include "core/bump_internal.hpp"
#include "gtbuild/core/bump.hpp"
#include "gtbuild/core/changes.hpp"

namespace {
using namespace gtbuild;

void search(benchmark::State& state, bool reference) {
  const tbb::global_control one_core(tbb::global_control::max_allowed_parallelism, 1);
  const test::BumpScene scene = test::noisy_bump_scene();
  LabelConfig label;
  label.difference_threshold = static_cast<double>(state.range(0)) / 1000.0;
  label.max_dist = 3.5;
  const Changes changes = detect_changes(scene.previous, scene.current, label);
  const BumpInputs in{scene.previous_labels, scene.previous, scene.current, changes, scene.camera};
  std::size_t examined = 0;
  for (auto _ : state) {
    const BumpResult r =
        reference ? find_bumped_objects_reference(in, label, label.bump) : find_bumped_objects(in, label, label.bump);
    examined = r.objects.size();
    benchmark::DoNotOptimize(r.moved_pixels);
  }
  state.counters["objects_examined"] = static_cast<double>(examined);
}
void BM_BumpSearchPruned(benchmark::State& state) { search(state, false); }
void BM_BumpSearchReference(benchmark::State& state) { search(state, true); }
BENCHMARK(BM_BumpSearchPruned)->Arg(5)->Arg(10)->Arg(20)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BumpSearchReference)->Arg(5)->Arg(10)->Arg(20)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

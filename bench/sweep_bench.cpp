// Sweep throughput against the number of threads: the same grid (2 materials × 8 seeds,
// 2 s of simulated time each) on 1, 2 and 4 threads, wall time per sweep. The speed-up
// is the ratio of medians from one run of this binary (README, Sweeps):
//   ./build/bench/sweep_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "haptics/config.h"
#include "haptics/sweep.h"

namespace {

haptics::SweepSpec Spec() {
  haptics::SweepSpec spec;
  spec.base = haptics::DefaultConfigJson();
  spec.grid = haptics::SweepGrid({haptics::ParseGridAxis(R"(environment.name=["gel","sponge"])"),
                                  haptics::ParseGridAxis("seed=1..8")});
  spec.duration = 2.0;
  haptics::ValidateSweep(spec);
  return spec;
}

void BM_Sweep(benchmark::State& state) {
  const haptics::SweepSpec spec = Spec();
  const int threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    const auto rows = haptics::RunSweep(spec, {0, spec.grid.size()}, threads);
    benchmark::DoNotOptimize(rows.data());
  }
  state.counters["points_per_s"] =
      benchmark::Counter(static_cast<double>(spec.grid.size() * state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Sweep)->Arg(1)->Arg(2)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();

// Core benchmarks. Targets (README "Benchmarks"): one full Experiment::Step with the SMNN
// learning (12 neurons) plus stiffness, its confidence and the baselines in a median of
// ≤ 120 ns; the wall time of a 10 s simulated run. Run: ./build/bench/core_bench
//   --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "haptics/config.h"
#include "haptics/experiment.h"
#include "haptics/smnn.h"

namespace {

haptics::ExperimentConfig Config(const char* material) {
  nlohmann::json j = haptics::DefaultConfigJson();
  j["environment"] = {{"type", "preset"}, {"name", material}};
  return haptics::LoadExperimentConfig(j);
}

// One tick: two plants (plant.substeps sub-steps each, 2 by default), two DOBs, two RFOBs, the controller, the
// environment, the SMNN forward pass + learning + stiffness, and the RLS update.
void BM_ExperimentStep(benchmark::State& state, const char* material) {
  haptics::Experiment experiment(Config(material));
  for (int i = 0; i < 2000; ++i) experiment.Step();  // into contact
  for (auto _ : state) benchmark::DoNotOptimize(experiment.Step().k_nn);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK_CAPTURE(BM_ExperimentStep, gel, "gel");
BENCHMARK_CAPTURE(BM_ExperimentStep, steel, "steel");
// Two threads of one process, each stepping its own experiment (what a two-thread sweep
// does): CPU time per step against the one-thread figure shows what the second core
// costs the first (README, Sweeps). Process CPU time over both threads, wall time.
BENCHMARK_CAPTURE(BM_ExperimentStep, gel_two_threads, "gel")->Threads(2)->MeasureProcessCPUTime()->UseRealTime();

// What a real-time worker does at N = 256 on two cores: 128 experiments, each stepped
// 10 times in turn (one 1-ms tick at 10 kHz), so each one's state has left the nearer
// caches by its next turn. Time per step against BM_ExperimentStep/gel's is what the
// cold state costs.
void BM_ExperimentStepInTurn(benchmark::State& state) {
  std::vector<std::unique_ptr<haptics::Experiment>> experiments;
  for (int i = 0; i < 128; ++i) {
    experiments.push_back(std::make_unique<haptics::Experiment>(Config("gel")));
    for (int k = 0; k < 2000; ++k) experiments.back()->Step();  // into contact
  }
  for (auto _ : state) {
    for (auto& e : experiments) {
      for (int k = 0; k < 10; ++k) benchmark::DoNotOptimize(e->Step().k_nn);
    }
  }
  state.SetItemsProcessed(state.iterations() * 128 * 10);
}
BENCHMARK(BM_ExperimentStepInTurn);

// The SMNN alone: forward pass (8)-(9), stiffness (30) and one learning step, for the
// default identifying law and for the paper's exact law.
void BM_SmnnEvaluateLearn(benchmark::State& state, haptics::SmnnParams params) {
  const haptics::Smnn net(params);
  haptics::SmnnState w = net.Initial(1);
  // Latch the contact coordinates of the identifying law (no-ops for the paper's).
  net.Learn(w, net.Evaluate(w, 1.0e-3, 0.0), 0.1);
  net.Learn(w, net.Evaluate(w, 1.2e-3, 0.0), 2.0);
  double x = 1.2e-3;
  for (auto _ : state) {
    const haptics::SmnnEval e = net.Evaluate(w, x, 0.01);
    benchmark::DoNotOptimize(net.Learn(w, e, 6e3 * (x - 1e-3)));
    x = 3e-3 - x;  // alternate between two points so learning never settles
  }
}
BENCHMARK_CAPTURE(BM_SmnnEvaluateLearn, identifying, haptics::IdentifyingSmnnParams());
BENCHMARK_CAPTURE(BM_SmnnEvaluateLearn, paper, haptics::SmnnParams{});

// 10 s of simulated time (100000 steps) from a fresh experiment.
void BM_TenSecondRun(benchmark::State& state) {
  const haptics::ExperimentConfig config = Config("gel");
  for (auto _ : state) {
    haptics::Experiment experiment(config);
    double sum = 0.0;
    for (int i = 0; i < 100000; ++i) sum += experiment.Step().f_nn;
    benchmark::DoNotOptimize(sum);
  }
}
BENCHMARK(BM_TenSecondRun)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

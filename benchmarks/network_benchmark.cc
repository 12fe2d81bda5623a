// The network adjustment (network.h) against its size: T trackers each reading every one of M
// targets (10% known with 2 cm), laser ranges, the Cauchy loss, end to end (initial values,
// solve, covariance): eocal's solver, and the straightforward Ceres formulation (one autodiff
// residual block per reading, the targets as parameter blocks, SPARSE_SCHUR), the baseline.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <utility>

#include "eocal/network.h"

namespace {

const eocal::SimulatedSite& Site(int trackers, int targets) {
  static std::map<std::pair<int, int>, std::unique_ptr<eocal::SimulatedSite>> cache;
  auto& slot = cache[{trackers, targets}];
  if (!slot) {
    eocal::SiteSimulationOptions o;
    o.num_trackers = trackers;
    o.num_targets = targets;
    o.known_fraction = 0.1;
    o.target_sigma = 0.02;
    o.seed = 4321;
    slot = std::make_unique<eocal::SimulatedSite>(eocal::SimulateSite(o));
  }
  return *slot;
}

void RunNetwork(benchmark::State& state, eocal::NetworkOptions::Solver solver) {
  const eocal::SimulatedSite& site =
      Site(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  eocal::NetworkOptions options;
  options.loss = eocal::LossType::kCauchy;
  options.num_threads = 2;
  options.solver = solver;
  int iterations = 0;
  for (auto _ : state) {
    const eocal::NetworkResult r = eocal::AdjustNetwork(site.network, options);
    iterations = r.num_iterations;
    benchmark::DoNotOptimize(r.variance_factor);
  }
  state.counters["solver_iterations"] = iterations;
  state.SetItemsProcessed(state.iterations() * site.network.observations.size());
}

void BM_Network(benchmark::State& state) {
  RunNetwork(state, eocal::NetworkOptions::Solver::kSchur);
}
// The baseline (named so that BENCH_QUICK=1 leaves it out with the other baselines).
void BM_RefineBaseline_NetworkCeres(benchmark::State& state) {
  RunNetwork(state, eocal::NetworkOptions::Solver::kCeres);
}

}  // namespace

// Arguments: trackers, targets (every tracker reads every target).
BENCHMARK(BM_Network)
    ->Args({3, 1000})
    ->Args({10, 10000})
    ->Args({10, 100000})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RefineBaseline_NetworkCeres)
    ->Args({3, 1000})
    ->Args({10, 10000})
    ->Args({10, 100000})
    ->Unit(benchmark::kMillisecond);

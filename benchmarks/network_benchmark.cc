// The network adjustment (network.h) against its size: T trackers each reading every one of M
// targets (10% known with 2 cm), laser ranges, the Cauchy loss, end to end (initial values,
// solve, covariance); eocal's solver (solver 0) and the straightforward Ceres formulation
// (solver 1: one autodiff residual block per reading, targets as parameter blocks,
// SPARSE_SCHUR), the baseline.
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

void BM_Network(benchmark::State& state) {
  const eocal::SimulatedSite& site =
      Site(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  eocal::NetworkOptions options;
  options.loss = eocal::LossType::kCauchy;
  options.num_threads = 2;
  options.solver = state.range(2) == 1 ? eocal::NetworkOptions::Solver::kCeres
                                       : eocal::NetworkOptions::Solver::kSchur;
  int iterations = 0;
  for (auto _ : state) {
    const eocal::NetworkResult r = eocal::AdjustNetwork(site.network, options);
    iterations = r.num_iterations;
    benchmark::DoNotOptimize(r.variance_factor);
  }
  state.counters["solver_iterations"] = iterations;
  state.SetItemsProcessed(state.iterations() * site.network.observations.size());
}

}  // namespace

BENCHMARK(BM_Network)
    ->Args({3, 1000, 0})
    ->Args({3, 1000, 1})
    ->Args({10, 10000, 0})
    ->Args({10, 10000, 1})
    ->Args({10, 100000, 0})
    ->Args({10, 100000, 1})
    ->Unit(benchmark::kMillisecond);

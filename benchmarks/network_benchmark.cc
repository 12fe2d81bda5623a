// The network adjustment (network.h) against its size: T trackers each reading every one of M
// targets (10% known with 2 cm), laser ranges, the Cauchy loss, end to end (initial values,
// solve, covariance): eocal's solver, and the straightforward Ceres formulation (one autodiff
// residual block per reading, the targets as parameter blocks, SPARSE_SCHUR), the baseline.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <tuple>
#include <utility>

#include "eocal/network.h"

namespace {

// With `terms`, every tracker has and fits CA NPAE TF RC (its block of 13).
const eocal::SimulatedSite& Site(int trackers, int targets, bool terms = false) {
  static std::map<std::tuple<int, int, bool>, std::unique_ptr<eocal::SimulatedSite>> cache;
  auto& slot = cache[{trackers, targets, terms}];
  if (!slot) {
    eocal::SiteSimulationOptions o;
    o.num_trackers = trackers;
    o.num_targets = targets;
    o.known_fraction = 0.1;
    o.target_sigma = 0.02;
    if (terms) {  // elevations to 50 deg, so that TF is told from the pitch offset
      o.max_el_deg = 50.0;
      o.terms = {{eocal::kTermCA, 20.0},
                 {eocal::kTermNPAE, -15.0},
                 {eocal::kTermTF, 10.0},
                 {eocal::kTermRC, 0.02}};
    }
    o.seed = 4321;
    slot = std::make_unique<eocal::SimulatedSite>(eocal::SimulateSite(o));
  }
  return *slot;
}

void RunNetwork(benchmark::State& state, eocal::NetworkOptions::Solver solver, bool terms = false) {
  const eocal::SimulatedSite& site =
      Site(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), terms);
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
// The same site with every tracker's CA NPAE TF RC: blocks of 13 instead of 7.
void BM_NetworkTerms(benchmark::State& state) {
  RunNetwork(state, eocal::NetworkOptions::Solver::kSchur, true);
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
BENCHMARK(BM_NetworkTerms)->Args({3, 1000})->Args({10, 100000})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RefineBaseline_NetworkCeres)
    ->Args({3, 1000})
    ->Args({10, 10000})
    ->Args({10, 100000})
    ->Unit(benchmark::kMillisecond);

// The refinement against n, angles only and with ranges, plain and robust; the straightforward
// baseline (one autodiff residual block per observation); the floor (one pass of residuals and
// Jacobians over the observations); the local-frame residual statistics on 1 and 2 threads; the
// paper's flow against n; CSV parsing.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cstring>
#include <map>
#include <memory>
#include <tuple>

#include "eocal/csv_reader.h"
#include "eocal/csv_writer.h"
#include "eocal/paper_flow.h"
#include "eocal/refine.h"
#include "eocal/residuals.h"
#include "eocal/simulate.h"
#include "estimation/pointing_cost.h"
#include "model/pointing_residual.h"

namespace {

eocal::Calibration Truth() {
  return eocal::Calibration::FromParameters({0.1, -0.2, 12.0}, Eigen::Vector3d(0.15, -0.1, 0.25),
                                            -0.05, eocal::AzimuthConvention::kNorthClockwise);
}

// Surveys are generated once per (n, ranges, outliers) and kept.
const eocal::ObservationSet& Survey(int n, bool ranges, bool outliers) {
  static std::map<std::tuple<int, bool, bool>, std::unique_ptr<eocal::ObservationSet>> cache;
  auto& slot = cache[{n, ranges, outliers}];
  if (!slot) {
    eocal::SimulationOptions sim;
    sim.num_targets = n;
    sim.gimbal_ranges = ranges;
    sim.outlier_fraction = outliers ? 0.1 : 0.0;
    sim.seed = 1234;
    slot = std::make_unique<eocal::ObservationSet>(eocal::Simulate(sim, Truth()).observations);
  }
  return *slot;
}

void RunRefine(benchmark::State& state, bool ranges, bool robust,
               eocal::RefineOptions::Evaluation ev, double reference_sigma = 0.0) {
  const int n = static_cast<int>(state.range(0));
  const eocal::ObservationSet& survey = Survey(n, ranges, robust);
  eocal::ObservationSet with_sigma;
  if (reference_sigma > 0.0) {
    with_sigma = survey;
    with_sigma.reference_sigma.assign(survey.observations.size(), reference_sigma);
  }
  const eocal::ObservationSet& set = reference_sigma > 0.0 ? with_sigma : survey;
  eocal::RefineOptions options;
  options.loss = robust ? eocal::LossType::kCauchy : eocal::LossType::kNone;
  options.sigma_range = 0.3;
  options.evaluation = ev;
  options.num_threads = 2;
  options.compute_residuals = false;  // per-observation output is reporting, not refinement
  int iterations = 0;
  for (auto _ : state) {
    eocal::RefineResult result;
    eocal::RefineSummary summary;
    eocal::Refine(options, set, &result, &summary);
    iterations = summary.num_iterations;
    benchmark::DoNotOptimize(result.calibration.pitch_offset_deg);
  }
  state.counters["solver_iterations"] = iterations;
  // Seconds per observation and solver iteration (compare with BM_Floor's seconds per observation).
  state.counters["s_per_obs_iter"] = benchmark::Counter(
      static_cast<double>(n) * std::max(iterations, 1),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.SetItemsProcessed(state.iterations() * n);
}

void BM_Refine_Angles(benchmark::State& s) {
  RunRefine(s, false, false, eocal::RefineOptions::Evaluation::kBatched);
}
void BM_Refine_Ranges(benchmark::State& s) {
  RunRefine(s, true, false, eocal::RefineOptions::Evaluation::kBatched);
}
void BM_Refine_Angles_Robust(benchmark::State& s) {
  RunRefine(s, false, true, eocal::RefineOptions::Evaluation::kBatched);
}
void BM_Refine_Ranges_Robust(benchmark::State& s) {
  RunRefine(s, true, true, eocal::RefineOptions::Evaluation::kBatched);
}
// The same survey with a survey sigma on every reference (ref_sigma_m, 2 cm): the whitening is
// per observation.
void BM_Refine_Ranges_Robust_ReferenceSigma(benchmark::State& s) {
  RunRefine(s, true, true, eocal::RefineOptions::Evaluation::kBatched, 0.02);
}
// The straightforward formulation: one autodiff residual block per observation (the baseline),
// the same pipeline otherwise (guess, solve, outliers, covariance).
void BM_RefineBaseline_AutoDiff_Ranges(benchmark::State& s) {
  RunRefine(s, true, false, eocal::RefineOptions::Evaluation::kAutoDiffPerObservation);
}

// Seconds per observation (s_per_obs, the figure compared across these benchmarks) and the
// observations processed, for a benchmark that passes over n observations per iteration.
void CountPerObservation(benchmark::State& state, int n) {
  state.counters["s_per_obs"] =
      benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate |
                                                     benchmark::Counter::kInvert);
  state.SetItemsProcessed(state.iterations() * n);
}

// The solver's observations of the n-observation survey (5 arcsec, 0.3 length units, ranges
// used): owned (every field stored), or a view of the set as the refinement makes them.
std::unique_ptr<eocal::internal::PointingArray> SurveyPointing(int n, bool view = false) {
  const eocal::ObservationSet& set = Survey(n, true, false);
  if (view)
    return eocal::internal::PointingArray::View(set.observations, set.reference_sigma,
                                                set.reference_sigma_vertical,
                                                5.0 / eocal::kArcsecPerRad, 0.3, true, 1.0, 1);
  auto obs = std::make_unique<eocal::internal::PointingArray>(set.observations.size());
  for (size_t i = 0; i < set.observations.size(); ++i)
    obs->Emplace(i, eocal::MakePointingObservation(set.observations[i], 5.0 / eocal::kArcsecPerRad,
                                                   0.3, true));
  return obs;
}

// The solver's parameters near the truth: q (w, x, y, z), t, d (radians).
struct SolverPoint {
  double q[4], t[3] = {0.15, -0.1, 0.25}, d = eocal::DegToRad(-0.05);
  SolverPoint() {
    const Eigen::Quaterniond rotation(Truth().local_from_gimbal);
    q[0] = rotation.w(), q[1] = rotation.x(), q[2] = rotation.y(), q[3] = rotation.z();
  }
};

// The floor: residuals and Jacobians of every observation, once (one Gauss-Newton pass's
// evaluation), single thread.
void BM_Floor_Ranges(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::unique_ptr<eocal::internal::PointingArray> obs = SurveyPointing(n);
  const SolverPoint x;
  double r[3], j[24];
  for (auto _ : state) {
    const double cd = std::cos(x.d), sd = std::sin(x.d);
    double acc = 0.0;
    for (size_t i = 0; i < obs->size(); ++i) {
      const eocal::PointingObservation& o = (*obs)[i];
      eocal::EvaluatePointingResidualsAnalytic(o, eocal::AzimuthConvention::kNorthClockwise, x.q,
                                               x.t, cd, sd, r, j);
      acc += r[0] + j[7];
    }
    benchmark::DoNotOptimize(acc);
  }
  CountPerObservation(state, n);
}

// One full evaluation of the batched cost (residuals, Jacobian, the normal equations compressed)
// over n observations in blocks of 1,500 as the refinement cuts them, on one thread: what each
// pass of the refit costs, per observation against BM_Floor's (which forms no normal equations).
// Arguments: n, and 1 for the view of the set (PointingArray::View), 0 for an owned array.
void BM_BatchedPass(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::unique_ptr<eocal::internal::PointingArray> obs = SurveyPointing(n, state.range(1));
  std::vector<std::unique_ptr<eocal::internal::BatchedPointingCost>> blocks;
  for (int begin = 0; begin < n; begin += 1500) {
    auto indices = std::make_shared<std::vector<int>>();
    for (int i = begin; i < std::min(n, begin + 1500); ++i) indices->push_back(i);
    blocks.push_back(std::make_unique<eocal::internal::BatchedPointingCost>(
        obs.get(), indices, eocal::AzimuthConvention::kNorthClockwise, nullptr));
  }
  SolverPoint x;
  double residuals[9], jq[9 * 4], jt[9 * 3], jd[9];
  const double* parameters[3] = {x.q, x.t, &x.d};
  double* jacobians[3] = {jq, jt, jd};
  for (auto _ : state) {
    x.t[0] += 1e-6;  // a new point each time: no block serves it from its cache
    double acc = 0.0;
    for (const auto& b : blocks) {
      b->Evaluate(parameters, residuals, jacobians);
      acc += residuals[8] + jq[0];
    }
    benchmark::DoNotOptimize(acc);
  }
  CountPerObservation(state, n);
}

// The residual statistics in the local frame (ComputeResidualStatistics, what every calibration
// reports) over n observations on the given threads: seconds per observation against BM_Floor's.
void BM_ResidualStatistics(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const eocal::ObservationSet& set = Survey(n, true, false);
  const eocal::Calibration truth = Truth();
  for (auto _ : state) {
    const eocal::ResidualStatistics s =
        eocal::ComputeResidualStatistics(truth, set, nullptr, static_cast<int>(state.range(1)));
    benchmark::DoNotOptimize(s.sky_rms_arcsec);
  }
  CountPerObservation(state, n);
}

void BM_PaperFlow(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const eocal::ObservationSet& set = Survey(n, true, false);
  eocal::PaperFlowOptions options;
  options.max_iterations = 20;  // a fixed number of passes: the time per pass is what scales
  options.tolerance_deg = 1e-300;
  for (auto _ : state) {
    eocal::Calibration c;
    eocal::PaperFlowSummary summary;
    eocal::EstimatePaperFlow(options, set, &c, &summary);
    benchmark::DoNotOptimize(c.pitch_offset_deg);
  }
  state.counters["passes"] = options.max_iterations;
  state.SetItemsProcessed(state.iterations() * n * options.max_iterations);
}

const std::string& CsvText(int n) {
  static std::map<int, std::string> cache;
  auto it = cache.find(n);
  if (it != cache.end()) return it->second;
  return cache[n] = eocal::FormatObservationsCsv(Survey(n, true, false), eocal::CsvWriteOptions());
}

void BM_ParseCsv(benchmark::State& state) {
  const std::string& text = CsvText(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    eocal::CsvReadOptions options;
    options.num_threads = static_cast<int>(state.range(1));
    eocal::ObservationSet set = eocal::ParseObservationsCsv(text, "bench.csv", options);
    benchmark::DoNotOptimize(set.observations.data());
  }
  state.SetBytesProcessed(state.iterations() * text.size());
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

// Baseline for parsing: only finding the line ends of the same text.
void BM_ParseCsvBaseline_CountLines(benchmark::State& state) {
  const std::string& text = CsvText(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    size_t lines = 0;
    const char* p = text.data();
    const char* end = p + text.size();
    while ((p = static_cast<const char*>(std::memchr(p, '\n', end - p))) != nullptr) {
      ++lines;
      ++p;
    }
    benchmark::DoNotOptimize(lines);
  }
  state.SetBytesProcessed(state.iterations() * text.size());
}

BENCHMARK(BM_Refine_Angles)->RangeMultiplier(10)->Range(10, 1000000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Refine_Ranges)->RangeMultiplier(10)->Range(10, 1000000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Refine_Angles_Robust)
    ->RangeMultiplier(10)
    ->Range(10, 1000000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Refine_Ranges_Robust_ReferenceSigma)->Arg(1000000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Refine_Ranges_Robust)
    ->RangeMultiplier(10)
    ->Range(10, 1000000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RefineBaseline_AutoDiff_Ranges)
    ->RangeMultiplier(10)
    ->Range(1000, 1000000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK(BM_Floor_Ranges)
    ->RangeMultiplier(10)
    ->Range(1000, 1000000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BatchedPass)->Args({1000000, 0})->Args({1000000, 1})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ResidualStatistics)
    ->Args({1000000, 1})
    ->Args({1000000, 2})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperFlow)->RangeMultiplier(10)->Range(10, 100000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ParseCsv)->Args({1000000, 1})->Args({1000000, 2})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ParseCsvBaseline_CountLines)->Arg(1000000)->Unit(benchmark::kMillisecond);

}  // namespace

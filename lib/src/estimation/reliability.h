// Internal: Baarda's w-test and the reliability of the final least-squares fit, per observation
// (statistics.h, docs/statistics.md): redundancy numbers r_i = 1 - a_i^T N^+ a_i of every
// whitened residual component, w_i = e_i / sqrt(r_i), the minimal detectable bias
// delta0 / sqrt(r_i) sigmas, and the bias-to-noise ratio delta0 sqrt((1 - r_i) / r_i).
#ifndef EOCAL_SRC_RELIABILITY_H_
#define EOCAL_SRC_RELIABILITY_H_

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "eocal/refine.h"
#include "eocal/statistics.h"
#include "eocal/types.h"
#include "estimation/covariance.h"
#include "estimation/problem_builder.h"
#include "estimation/solver_state.h"
#include "model/pointing_residual.h"

namespace eocal {
namespace internal {

// One observation's tests, as the residuals report them (NaN for an observation not in the fit):
// kept compact and free of the solver's arrays, so that those can go before the residuals come.
struct ObservationTest {
  double w = NAN;           // the component of largest |w|
  double redundancy = NAN;  // the smallest of its components, in [0, 1]
  double mdb_arcsec = NAN;  // minimal detectable bias of its angles (the larger, arcsec on sky)
  double mdb_range = NAN;   // of its laser range (length unit; NaN without)
  double bnr = NAN;         // its largest bias-to-noise ratio
};

// The tests of one observation's residual components (at most 3: az, el, range).
struct ComponentTests {
  double w[3] = {NAN, NAN, NAN};                // az, el, range components
  double redundancy[3] = {NAN, NAN, NAN};       // in [0, 1]
  double sqrt_redundancy[3] = {NAN, NAN, NAN};  // its square root, taken once
  int rows = 0;

  int WorstComponent() const;  // the component of largest |w|
};

// One observation's MDB of its angles (arcsec on the sky, the larger), of its range (length
// unit; NaN without), its bias-to-noise ratio and smallest redundancy number, from its
// components' redundancy numbers, `o`'s whitening scales and delta0 (WTestCritical).
void Reliability(const ComponentTests& t, const PointingObservation& o, double delta0,
                 double* mdb_angle, double* mdb_range, double* bnr, double* r_min);

// The extremes of the tests over the fit (what the summary and data snooping need).
struct TestExtremes {
  int worst = -1;  // the observation of largest |w|
  double worst_abs_w = 0.0;
  int num_beyond = 0;  // observations with |w| beyond the critical value
  double min_redundancy = 1.0, max_mdb_arcsec = 0.0, max_bnr = 0.0;
  // The largest |shift| of each parameter from a bias of one MDB in any component.
  std::array<double, kNumParameters> max_parameter_effect{};
};

// The tests of every observation with use[i] at `state`: `tangent_normal_inverse` is the
// pseudo-inverse of the normal matrix in the coordinates of `tangent` (the unscaled covariance).
// Their extremes always; each observation's test into *tests when it is not null (else nothing
// per observation is kept: a summary of 1e6 observations needs no 40 MB).
TestExtremes TestObservations(const PointingArray& obs, AzimuthConvention convention,
                              const SolverState& state, const Tangent& tangent,
                              const Eigen::MatrixXd& tangent_normal_inverse,
                              const std::vector<bool>& use, const WTestCritical& critical,
                              const Eigen::MatrixXd& tangent_to_parameters, int num_threads,
                              std::vector<ObservationTest>* tests);

// Puts the tests into the residuals (w, redundancy, MDB, BNR, rejected; `tests` may be empty)
// and their extremes into the summary.
void FillTests(const std::vector<ObservationTest>& tests, const TestExtremes& extremes,
               RefineSummary* summary, RefineResult* result);

// The number of residual components tested (those of the observations in use).
int NumTestedComponents(const PointingArray& obs, const std::vector<bool>& use);

// The final least-squares fit as the tests find it and data snooping changes it: its state, its
// problem, the observations it uses and its uncertainty.
struct FitState {
  SolverState state;
  std::unique_ptr<ceres::Problem> problem;
  std::vector<bool> use;
  Uncertainty uncertainty;
};

// The phase "w-tests and data snooping".
struct TestOutcome {
  WTestCritical w_test;
  std::vector<int> rejected;           // by data snooping, in order
  std::vector<ObservationTest> tests;  // per observation (when residuals are computed)
  TestExtremes extremes;
};

// Baarda's w-tests of the final least-squares fit `fit`, with data snooping when asked: the
// observation of largest |w| beyond the critical value is left out, the problem solved again
// (into *log) and its uncertainty analysed again, until none is beyond.
TestOutcome TestAndSnoop(const RefineOptions& options, const ProblemBuilder& builder,
                         const PointingArray& obs, AzimuthConvention convention,
                         bool directions_only, FitState* fit, SolveLog* log);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_RELIABILITY_H_

// Internal: the one outlier verdict of the network's readings (NetworkOptions, network.h): the
// classification of a solution, the layout of its inliers and the least-squares refit, with the
// critical value the classification and the w-tests share (calibrate's rule, outlier_refit.h).
#ifndef EOCAL_SRC_NETWORK_NETWORK_OUTLIERS_H_
#define EOCAL_SRC_NETWORK_NETWORK_OUTLIERS_H_

#include <string>
#include <vector>

#include "eocal/statistics.h"
#include "network/network_internal.h"
#include "network/network_schur.h"

namespace eocal {
namespace internal {

// Baarda's critical value, family-wise at options.w_test_alpha over the residual components of
// the readings of `layout` and the priors of the known targets with a sigma that readings see.
WTestCritical NetworkCriticalValue(const Network& network, const NetworkOptions& options,
                                   const NetworkLayout& layout,
                                   const std::vector<PointingObservation>& observations);

// A solution's classification: per observation, whether its largest whitened component over the
// robust scale (1.4826 x the median |component|, at least 1) is beyond the threshold. Each
// reading's residual at the solution goes to *residuals (one per observation, as calibrate's:
// residuals.h; a masked one's flagged masked), the final fit's as the result's.
struct ReadingClassification {
  std::vector<char> flagged;
  double robust_scale = 1.0;
  int num_flagged = 0;
  // Per target: its survey prior's largest whitened component (the shift from the survey over
  // its sigma) beyond the threshold; the priors are in the robust scale's sample.
  std::vector<char> prior_flagged;
};
ReadingClassification ClassifyReadings(const SchurProblem& all,
                                       const std::vector<TrackerFrame>& frames,
                                       const std::vector<TargetBlock>& targets, double threshold,
                                       std::vector<NetworkReadingResidual>* residuals);

// The readings of `all` that are not flagged, without the flagged priors (their targets are
// then adjusted as unknown ones), and those flagged that the network cannot do without
// (CheckNetworkDetermined()'s rules: a target's prior, or its only second tracker or range; a
// tracker's third known target), counted in *kept and *priors_kept.
NetworkLayout InlierLayout(const Network& network, const NetworkLayout& all,
                           const ReadingClassification& classification, int* kept,
                           int* priors_kept);

// Whether the outliers are left out and the rest refitted (a robust loss with the refit), and
// whether the final fit is one of least squares whose w-tests are computed (the refit's, or the
// loss 'none').
inline bool RefitsWithoutOutliers(const NetworkOptions& o) {
  return o.loss != LossType::kNone && o.refit_without_outliers;
}
inline bool TestsFinalFit(const NetworkOptions& o) {
  return o.loss == LossType::kNone || o.refit_without_outliers;
}

// The phase "outliers and refit": the final fit's layout, its classification, the critical
// value, the flagged readings it keeps, and the warnings.
struct NetworkFit {
  NetworkLayout layout;
  ReadingClassification classification;
  WTestCritical w_test;
  int num_kept = 0, num_priors_kept = 0;
  std::vector<std::string> warnings;
};

// From the solution of every reading of `all` with options.loss at (*theta, *targets): under a
// robust loss with the refit, the least-squares refit of the inliers (in place) until the set
// is stable; otherwise the classification only (the flagged readings kept in the fit).
NetworkFit RefitWithoutOutliers(const Network& network, const NetworkOptions& options,
                                const NetworkLayout& all,
                                const std::vector<PointingObservation>& observations,
                                std::vector<TrackerTheta>* theta, std::vector<TargetBlock>* targets,
                                SolveMemory* memory, NetworkResult* result);

// The verdict into *result, after NetworkCovariance(): each reading's outlier flag (flagged by
// the fit's classification), the counts, the mis-surveyed targets (|w| of the prior beyond the
// critical value) and the warnings.
void JudgeReadings(const Network& network, const NetworkOptions& options, const NetworkFit& fit,
                   NetworkResult* result);

// The solve of the readings of `layout` by options.solver (SolveNetworkSchur() to steps below
// `step_tolerance` sigma, or SolveNetwork()).
void SolveNetworkWith(const Network& network, const NetworkOptions& options,
                      const NetworkLayout& layout,
                      const std::vector<PointingObservation>& observations,
                      std::vector<TrackerTheta>* theta, std::vector<TargetBlock>* targets,
                      SolveMemory* memory, NetworkResult* result,
                      double step_tolerance = kStepTolerance);

// The robust solve's step tolerance when the refit follows: it only classifies, and the refit
// continues from it and classifies again at its own solution. Within 1 sigma of the robust
// minimum (in the information's metric) a reading's residual is within sqrt(1 - r) sigma of its
// value there. (At 3 sigma a clean site of 54 angle readings had a reading flagged that the
// converged robust fit keeps: once out of the fit, its residual is a prediction's, and stays
// beyond the threshold.)
constexpr double kClassifyingStepTolerance = 1.0;

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_NETWORK_NETWORK_OUTLIERS_H_

// Internal: the robust solve, the outlier classification, and the least-squares refit of the
// inliers until the outlier set is stable.
#ifndef EOCAL_SRC_OUTLIER_REFIT_H_
#define EOCAL_SRC_OUTLIER_REFIT_H_

#include <ceres/ceres.h>

#include <memory>
#include <string>
#include <vector>

#include "eocal/refine.h"
#include "estimation/problem_builder.h"

namespace eocal {
namespace internal {

// The losses of a refinement: the chosen one and the Huber start of the redescending ones, at the
// scale of RefineOptions (in units of the whitened residual).
struct Losses {
  explicit Losses(const RefineOptions& options);
  std::unique_ptr<ceres::LossFunction> loss;   // null for kNone
  std::unique_ptr<ceres::LossFunction> huber;  // for cauchy, arctan, tukey
  bool robust = false;
  bool refit = false;  // robust, and the outliers are refitted without (coarse-to-fine)
};

// The first solve(s): a Huber start for redescending losses, then the chosen loss. On large
// surveys with the refit the robust solves use every CoarseStride()-th observation only.
// `fit`: the observations that may be used (not masked).
void RobustSolve(const ProblemBuilder& builder, const PointingArray& obs, const Losses& losses,
                 const std::vector<bool>& fit, SolverState* state, SolveLog* log);

// The outlier classification of a fit: what RefineSummary and RefineResult report of it.
struct OutlierClassification {
  // Per observation, its largest whitened residual component over the robust scale (at least 1).
  std::vector<double> normalized_residual;
  double robust_scale = 1.0;  // 1.4826 x median |whitened residual|
  double threshold = 0.0;     // OutlierThreshold()
  int num_outliers = 0;       // of the observations that may be fitted
  std::vector<std::string> warnings;
};

// The classification threshold: RefineOptions::outlier_threshold, or (when 0) Baarda's
// family-wise critical value at w_test_alpha over the residual components of the observations
// of `fit` (the same rule as the w-tests of the final fit).
double OutlierThreshold(const RefineOptions& options, const PointingArray& obs,
                        const std::vector<bool>& fit);

// Classifies every observation of `fit` at `state` (largest whitened component over the robust
// scale, at least 1, against out->threshold): sets use[i] (inlier; false for
// those not in `fit`) and out's normalized residuals, robust scale and outlier count. Returns
// how many flags changed. With `solved` (the problem solved to `state`) and its `record`, the
// observations its last evaluations noted at `state` are not evaluated again (the same values).
int ClassifyOutliers(const RefineOptions& options, const PointingArray& obs,
                     AzimuthConvention convention, const SolverState& state,
                     const std::vector<bool>& fit, std::vector<bool>* use,
                     OutlierClassification* out, const ceres::Problem* solved = nullptr,
                     ResidualRecord* record = nullptr);

// RobustScale() at `state` into *record's `largest`, taking the observations of every batched
// block of `solved` one of whose last two full evaluations noted them at exactly `state` from the
// record (either slot) and evaluating the others (the same values as RobustScale()).
double RobustScaleFromRecord(const PointingArray& obs, AzimuthConvention convention,
                             const SolverState& state, const ceres::Problem& solved,
                             int num_threads, ResidualRecord* record);

// The phase "outliers and refit": the final problem (for the covariance), the observations it
// uses and the classification.
struct RefitOutcome {
  std::unique_ptr<ceres::Problem> problem;
  std::vector<bool> use;
  OutlierClassification outliers;
};

// Classifies the observations of `fit` at *state, then refits the inliers without a loss and
// classifies again, up to 3 rounds, when the refit applies; otherwise keeps every observation in
// the fit. Its solves go to *log.
RefitOutcome RefitWithoutOutliers(const RefineOptions& options, const ProblemBuilder& builder,
                                  const Losses& losses, const PointingArray& obs,
                                  AzimuthConvention convention, const std::vector<bool>& fit,
                                  SolverState* state, SolveLog* log);

// What the final fit says of each observation, for the one outlier verdict.
struct FinalFitFlags {
  const std::vector<bool>* fittable = nullptr;  // not masked
  const std::vector<bool>* use = nullptr;       // in the final fit
  bool robust = false, refit = false;
  const OutlierClassification* classification = nullptr;  // of the fit before any refit
};

// The one outlier verdict of a run, from its final fit.
struct OutlierVerdict {
  std::vector<bool> is_outlier;  // per observation (masked ones are not)
  int num_outliers = 0;          // out of the final fit, or flagged and kept
  int num_kept = 0;              // flagged and kept in the final fit
  bool residuals_look_non_normal = false;
  std::vector<std::string> warnings;
};

// An observation is an outlier when it may be fitted and is not in the final fit (the refit's
// and data snooping's), or, without the refit (the loss 'none', or a robust loss with --refit=
// false), is kept in it but classified an outlier. Under the loss 'none' more than 3 and 0.5%
// kept outliers make the residuals look non-normal (the fit is pulled by blunders).
OutlierVerdict JudgeOutliers(const FinalFitFlags& final_fit);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_OUTLIER_REFIT_H_

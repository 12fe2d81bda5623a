// Cross-validation of the refinement (docs/statistics.md, "Cross-validation"): how well the
// calibrated tracker points at directions the fit did not use. The survey's observations are
// split into K folds (observations with the same id in the same fold: a target observed several
// times is held out as a whole); each fold is predicted by the refinement of the other folds.
// The prediction errors, on the sky per axis, are the number to quote for "how well will it
// point", next to the fit's own RMS (optimistic: the fit has seen those residuals) and the
// prediction from the covariance.
#ifndef EOCAL_CROSS_VALIDATION_H_
#define EOCAL_CROSS_VALIDATION_H_

#include <cstdint>
#include <vector>

#include "eocal/observations.h"
#include "eocal/refine.h"

namespace eocal {

struct CrossValidationOptions {
  // Folds; the number of groups (observations, or ids when repeated) for leave-one-out.
  int folds = 10;
  std::uint64_t seed = 1;  // the random assignment of groups to folds
  // Threads: folds refined in parallel, each refinement on one thread; beyond
  // kParallelFoldsMaxObservations observations one fold at a time on every thread (one training
  // set in memory at a time). A training set holds only the other folds' observations (not the
  // masked ones).
  int num_threads = 1;
  static constexpr int kParallelFoldsMaxObservations = 100000;
};

// Prediction errors of one axis on the sky, arcsec: azimuth as dA cos E, elevation dE, and
// their combination sqrt(dA^2 cos^2 E + dE^2).
struct PredictionErrors {
  double rms_arcsec = 0.0;
  double p95_arcsec = 0.0;  // 95th percentile of |error|
};

struct CrossValidationResult {
  int folds = 0;
  int num_groups = 0;
  int num_predicted = 0;  // held-out observations predicted (the full fit's inliers)
  int failed_folds = 0;   // folds whose training set determined no calibration
  PredictionErrors azimuth, elevation, total;
  // The full fit's own residuals over the same observations (on the sky).
  PredictionErrors fit_azimuth, fit_elevation, fit_total;
  // The RMS the covariance predicts for a held-out residual: the full fit's a posteriori noise of
  // a reading and the uncertainty of the fold's calibration at the observation's direction (its
  // held-out leverage; the full fit's covariance when a fold has none), per axis.
  double predicted_azimuth_arcsec = 0.0, predicted_elevation_arcsec = 0.0;
};

// The folds' half of the cross-validation: each fold's observations predicted by the refinement
// of the others, before (and without) the full fit. Calibrate() runs it before the full fit, so
// that a training set and the full fit's residuals are never in memory together.
struct HeldOutPredictions {
  int folds = 0;
  int num_groups = 0;
  int failed_folds = 0;  // folds whose training set determined no calibration
  // Per observation, its prediction error on the sky at its fold's calibration, arcsec: azimuth
  // as dA cos E, elevation dE (float: 8 bytes an observation). NaN when it was not predicted
  // (masked, or its fold failed).
  struct SkyError {
    float azimuth_arcsec, elevation_arcsec;
    // The variance of the fold's calibration at the observation's direction (arcsec^2 on the
    // sky; from the fold's covariance, the held-out point's own leverage), NaN without.
    float azimuth_variance_arcsec2, elevation_variance_arcsec2;
  };
  std::vector<SkyError> sky_errors;
};

// The folds of `options` (the refinement as configured, with its outlier handling: robust loss
// and refit, or data snooping; without residuals) on `set`. Throws eocal::Error for folds < 2 or
// more folds than groups.
HeldOutPredictions PredictHeldOut(const RefineOptions& options, const ObservationSet& set,
                                  const CrossValidationOptions& cv);

// The prediction errors of `held_out` over the full fit's inliers, and the full fit's own
// residuals and covariance prediction over the same observations. `full_result` is the full fit
// of `options` on `set`, with its residuals (their outlier flags).
CrossValidationResult ScoreCrossValidation(const HeldOutPredictions& held_out,
                                           const RefineOptions& options, const ObservationSet& set,
                                           const RefineResult& full_result,
                                           const RefineSummary& full_summary);

// Both: cross-validates `options` on `set`, whose full fit is `full_result` (its outlier flags
// and covariance). Throws eocal::Error for folds < 2 or more folds than groups.
CrossValidationResult CrossValidate(const RefineOptions& options, const ObservationSet& set,
                                    const RefineResult& full_result,
                                    const RefineSummary& full_summary,
                                    const CrossValidationOptions& cv);

}  // namespace eocal

#endif  // EOCAL_CROSS_VALIDATION_H_

// The joint refinement: rotation (on the quaternion manifold), translation and pitch offset
// refined together over all observations by Ceres, with robust losses, outlier classification,
// covariance and an identifiability analysis. Shaped like ceres::Solver:
//
//   RefineOptions options;                 // loss, sigmas, fixed parameters, limits
//   RefineResult result;                   // the 7 parameters, covariance, residuals
//   RefineSummary summary;                 // costs, iterations, what the data cannot determine
//   Refine(options, observations, &result, &summary);
//   std::cout << summary.FullReport();
//
// See docs/refinement.md for the model, the residuals, the losses and the statistics.
#ifndef EOCAL_REFINE_H_
#define EOCAL_REFINE_H_

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "eocal/axis_terms.h"
#include "eocal/calibration.h"
#include "eocal/observations.h"
#include "eocal/paper_flow.h"
#include "eocal/parameters.h"
#include "eocal/residuals.h"
#include "eocal/statistics.h"
#include "eocal/types.h"

namespace eocal {

enum class InitialGuess {
  kClosedForm,           // the weighted closed form with d = 0 (closed_form.h)
  kClosedFormThenPaper,  // the closed form followed by the paper's flow (paper_flow.h)
  kGiven,                // RefineOptions::initial_calibration
};

struct RefineOptions {
  // Robust loss on the whitened residuals, and its scale in arcseconds (for angles; the range
  // residual uses the same scale in units of its standard deviation). A scale of 0 means
  // 3 * sigma_arcsec.
  LossType loss = LossType::kCauchy;  // the CLI default too (--loss=cauchy)
  double loss_scale_arcsec = 0.0;
  // A priori standard deviations of a gimbal angle reading (arcsec) and of a laser range (length
  // unit of the survey). The covariance is scaled by the a posteriori variance factor, so these
  // set the relative weighting of angles and ranges more than the size of the uncertainties.
  double sigma_arcsec = 5.0;
  double sigma_range = 0.5;
  // Use the laser ranges when present (false: angles only: the fit, the residuals and the
  // cross-validation's predictions as if the set had none; Refine() then works on a copy of the
  // set without them unless the caller dropped them, ObservationSet::DropGimbalRanges()).
  bool use_ranges = true;

  // Parameters and terms held at their initial values (parameters.h).
  FixedParameters fixed;
  // Terms to fit besides the 7 parameters (parameters.h, Term order): the axis terms CA, NPAE,
  // TF, TX (axis_terms.h; north_cw only) and the laser range constant RC and scale RS (need laser
  // ranges). With any term the refinement uses one automatically differentiated block per
  // observation.
  TermSet terms{};
  InitialGuess initial_guess = InitialGuess::kClosedForm;
  std::optional<Calibration> initial_calibration;  // for kGiven
  // The paper's flow for kClosedFormThenPaper; its closed_form is the closed form of every
  // initial guess (and, in calibrate.h, of the svd and paper methods).
  PaperFlowOptions paper_flow;
  // Before the robust solve, reweight the closed form iteratively (Tukey weights on the
  // residuals scaled by their median absolute deviation) so that gross outliers do not spoil the
  // initial guess. Applies when a robust loss is chosen.
  bool robust_initial_guess = true;

  // Outliers: an observation whose largest whitened residual component, divided by the robust
  // scale of all residuals (1.4826 x median absolute residual, at least 1), exceeds this is an
  // outlier. 0 (the default): Baarda's family-wise critical value at w_test_alpha over the
  // residual components fitted (statistics.h), so that a survey without blunders flags one
  // with probability about w_test_alpha, whatever its size.
  double outlier_threshold = 0.0;
  // Solve again on the inliers only, without a robust loss; the reported estimate, covariance and
  // statistics are then those of the inliers.
  bool refit_without_outliers = true;

  // How the residuals are evaluated. kBatched (default): blocks of many observations with analytic
  // Jacobians, each block handing Ceres an exact square-root compression of its normal equations
  // (same cost, gradient and Gauss-Newton matrix; memory independent of the number of
  // observations). kAutoDiffPerObservation: one automatically differentiated residual block per
  // observation (the straightforward formulation; slower, kept as the reference and a baseline).
  enum class Evaluation { kBatched, kAutoDiffPerObservation };
  Evaluation evaluation = Evaluation::kBatched;
  int observations_per_block = 2048;

  int max_iterations = 100;
  double function_tolerance = 1e-12;
  double parameter_tolerance = 1e-14;
  int num_threads = 1;  // at most kMaxThreads (the CLI's --threads, 0 there: EveryCore())
  static constexpr int kMaxThreads = 256;
  // The machine's cores, at most kMaxThreads: what --threads=0 (the CLI's default) and Python's
  // threads=0 ask for.
  static int EveryCore();
  // Singular values of the column-scaled whitened Jacobian below this fraction of the largest
  // mark a combination of parameters the data do not determine.
  double rank_tolerance = 1e-8;
  // A parameter that is formally estimable but whose one-sigma exceeds these bounds is reported as
  // not determined (sigma null, with the reason): e.g. the translation when every target is far
  // away and no laser range is used (its effect on the angles is ~T/range). The translation's
  // bound is relative to the survey's length scale, the range sigma: this many sigma_range (the
  // default, 2 x 0.5, is 1 length unit), so that a change of unit changes nothing but the unit.
  double max_translation_sigma_in_range_sigmas = 2.0;
  double max_angle_sigma_deg = 1.0;  // roll, pitch, yaw, pitch offset
  // Fill RefineResult::residuals (the statistics are always computed).
  bool compute_residuals = true;
  // Compute the covariance and the identifiability analysis.
  bool compute_covariance = true;

  // Checks every option, and the options against the data when `set` is given (the azimuth
  // convention of axis terms, laser ranges for range terms, something left to estimate).
  // Significance of the global test of the variance factor (statistics.h).
  double global_test_alpha = 0.05;
  // Baarda's w-test of every residual component of the final least-squares fit (statistics.h):
  // the family-wise significance over all components, and the power that sets the minimal
  // detectable biases.
  double w_test_alpha = 0.001;
  double test_power = 0.8;
  // Data snooping: remove the observation whose |w| is largest beyond the critical value, solve
  // again, repeat (at most max_rejected observations); each is flagged an outlier ("rejected").
  bool data_snooping = false;
  int max_rejected = 1000;

  bool IsValid(std::string* error) const;
  bool IsValidFor(const ObservationSet& set, std::string* error) const;
};

struct RefineResult {
  Calibration calibration;
  // Covariance of the 7 parameters in ParameterIndex order and units (deg for angles, the length
  // unit for translations), scaled by the a posteriori variance factor. Rows and columns of
  // undetermined or fixed parameters are NaN.
  Eigen::Matrix<double, kNumParameters, kNumParameters> covariance =
      Eigen::Matrix<double, kNumParameters, kNumParameters>::Constant(std::nan(""));
  // One sigma per parameter (sqrt of the diagonal) or empty with a reason.
  std::array<std::optional<double>, kNumParameters> sigma;
  std::array<std::string, kNumParameters> sigma_reason;
  // Every fitted term (RefineOptions::terms, Term order): value and one sigma in the term's unit
  // (arcsec, length unit, ppm) or the reason; the values equal those in `calibration`.
  std::vector<TermEstimate> terms;
  Eigen::Matrix<double, kNumParameters, kNumParameters> correlation =
      Eigen::Matrix<double, kNumParameters, kNumParameters>::Constant(std::nan(""));
  // The covariance of every fitted quantity, named by full_covariance_names: the 7 parameters
  // (deg, length unit, deg) then the fitted terms (each in its unit: arcsec, length unit, ppm);
  // NaN rows and columns where there is no sigma. Without terms it equals `covariance`.
  Eigen::MatrixXd full_covariance;
  std::vector<std::string> full_covariance_names;
  // Residuals of every observation in the local frame (residuals.h), with outlier flags (empty
  // when RefineOptions::compute_residuals is false).
  std::vector<ObservationResidual> residuals;
  ResidualStatistics statistics;  // over the inliers
  // Largest whitened residual component of each observation divided by the robust scale.
  std::vector<double> normalized_residual;
  // The observations data snooping removed (RefineOptions::data_snooping), in order.
  std::vector<int> rejected;
};

struct RefineSummary {
  std::string termination;  // Ceres' termination type and message
  bool converged = false;
  int num_observations = 0;
  int num_residuals = 0;
  // The one outlier verdict of the run, from its final fit: the observations out of it (the
  // refit's and data snooping's), and, with no refit and no snooping of them, those flagged but
  // kept (num_outliers_kept): beyond the w-test's critical value under the loss 'none', beyond
  // outlier_threshold under a robust loss without the refit.
  int num_outliers = 0;
  int num_outliers_kept = 0;
  double outlier_threshold = 0.0;  // the classification threshold used (robust sigmas)
  int num_masked = 0;              // weight 0: left out of the fit, kept in the residuals
  int num_iterations = 0;          // over all solves
  // Cost at each solver iteration, over all solves in order (robust solve(s), then refits).
  std::vector<double> iteration_costs;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double seconds = 0.0;
  // Wall time of each phase (initial guess, solves, outliers, covariance, residuals), seconds.
  std::vector<std::pair<std::string, double>> phase_seconds;
  // A posteriori variance factor sigma0^2 = sum of squared whitened inlier residuals / redundancy.
  double variance_factor = 1.0;
  int redundancy = 0;  // residuals minus determined parameters
  // The global test of the variance factor on the final least-squares fit (not meaningful under a
  // robust loss without the refit: then accepted is set but the statistic is the robust cost).
  GlobalTest global_test;
  // The w-tests and reliability of the final least-squares fit (in each residual: w, redundancy,
  // MDB, BNR). Not computed when the final fit is robust (a robust loss without the refit).
  bool w_tested = false;
  WTestCritical w_test;
  int num_rejected = 0;         // by data snooping
  int num_beyond_critical = 0;  // observations of the final fit with |w| > the critical value
  double min_redundancy = 0.0;  // over the components of the final fit
  double max_mdb_arcsec = 0.0;  // the largest angle MDB (the least reliable observation)
  double max_bnr = 0.0;         // the largest bias-to-noise ratio
  // External reliability per parameter: the largest shift of each of the 7 parameters
  // (ParameterIndex units: deg, length unit) that an undetected bias of one MDB in any
  // component of the fit would cause.
  std::array<double, kNumParameters> max_parameter_effect{};
  double robust_scale = 1.0;  // 1.4826 x median |whitened residual|
  // TPOINT's population SD: sky RMS x sqrt(N / (N - M)), N observations in the fit, M the rank.
  double population_sd_arcsec = 0.0;
  // The fitted terms, as in RefineResult::terms (for the reports).
  std::vector<TermEstimate> terms;
  // Identifiability: the rank of the problem and the undetermined combinations.
  int num_free_parameters = 0;
  int rank = 0;
  std::vector<std::string> undetermined;  // one description per null-space direction
  // Estimable parameters whose sigma exceeds RefineOptions' bounds, with the reason.
  std::vector<std::string> weakly_determined;
  std::vector<std::string> warnings;
  // Pairs of the 7 parameters correlated beyond 0.9 (one warning says how many).
  struct Correlation {
    int a = 0, b = 0;  // ParameterIndex
    double value = 0.0;
  };
  std::vector<Correlation> strong_correlations;
  std::string length_unit = "m";  // the set's (ObservationSet::length_unit), for the reports
  std::string initial_guess;      // what was used as the initial guess
  Calibration initial_calibration;

  // Under a plain least-squares loss (kNone), more observations of the final fit fail the w-test
  // than normal residuals would give (more than 3 and 0.5% of them): the estimate is pulled by
  // blunders (data snooping, which removes them, clears it).
  bool residuals_look_non_normal = false;

  // Converged, every free parameter determined (in theory and in practice), not pulled by
  // blunders (residuals_look_non_normal), and residuals at most kMaxUsableSigma0 times the a
  // priori sigmas (the global test rejected by more than that factor: a missing term, blunders
  // or wrong sigmas); UnusableReasons() says why not, one reason each, with the fix.
  static constexpr double kMaxUsableSigma0 = 3.0;
  std::vector<std::string> UnusableReasons() const;
  bool IsSolutionUsable() const { return UnusableReasons().empty(); }
  bool IsFullyDetermined() const { return rank == num_free_parameters; }
  std::string BriefReport() const;
  std::string FullReport() const;
  // "roll-pitch -0.998, ..." (strong_correlations).
  std::string CorrelationList() const;
};

// Refines the calibration on `set`. Throws eocal::Error for invalid options or data from which no
// initial guess can be computed.
void Refine(const RefineOptions& options, const ObservationSet& set, RefineResult* result,
            RefineSummary* summary);

}  // namespace eocal

#endif  // EOCAL_REFINE_H_

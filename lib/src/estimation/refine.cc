// The Ceres refinement as a pipeline of phases, each in the file of its concept:
//   initial_guess.cc     closed form, iteratively reweighted closed form, paper's flow
//   problem_builder.cc   the Ceres problem: which parameters are free, solving
//   pointing_cost.cc     the per-observation (autodiff) and batched (analytic) costs
//   outlier_refit.cc     robust solve, outlier classification, refit of the inliers
//   identifiability.cc   rank and undetermined combinations (plain Eigen)
//   covariance.cc        covariance, sigmas or the reasons, correlations
//   refine_summary.cc    the reports and every message
#include "eocal/refine.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include "base/parallel.h"
#include "estimation/covariance.h"
#include "estimation/identifiability.h"
#include "estimation/initial_guess.h"
#include "estimation/outlier_refit.h"
#include "estimation/problem_builder.h"
#include "estimation/refine_messages.h"
#include "estimation/reliability.h"

namespace eocal {

int RefineOptions::EveryCore() {
  return std::max(1, std::min<int>(std::thread::hardware_concurrency(), kMaxThreads));
}

bool RefineOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& e) {
    *error = e;
    return false;
  };
  if (!(sigma_arcsec > 0.0 && std::isfinite(sigma_arcsec))) return fail("sigma_arcsec must be > 0");
  if (!(sigma_range > 0.0 && std::isfinite(sigma_range)))
    return fail("sigma_range (--sigma_range_m) must be > 0");
  if (!(std::isfinite(loss_scale_arcsec) && loss_scale_arcsec >= 0.0))
    return fail("loss_scale_arcsec must be >= 0 (0: 3 x sigma_arcsec)");
  if (!(outlier_threshold >= 0.0 && std::isfinite(outlier_threshold)))
    return fail("outlier_threshold must be >= 0 (0: the w-test's family-wise critical value)");
  if (!(global_test_alpha > 0.0 && global_test_alpha < 1.0))
    return fail("global_test_alpha must be in (0, 1)");
  if (!(w_test_alpha > 0.0 && w_test_alpha < 1.0)) return fail("w_test_alpha must be in (0, 1)");
  if (!(test_power > 0.0 && test_power < 1.0)) return fail("test_power must be in (0, 1)");
  if (max_rejected < 0) return fail("max_rejected must be >= 0");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (num_threads < 1 || num_threads > kMaxThreads)
    return fail("num_threads (--threads) must be in [1, " + std::to_string(kMaxThreads) + "]");
  if (observations_per_block < 1) return fail("observations_per_block must be >= 1");
  if (!(rank_tolerance > 0.0 && rank_tolerance < 1.0))
    return fail("rank_tolerance must be in (0, 1)");
  if (!(max_translation_sigma_in_range_sigmas > 0.0) || !(max_angle_sigma_deg > 0.0))
    return fail("max_translation_sigma_in_range_sigmas and max_angle_sigma_deg must be > 0");
  if (AnyAxisTerm(terms) && initial_guess == InitialGuess::kGiven && initial_calibration &&
      initial_calibration->convention != AzimuthConvention::kNorthClockwise)
    return fail("axis terms are defined in the north_cw convention");
  for (int k : fixed.terms)
    if (!terms[k])
      return fail(std::string("--fix lists ") + TermName(k) +
                  ", which is not fitted (add it to "
                  "--terms, or drop it from --fix)");
  if (initial_guess == InitialGuess::kGiven && !initial_calibration)
    return fail("initial_guess is kGiven but initial_calibration is empty");
  if (initial_guess == InitialGuess::kClosedFormThenPaper && !paper_flow.IsValid(error))
    return false;
  bool any_free =
      !fixed.rotation || !fixed.pitch_offset ||
      std::any_of(fixed.translation.begin(), fixed.translation.end(), [](bool b) { return !b; });
  for (int k : terms) any_free = any_free || !fixed.terms[k];
  if (!any_free) return fail("every parameter is held fixed: nothing to estimate (shorten --fix)");
  return paper_flow.closed_form.IsValid(error);
}

bool RefineOptions::IsValidFor(const ObservationSet& set, std::string* error) const {
  if (!IsValid(error)) return false;
  if ((AnyAxisTerm(terms) || AnyFirstOrderTerm(terms)) &&
      set.convention != AzimuthConvention::kNorthClockwise) {
    *error =
        "axis terms (CA, NPAE, TF, TX) are defined in the north_cw azimuth convention: give the "
        "observations with --azimuth=north_cw";
    return false;
  }
  if ((terms[kTermNRX] || terms[kTermNRY]) && set.left_nasmyth) {
    *error =
        "NRX and NRY are known in TPOINT's form for a right Nasmyth focus (': ROTNR') only, and " +
        set.source_name + " is a left Nasmyth run (': ROTNL'): drop NRX and NRY (docs/terms.md)";
    return false;
  }
  if (AnyRangeTerm(terms) && !(use_ranges && set.AnyHasGimbalRange())) {
    *error = "the range terms RC and RS need laser ranges (gimbal_range_m): drop RC and RS";
    return false;
  }
  return true;
}

namespace {

using Clock = std::chrono::steady_clock;
using internal::PointingArray;
using internal::SolverState;

// Wall time of each phase, for RefineSummary::phase_seconds.
class PhaseTimer {
 public:
  void End(const char* name) {
    const auto now = Clock::now();
    phases_.emplace_back(name, std::chrono::duration<double>(now - last_).count());
    last_ = now;
  }
  double Total() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }
  const std::vector<std::pair<std::string, double>>& phases() const { return phases_; }

 private:
  std::vector<std::pair<std::string, double>> phases_;
  Clock::time_point start_ = Clock::now(), last_ = start_;
};

// Angles only: the laser ranges are not used anywhere (guess, fit, residuals).
ObservationSet WithoutRanges(const ObservationSet& input) {
  ObservationSet set = input;
  set.DropGimbalRanges();
  return set;
}

// What the fit and its tests leave (every phase but the residuals); the solver's arrays (a
// compact copy of every observation, the problem) are gone by then.
struct FitOutcome {
  std::string initial_guess;  // what the initial guess was
  Calibration initial_calibration;
  std::vector<std::string> setup_warnings;
  int num_masked = 0;
  internal::SolveLog solves;
  bool refit = false;  // the final fit is the least-squares refit of the inliers
  internal::OutlierClassification outliers;
  std::vector<bool> use;  // the observations of the final fit
  Calibration calibration;
  internal::Uncertainty uncertainty;  // its tangent refers to a state that is gone
  bool w_tested = false;
  internal::TestOutcome tests;
  internal::OutlierVerdict verdict;  // from the final fit
};

// The phases from the initial guess to the tests.
FitOutcome FitAndTest(const RefineOptions& options, const ObservationSet& set, PhaseTimer* timer) {
  const double weight_scale = WeightNormalization(set);  // one pass over the set, for both
  // The solver's view of the set (its trigonometry and scales; the rest read from the set).
  const std::unique_ptr<PointingArray> view =
      PointingArray::View(set.observations, set.reference_sigma, set.reference_sigma_vertical,
                          options.sigma_arcsec / kArcsecPerRad, options.sigma_range,
                          options.use_ranges, weight_scale, options.num_threads);
  const PointingArray& obs = *view;
  timer->End("validation and setup");

  FitOutcome out;
  out.initial_calibration =
      internal::ComputeInitialGuess(options, set, obs, weight_scale, &out.initial_guess);
  timer->End("initial guess");

  // Every reference a direction: the translation has no effect; it is held at its initial value.
  const bool directions_only = set.AllReferencesAreDirections();
  if (directions_only) out.setup_warnings.push_back(internal::DirectionsOnlyWarning());
  internal::FitState fit;
  if (options.fixed.pitch_offset_at_zero) out.initial_calibration.pitch_offset_deg = 0.0;
  fit.state = SolverState::FromCalibration(out.initial_calibration);
  fit.state.with_terms = fit.state.with_terms || AnyTerm(options.terms);
  for (int k : options.terms)
    if (IsFirstOrderTerm(k)) fit.state.AddFirstOrderTerm(k);
  const internal::ProblemBuilder builder(options, obs, set.convention, directions_only);
  const internal::Losses losses(options);
  // Masked observations (weight 0) are in no fit.
  std::vector<bool> fittable(obs.size());
  for (size_t i = 0; i < obs.size(); ++i) fittable[i] = !set.observations[i].masked();
  out.num_masked = static_cast<int>(std::count(fittable.begin(), fittable.end(), false));
  internal::RobustSolve(builder, obs, losses, fittable, &fit.state, &out.solves);
  timer->End("solve");

  internal::RefitOutcome refit = internal::RefitWithoutOutliers(
      options, builder, losses, obs, set.convention, fittable, &fit.state, &out.solves);
  out.refit = losses.refit;
  out.outliers = std::move(refit.outliers);
  fit.problem = std::move(refit.problem);
  fit.use = std::move(refit.use);
  timer->End("outliers and refit");

  fit.uncertainty = internal::AnalyzeUncertainty(options, builder, fit.problem.get(), obs, fit.use,
                                                 directions_only, set.convention, &fit.state);
  timer->End("identifiability and covariance");

  // The w-tests need the final fit to be least squares (no loss, or the refit of the inliers).
  if (options.compute_covariance && (losses.refit || !losses.robust) &&
      fit.uncertainty.tangent.size() > 0) {
    out.w_tested = true;
    out.tests = internal::TestAndSnoop(options, builder, obs, set.convention, directions_only, &fit,
                                       &out.solves);
    timer->End("w-tests and data snooping");
  }
  // Without the refit the classification is that of the final fit: again after data snooping.
  if (!losses.refit && !out.tests.rejected.empty()) {
    std::vector<bool> flags(obs.size());
    internal::ClassifyOutliers(options, obs, set.convention, fit.state, fit.use, &flags,
                               &out.outliers);
  }
  internal::FinalFitFlags final_fit;
  final_fit.fittable = &fittable;
  final_fit.use = &fit.use;
  final_fit.robust = losses.robust;
  final_fit.refit = losses.refit;
  final_fit.classification = &out.outliers;
  out.verdict = internal::JudgeOutliers(final_fit);
  out.calibration = fit.state.ToCalibration(set.convention);
  out.use = std::move(fit.use);
  out.uncertainty = std::move(fit.uncertainty);
  return out;
}

// The phase "residuals": residuals in the local frame with the outlier flags, and statistics over
// the observations the final fit used (without the refit, all of them: outliers are then only
// flagged).
struct FinalResiduals {
  std::vector<ObservationResidual> residuals;  // when options.compute_residuals
  ResidualStatistics statistics;
  double population_sd_arcsec = 0.0;  // TPOINT's
};

FinalResiduals ComputeFinalResiduals(const RefineOptions& options, const ObservationSet& set,
                                     const FitOutcome& fit) {
  const size_t n = set.observations.size();
  std::vector<bool> not_in_fit(n, false);
  for (size_t i = 0; i < n; ++i) not_in_fit[i] = !set.observations[i].masked() && !fit.use[i];
  FinalResiduals out;
  if (options.compute_residuals) {
    out.residuals =
        ComputeResiduals(fit.calibration, set, &out.statistics, options.num_threads, &not_in_fit);
    for (size_t i = 0; i < n; ++i) out.residuals[i].outlier = fit.verdict.is_outlier[i];
  } else {
    out.statistics =
        ComputeResidualStatistics(fit.calibration, set, &not_in_fit, options.num_threads);
  }
  // TPOINT's population SD: the sky residuals corrected for the number of determined parameters.
  const int rank = fit.uncertainty.rank;
  const int n_fit =
      static_cast<int>(std::count(not_in_fit.begin(), not_in_fit.end(), false)) - fit.num_masked;
  out.population_sd_arcsec =
      n_fit > rank
          ? out.statistics.sky_rms_arcsec * std::sqrt(static_cast<double>(n_fit) / (n_fit - rank))
          : std::nan("");
  return out;
}

// The summary of the phases, assembled once (Refine() adds their times).
RefineSummary SummaryOf(const FitOutcome& fit, const FinalResiduals& residuals,
                        int num_observations) {
  RefineSummary s;
  const internal::SolveLog& solves = fit.solves;
  s.termination = solves.termination;
  s.converged = solves.converged;
  s.num_iterations = solves.num_iterations;
  s.iteration_costs = solves.iteration_costs;
  s.initial_cost = solves.initial_cost;
  s.final_cost = solves.final_cost;
  s.num_observations = num_observations;
  s.num_masked = fit.num_masked;
  s.initial_guess = fit.initial_guess;
  s.initial_calibration = fit.initial_calibration;
  s.robust_scale = fit.outliers.robust_scale;
  s.residuals_look_non_normal = fit.verdict.residuals_look_non_normal;
  s.outlier_threshold = fit.outliers.threshold;
  s.num_outliers = fit.verdict.num_outliers;
  s.num_outliers_kept = fit.verdict.num_kept;
  const internal::Uncertainty& u = fit.uncertainty;
  s.num_free_parameters = u.num_free_parameters;
  s.rank = u.rank;
  s.num_residuals = u.num_residuals;
  s.redundancy = u.redundancy;
  s.variance_factor = u.variance_factor;
  s.global_test = u.global_test;
  s.undetermined = u.undetermined;
  s.weakly_determined = u.weakly_determined;
  s.strong_correlations = u.strong_correlations;
  s.terms = u.terms;
  s.warnings = fit.setup_warnings;
  for (const auto* w : {&fit.outliers.warnings, &fit.verdict.warnings, &u.warnings})
    s.warnings.insert(s.warnings.end(), w->begin(), w->end());
  s.w_tested = fit.w_tested;
  s.w_test = fit.tests.w_test;
  s.num_rejected = static_cast<int>(fit.tests.rejected.size());
  s.population_sd_arcsec = residuals.population_sd_arcsec;
  return s;
}

// The result of the phases, assembled once.
RefineResult ResultOf(FitOutcome* fit, FinalResiduals* residuals) {
  RefineResult r;
  r.calibration = fit->calibration;
  const internal::Uncertainty& u = fit->uncertainty;
  r.covariance = u.covariance;
  r.full_covariance = u.full_covariance;
  r.full_covariance_names = u.full_names;
  r.sigma = u.sigma;
  r.sigma_reason = u.sigma_reason;
  r.terms = u.terms;
  r.correlation = u.correlation;
  r.residuals = std::move(residuals->residuals);
  r.statistics = residuals->statistics;
  r.normalized_residual = std::move(fit->outliers.normalized_residual);
  r.rejected = fit->tests.rejected;
  return r;
}

}  // namespace

void Refine(const RefineOptions& options, const ObservationSet& input, RefineResult* result,
            RefineSummary* summary) {
  PhaseTimer timer;
  std::string error;
  if (!options.IsValidFor(input, &error)) throw Error("invalid refinement options: " + error);
  ValidateObservationsOnce(input);
  const bool drop_ranges = !options.use_ranges && input.AnyHasGimbalRange();
  const ObservationSet angles_only = drop_ranges ? WithoutRanges(input) : ObservationSet();
  const ObservationSet& set = drop_ranges ? angles_only : input;
  FitOutcome fit = FitAndTest(options, set, &timer);
  FinalResiduals residuals = ComputeFinalResiduals(options, set, fit);
  RefineSummary s = SummaryOf(fit, residuals, set.size());
  s.length_unit = set.length_unit;
  *result = ResultOf(&fit, &residuals);
  if (s.w_tested) internal::FillTests(fit.tests.tests, fit.tests.extremes, &s, result);
  timer.End("residuals");
  s.phase_seconds = timer.phases();
  s.seconds = timer.Total();
  if (summary != nullptr) *summary = std::move(s);
}

}  // namespace eocal

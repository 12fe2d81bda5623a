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
  if (!(outlier_threshold > 0.0)) return fail("outlier_threshold must be > 0");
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
  if (!(max_translation_sigma > 0.0) || !(max_angle_sigma_deg > 0.0))
    return fail("max_translation_sigma and max_angle_sigma_deg must be > 0");
  if (AnyAxisTerm(terms) && initial_guess == InitialGuess::kGiven && initial_calibration &&
      initial_calibration->convention != AzimuthConvention::kNorthClockwise)
    return fail("axis terms are defined in the north_cw convention");
  for (int k = 0; k < kNumTerms; ++k)
    if (fixed.terms[k] && !terms[k])
      return fail(std::string("--fix lists ") + TermName(k) +
                  ", which is not fitted (add it to "
                  "--terms, or drop it from --fix)");
  if (initial_guess == InitialGuess::kGiven && !initial_calibration)
    return fail("initial_guess is kGiven but initial_calibration is empty");
  if (initial_guess == InitialGuess::kClosedFormThenPaper && !paper_flow.IsValid(error))
    return false;
  return paper_flow.closed_form.IsValid(error);
}

bool RefineOptions::IsValidFor(const ObservationSet& set, std::string* error) const {
  if (!IsValid(error)) return false;
  if (AnyAxisTerm(terms) && set.convention != AzimuthConvention::kNorthClockwise) {
    *error =
        "axis terms (CA, NPAE, TF, TX) are defined in the north_cw azimuth convention: give the "
        "observations with --azimuth=north_cw";
    return false;
  }
  if (AnyRangeTerm(terms) && !(use_ranges && set.AnyHasGimbalRange())) {
    *error = "the range terms RC and RS need laser ranges (gimbal_range_m): drop RC and RS";
    return false;
  }
  bool any_free =
      !fixed.rotation || !fixed.pitch_offset ||
      std::any_of(fixed.translation.begin(), fixed.translation.end(), [](bool b) { return !b; });
  for (int k = 0; k < kNumTerms; ++k) any_free = any_free || (terms[k] && !fixed.terms[k]);
  if (!any_free) {
    *error = "every parameter is held fixed: nothing to estimate (shorten --fix)";
    return false;
  }
  return true;
}

namespace {

using Clock = std::chrono::steady_clock;
using internal::PointingArray;
using internal::SolverState;

// Wall time of each phase into RefineSummary::phase_seconds.
class PhaseTimer {
 public:
  explicit PhaseTimer(RefineSummary* summary) : summary_(summary) {}
  void End(const char* name) {
    const auto now = Clock::now();
    summary_->phase_seconds.emplace_back(name, std::chrono::duration<double>(now - last_).count());
    last_ = now;
  }
  double Total() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

 private:
  RefineSummary* summary_;
  Clock::time_point start_ = Clock::now(), last_ = start_;
};

// Angles only: the laser ranges are not used anywhere (guess, fit, residuals).
ObservationSet WithoutRanges(const ObservationSet& input) {
  ObservationSet set = input;
  set.DropGimbalRanges();
  return set;
}

// Identifiability, the variance factor and the covariance of the final problem.
// The tangent of the free coordinates and its unscaled covariance (the pseudo-inverse of the
// normal matrix), for the w-tests.
struct TangentUncertainty {
  internal::Tangent tangent;
  Eigen::MatrixXd normal_inverse;
};

TangentUncertainty AnalyzeUncertainty(const RefineOptions& options,
                                      const internal::ProblemBuilder& builder,
                                      ceres::Problem* problem, const PointingArray& obs,
                                      const std::vector<bool>& use, bool translation_has_no_effect,
                                      SolverState* state, RefineResult* result,
                                      RefineSummary* sum) {
  sum->weakly_determined.clear();
  sum->strong_correlations.clear();
  result->terms.clear();
  const internal::Tangent tangent = builder.FreeTangent(state);
  sum->num_free_parameters = tangent.size();
  double cost = 0.0;
  const Eigen::MatrixXd normal =
      internal::NormalMatrix(problem, tangent, options.num_threads, &cost);
  const internal::IdentifiabilityAnalysis analysis =
      internal::AnalyzeIdentifiability(normal, tangent.names, options.rank_tolerance);
  sum->rank = analysis.rank;
  sum->undetermined = analysis.undetermined;
  for (double sv : analysis.weak_singular_values)
    sum->warnings.push_back(internal::WeakCombinationWarning(sv));
  sum->num_residuals = 0;
  for (size_t i = 0; i < obs.size(); ++i)
    if (use[i]) sum->num_residuals += NumPointingResiduals(obs[i]);
  if (!analysis.undetermined.empty())
    sum->warnings.push_back(
        internal::UndeterminedWarning(sum->num_residuals, analysis.rank, tangent.size()));
  sum->redundancy = sum->num_residuals - analysis.rank;
  sum->variance_factor = sum->redundancy > 0 ? 2.0 * cost / sum->redundancy : 1.0;
  if (sum->redundancy <= 0) sum->warnings.push_back(internal::NoRedundancyWarning());
  sum->global_test =
      GlobalVarianceTest(sum->variance_factor, sum->redundancy, options.global_test_alpha);
  Eigen::MatrixXd cov;
  bool have_cov = false;
  if (options.compute_covariance && tangent.size() > 0) {
    cov = analysis.pseudo_inverse;  // the normal matrix's, from the identifiability analysis
    have_cov = cov.allFinite();
    if (!have_cov) sum->warnings.push_back(internal::CovarianceFailedWarning());
  }
  internal::UncertaintyInputs in;
  in.tangent = &tangent;
  in.analysis = &analysis;
  in.tangent_covariance = have_cov ? &cov : nullptr;
  in.variance_factor = sum->variance_factor;
  in.translation_has_no_effect = translation_has_no_effect;
  internal::FillUncertainty(options, *state, in, result, sum);
  return {tangent, analysis.pseudo_inverse};
}

// Baarda's w-tests of the final least-squares fit, with data snooping when asked: the
// observation of largest |w| beyond the critical value is left out, the problem solved again and
// the uncertainty analysed again, until none is beyond (internal::TestObservations).
void TestAndSnoop(const RefineOptions& options, const internal::ProblemBuilder& builder,
                  const PointingArray& obs, AzimuthConvention convention, bool directions_only,
                  std::unique_ptr<ceres::Problem>* problem, SolverState* state,
                  std::vector<bool>* use, TangentUncertainty* u, size_t warnings_mark,
                  RefineResult* result, RefineSummary* sum,
                  std::vector<internal::ObservationTest>* tests, internal::TestExtremes* extremes) {
  sum->w_tested = true;
  // Per-observation tests only when there are residuals to put them in.
  std::vector<internal::ObservationTest>* keep = options.compute_residuals ? tests : nullptr;
  std::vector<std::pair<int, internal::ObservationTest>> at_rejection;
  while (true) {
    sum->w_test = WTestCriticalValue(options.w_test_alpha, internal::NumTestedComponents(obs, *use),
                                     options.test_power);
    *extremes = internal::TestObservations(
        obs, convention, *state, u->tangent, u->normal_inverse, *use, sum->w_test,
        internal::TangentToParameters(*state, u->tangent, convention), options.num_threads, keep);
    const int worst = extremes->worst_abs_w > sum->w_test.critical_value ? extremes->worst : -1;
    if (worst < 0 || !options.data_snooping || sum->num_rejected >= options.max_rejected) break;
    (*use)[worst] = false;
    result->rejected.push_back(worst);
    if (keep != nullptr) {
      at_rejection.emplace_back(worst, (*tests)[worst]);
    }
    ++sum->num_rejected;
    *problem = builder.BuildAndSolve(state, *use, nullptr, sum);
    result->calibration = state->ToCalibration(convention);
    sum->warnings.resize(warnings_mark);  // the analysis' warnings are those of the last fit
    *u = AnalyzeUncertainty(options, builder, problem->get(), obs, *use, directions_only, state,
                            result, sum);
  }
  for (const auto& [i, test] : at_rejection) (*tests)[i] = test;
}

// Residuals in the local frame with the outlier flags; statistics over the observations the
// final fit used (without the refit, all of them: outliers are then only flagged).
void ComputeFinalResiduals(const RefineOptions& options, const ObservationSet& set, bool refit,
                           const std::vector<bool>& use, RefineResult* result, RefineSummary* sum) {
  const size_t n = set.observations.size();
  std::vector<bool> is_outlier(n), not_in_fit(n, false);
  for (size_t i = 0; i < n; ++i) {
    if (set.observations[i].masked()) continue;  // neither fitted nor an outlier
    // Without the refit, only the observations data snooping rejected are out of the fit.
    is_outlier[i] =
        !use[i] || (!refit && result->normalized_residual[i] > options.outlier_threshold);
    not_in_fit[i] = !use[i];
  }
  sum->num_outliers = static_cast<int>(std::count(is_outlier.begin(), is_outlier.end(), true));
  if (options.compute_residuals) {
    result->residuals = ComputeResiduals(result->calibration, set, &result->statistics,
                                         options.num_threads, &not_in_fit);
    for (size_t i = 0; i < n; ++i) result->residuals[i].outlier = is_outlier[i];
  } else {
    result->statistics =
        ComputeResidualStatistics(result->calibration, set, &not_in_fit, options.num_threads);
  }
  // TPOINT's population SD: the sky residuals corrected for the number of determined parameters.
  const int n_fit =
      static_cast<int>(std::count(not_in_fit.begin(), not_in_fit.end(), false)) - sum->num_masked;
  sum->population_sd_arcsec = n_fit > sum->rank
                                  ? result->statistics.sky_rms_arcsec *
                                        std::sqrt(static_cast<double>(n_fit) / (n_fit - sum->rank))
                                  : std::nan("");
}

// What the fit leaves for the residuals: the observations of the final fit and their tests.
struct FitOutcome {
  std::vector<bool> use;
  bool refit = false;  // the final fit is the least-squares refit of the inliers
  std::vector<internal::ObservationTest> tests;
  internal::TestExtremes extremes;
};

// The fit and its tests (every phase but the residuals). The solver's arrays (a compact copy of
// every observation, the problem) are local: they are gone before the residuals are made.
FitOutcome FitAndTest(const RefineOptions& options, const ObservationSet& set, RefineResult* result,
                      RefineSummary* sum, PhaseTimer* timer) {
  const double weight_scale = WeightNormalization(set);  // one pass over the set, for both
  // The solver's view of the set (its trigonometry and scales; the rest read from the set).
  const std::unique_ptr<PointingArray> view = PointingArray::View(
      set.observations, options.sigma_arcsec / kArcsecPerRad, options.sigma_range,
      options.use_ranges, weight_scale, options.num_threads);
  const PointingArray& obs = *view;
  timer->End("validation and setup");

  sum->initial_calibration =
      internal::ComputeInitialGuess(options, set, obs, weight_scale, &sum->initial_guess);
  timer->End("initial guess");

  // Every reference a direction: the translation has no effect; it is held at its initial value.
  const bool directions_only = set.AllReferencesAreDirections();
  if (directions_only) sum->warnings.push_back(internal::DirectionsOnlyWarning());
  SolverState state = SolverState::FromCalibration(sum->initial_calibration);
  state.with_terms = state.with_terms || AnyTerm(options.terms);
  const internal::ProblemBuilder builder(options, obs, set.convention, directions_only);
  const internal::Losses losses(options);
  // Masked observations (weight 0) are in no fit.
  std::vector<bool> fit(obs.size());
  for (size_t i = 0; i < obs.size(); ++i) fit[i] = !set.observations[i].masked();
  sum->num_masked = static_cast<int>(std::count(fit.begin(), fit.end(), false));
  internal::RobustSolve(builder, obs, losses, fit, &state, sum);
  timer->End("solve");

  FitOutcome out;
  out.refit = losses.refit;
  out.use = fit;
  std::unique_ptr<ceres::Problem> problem = internal::RefitWithoutOutliers(
      options, builder, losses, obs, fit, &state, &out.use, result, sum);
  result->calibration = state.ToCalibration(set.convention);
  timer->End("outliers and refit");

  const size_t warnings_mark = sum->warnings.size();
  TangentUncertainty u = AnalyzeUncertainty(options, builder, problem.get(), obs, out.use,
                                            directions_only, &state, result, sum);
  timer->End("identifiability and covariance");

  // The w-tests need the final fit to be least squares (no loss, or the refit of the inliers).
  if (options.compute_covariance && (losses.refit || !losses.robust) && u.tangent.size() > 0) {
    TestAndSnoop(options, builder, obs, set.convention, directions_only, &problem, &state, &out.use,
                 &u, warnings_mark, result, sum, &out.tests, &out.extremes);
    timer->End("w-tests and data snooping");
  }
  return out;
}

}  // namespace

void Refine(const RefineOptions& options, const ObservationSet& input, RefineResult* result,
            RefineSummary* summary) {
  RefineSummary local_summary;
  RefineSummary* sum = summary ? summary : &local_summary;
  *sum = RefineSummary();
  *result = RefineResult();
  PhaseTimer timer(sum);
  std::string error;
  if (!options.IsValidFor(input, &error)) throw Error("invalid refinement options: " + error);
  ValidateObservationsOnce(input);
  const bool drop_ranges = !options.use_ranges && input.AnyHasGimbalRange();
  const ObservationSet angles_only = drop_ranges ? WithoutRanges(input) : ObservationSet();
  const ObservationSet& set = drop_ranges ? angles_only : input;
  sum->num_observations = set.size();
  result->calibration.convention = set.convention;
  FitOutcome fit = FitAndTest(options, set, result, sum, &timer);

  ComputeFinalResiduals(options, set, fit.refit, fit.use, result, sum);
  if (sum->w_tested) internal::FillTests(fit.tests, fit.extremes, sum, result);
  timer.End("residuals");
  sum->seconds = timer.Total();
}

}  // namespace eocal

#include "estimation/covariance.h"

#include <ceres/manifold.h>

#include <algorithm>
#include <cmath>

#include "estimation/refine_messages.h"

namespace eocal {
namespace internal {
namespace {

// Euler-angle columns of the rotation tangent coordinate `axis` by central differences.
Eigen::Vector3d EulerDerivative(const SolverState& state, int axis, AzimuthConvention conv) {
  const double h = 1e-7;
  ceres::QuaternionManifold manifold;
  double delta[3] = {0, 0, 0};
  SolverState sp = state, sm = state;
  delta[axis] = h;
  manifold.Plus(state.q, delta, sp.q);
  delta[axis] = -h;
  manifold.Plus(state.q, delta, sm.q);
  const EulerXyzDeg ep = sp.ToCalibration(conv).Euler();
  const EulerXyzDeg em = sm.ToCalibration(conv).Euler();
  return Eigen::Vector3d(WrapDeg180(ep.roll_deg - em.roll_deg),
                         WrapDeg180(ep.pitch_deg - em.pitch_deg),
                         WrapDeg180(ep.yaw_deg - em.yaw_deg)) /
         (2 * h);
}

// The sigma of parameter k (deg or length unit) from the scaled covariance, or why there is none.
// *beyond_bound: estimable, but the sigma exceeds the practical bound.
ParameterSigma SigmaOfParameter(const RefineOptions& options, int k, const Eigen::MatrixXd& g,
                                const Eigen::MatrixXd& cov_params, const UncertaintyInputs& in,
                                bool* beyond_bound) {
  *beyond_bound = false;
  ParameterSigma s;
  const bool is_translation = k >= kTx && k <= kTz;
  if (options.fixed.IsFixed(k)) {
    s.reason = HeldFixedReason();
  } else if (is_translation && in.translation_has_no_effect) {
    s.reason = DirectionsOnlyTranslationReason();
  } else if (!in.analysis->IsEstimable(g.row(k).transpose())) {
    s.reason = UndeterminedReason();
  } else if (in.tangent_covariance == nullptr) {
    s.reason = NoCovarianceReason();
  } else {
    const double sigma = std::sqrt(std::max(cov_params(k, k), 0.0));
    const double bound = is_translation
                             ? options.max_translation_sigma_in_range_sigmas * options.sigma_range
                             : options.max_angle_sigma_deg;
    if (sigma > bound) {
      s.reason = SigmaBeyondBoundReason(sigma, is_translation, bound);
      *beyond_bound = true;
    } else {
      s.value = sigma;
    }
  }
  return s;
}

// A term's unit per solver unit: arcsec per rad for axis terms, 1 for RC, ppm for RS.
double TermUnit(int term) {
  return term < kNumAxisTerms || IsFirstOrderTerm(term) ? kArcsecPerRad
         : term == kTermRC                              ? 1.0
                                                        : 1e6;
}

// The tangent coordinate of a term, or -1 (held, or not fitted).
int TangentCoordinateOfTerm(const Tangent& t, int term) {
  const bool axis = term < kNumAxisTerms;
  int a = -1;
  for (int j = 0; j < t.size(); ++j) {
    const bool same = IsFirstOrderTerm(term) ? (t.block[j] == Tangent::kFirstOrderTerms &&
                                                t.names[j] == TermName(term))
                      : axis ? (t.block[j] == Tangent::kAxisTerms && t.index[j] == term)
                             : (t.block[j] == Tangent::kRangeTerms && t.index[j] == term - kTermRC);
    if (same) a = j;
  }
  return a;
}

// The estimate of a fitted term: value and sigma in its unit, or why there is no sigma.
TermEstimate EstimateOfTerm(const RefineOptions& options, int term, const SolverState& state,
                            const UncertaintyInputs& in) {
  TermEstimate e;
  e.term = term;
  const bool axis = term < kNumAxisTerms;
  const double unit = TermUnit(term);
  if (IsFirstOrderTerm(term)) {
    for (size_t k = 0; k < state.first_order_ids.size(); ++k)
      if (state.first_order_ids[k] == term) e.value = state.first_order[k] * unit;
  } else {
    e.value = (axis ? state.terms[term] : state.range_terms[term - kTermRC]) * unit;
  }
  e.spelling = options.terms.Spelling(term);
  if (options.fixed.terms[term]) {
    e.sigma.reason = HeldFixedReason();
    return e;
  }
  const int a = TangentCoordinateOfTerm(*in.tangent, term);
  if (a < 0 || !in.analysis->IsCoordinateDetermined(a)) {
    e.sigma.reason = UndeterminedReason();
  } else if (in.tangent_covariance == nullptr) {
    e.sigma.reason = NoCovarianceReason();
  } else {
    e.sigma.value =
        std::sqrt(std::max(0.0, (*in.tangent_covariance)(a, a) * in.variance_factor)) * unit;
  }
  return e;
}

// Correlations above 0.9 between a term and any other fitted quantity (tangent space).
void WarnTermCorrelations(const UncertaintyInputs& in, Uncertainty* summary) {
  if (in.tangent_covariance == nullptr) return;
  const Eigen::MatrixXd& c = *in.tangent_covariance;
  const Tangent& t = *in.tangent;
  for (int a = 0; a < t.size(); ++a) {
    for (int b = a + 1; b < t.size(); ++b) {
      if (t.block[a] < Tangent::kAxisTerms && t.block[b] < Tangent::kAxisTerms) continue;
      const double den = std::sqrt(c(a, a) * c(b, b));
      const double corr = den > 0 ? c(a, b) / den : 0.0;
      if (std::abs(corr) > 0.9)
        summary->warnings.push_back(TermCorrelationWarning(t.names[a], t.names[b], corr));
    }
  }
}

void FillCorrelations(const Eigen::MatrixXd& cov_params, Uncertainty* result) {
  Uncertainty* summary = result;
  for (int a = 0; a < kNumParameters; ++a) {
    for (int b = 0; b < kNumParameters; ++b) {
      if (!result->sigma[a] || !result->sigma[b]) continue;
      result->covariance(a, b) = cov_params(a, b);
      const double den = *result->sigma[a] * *result->sigma[b];
      result->correlation(a, b) = den > 0 ? cov_params(a, b) / den : (a == b ? 1.0 : 0.0);
    }
  }
  for (int a = 0; a < kNumParameters; ++a)
    for (int b = a + 1; b < kNumParameters; ++b)
      if (result->sigma[a] && result->sigma[b] && std::abs(result->correlation(a, b)) > 0.9)
        summary->strong_correlations.push_back({a, b, result->correlation(a, b)});
  if (!summary->strong_correlations.empty())
    summary->warnings.push_back(
        StrongCorrelationsWarning(static_cast<int>(summary->strong_correlations.size())));
}

// The covariance of the 7 parameters and the fitted terms together: the parameters' Jacobian `g`
// with a row per fitted term (its tangent coordinate in its unit), NaN where there is no sigma.
void FillFullCovariance(const Eigen::MatrixXd& g, const UncertaintyInputs& in,
                        Uncertainty* result) {
  const int n = kNumParameters + static_cast<int>(result->terms.size());
  result->full_names.clear();
  for (int k = 0; k < kNumParameters; ++k) result->full_names.push_back(ParameterName(k));
  Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(n, in.tangent->size());
  jac.topRows(kNumParameters) = g;
  std::vector<bool> has_sigma(n, false);
  for (int k = 0; k < kNumParameters; ++k) has_sigma[k] = result->sigma[k].has_value();
  for (size_t e = 0; e < result->terms.size(); ++e) {
    const int term = result->terms[e].term, row = kNumParameters + static_cast<int>(e);
    result->full_names.push_back(TermName(term));
    has_sigma[row] = result->terms[e].sigma.value.has_value();
    const int a = TangentCoordinateOfTerm(*in.tangent, term);
    if (a >= 0) jac(row, a) = TermUnit(term);
  }
  result->full_covariance = Eigen::MatrixXd::Constant(n, n, std::nan(""));
  if (in.tangent_covariance == nullptr) return;
  const Eigen::MatrixXd c = jac * *in.tangent_covariance * jac.transpose() * in.variance_factor;
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      if (has_sigma[a] && has_sigma[b]) result->full_covariance(a, b) = c(a, b);
}

// Sigmas (or reasons), covariance and correlation of the 7 parameters; the terms with their
// sigmas; the correlation warnings.
void FillUncertainty(const RefineOptions& options, const SolverState& state,
                     AzimuthConvention convention, const UncertaintyInputs& in,
                     Uncertainty* result) {
  Uncertainty* summary = result;
  const Eigen::MatrixXd g = TangentToParameters(state, *in.tangent, convention);
  const Eigen::MatrixXd cov_params =
      in.tangent_covariance != nullptr
          ? Eigen::MatrixXd(g * *in.tangent_covariance * g.transpose() * in.variance_factor)
          : Eigen::MatrixXd::Constant(kNumParameters, kNumParameters, std::nan(""));
  for (int k = 0; k < kNumParameters; ++k) {
    bool beyond_bound = false;
    const ParameterSigma s = SigmaOfParameter(options, k, g, cov_params, in, &beyond_bound);
    result->sigma[k] = s.value;
    result->sigma_reason[k] = s.reason;
    if (beyond_bound)
      summary->weakly_determined.push_back(std::string(ParameterName(k)) + ": " + s.reason);
  }
  for (int k : options.terms) {
    result->terms.push_back(EstimateOfTerm(options, k, state, in));
    const std::optional<double> t = result->terms.back().t_statistic();
    if (t && std::abs(*t) < 2.0)
      summary->warnings.push_back(TermNotSignificantWarning(TermName(k), *t));
  }
  WarnTermCorrelations(in, summary);
  FillCorrelations(cov_params, result);
  FillFullCovariance(g, in, result);
}

}  // namespace

Eigen::MatrixXd NormalMatrix(ceres::Problem* problem, const Tangent& tangent, int num_threads,
                             double* cost) {
  const int nt = tangent.size();
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = tangent.blocks;
  eo.num_threads = num_threads;
  std::vector<double> residuals;
  ceres::CRSMatrix jac;
  problem->Evaluate(eo, cost, &residuals, nullptr, nt > 0 ? &jac : nullptr);
  Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(nt, nt);
  if (nt == 0) return normal;
  for (int row = 0; row < jac.num_rows; ++row)
    for (int a = jac.rows[row]; a < jac.rows[row + 1]; ++a)
      for (int b = jac.rows[row]; b < jac.rows[row + 1]; ++b)
        normal(jac.cols[a], jac.cols[b]) += jac.values[a] * jac.values[b];
  return normal;
}

Eigen::MatrixXd TangentToParameters(const SolverState& state, const Tangent& tangent,
                                    AzimuthConvention convention) {
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(kNumParameters, tangent.size());
  for (int a = 0; a < tangent.size(); ++a) {
    if (tangent.block[a] == Tangent::kRotation) {
      g.block<3, 1>(kRoll, a) = EulerDerivative(state, tangent.index[a], convention);
    } else if (tangent.block[a] == Tangent::kTranslation) {
      g(kTx + tangent.index[a], a) = 1.0;
    } else if (tangent.block[a] == Tangent::kPitchOffset) {
      g(kPitchOffset, a) = kDegPerRad;
    }
  }
  return g;
}

Uncertainty AnalyzeUncertainty(const RefineOptions& options, const ProblemBuilder& builder,
                               ceres::Problem* problem, const PointingArray& obs,
                               const std::vector<bool>& use, bool translation_has_no_effect,
                               AzimuthConvention convention, SolverState* state) {
  Uncertainty u;
  u.tangent = builder.FreeTangent(state);
  u.num_free_parameters = u.tangent.size();
  double cost = 0.0;
  const Eigen::MatrixXd normal = NormalMatrix(problem, u.tangent, options.num_threads, &cost);
  const IdentifiabilityAnalysis analysis =
      AnalyzeIdentifiability(normal, u.tangent.names, options.rank_tolerance);
  u.rank = analysis.rank;
  u.undetermined = analysis.undetermined;
  for (double sv : analysis.weak_singular_values) u.warnings.push_back(WeakCombinationWarning(sv));
  for (size_t i = 0; i < obs.size(); ++i)
    if (use[i]) u.num_residuals += NumPointingResiduals(obs[i]);
  if (!analysis.undetermined.empty())
    u.warnings.push_back(UndeterminedWarning(u.num_residuals, analysis.rank, u.tangent.size()));
  u.redundancy = u.num_residuals - analysis.rank;
  u.variance_factor = u.redundancy > 0 ? 2.0 * cost / u.redundancy : 1.0;
  if (u.redundancy <= 0) u.warnings.push_back(NoRedundancyWarning());
  u.global_test = GlobalVarianceTest(u.variance_factor, u.redundancy, options.global_test_alpha);
  Eigen::MatrixXd cov;
  bool have_cov = false;
  if (options.compute_covariance && u.tangent.size() > 0) {
    cov = analysis.pseudo_inverse;  // the normal matrix's, from the identifiability analysis
    have_cov = cov.allFinite();
    if (!have_cov) u.warnings.push_back(CovarianceFailedWarning());
  }
  UncertaintyInputs in;
  in.tangent = &u.tangent;
  in.analysis = &analysis;
  in.tangent_covariance = have_cov ? &cov : nullptr;
  in.variance_factor = u.variance_factor;
  in.translation_has_no_effect = translation_has_no_effect;
  FillUncertainty(options, *state, convention, in, &u);
  u.normal_inverse = analysis.pseudo_inverse;
  return u;
}

}  // namespace internal
}  // namespace eocal

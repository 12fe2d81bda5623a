// RefineSummary's reports and every message of the refinement (refine_messages.h): the summary
// holds typed fields, and text is made only here.
#include <cmath>
#include <cstdio>
#include <sstream>

#include "eocal/refine.h"
#include "estimation/refine_messages.h"

namespace eocal {
namespace internal {

std::string HeldFixedReason() { return "held fixed"; }
std::string NotFittedReason() { return "not fitted"; }
std::string NoCovarianceReason() { return "no covariance"; }
std::string UndeterminedReason() {
  return "not determined by the data: it is part of an undetermined combination (see "
         "identifiability)";
}
std::string DirectionsOnlyTranslationReason() {
  return "not determined: every reference is a direction (target at infinity), on which the "
         "translation has no effect";
}

std::string SigmaBeyondBoundReason(double sigma, bool is_translation, double bound) {
  char buf[320];
  std::snprintf(buf, sizeof(buf), "not determined: its one-sigma %.3g %s exceeds the bound %.3g%s",
                sigma, is_translation ? "(length unit)" : "deg", bound,
                is_translation ? "; the targets are too far (or too few) for the sensor offset "
                                 "to show in the angles, and no laser range pins it down"
                               : "; the data barely constrain it");
  return buf;
}

std::string DirectionsOnlyWarning() {
  return "every reference is a direction: the translation has no effect and is held fixed";
}

std::string WeakCombinationWarning(double rel_sv) {
  char buf[200];
  std::snprintf(buf, sizeof(buf),
                "a parameter combination is only weakly determined (relative singular value "
                "%.2e): expect large sigmas and correlations",
                rel_sv);
  return buf;
}

std::string UndeterminedWarning(int num_residuals, int rank, int num_free) {
  return "the data do not determine every parameter (" + std::to_string(num_residuals) +
         " residuals, rank " + std::to_string(rank) + " of " + std::to_string(num_free) +
         "): add targets, laser ranges, or a spread in range and elevation, or fix parameters "
         "with --fix";
}

std::string NoRedundancyWarning() {
  return "no redundancy (as many residuals as determined parameters): the covariance is the a "
         "priori one, from the given sigmas";
}

std::string CovarianceFailedWarning() { return "ceres::Covariance failed: no covariance reported"; }

std::string TermNotSignificantWarning(const std::string& term, double t) {
  char buf[200];
  std::snprintf(buf, sizeof(buf),
                "%s is not significant (t = %.1f): the data barely determine it; consider leaving "
                "it out",
                term.c_str(), t);
  return buf;
}

std::string TermCorrelationWarning(const std::string& a, const std::string& b, double corr) {
  char buf[240];
  std::snprintf(buf, sizeof(buf),
                "%s and %s are strongly correlated (%.3f): hard to separate (observe both faces, "
                "or a wider elevation range)",
                a.c_str(), b.c_str(), corr);
  return buf;
}

std::string ParameterCorrelationWarning(const std::string& a, const std::string& b, double corr) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), "%s and %s are strongly correlated (%.3f)", a.c_str(), b.c_str(),
                corr);
  return buf;
}

std::string StrongCorrelationsWarning(int num_pairs) {
  return std::to_string(num_pairs) +
         " pair(s) of parameters are strongly correlated (|r| > 0.9): listed in the JSON "
         "(refinement.strong_correlations) and with --v=1";
}

std::string OutliersKeptWarning(int flagged) {
  return std::to_string(flagged) +
         " observation(s) look like outliers (beyond the outlier threshold) but the loss is "
         "'none': they were kept in the fit; use --data_snooping to remove them, "
         "or a robust loss (--loss=cauchy)";
}

std::string NonNormalResidualsWarning(int flagged, int n) {
  return "the residuals are far from normal under a plain least-squares loss (" +
         std::to_string(flagged) + " of " + std::to_string(n) +
         " observations of the final fit are outliers): the estimate is pulled by blunders and "
         "is not usable as is; use --data_snooping or --loss=cauchy (the default)";
}

std::string OutlierSetChangingWarning() {
  return "the outlier set was still changing after 3 refits";
}

}  // namespace internal

std::vector<std::string> RefineSummary::UnusableReasons() const {
  std::vector<std::string> reasons;
  if (!converged)
    reasons.push_back("not converged (" + termination +
                      "): raise --max_iterations, or look for blunders");
  if (!IsFullyDetermined())
    reasons.push_back("rank deficient: " + std::to_string(num_free_parameters - rank) + " of " +
                      std::to_string(num_free_parameters) +
                      " free parameter combinations are not determined by the data (see "
                      "identifiability); hold them with --fix or add observations");
  for (const std::string& w : weakly_determined)
    reasons.push_back("not determined in practice: " + w);
  if (residuals_look_non_normal)
    reasons.push_back("blunder-pulled: a least-squares fit with " +
                      std::to_string(num_outliers_kept) +
                      " outliers kept; use --data_snooping or a robust loss (--loss=cauchy)");
  const double sigma0 = std::sqrt(variance_factor);
  if (redundancy > 0 && sigma0 > kMaxUsableSigma0) {
    char text[320];
    std::snprintf(text, sizeof(text),
                  "the residuals are %.1f times the a priori sigmas (sigma0; the global test "
                  "rejects by more than a factor %.0f): a missing term, blunders, or sigmas "
                  "that are too small (--sigma_arcsec, --sigma_range_m)",
                  sigma0, kMaxUsableSigma0);
    reasons.push_back(text);
  }
  return reasons;
}

std::string RefineSummary::BriefReport() const {
  char buf[512];
  // The counts of the one outlier verdict: masked, out of the fit, and kept in it.
  std::string counts = std::to_string(num_outliers) + " outliers";
  if (num_outliers_kept > 0)
    counts += ", " + std::to_string(num_outliers_kept) + " kept in the fit";
  if (num_masked > 0) counts = std::to_string(num_masked) + " masked, " + counts;
  std::snprintf(buf, sizeof(buf),
                "ceres refinement: %s, %d observations (%s), cost %.6g -> %.6g, "
                "%d iterations, %.3f s, rank %d/%d%s",
                converged ? "converged" : "NOT converged", num_observations, counts.c_str(),
                initial_cost, final_cost, num_iterations, seconds, rank, num_free_parameters,
                IsFullyDetermined() ? "" : " (NOT all parameters determined)");
  return buf;
}

namespace {

std::string Fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

std::string TermLine(const TermEstimate& t, const std::string& length_unit) {
  const std::string unit_text = UnitText(InfoOfTerm(t.term), length_unit);
  const char* unit = unit_text.c_str();
  char buf[200];
  if (!t.sigma.value) {
    std::snprintf(buf, sizeof(buf), "%s = %s %s (%s)", t.name(), FormatTermNumber(t.value).c_str(),
                  unit, t.sigma.reason.c_str());
  } else {
    std::snprintf(buf, sizeof(buf), "%s = %s +- %s %s (t = %.1f)", t.name(),
                  FormatTermNumber(t.value).c_str(), FormatTermNumber(*t.sigma.value).c_str(), unit,
                  t.t_statistic().value_or(0.0));
  }
  return buf;
}

}  // namespace

std::string RefineSummary::CorrelationList() const {
  std::string s;
  for (const Correlation& c : strong_correlations)
    s += std::string(s.empty() ? "" : ", ") + ParameterName(c.a) + "-" + ParameterName(c.b) + " " +
         Fixed(c.value, 3);
  return s;
}

std::string RefineSummary::FullReport() const {
  std::ostringstream s;
  s << BriefReport() << "\n";
  s << "  initial guess: " << initial_guess << "\n";
  s << "  termination: " << termination << "\n";
  s << "  residuals: " << num_residuals << ", redundancy " << redundancy
    << ", a posteriori variance factor " << variance_factor << " (sigma0 "
    << std::sqrt(variance_factor) << ")\n";
  s << "  robust scale of the whitened residuals: " << robust_scale << "\n";
  if (global_test.redundancy > 0)
    s << "  global test (alpha " << global_test.alpha
      << "): r sigma0^2 = " << Fixed(global_test.statistic, 1) << " in ["
      << Fixed(global_test.lower, 1) << ", " << Fixed(global_test.upper, 1) << "]: "
      << (global_test.accepted ? "accepted" : "REJECTED (the a priori sigmas or the model are off)")
      << "\n";
  if (w_tested) {
    s << "  w-test (alpha " << w_test.alpha << " family-wise over " << w_test.num_tests
      << " components, critical |w| " << Fixed(w_test.critical_value, 2)
      << "): " << num_beyond_critical << " beyond";
    if (num_rejected > 0) s << "; data snooping rejected " << num_rejected;
    s << "\n  reliability (power " << w_test.power << ", delta0 " << Fixed(w_test.delta0, 2)
      << "): smallest redundancy number " << Fixed(min_redundancy, 3) << ", largest MDB "
      << Fixed(max_mdb_arcsec, 1) << " arcsec, largest bias-to-noise ratio " << Fixed(max_bnr, 2)
      << "\n  external reliability (largest shift from an undetected bias of one MDB):";
    for (int k = 0; k < kNumParameters; ++k) {
      if (!(max_parameter_effect[k] > 0.0)) continue;  // held, or without effect
      const bool angle = InfoOfParameter(k).kind != ParameterKind::kTranslation;
      s << " " << ParameterName(k) << " "
        << Fixed(max_parameter_effect[k] * (angle ? 3600.0 : 1.0), angle ? 2 : 4)
        << (angle ? std::string("\"") : " " + length_unit);
    }
    s << "\n";
  }
  if (undetermined.empty()) {
    s << "  identifiability: all " << num_free_parameters << " free parameters are determined\n";
  } else {
    s << "  identifiability: the data determine " << rank << " of " << num_free_parameters
      << " free parameter combinations; undetermined:\n";
    for (const std::string& u : undetermined) s << "    " << u << "\n";
  }
  for (const std::string& w : weakly_determined) s << "  not determined in practice: " << w << "\n";
  for (const TermEstimate& t : terms) s << "  term " << TermLine(t, length_unit) << "\n";
  if (std::isfinite(population_sd_arcsec))
    s << "  population SD (sky residuals, dof-corrected): " << population_sd_arcsec << " arcsec\n";
  for (const std::string& w : warnings) s << "  warning: " << w << "\n";
  s << "  time (ms):";
  for (size_t k = 0; k < phase_seconds.size(); ++k)
    s << (k ? ", " : " ") << phase_seconds[k].first << " "
      << Fixed(phase_seconds[k].second * 1e3, 2);
  s << "\n";
  return s.str();
}

}  // namespace eocal

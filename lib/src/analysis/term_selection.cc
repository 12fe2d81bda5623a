#include "eocal/term_selection.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "eocal/error.h"
#include "eocal/first_order_terms.h"

namespace eocal {

const char* TermSelectionActionName(TermSelectionStep::Action action) {
  switch (action) {
    case TermSelectionStep::Action::kStart:
      return "start";
    case TermSelectionStep::Action::kEnter:
      return "enter";
    case TermSelectionStep::Action::kLeave:
      return "leave";
    case TermSelectionStep::Action::kHoldOut:
      return "hold out";
    case TermSelectionStep::Action::kStop:
      return "stop";
  }
  return "?";
}

std::string SelectedTermsText(const TermSet& terms) {
  std::string out;
  for (int k : terms) out += std::string(out.empty() ? "" : " ") + terms.Spelling(k);
  return out.empty() ? "none" : out;
}

TermSet DefaultTermCandidates(const RefineOptions& base, const ObservationSet& set,
                              int max_harmonic_frequency) {
  TermSet c;
  if (set.convention == AzimuthConvention::kNorthClockwise) {
    for (int k = kTermCA; k <= kTermTX; ++k) c.Set(k);
    for (char result : {'A', 'E', 'S'})
      for (char function : {'S', 'C'})
        for (char coordinate : {'A', 'E'})
          for (int f = 1; f <= max_harmonic_frequency; ++f) {
            HarmonicTerm h;
            h.result = result;
            h.components.push_back({function, coordinate, f});
            c.Set(HarmonicTermId(h));
          }
    for (int k = kTermACEC; k <= kTermECES; ++k) c.Set(k);
  }
  if (base.use_ranges && set.AnyHasGimbalRange()) c.Set(kTermRC), c.Set(kTermRS);
  return c;
}

namespace {

struct Fit {
  RefineResult result;
  RefineSummary summary;
  double bic = 0.0;
};

// One plain least-squares fit of `terms` on the selection's observations.
Fit FitTerms(const RefineOptions& ls, const ObservationSet& set, const TermSet& terms) {
  RefineOptions o = ls;
  o.terms = terms;
  Fit f;
  Refine(o, set, &f.result, &f.summary);
  const double n = f.summary.num_residuals;
  const double chi2 = f.summary.variance_factor * f.summary.redundancy;
  f.bic = n * std::log(std::max(chi2, 1e-300) / n) + f.summary.rank * std::log(n);
  return f;
}

double AbsT(const Fit& f, int term) {
  const TermEstimate* e = FindTermEstimate(f.result.terms, term);
  const std::optional<double> t = e ? e->t_statistic() : std::nullopt;
  return t ? std::abs(*t) : 0.0;
}

std::string Format(const char* format, double a, double b = 0.0) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), format, a, b);
  return buf;
}

// The row of `name` in a fit's covariance of every fitted quantity, or -1.
int CovarianceRow(const RefineResult& r, const std::string& name) {
  for (size_t k = 0; k < r.full_covariance_names.size(); ++k)
    if (r.full_covariance_names[k] == name) return static_cast<int>(k);
  return -1;
}

// True when `term` is correlated beyond max_correlation with a term of `model` (*with_what names
// it), in the covariance of `joint`, the fit of the model with `term`: one fit, one sigma0.
bool CorrelatedWithModel(const Fit& joint, const TermSet& model, int term, double max_correlation,
                         std::string* with_what) {
  const Eigen::MatrixXd& c = joint.result.full_covariance;
  const int a = CovarianceRow(joint.result, TermName(term));
  if (a < 0) return false;
  for (int k : model) {
    const int b = CovarianceRow(joint.result, TermName(k));
    if (b < 0 || !(c(a, a) > 0.0) || !(c(b, b) > 0.0)) continue;
    const double rho = std::abs(c(a, b)) / std::sqrt(c(a, a) * c(b, b));
    if (rho > max_correlation) {
      *with_what = std::string(TermName(k)) + Format(" (correlation %.3f)", rho);
      return true;
    }
  }
  return false;
}

}  // namespace

TermSelection SelectTerms(const RefineOptions& base, const ObservationSet& set,
                          const TermSelectionOptions& options) {
  TermSelection out;
  out.candidates = options.candidates;
  if (!AnyTerm(out.candidates))
    out.candidates = DefaultTermCandidates(base, set, options.max_harmonic_frequency);
  // The base fit (the user's loss) decides the inliers; the selection compares plain
  // least-squares fits on them.
  RefineOptions b = base;
  b.terms = TermSet{};
  b.fixed.terms = TermSet{};
  b.compute_residuals = true;
  RefineResult base_result;
  RefineSummary base_summary;
  Refine(b, set, &base_result, &base_summary);
  // The observations the base fit left out (the outliers of a robust fit with the refit, those
  // data snooping rejected) are left out of every candidate fit; a plain fit's flagged outliers
  // stay, as they stay in its fit.
  // The candidates are fitted on a copy of the others only (no masked ones either: they are in
  // no fit), so that its solver arrays have one weight again and are no larger than needed.
  const bool refit = b.loss != LossType::kNone && b.refit_without_outliers;
  std::vector<char> keep(set.observations.size());
  for (size_t i = 0; i < keep.size(); ++i) {
    const ObservationResidual& r = base_result.residuals[i];
    keep[i] = !r.masked && !(r.rejected || (refit && r.outlier));
  }
  base_result = RefineResult();  // its residuals are not needed again
  const ObservationSet inliers = set.Subset(keep);
  out.num_observations = inliers.size();
  RefineOptions ls = b;
  ls.loss = LossType::kNone;
  ls.compute_residuals = false;
  ls.data_snooping = false;

  TermSet model{}, held{};
  Fit current = FitTerms(ls, inliers, model);
  out.path.push_back({TermSelectionStep::Action::kStart, -1, current.bic, 0.0,
                      current.result.statistics.sky_rms_arcsec, "the 7 parameters"});
  for (int round = 0; round < 2 * out.candidates.size(); ++round) {
    int best = -1;
    Fit best_fit;
    for (int k : out.candidates) {
      if (model[k] || held[k]) continue;
      TermSet trial = model;
      trial[k] = true;
      Fit f = FitTerms(ls, inliers, trial);
      if (AbsT(f, k) < options.t_threshold || f.bic >= current.bic) continue;
      if (best < 0 || f.bic < best_fit.bic) best = k, best_fit = std::move(f);
    }
    if (best < 0) break;
    std::string with;
    if (CorrelatedWithModel(best_fit, model, best, options.max_correlation, &with)) {
      held[best] = true;
      out.path.push_back({TermSelectionStep::Action::kHoldOut, best, current.bic,
                          AbsT(best_fit, best), current.result.statistics.sky_rms_arcsec,
                          "too correlated with " + with + " to separate"});
      continue;
    }
    model.Set(best);
    out.path.push_back({TermSelectionStep::Action::kEnter, best, best_fit.bic, AbsT(best_fit, best),
                        best_fit.result.statistics.sky_rms_arcsec,
                        Format("BIC %.1f -> %.1f", current.bic, best_fit.bic) +
                            Format(", |t| %.1f", AbsT(best_fit, best))});
    current = std::move(best_fit);
    // Backward: the least significant term leaves while one is below the threshold.
    while (true) {
      int weakest = -1;
      for (int k : model)
        if (weakest < 0 || AbsT(current, k) < AbsT(current, weakest)) weakest = k;
      if (weakest < 0 || AbsT(current, weakest) >= options.t_threshold) break;
      const double t = AbsT(current, weakest);
      model.Set(weakest, false);
      held[weakest] = true;  // not offered again: the path stays finite
      current = FitTerms(ls, inliers, model);
      out.path.push_back({TermSelectionStep::Action::kLeave, weakest, current.bic, t,
                          current.result.statistics.sky_rms_arcsec,
                          Format("|t| %.1f below %.1f", t, options.t_threshold)});
    }
  }
  out.selected = model;
  out.path.push_back(
      {TermSelectionStep::Action::kStop, -1, current.bic, 0.0,
       current.result.statistics.sky_rms_arcsec,
       "no candidate lowers the BIC with |t| >= " + Format("%.1f", options.t_threshold)});
  return out;
}

}  // namespace eocal

#include "eocal/term_selection.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "eocal/error.h"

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
  for (int k = 0; k < kNumTerms; ++k)
    if (terms[k]) out += std::string(out.empty() ? "" : " ") + TermName(k);
  return out.empty() ? "none" : out;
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

// True when `term` is correlated beyond max_correlation with a term of `model` (*with_what names
// it): the pairwise correlation from the fits of `term` alone and with each model term.
bool CorrelatedWithModel(const RefineOptions& ls, const ObservationSet& set, const TermSet& model,
                         int term, double max_correlation, std::string* with_what) {
  // The variance inflation of `term` when each model term is added: sigma_with^2 / sigma_alone^2
  // = 1 / (1 - rho^2) for a pair, so rho^2 = 1 - sigma_alone^2 / sigma_with^2.
  TermSet alone{};
  alone[term] = true;
  const Fit a = FitTerms(ls, set, alone);
  const TermEstimate* ea = FindTermEstimate(a.result.terms, term);
  for (int k = 0; k < kNumTerms; ++k) {
    if (!model[k]) continue;
    TermSet pair = alone;
    pair[k] = true;
    const Fit p = FitTerms(ls, set, pair);
    const TermEstimate* ep = FindTermEstimate(p.result.terms, term);
    if (!ea || !ep || !ea->sigma.value || !ep->sigma.value || *ep->sigma.value <= 0) continue;
    const double ratio = *ea->sigma.value / *ep->sigma.value;
    const double rho = std::sqrt(std::max(0.0, 1.0 - ratio * ratio));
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
  if (!AnyTerm(out.candidates)) {
    const bool axis = set.convention == AzimuthConvention::kNorthClockwise;
    const bool ranges = base.use_ranges && set.AnyHasGimbalRange();
    for (int k = kTermCA; k <= kTermTX; ++k) out.candidates[k] = axis;
    out.candidates[kTermRC] = out.candidates[kTermRS] = ranges;
  }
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
  for (int round = 0; round < 2 * kNumTerms; ++round) {
    int best = -1;
    Fit best_fit;
    for (int k = 0; k < kNumTerms; ++k) {
      if (!out.candidates[k] || model[k] || held[k]) continue;
      TermSet trial = model;
      trial[k] = true;
      Fit f = FitTerms(ls, inliers, trial);
      if (AbsT(f, k) < options.t_threshold || f.bic >= current.bic) continue;
      if (best < 0 || f.bic < best_fit.bic) best = k, best_fit = std::move(f);
    }
    if (best < 0) break;
    std::string with;
    if (CorrelatedWithModel(ls, inliers, model, best, options.max_correlation, &with)) {
      held[best] = true;
      out.path.push_back({TermSelectionStep::Action::kHoldOut, best, current.bic,
                          AbsT(best_fit, best), current.result.statistics.sky_rms_arcsec,
                          "too correlated with " + with + " to separate"});
      continue;
    }
    model[best] = true;
    out.path.push_back({TermSelectionStep::Action::kEnter, best, best_fit.bic, AbsT(best_fit, best),
                        best_fit.result.statistics.sky_rms_arcsec,
                        Format("BIC %.1f -> %.1f", current.bic, best_fit.bic) +
                            Format(", |t| %.1f", AbsT(best_fit, best))});
    current = std::move(best_fit);
    // Backward: the least significant term leaves while one is below the threshold.
    while (true) {
      int weakest = -1;
      for (int k = 0; k < kNumTerms; ++k)
        if (model[k] && (weakest < 0 || AbsT(current, k) < AbsT(current, weakest))) weakest = k;
      if (weakest < 0 || AbsT(current, weakest) >= options.t_threshold) break;
      const double t = AbsT(current, weakest);
      model[weakest] = false;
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

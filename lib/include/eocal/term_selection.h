// Automatic term selection (`--terms=auto[:CANDIDATES]`, docs/statistics.md "Term selection"):
// which axis and range terms the data support, by forward selection with backward elimination,
// like TPOINT's fauto but with a stated criterion and the path reported.
//
// The criterion: a term enters when it lowers the Bayesian information criterion
//   BIC = n ln(chi2 / n) + k ln(n)     (n residual components, k determined parameters,
//                                       chi2 the sum of squared whitened residuals)
// most among the candidates and is significant (|value / sigma| >= t_threshold); a term in the
// model whose |t| falls below the threshold leaves. A candidate correlated beyond
// max_correlation with a term already in the model, in the covariance of the fit of both (the
// model with the candidate), is held out (the data cannot separate them).
//
// The default candidates (north_cw): CA NPAE TF TX; the harmonics of the results A, E and S with
// one component, the sine or cosine of A or E at frequencies 1 to max_harmonic_frequency (4 x 3
// x max_harmonic_frequency terms; Z results are E results with the opposite sign); the encoder
// centring terms ACEC ACES ECEC ECES; and RC RS with laser ranges.
// The selection runs on the base fit's inliers with plain least squares (so that every model is
// judged on the same observations); the final fit with the chosen terms uses the given options.
#ifndef EOCAL_TERM_SELECTION_H_
#define EOCAL_TERM_SELECTION_H_

#include <string>
#include <vector>

#include "eocal/observations.h"
#include "eocal/parameters.h"
#include "eocal/refine.h"

namespace eocal {

struct TermSelectionOptions {
  TermSet candidates{};  // empty: the default candidates above
  double t_threshold = 3.0;
  double max_correlation = 0.95;
  int max_harmonic_frequency = 5;  // of the default candidates (0: no harmonics)
};

struct TermSelectionStep {
  enum class Action { kStart, kEnter, kLeave, kHoldOut, kStop };
  Action action = Action::kStart;
  int term = -1;     // Term (-1 for start and stop)
  double bic = 0.0;  // of the model after the step
  double t = 0.0;    // the term's |value / sigma| (enter, leave)
  double sky_rms_arcsec = 0.0;
  std::string reason;  // why, in words
};
const char* TermSelectionActionName(TermSelectionStep::Action action);  // "enter", ...

struct TermSelection {
  TermSet selected{};
  TermSet candidates{};
  std::vector<TermSelectionStep> path;
  int num_observations = 0;  // the inliers the selection used
};

// Selects the terms of `base` (its own terms are ignored) on `set`. Throws eocal::Error as
// Refine() does.
TermSelection SelectTerms(const RefineOptions& base, const ObservationSet& set,
                          const TermSelectionOptions& options);

// The default candidates for `set` (above).
TermSet DefaultTermCandidates(const RefineOptions& base, const ObservationSet& set,
                              int max_harmonic_frequency);

// "CA NPAE TF" (the selected terms) or "none".
std::string SelectedTermsText(const TermSet& terms);

}  // namespace eocal

#endif  // EOCAL_TERM_SELECTION_H_

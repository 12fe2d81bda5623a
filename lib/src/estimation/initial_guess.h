// Internal: the refinement's initial guess: the weighted closed form straight from the solver's
// observations, iteratively reweighted against gross outliers, optionally followed by the paper's
// flow, or a given calibration.
#ifndef EOCAL_SRC_INITIAL_GUESS_H_
#define EOCAL_SRC_INITIAL_GUESS_H_

#include <string>
#include <vector>

#include "eocal/closed_form.h"
#include "eocal/refine.h"
#include "estimation/solver_state.h"

namespace eocal {
namespace internal {

// RefineOptions::paper_flow with its closed form on RefineOptions::num_threads: the closed forms
// and the paper's flow of a refinement (and of the svd and paper methods) use its threads.
PaperFlowOptions PaperFlowOnThreads(const RefineOptions& options);

// The closed form (closed_form.h) from the precomputed trigonometry at pitch offset d_rad,
// streaming over every stride-th observation: observation i is used with weight
// w_i * weight_scale * factor[i] when factor[i] > 0 (all when factor is null); weight_scale is
// WeightNormalization(set), computed once by the caller. Like EstimateClosedForm(): positions
// when at least 3 references are positions (gimbal points at the laser range, or at the reference
// range as a proxy), else directions.
void ClosedFormFromPointing(const ClosedFormOptions& options, const ObservationSet& set,
                            const PointingArray& obs, double d_rad,
                            const std::vector<double>* factor, int stride, double weight_scale,
                            Calibration* out);

// Iteratively reweighted closed form (Tukey weights on the residuals over their robust scale),
// for a guess that gross outliers do not spoil. Keeps *guess when the inliers are degenerate.
// weight_scale: WeightNormalization(set).
void RobustClosedForm(const RefineOptions& options, const ObservationSet& set,
                      const PointingArray& obs, double weight_scale, Calibration* guess);

// The initial guess of RefineOptions::initial_guess; *description says what it was.
// weight_scale: WeightNormalization(set) (a pass over the set: computed once by the caller).
Calibration ComputeInitialGuess(const RefineOptions& options, const ObservationSet& set,
                                const PointingArray& obs, double weight_scale,
                                std::string* description);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_INITIAL_GUESS_H_

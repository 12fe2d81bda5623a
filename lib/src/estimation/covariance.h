// Internal: the refinement's uncertainty: the normal matrix and the covariance in the free tangent
// coordinates (ceres::Covariance, DENSE_SVD, dropping the null space), its map to the 7 reported
// parameters and the terms, and the rule "a sigma, or the reason there is none".
#ifndef EOCAL_SRC_COVARIANCE_H_
#define EOCAL_SRC_COVARIANCE_H_

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <vector>

#include "eocal/refine.h"
#include "estimation/identifiability.h"
#include "estimation/problem_builder.h"

namespace eocal {
namespace internal {

// J^T J of the whitened residuals of `problem` in the coordinates of `tangent`; *cost receives
// the problem's cost (0.5 sum of squares, loss included).
Eigen::MatrixXd NormalMatrix(ceres::Problem* problem, const Tangent& tangent, int num_threads,
                             double* cost);

// The Jacobian of the 7 reported parameters (deg, length unit, deg) with respect to the tangent
// coordinates, at `state` (numerical for the Euler angles). Term columns are zero.
Eigen::MatrixXd TangentToParameters(const SolverState& state, const Tangent& tangent,
                                    AzimuthConvention convention);

// What the uncertainty step knows: the analysis, the (unscaled) tangent covariance if any, the
// variance factor, and why the translation is not free.
struct UncertaintyInputs {
  const Tangent* tangent = nullptr;
  const IdentifiabilityAnalysis* analysis = nullptr;
  const Eigen::MatrixXd* tangent_covariance = nullptr;  // null: no covariance
  double variance_factor = 1.0;
  bool translation_has_no_effect = false;
};

// Sigmas (or reasons), covariance and correlation of the 7 parameters; the terms with their
// sigmas; the correlation warnings.
void FillUncertainty(const RefineOptions& options, const SolverState& state,
                     const UncertaintyInputs& in, RefineResult* result, RefineSummary* summary);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_COVARIANCE_H_

// Internal: the refinement's uncertainty: the normal matrix and the covariance in the free tangent
// coordinates (ceres::Covariance, DENSE_SVD, dropping the null space), its map to the 7 reported
// parameters and the terms, and the rule "a sigma, or the reason there is none".
#ifndef EOCAL_SRC_COVARIANCE_H_
#define EOCAL_SRC_COVARIANCE_H_

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "eocal/refine.h"
#include "estimation/identifiability.h"
#include "estimation/problem_builder.h"

namespace eocal {
namespace internal {

using ParameterMatrix7 = Eigen::Matrix<double, kNumParameters, kNumParameters>;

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

// The phase "identifiability and covariance" of the final problem: what the data determine, the
// variance factor and its global test, and the parameters' and terms' uncertainty.
struct Uncertainty {
  Tangent tangent;                 // the free coordinates
  Eigen::MatrixXd normal_inverse;  // their unscaled covariance (pseudo-inverse), for the w-tests
  int num_free_parameters = 0, rank = 0, num_residuals = 0, redundancy = 0;
  double variance_factor = 1.0;
  GlobalTest global_test;
  std::vector<std::string> undetermined;       // one per null-space direction
  std::vector<std::string> weakly_determined;  // sigma beyond the practical bound
  std::vector<std::string> warnings;
  std::vector<RefineSummary::Correlation> strong_correlations;  // |r| > 0.9
  // Sigmas (or reasons), covariance and correlation of the 7 parameters (NaN where undetermined).
  std::array<std::optional<double>, kNumParameters> sigma;
  std::array<std::string, kNumParameters> sigma_reason;
  ParameterMatrix7 covariance = ParameterMatrix7::Constant(std::nan(""));
  ParameterMatrix7 correlation = ParameterMatrix7::Constant(std::nan(""));
  std::vector<TermEstimate> terms;  // the fitted terms with their sigmas
  // The covariance of every fitted quantity: the 7 parameters (their units) then the fitted
  // terms (each in its unit), NaN rows and columns where there is no sigma.
  Eigen::MatrixXd full_covariance;
  std::vector<std::string> full_names;
};

// The uncertainty of `problem` (built by `builder` on *state over the observations `use` of
// `obs`); `translation_has_no_effect` when every reference is a direction.
Uncertainty AnalyzeUncertainty(const RefineOptions& options, const ProblemBuilder& builder,
                               ceres::Problem* problem, const PointingArray& obs,
                               const std::vector<bool>& use, bool translation_has_no_effect,
                               AzimuthConvention convention, SolverState* state);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_COVARIANCE_H_

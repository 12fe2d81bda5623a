// Internal: what the data determine, from the normal matrix J^T J of the whitened residuals in the
// free tangent coordinates (plain Eigen, no Ceres). The columns are scaled to unit norm, and the
// singular values of the scaled Jacobian below rank_tolerance x the largest mark combinations the
// data do not determine (docs/refinement.md, "Identifiability").
#ifndef EOCAL_SRC_IDENTIFIABILITY_H_
#define EOCAL_SRC_IDENTIFIABILITY_H_

#include <Eigen/Core>
#include <string>
#include <vector>

namespace eocal {
namespace internal {

struct IdentifiabilityAnalysis {
  int rank = 0;
  // Unit null-space directions in unscaled tangent coordinates, and in scaled coordinates.
  std::vector<Eigen::VectorXd> null_vectors;
  std::vector<Eigen::VectorXd> null_scaled;
  // Relative singular values of determined but weak combinations (below 1e-4).
  std::vector<double> weak_singular_values;
  // "combination +0.71 tx -0.71 ty" per null-space direction (coefficients above 0.05).
  std::vector<std::string> undetermined;
  // The pseudo-inverse of the normal matrix on its determined subspace (the null directions
  // removed), computed in column-scaled coordinates: the unscaled tangent covariance before the
  // variance factor.
  Eigen::MatrixXd pseudo_inverse;

  // True when tangent coordinate `a` has no component in any null direction.
  bool IsCoordinateDetermined(int a) const;
  // True when the linear functional `row` (over tangent coordinates) is orthogonal to the null
  // space, i.e. estimable.
  bool IsEstimable(const Eigen::VectorXd& row) const;
};

IdentifiabilityAnalysis AnalyzeIdentifiability(const Eigen::MatrixXd& normal,
                                               const std::vector<std::string>& names,
                                               double rank_tolerance);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_IDENTIFIABILITY_H_
